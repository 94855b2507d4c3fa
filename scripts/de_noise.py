#!/usr/bin/python3
"""Non-affine velocity noise of the DEs of a solver run (results.h5), frame by frame.

usage: scripts/de_noise.py RUN_DIR [--box X0 X1 Y0 Y1] [--frames K ...] [--json out.json]

For each DE that is not coupled and has at least six intact beams, fits an affine velocity
field v = a + G (x − x_i) over its beam neighbours (least squares) and takes |v_i − a|:
what the DE moves unlike its neighbourhood. A continuum-like state (a wave passing a
packing) gives a few percent of the particle speeds; a part that starts out of balance
rings at the lattice's own frequencies and shows it here long after the event. Prints,
per frame, the count, median and rms over the DEs whose centre lies in the box (x-y, m;
default everything), and the number of broken beams, as JSON lines.
Uses the Debian python3-h5py / numpy (run with /usr/bin/python3).
"""
import argparse
import json
import sys

import h5py
import numpy as np


def residuals(g, box):
    x = g["de/position"][...]
    v = g["de/velocity"][...]
    coupled = g["de/coupled"][...].astype(bool) if "de/coupled" in g else np.zeros(len(x), bool)
    pairs = g["beams/pairs"][...]
    broken = g["beams/broken"][...].astype(bool)
    pairs = pairs[~broken]
    inside = np.ones(len(x), bool)
    if box is not None:
        x0, x1, y0, y1 = box
        inside = (x[:, 0] > x0) & (x[:, 0] < x1) & (x[:, 1] > y0) & (x[:, 1] < y1)
    neighbours = {}
    for i, j in pairs:
        if inside[i] or inside[j]:
            neighbours.setdefault(i, []).append(j)
            neighbours.setdefault(j, []).append(i)
    out = []
    for i in np.where(inside & ~coupled)[0]:
        nb = neighbours.get(i, [])
        if len(nb) < 6:
            continue
        idx = np.array(nb)
        a = np.hstack([np.ones((len(idx), 1)), x[idx] - x[i]])
        coef, *_ = np.linalg.lstsq(a, v[idx], rcond=None)
        out.append(np.linalg.norm(v[i] - coef[0]))
    return np.array(out), int(broken.sum())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("--box", type=float, nargs=4, metavar=("X0", "X1", "Y0", "Y1"))
    ap.add_argument("--frames", nargs="*", help="frame keys (default: all)")
    ap.add_argument("--json", help="also write the rows to this file")
    args = ap.parse_args()
    try:
        f = h5py.File(args.run + "/results.h5", "r")
    except OSError as e:
        print(f"de_noise.py: cannot open {args.run}/results.h5: {e}", file=sys.stderr)
        return 2
    keys = sorted(f["/frames"].keys(), key=int)
    if args.frames:
        missing = [k for k in args.frames if k not in f["/frames"]]
        if missing:
            print(f"de_noise.py: no frame {missing[0]} in {args.run} (0..{keys[-1]})",
                  file=sys.stderr)
            return 2
        keys = args.frames
    rows = []
    for k in keys:
        g = f[f"/frames/{k}"]
        if "beams" not in g:
            continue
        r, broken = residuals(g, args.box)
        row = {"frame": int(k), "time": float(g.attrs["time"]), "des": int(len(r)),
               "median_m_s": float(np.median(r)) if len(r) else None,
               "rms_m_s": float(np.sqrt((r ** 2).mean())) if len(r) else None,
               "broken_beams": broken}
        rows.append(row)
        print(json.dumps(row))
    if args.json:
        with open(args.json, "w") as out:
            json.dump(rows, out, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
