#!/usr/bin/env python3
"""Validate a gearsfd recording with the official MCAP record parsers and jsonschema.

Usage: validate_recording.py FILE.mcap [FILE.mcap …]  (several files: each reported in turn; exit code the worst)

Prints the message count per topic and, as the last line on stdout, `FILE: VERDICT`. The
verdicts and exit codes are the ones of `gearsfd-analyze verify` (the same rules, in the same
order; a Rust test feeds both the same damaged files and compares):

  complete                                  0  whole, end record "complete", every case finished
  interrupted                               3  whole, end record "interrupted" (Ctrl-C)
  truncated: N complete chunks recovered    3  the file ends early (a killed producer, a partial
                                               copy; a chunk whose length is still the writer's
                                               placeholder 2^64 - 1); every recovered message is
                                               valid
  invalid                                   1  a message is not JSON (also: a non-finite literal
                                               NaN/Infinity/-Infinity, or arrays and objects nested
                                               deeper than MAX_JSON_DEPTH = 64 levels), fails its
                                               schema or a cross-field rule, comes before its
                                               /case, repeats a case id or breaks
                                               the strict log_time order within its case; a damaged
                                               record or chunk; a damaged summary section or footer;
                                               bytes after the closing magic; a whole file without
                                               the producer's end record (its writer failed), or
                                               whose counts disagree with it or with the summary
                                               statistics; a "complete" file with a case without
                                               /summary (or /failure), or without any case
  unreadable                                1  cannot be opened, no MCAP magic at the start, no
                                               `gearsfd` metadata record (another producer's file),
                                               a metadata key missing, an unknown schema_version

How the file is read (gearsfd_mcap.py): from the start, record by record, as gearsfd's own reader
does; chunks are accepted whole or not at all, so a truncated file yields every complete chunk and
never a raw reader exception. Policy on the MCAP spec's magic and summary rules: the leading magic
must be exact (a flipped byte there: unreadable); a flipped byte in the header record or anywhere
else is damage (invalid, or unreadable when it hides the metadata record); after the data end
record (whose data-section CRC must match when stored) the summary section must parse, the footer
must point at it and match its CRC, the closing magic must follow the footer and the file must end
there. So an appended copy of the file and any appended bytes are both invalid ("bytes after the
closing magic"), and a file cut inside the summary section or footer is truncated (all its chunks
recovered). This script also checks two things that live inside CRC-checked chunks (so damage
cannot make it disagree with the Rust verdict): message encoding "json" / schema encoding
"jsonschema", and publish_time == log_time.

Schemas: every message is validated against the published schema of the file's schema version,
the same files gearsfd-analyze uses: version 5 = schemas/*.json of this repository, versions 1 to 4 =
tools/analyze/schemas/v1/ … v4/*.json (the last schemas of those versions). A copy of this
script outside the repository falls back to the schemas embedded in the file, and says so.

Recording lifecycle (schemas/README.md): a producer writes FILE.partial and renames it to FILE when
it finishes. A .partial file is read like any other (a note says it is unfinished); a missing FILE
whose FILE.partial exists is unreadable, and the problem names the .partial.
"""

from __future__ import annotations

import json
import os
import re
import sys
from collections import Counter

import jsonschema

import gearsfd_mcap as G

