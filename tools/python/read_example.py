#!/usr/bin/env python3
"""Reading a gearsfd recording from Python (no numpy needed).

Usage: read_example.py FILE.mcap [CASE_ID]

Lists the cases (with damper and sweep direction; failed points with their reason), then loads one
case's state history into plain lists:
  t_s[i]           simulated time of sample i in s
  states[name][i]  physical value of state `name` (x1_m, vx1_m_s, …) at sample i
and prints its summary. The message fields are documented in schemas/README.md; schema versions 1
and 2 are read (version 1 has no /case.damper, no /failure, no ppv_recorded_um).

Works on killed and truncated files too: gearsfd_mcap.scan recovers every complete chunk (as
gearsfd's own reader does) and says what it could not read. An unfinished recording is FILE.partial
(the producer renames it to FILE when it finishes): give that name to read it.
"""

from __future__ import annotations

import json
import os
import sys
from collections import defaultdict

import gearsfd_mcap as G


def damper_of(case: dict) -> str:
    """/case.damper (schema 2), else from the version-1 label."""
    if "damper" in case:
        return case["damper"]
    return {"with_sfd": "sfd", "without_sfd": "none", "linear_damper": "linear"}.get(case["label"], case["label"])


def load(path: str) -> tuple[dict[str, list[dict]], G.ScanResult]:
    """All recovered messages, decoded, grouped by topic, in file order; and what the scan saw."""
    by_topic: dict[str, list[dict]] = defaultdict(list)
    res = G.scan(path, lambda m: by_topic[m.topic].append(json.loads(m.data)))
    return by_topic, res


def state_history(messages: dict[str, list[dict]], case_id: int) -> tuple[list[float], dict[str, list[float]]]:
    t_s: list[float] = []
    states: dict[str, list[float]] = defaultdict(list)
    for block in messages["/state"]:
        if block["case_id"] != case_id:
            continue
        for i, row in enumerate(block["rows"]):
            t_s.append(block["t0_s"] + i * block["dt_s"])
            for name, value in zip(block["state_names"], row):
                states[name].append(value)
    return t_s, dict(states)


def main(argv: list[str]) -> int:
    if len(argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    path = argv[1]
    if not os.path.exists(path) and os.path.isfile(G.partial_path(path)):
        print(f"{path}: no such file, but {G.partial_path(path)} exists: the recording is unfinished "
              "(its producer is still writing it, or was killed or failed); give that file to read it",
              file=sys.stderr)
        return 1
    note = G.partial_note(path)
    if note:
        print(f"note: {note}", file=sys.stderr)
    try:
        messages, res = load(path)
    except (OSError, G.NotMcap, G.ForeignProducer) as e:
        print(f"{path}: cannot read as a gearsfd recording: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    if res.stop != "data_end":
        print(f"{argv[1]}: {res.stop} at offset {res.stop_offset} ({res.stop_what}); "
              f"read the {res.messages} messages of {res.complete_chunks} complete chunks", file=sys.stderr)
    elif res.end is None:
        print(f"{argv[1]}: no end record: the producer did not finish the file", file=sys.stderr)
    meta = res.metadata or {}
    print(f"gearsfd {meta.get('software_version', '?')}, schema version {meta.get('schema_version', '?')}, "
          f"preset {meta.get('preset', '(none recorded)')}")
    if "plan" in meta:
        plan = json.loads(meta["plan"])
        if "chains" in plan:
            print(f"plan: {plan['kind']}, {len(plan['speeds_rpm'])} speeds, {len(plan['cases'])} cases in "
                  f"{len(plan['chains'])} chains")
        else:
            # a single run's plan: its one case (kind "run"), no speed grid or chains
            print(f"plan: {plan['kind']}, {len(plan['cases'])} case")
    failures = {f["case_id"]: f for f in messages["/failure"]}
    cases = messages["/case"]
    print("cases:")
    for c in cases:
        failed = failures.get(c["case_id"])
        tail = f"  FAILED ({failed['kind']}): {failed['message']}" if failed else ""
        print(f"  {c['case_id']:>4}  {damper_of(c):<6} {c['sweep_direction']:<8} {c['speed_rpm']:8.1f} rpm"
              f"  T = {c['system_period_s']:.6g} s{tail}")
    if not cases:
        return 0 if res.stop == "data_end" else 3
    case_id = int(argv[2]) if len(argv) == 3 else cases[0]["case_id"]
    t_s, states = state_history(messages, case_id)
    print(f"case {case_id}: {len(t_s)} samples from {t_s[0] if t_s else 0:.6g} s to {t_s[-1] if t_s else 0:.6g} s")
    if t_s:
        x1 = states["x1_m"]
        print(f"  x1: min {min(x1):.4g} m, max {max(x1):.4g} m")
    for s in messages["/summary"]:
        if s["case_id"] == case_id:
            print(f"  motion: {s['motion_class']}" + (f" ({s['motion_reason']})" if "motion_reason" in s else "") +
                  ", PPV (µm): " + ", ".join(f"{k} {v:.3g}" for k, v in s["ppv_um"].items()))
            if "ppv_recorded_um" in s:
                print("  PPV of the recorded samples (µm): " +
                      ", ".join(f"{k} {v:.3g}" for k, v in s["ppv_recorded_um"].items()))
    if case_id in failures:
        print(f"  failed: {failures[case_id]['kind']}: {failures[case_id]['message']}")
    return 0 if res.stop == "data_end" and res.end is not None else 3


if __name__ == "__main__":
    sys.exit(main(sys.argv))
