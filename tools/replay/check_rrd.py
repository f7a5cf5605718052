#!/usr/bin/env python3
"""Check a replayed .rrd with Rerun's own reader (rerun-sdk, see requirements.txt).

Usage: check_rrd.py FILE.rrd EXPECTED.tsv

EXPECTED.tsv lists `entity path<TAB>rows` (lines starting with # are comments), e.g.
tests/reference-entities.tsv for the committed reference recording. Every listed entity path
must exist in the recording store of FILE.rrd with exactly that many rows (summed over its
chunks, static and temporal), and the recording must hold no other entity paths (Rerun's own
`/__properties` excepted). Prints one line per problem and a closing line
`rrd check: N passed, M failed`; exit 0 when nothing failed, 1 otherwise, 2 on a usage error.
"""

from __future__ import annotations

import sys
from collections import Counter


def expected_rows(path: str) -> dict[str, int]:
    rows: dict[str, int] = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.rstrip("\n")
            if not line or line.startswith("#"):
                continue
            entity, n = line.split("\t")
            rows["/" + entity.lstrip("/")] = int(n)
    return rows


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    from rerun.experimental import RrdReader

    rows: Counter[str] = Counter()
    reader = RrdReader(argv[1])
    for chunk in reader.stream():
        rows[chunk.entity_path] += chunk.num_rows
    expected = expected_rows(argv[2])
    passed = failed = 0
    for entity, n in sorted(expected.items()):
        if rows.get(entity) == n:
            passed += 1
        else:
            failed += 1
            print(f"{entity}: expected {n} rows, found {rows.get(entity, 'no entity')}")
    for entity in sorted(set(rows) - set(expected) - {"/__properties"}):
        failed += 1
        print(f"{entity}: in the .rrd ({rows[entity]} rows) but not expected")
    print(f"rrd check: {passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