CURRENT_SCHEMA_VERSION = "5"
SUPPORTED_SCHEMA_VERSIONS = {"1", "2", "3", "4", "5"}
METADATA_KEYS = ("software_version", "schema_version", "command_line", "config_toml")
# topic -> (schema name, file) (schemas/README.md); /failure arrives with schema version 2
TOPICS_V1 = {
    "/case": ("gearsfd.Case", "case.json"),
    "/state": ("gearsfd.StateBlock", "state_block.json"),
    "/poincare": ("gearsfd.PoincareSet", "poincare.json"),
    "/sfd/pressure": ("gearsfd.SfdPressure", "sfd_pressure.json"),
    "/stability/floquet": ("gearsfd.FloquetResult", "floquet.json"),
    "/stability/lyapunov": ("gearsfd.LyapunovResult", "lyapunov.json"),
    "/summary": ("gearsfd.CaseSummary", "summary.json"),
    "/sweep": ("gearsfd.SweepResult", "sweep.json"),
}
TOPICS_V2 = {**TOPICS_V1, "/failure": ("gearsfd.CaseFailure", "failure.json")}
# /map arrives with schema version 3 (maps), /modes with version 4
TOPICS_V3 = {**TOPICS_V2, "/map": ("gearsfd.MapResult", "map.json")}
# version 5 changes /stability/lyapunov (method; the QR fields absent for Floquet-derived exponents)
TOPICS_V4 = {**TOPICS_V3, "/modes": ("gearsfd.ModesResult", "modes.json")}
TOPICS = {"1": TOPICS_V1, "2": TOPICS_V2, "3": TOPICS_V3, "4": TOPICS_V4, "5": TOPICS_V4}
REPOSITORY = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCHEMA_DIRS = {
    "1": os.path.join(REPOSITORY, "tools", "analyze", "schemas", "v1"),
    "2": os.path.join(REPOSITORY, "tools", "analyze", "schemas", "v2"),
    "3": os.path.join(REPOSITORY, "tools", "analyze", "schemas", "v3"),
    "4": os.path.join(REPOSITORY, "tools", "analyze", "schemas", "v4"),
    "5": os.path.join(REPOSITORY, "schemas"),
}
FINISHING_TOPICS = ("/summary", "/failure")
MAX_REPORTED = 20
STATE_DIM = 16
# Deepest nesting of arrays and objects accepted in a message (and in a schema). The gearsfd messages and
# schemas nest fewer than 10 levels; the limit keeps json.loads and jsonschema, which both recurse once
# per level, far from Python's recursion limit (a 100 000-deep array would raise RecursionError).
MAX_JSON_DEPTH = 64
# A JSON string (closing quote optional, so an unterminated string swallows the rest) or a bracket
_JSON_TOKEN = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"?|[\[\]{}]', re.DOTALL)
_OPEN = frozenset(b"[{")
_CLOSE = frozenset(b"]}")


def _reject_constant(name: str) -> float:
    """json.loads' parse_constant: the literals NaN, Infinity and -Infinity are not JSON."""
    raise ValueError(f"non-finite literal {name} (JSON allows only finite numbers)")


def nested_deeper_than(data: bytes, limit: int = MAX_JSON_DEPTH) -> bool:
    """Whether the JSON text `data` nests arrays and objects more than `limit` levels deep, measured
    iteratively on the raw bytes (no recursion): `[` and `{` outside strings open a level, `]` and `}`
    close one. Malformed text is left to the parser."""
    if data.count(b"[") + data.count(b"{") <= limit:
        return False
    depth = 0
    for token in _JSON_TOKEN.finditer(data):
        c = data[token.start()]
        if c in _OPEN:
            depth += 1
            if depth > limit:
                return True
        elif c in _CLOSE:
            depth = max(0, depth - 1)
    return False


def load_json(data: bytes):
    """json.loads of a message or schema, refusing without recursion what the parser or jsonschema
    cannot take: ValueError names a nesting deeper than MAX_JSON_DEPTH or a non-finite literal."""
    if nested_deeper_than(data):
        raise ValueError(f"arrays and objects nested deeper than {MAX_JSON_DEPTH} levels (the limit of this "
                         "validator; the gearsfd messages need fewer than 10)")
    try:
        return json.loads(data, parse_constant=_reject_constant)
    except RecursionError:  # not expected within MAX_JSON_DEPTH; never a traceback
        raise ValueError("nested too deeply for the JSON parser") from None


