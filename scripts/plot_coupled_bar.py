#!/usr/bin/python3
"""Coupled-bar comparison (paper sec. 6.1, Figures 17-18).

usage: scripts/plot_coupled_bar.py COUPLED_DIR FE_DIR DE_DIR [-o figure.png] [--json out.json]

Reads the three runs' results.h5 and prints, as JSON:
  peak reaction of each run (clamp, z), the coupled run's peak deviation from the FE-only
  and DE-only runs, and the interface continuity |u*_M - u*_m| / max |u*| at the probe.
Writes a PNG with the three reaction histories and the two interface displacements.
Uses the Debian python3-h5py / numpy / matplotlib (run with /usr/bin/python3).
"""
import argparse
import json
import sys

import h5py
import numpy as np


def history(run_dir, bc="clamp"):
    with h5py.File(f"{run_dir}/results.h5", "r") as f:
        t = f["/history/time"][...]
        r = f[f"/history/reaction/{bc}"][...]
        series = {k: f[f"/history/series/{k}"][...] for k in f["/history/series"].keys()}
    return t, r, series


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("coupled")
    ap.add_argument("fe")
    ap.add_argument("de")
    ap.add_argument("-o", "--output", default=None, help="PNG to write")
    ap.add_argument("--json", default=None, help="also write the numbers here")
    ap.add_argument("--probe", default="interface_centre")
    a = ap.parse_args()

    runs = {name: history(d) for name, d in (("coupled", a.coupled), ("fe", a.fe), ("de", a.de))}
    peak = {name: float(np.max(np.abs(r[:, 2]))) for name, (t, r, s) in runs.items()}
    out = {
        "peak_reaction_N": peak,
        "coupled_vs_fe": abs(peak["coupled"] - peak["fe"]) / peak["fe"],
        "coupled_vs_de": abs(peak["coupled"] - peak["de"]) / peak["de"],
        "fe_vs_de": abs(peak["fe"] - peak["de"]) / peak["fe"],
    }
    t, r, s = runs["coupled"]
    ufe, ude = s[f"{a.probe}_fe"], s[f"{a.probe}_de"]
    scale = float(np.max(np.linalg.norm(ufe, axis=1)))
    gap = np.linalg.norm(ufe - ude, axis=1)
    out["interface_max_displacement_m"] = scale
    out["interface_continuity"] = float(np.max(gap) / scale) if scale > 0 else 0.0
    if "interface_gap" in s:
        g = s["interface_gap"]
        out["interface_gap_all_points"] = float(np.max(g[:, 0]) / np.max(g[:, 1]))
    work = s.get("work_coupling")
    if work is not None:
        out["coupling_work_J"] = float(np.max(np.abs(work)))
    text = json.dumps(out, indent=2)
    print(text)
    if a.json:
        with open(a.json, "w") as f:
            f.write(text + "\n")

    if a.output:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
        for name, style in (("fe", "-"), ("de", "--"), ("coupled", ":")):
            tt, rr, _ = runs[name]
            ax1.plot(tt * 1e6, -rr[:, 2] / 1e3, style, label={"fe": "FEM", "de": "DEM",
                                                                 "coupled": "FEM/DEM"}[name])
        ax1.set_xlabel("time [us]")
        ax1.set_ylabel("clamp reaction -R_z [kN]")
        ax1.set_title("Reaction force (cf. paper Fig. 17)")
        ax1.legend()
        ax2.plot(t * 1e6, ufe[:, 2] * 1e6, "-", label="u*_M (FE side)")
        ax2.plot(t * 1e6, ude[:, 2] * 1e6, "--", label="u*_m (DE side)")
        ax2.set_xlabel("time [us]")
        ax2.set_ylabel("u_z at the interface centre [um]")
        ax2.set_title(f"Interface continuity: max gap {out['interface_continuity']:.2e} of max |u|")
        ax2.legend()
        fig.tight_layout()
        fig.savefig(a.output, dpi=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
