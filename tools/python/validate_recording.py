#!/usr/bin/env python3
"""Validate a gearsfd recording with the official MCAP reader and jsonschema.

Usage: validate_recording.py FILE.mcap

Checks, failing (exit status 1) on the first kind of problem found in any message:
  * the file opens with the official `mcap` reader, CRCs included, and has its summary;
  * a `gearsfd` metadata record with software_version, schema_version, command_line and
    config_toml, and a schema_version this script knows;
  * every channel uses message encoding "json" and a "jsonschema" schema, and every embedded
    schema is a valid JSON Schema;
  * every message is valid JSON without NaN/Infinity and validates against its channel's
    embedded schema;
  * log_time is strictly increasing in file order and publish_time == log_time
    (schemas/README.md, "log_time");
  * the message count equals the summary's statistics.
Prints the message count per topic.
"""

from __future__ import annotations

import json
import sys
from collections import Counter

import jsonschema
from mcap.reader import make_reader

SUPPORTED_SCHEMA_VERSIONS = {"1"}
METADATA_KEYS = ("software_version", "schema_version", "command_line", "config_toml")
MAX_REPORTED = 20


def _reject_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name} in message")


def validate(path: str) -> tuple[Counter, list[str]]:
    errors: list[str] = []
    counts: Counter = Counter()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            return counts, [f"{path}: no summary section (file truncated or not finished)"]

        gearsfd_meta = [m for m in reader.iter_metadata() if m.name == "gearsfd"]
        if len(gearsfd_meta) != 1:
            errors.append(f"expected one `gearsfd` metadata record, found {len(gearsfd_meta)}")
        else:
            meta = gearsfd_meta[0].metadata
            for key in METADATA_KEYS:
                if key not in meta:
                    errors.append(f"`gearsfd` metadata has no key {key!r}")
            version = meta.get("schema_version")
            if version is not None and version not in SUPPORTED_SCHEMA_VERSIONS:
                errors.append(f"unsupported schema_version {version!r}")

        validators: dict[int, jsonschema.protocols.Validator] = {}
        for schema_id, schema in summary.schemas.items():
            if schema.encoding != "jsonschema":
                errors.append(f"schema {schema.name}: encoding {schema.encoding!r}, expected 'jsonschema'")
                continue
            try:
                doc = json.loads(schema.data)
                cls = jsonschema.validators.validator_for(doc)
                cls.check_schema(doc)
                validators[schema_id] = cls(doc)
            except (ValueError, jsonschema.SchemaError) as e:
                errors.append(f"schema {schema.name} is not a valid JSON Schema: {e}")
        for channel in summary.channels.values():
            if channel.message_encoding != "json":
                errors.append(f"channel {channel.topic}: encoding {channel.message_encoding!r}, expected 'json'")

        last_log_time = None
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            counts[channel.topic] += 1
            where = f"{channel.topic} message #{message.sequence} (log_time {message.log_time})"
            if last_log_time is not None and message.log_time <= last_log_time:
                errors.append(f"{where}: log_time not increasing (previous {last_log_time})")
            last_log_time = message.log_time
            if message.publish_time != message.log_time:
                errors.append(f"{where}: publish_time {message.publish_time} != log_time")
            if schema is None or schema.id not in validators:
                errors.append(f"{where}: channel has no usable schema")
                continue
            try:
                doc = json.loads(message.data, parse_constant=_reject_constant)
            except ValueError as e:
                errors.append(f"{where}: not valid JSON: {e}")
                continue
            for err in validators[schema.id].iter_errors(doc):
                field = "/".join(str(p) for p in err.absolute_path) or "(message)"
                errors.append(f"{where}: {schema.name} at {field}: {err.message}")

        stats = summary.statistics
        total = sum(counts.values())
        if stats is not None and stats.message_count != total:
            errors.append(f"read {total} messages but the summary counts {stats.message_count}")
    return counts, errors


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = argv[1]
    try:
        counts, errors = validate(path)
    except Exception as e:  # the official reader refused the file
        print(f"{path}: cannot read as MCAP: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    for topic in sorted(counts):
        print(f"{topic}\t{counts[topic]}")
    print(f"total\t{sum(counts.values())}")
    if errors:
        for e in errors[:MAX_REPORTED]:
            print(f"error: {e}", file=sys.stderr)
        if len(errors) > MAX_REPORTED:
            print(f"error: … and {len(errors) - MAX_REPORTED} more", file=sys.stderr)
        print(f"{path}: INVALID ({len(errors)} problems)", file=sys.stderr)
        return 1
    print(f"{path}: valid", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