def invariant_problem(topic: str, doc: dict) -> str | None:
    """The cross-field rules the schemas cannot express (src/record/messages.rs, Invariants)."""
    if topic == "/state" and not doc["rows"]:
        return "rows is empty"
    if topic == "/poincare" and len(doc["t_s"]) != len(doc["points"]):
        return f"t_s has {len(doc['t_s'])} entries but points has {len(doc['points'])}"
    if topic == "/sfd/pressure":
        expected = len(doc["theta_rad"]) * len(doc["z_m"])
        if len(doc["pressure_pa"]) != expected or expected == 0:
            return f"pressure_pa has {len(doc['pressure_pa'])} entries, expected {expected} (> 0)"
    if topic == "/stability/floquet":
        re, im = doc["multipliers_re"], doc["multipliers_im"]
        if len(re) != len(im) or not re:
            return f"multipliers_re has {len(re)} entries and multipliers_im {len(im)} (must agree, > 0)"
    if topic == "/modes" and len(doc["modes"]) > STATE_DIM:
        return f"modes has {len(doc['modes'])} entries, at most {STATE_DIM}"
    if topic == "/stability/lyapunov":
        k = len(doc["exponents_1_s"])
        if k == 0 or k > STATE_DIM or len(doc["exponents_per_period"]) != k:
            return f"exponents_1_s has {k} entries and exponents_per_period {len(doc['exponents_per_period'])}"
        method = doc.get("method", "qr")
        if method == "floquet":
            for name in ("settle_periods", "accumulated_periods", "convergence_1_s", "history", "spread_1_s",
                         "pair_spread_1_s", "extensions", "from_orbit"):
                if name in doc:
                    return f'{name} is present but method is "floquet" (QR fields only)'
            if "period_n" not in doc:
                return 'period_n is absent but method is "floquet"'
            return None
        h = doc["history"]
        if len(h["time_s"]) != len(h["exponents_1_s"]):
            return "history.time_s and history.exponents_1_s differ in length"
        for i, row in enumerate(h["exponents_1_s"]):
            if len(row) != k:
                return f"history.exponents_1_s[{i}] has {len(row)} entries, expected {k}"
    if topic == "/sweep" and "forward_case_ids" in doc:
        n = len(doc["speeds_rpm"])
        for name in ("forward_case_ids", "backward_case_ids"):
            ids = doc[name]
            if ids and len(ids) != n:
                return f"{name} has {len(ids)} entries, speeds_rpm {n}"
    return None


_PUBLISHED: dict[tuple[str, str], bytes | None] = {}


def published_schema(version: str, file: str) -> bytes | None:
    """The published schema `file` of schema `version`, or None outside the repository."""
    key = (version, file)
    if key not in _PUBLISHED:
        try:
            with open(os.path.join(SCHEMA_DIRS[version], file), "rb") as f:
                _PUBLISHED[key] = f.read()
        except OSError:
            _PUBLISHED[key] = None
    return _PUBLISHED[key]


