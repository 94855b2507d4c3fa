#!/usr/bin/env python3
"""Checks the solver's layering (docs/architecture.md): each folder of solver/ includes only
headers of its own layer or lower ones, and no solver layer above remesh includes cooker/
or calibrate/ internals.

  common → fem, dem → coupling → model → remesh → output → run

Usage: scripts/check_layers.py [REPO]   (exit 0 clean, 1 with one line per violation)
"""
import re
import sys
from pathlib import Path

LEVEL = {"common": 0, "fem": 1, "dem": 1, "coupling": 2, "model": 3, "remesh": 4, "output": 5,
         "run": 6}
# Programs' internals a layer may use: the filler packs with the cooker.
PROGRAMS = {"cooker": "remesh", "calibrate": None}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def main(argv):
    repo = Path(argv[1]) if len(argv) > 1 else Path(__file__).resolve().parent.parent
    bad = []
    for path in sorted((repo / "solver").rglob("*.[ch]pp")):
        layer = path.relative_to(repo / "solver").parts[0]
        if layer not in LEVEL:
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            parts = m.group(1).split("/")
            where = f"{path.relative_to(repo)}:{n}"
            if parts[0] == "solver" and len(parts) > 2 and parts[1] in LEVEL:
                other = parts[1]
                if other != layer and LEVEL[other] >= LEVEL[layer]:
                    bad.append(f"{where}: {layer} includes {m.group(1)} (layer {other} is not below)")
            elif parts[0] in PROGRAMS and PROGRAMS[parts[0]] != layer:
                bad.append(f"{where}: {layer} includes {m.group(1)} ({parts[0]} internals)")
    for b in bad:
        print(b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
