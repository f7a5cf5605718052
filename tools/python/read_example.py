#!/usr/bin/env python3
"""Reading a gearsfd recording from Python (no numpy needed).

Usage: read_example.py FILE.mcap [CASE_ID]

Lists the cases, then loads one case's state history into plain lists:
  t_s[i]           simulated time of sample i in s
  states[name][i]  physical value of state `name` (x1_m, vx1_m_s, …) at sample i
and prints its summary. The message fields are documented in schemas/README.md.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict

from mcap.reader import make_reader


def load(path: str) -> dict[str, list[dict]]:
    """All messages of the recording, decoded, grouped by topic, in file order."""
    by_topic: dict[str, list[dict]] = defaultdict(list)
    with open(path, "rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            by_topic[channel.topic].append(json.loads(message.data))
    return by_topic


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
    messages = load(argv[1])
    cases = messages["/case"]
    print("cases:")
    for c in cases:
        print(f"  {c['case_id']:>4}  {c['label']:<12} {c['sweep_direction']:<8} {c['speed_rpm']:8.1f} rpm"
              f"  T = {c['system_period_s']:.6g} s")
    if not cases:
        return 0
    case_id = int(argv[2]) if len(argv) == 3 else cases[0]["case_id"]
    t_s, states = state_history(messages, case_id)
    print(f"case {case_id}: {len(t_s)} samples from {t_s[0] if t_s else 0:.6g} s to {t_s[-1] if t_s else 0:.6g} s")
    if t_s:
        x1 = states["x1_m"]
        print(f"  x1: min {min(x1):.4g} m, max {max(x1):.4g} m")
    for s in messages["/summary"]:
        if s["case_id"] == case_id:
            print(f"  motion: {s['motion_class']}, PPV (µm): " +
                  ", ".join(f"{k} {v:.3g}" for k, v in s["ppv_um"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