class Checker:
    def __init__(self):
        self.counts: Counter = Counter()
        self.problems: list[str] = []
        self.notes: list[str] = []
        self.invalid_messages = 0
        self.cases: set[int] = set()
        self.finished: set[int] = set()
        self.last_log_time: dict[int, int] = {}
        self.validators: dict[bytes, object] = {}
        # the schemas of the file's version; a file cut before its metadata: the current version
        self.version = CURRENT_SCHEMA_VERSION

    def metadata(self, meta: dict) -> None:
        v = meta.get("schema_version")
        if v in SUPPORTED_SCHEMA_VERSIONS:
            self.version = v

    def validator(self, m: G.RawMessage, file: str):
        text = published_schema(self.version, file)
        if text is None:
            if not any("embedded" in n for n in self.notes):
                self.notes.append(f"the published schemas of version {self.version} are not at "
                                  f"{SCHEMA_DIRS[self.version]}; validating against the schemas embedded in the file")
            text = m.schema_data
        v = self.validators.get(text)
        if v is None:
            doc = load_json(text)
            cls = jsonschema.validators.validator_for(doc)
            try:
                cls.check_schema(doc)
            except RecursionError:  # not expected within MAX_JSON_DEPTH
                raise ValueError("nested too deeply for jsonschema") from None
            v = cls(doc)
            self.validators[text] = v
        return v

    def message_problem(self, m: G.RawMessage, doc) -> str | None:
        entry = TOPICS[self.version].get(m.topic)
        if entry is None:
            return f"unknown topic {m.topic}"
        expected, file = entry
        if m.schema_name != expected:
            return f"schema {m.schema_name!r}, expected {expected!r}"
        if m.message_encoding != "json" or m.schema_encoding != "jsonschema":
            return f"encodings {m.message_encoding!r}/{m.schema_encoding!r}, expected 'json'/'jsonschema'"
        if doc is None:
            return "not valid JSON"
        try:
            validator = self.validator(m, file)
        except (ValueError, jsonschema.SchemaError) as e:
            return f"embedded schema {m.schema_name} is not a valid JSON Schema: {e}"
        try:
            for err in validator.iter_errors(doc):
                where = "/".join(str(p) for p in err.absolute_path) or "(message)"
                return f"{m.schema_name} at {where}: {err.message}"
        except RecursionError:  # not expected within MAX_JSON_DEPTH; never a traceback
            return f"{m.schema_name}: nested too deeply for jsonschema"
        return invariant_problem(m.topic, doc)

    def __call__(self, m: G.RawMessage) -> None:
        self.counts[m.topic] += 1
        where = f"{m.topic} message #{m.sequence} (log_time {m.log_time})"
        bad = []
        try:
            doc = load_json(m.data)
        except ValueError as e:
            doc = None
            bad.append(f"not valid JSON: {e}")
        if doc is not None:
            p = self.message_problem(m, doc)
            if p:
                bad.append(p)
        if m.publish_time != m.log_time:
            bad.append(f"publish_time {m.publish_time} != log_time")
        case_id = doc.get("case_id") if isinstance(doc, dict) else None
        if isinstance(case_id, int) and not isinstance(case_id, bool) and 0 <= case_id <= 0xFFFFFFFF:
            if m.topic == "/case":
                if case_id in self.cases:
                    bad.append(f"case {case_id} announced twice")
                self.cases.add(case_id)
            elif m.topic != "/sweep" and case_id not in self.cases:
                bad.append(f"case {case_id} has no /case message before it")
            prev = self.last_log_time.get(case_id)
            if prev is not None and m.log_time <= prev:
                bad.append(f"log_time not increasing within case {case_id} (previous {prev})")
            self.last_log_time[case_id] = m.log_time
            if m.topic in FINISHING_TOPICS:
                self.finished.add(case_id)
        if bad:
            self.invalid_messages += 1
            self.problems.extend(f"{where}: {b}" for b in bad)


def verdict_of(path: str) -> tuple[str, Counter, list[str]]:
    """(verdict, messages per topic, problems) of the recording at `path`; remarks that do not
    change the verdict go to stderr."""
    verdict, counts, problems, notes = _verdict(path)
    for n in notes:
        print(f"note: {n}", file=sys.stderr)
    return verdict, counts, problems


def _verdict(path: str) -> tuple[str, Counter, list[str], list[str]]:
    checker = Checker()
    try:
        res = G.scan(path, checker, check_tail=True, on_metadata=checker.metadata)
    except FileNotFoundError:
        partial = G.partial_path(path)
        if os.path.isfile(partial):
            return "unreadable", checker.counts, [
                f"no such file, but {partial} exists: the recording is unfinished (its producer is still "
                "writing it, or was killed or failed); give that file to read what it holds"], checker.notes
        return "unreadable", checker.counts, ["no such file"], checker.notes
    except IsADirectoryError:
        return "unreadable", checker.counts, ["is a directory, not a recording"], checker.notes
    except OSError as e:
        return "unreadable", checker.counts, [f"cannot read: {e}"], checker.notes
    except G.NotMcap:
        return "unreadable", checker.counts, ["not an MCAP file (it does not start with the MCAP magic bytes)"], checker.notes
    except G.ForeignProducer as e:
        return "unreadable", checker.counts, [f"not a gearsfd recording: no `gearsfd` metadata record (header library {e})"], checker.notes
    problems = checker.problems
    if res.metadata is None:
        problems.insert(0, "no `gearsfd` metadata record could be read (the file is cut or damaged before it)")
        return "unreadable", checker.counts, problems, checker.notes
    missing = [k for k in METADATA_KEYS if k not in res.metadata]
    if missing:
        return "unreadable", checker.counts, [f"the `gearsfd` metadata record has no key {missing[0]!r}"], checker.notes
    version = res.metadata["schema_version"]
    if version not in SUPPORTED_SCHEMA_VERSIONS:
        return "unreadable", checker.counts, [f"recording schema_version {version!r} is not supported"], checker.notes
    if not res.library.startswith("gearsfd"):
        problems.append(f"the MCAP header names the library {res.library!r}, not gearsfd")
        checker.invalid_messages += 1
    n = res.messages
    structural = None
    if res.stop == "truncated":
        problems.append(f"the file is cut: {res.stop_what}")
        structural = f"truncated: {res.complete_chunks} complete chunks recovered"
    elif res.stop == "damaged":
        problems.append(f"damaged record at offset {res.stop_offset}: {res.stop_what}")
        structural = "invalid"
    else:
        if res.data_crc_stored != 0 and res.data_crc_stored != res.data_crc_computed:
            problems.append(f"data section CRC {res.data_crc_computed:08x} does not match the data end record's {res.data_crc_stored:08x}")
            structural = "invalid"
        if res.tail == "intact":
            c = res.statistics_message_count
            if c is not None and c != n:
                problems.append(f"read {n} messages but the summary statistics count {c}")
                structural = "invalid"
        elif res.tail == "truncated":
            problems.append(f"the file is cut after the data: {res.tail_what}")
            if structural is None:
                structural = f"truncated: {res.complete_chunks} complete chunks recovered"
        elif res.tail == "damaged":
            problems.append(f"summary section or footer damaged at offset {res.tail_offset}: {res.tail_what}")
            structural = "invalid"
        elif res.tail == "trailing":
            problems.append(f"{res.tail_what} bytes after the closing magic at offset {res.tail_offset} "
                            "(an appended copy or appended data): an MCAP file ends with its closing magic")
            structural = "invalid"
    whole = structural is None
    status = res.end.get("status") if res.end else None
    if whole:
        if res.end is None:
            problems.append("no `gearsfd.end` record: the producer did not finish the file (its writer failed)")
        else:
            count = res.end.get("message_count")
            if count is not None and count.isdigit() and int(count) != n:
                problems.append(f"read {n} messages but the end record counts {count}")
            if status == "complete":
                if not checker.cases:
                    problems.append("a complete recording without any /case message")
                for case_id in sorted(checker.cases - checker.finished):
                    problems.append(f"case {case_id} has no /summary in a complete recording")
    if checker.invalid_messages > 0 or (whole and problems):
        verdict = "invalid"
    elif structural is not None:
        verdict = structural
    elif status == "complete":
        verdict = "complete"
    elif status == "interrupted":
        verdict = "interrupted"
    else:
        verdict = "invalid"
    return verdict, checker.counts, problems, checker.notes


def exit_code(verdict: str) -> int:
    if verdict == "complete":
        return 0
    if verdict == "interrupted" or verdict.startswith("truncated"):
        return 3
    return 1


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    # several files: each is reported as one would be; the exit code is the worst (1 over 3 over 0)
    codes = [validate_one(path) for path in argv[1:]]
    return 1 if 1 in codes else max(codes)


def validate_one(path: str) -> int:
    note = G.partial_note(path)
    if note:
        print(f"note: {note}", file=sys.stderr)
    verdict, counts, problems = verdict_of(path)
    for topic in sorted(counts):
        print(f"{topic}\t{counts[topic]}")
    print(f"total\t{sum(counts.values())}")
    for p in problems[:MAX_REPORTED]:
        print(f"problem: {p}", file=sys.stderr)
    if len(problems) > MAX_REPORTED:
        print(f"problem: … and {len(problems) - MAX_REPORTED} more", file=sys.stderr)
    print(f"{path}: {verdict}")
    return exit_code(verdict)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
