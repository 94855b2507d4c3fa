#!/usr/bin/env python3
"""Measures the solver's peak memory against its up-front estimate (docs/memory.md).

Runs `solver run` on FE-only cases of several sizes (H8 and T4 boxes from the generator,
T4 boxes meshed by the gmsh CLI from data/meshes/box_t4.geo at finer sizes) and on cases
with DEs, a few steps each with one thread, and prints one Markdown table row per run:
the overrides, the counts the solver's estimate saw (its "memory estimate:" log line), the
measured peak (summary.json memory_peak_bytes, the process's peak RSS), the estimate and
their ratio. Also --fit: the least-squares coefficients per H8 element, T4 element, node
and base over the FE-only rows, to compare with solver/run/memory_estimate.cpp.

Usage (--fit needs numpy: /usr/bin/python3 on Debian):
  scripts/measure_memory.py [--solver build/release/bin/solver] [--only NAME...] [--fit]
"""
import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
BAR_FE = "data/cases/small/01_coupled_bar_fe.yaml"
SHORT = ["time.end_time=2e-7"]


def gmsh_box(tmp, size):
    """data/meshes/box_t4.geo (0.2 x 0.1 x 0.05 m) at another element size, meshed."""
    geo = (REPO / "data/meshes/box_t4.geo").read_text()
    geo = geo.replace("MeshSizeMin = 0.025", f"MeshSizeMin = {size}")
    geo = geo.replace("MeshSizeMax = 0.025", f"MeshSizeMax = {size}")
    g = tmp / f"box_t4_{size}.geo"
    g.write_text(geo)
    m = g.with_suffix(".msh")
    subprocess.run(["gmsh", "-3", "-nt", "1", str(g), "-o", str(m)], check=True,
                   stdout=subprocess.DEVNULL)
    return m


def runs(tmp):
    """(name, case file, overrides, fitted) for every run of the table."""
    out = []
    for cells in ([1, 1, 2], [50, 50, 40], [100, 100, 20], [300, 300, 1], [200, 200, 3],
                  [80, 80, 80]):
        out.append((f"H8 box {'x'.join(map(str, cells))}", BAR_FE,
                    [f"mesh.cells=[{','.join(map(str, cells))}]"] + SHORT, True))
    for cells in ([20, 20, 25], [30, 30, 30], [60, 60, 4]):
        out.append((f"T4 box {'x'.join(map(str, cells))}", BAR_FE,
                    [f"mesh.cells=[{','.join(map(str, cells))}]", "mesh.element=T4"] + SHORT,
                    True))
    for size in (0.006, 0.004, 0.003):
        mesh = gmsh_box(tmp, size)
        out.append((f"T4 gmsh box {size} m", BAR_FE,
                    ["mesh.source=file", f"mesh.file={mesh}",
                     "boundary_conditions.pull.point=[0,0,0.05]"] + SHORT, size != 0.004))
    # Not fitted: checks on cases the coefficients were not made from.
    out.append(("H8 box 120x120x12", BAR_FE, ["mesh.cells=[120,120,12]"] + SHORT, False))
    out.append(("Charpy T4 (data/cases/04), FE only", "data/cases/04_charpy_t4.yaml",
                ["remesh.enabled=false", "time.end_time=2e-7"], False))
    # DEs: the bar packed whole or half at several radii.
    for r in ("8e-4", "4.8e-4", "3e-4"):
        out.append((f"DE bar r = {r}", "data/cases/small/01_coupled_bar_de.yaml",
                    [f"de.radius_mean={r}", "time.end_time=2e-8"], r != "4.8e-4"))
    for r in ("8e-4", "4.8e-4", "3.8e-4", "3e-4"):
        out.append((f"coupled bar r = {r}", "data/cases/small/01_coupled_bar.yaml",
                    [f"de.radius_mean={r}", "time.end_time=2e-8"], r == "3.8e-4"))
    out.append(("notched plate, full DEM (data/cases/02 full)",
                "data/cases/02_notched_plate_full_dem.yaml", ["time.end_time=2e-7"], False))
    return out


ESTIMATE = re.compile(r"memory estimate: (\S+ \S+) \((.*)\)")
COUNTS = {
    "elements": re.compile(r"(\d+) (H8|T4) elements"),
    "nodes": re.compile(r"(\d+) nodes"),
    "des": re.compile(r"(\d+) DEs"),
    "beams": re.compile(r"(\d+) beams"),
    "packed": re.compile(r"packing (\d+) spheres"),
}
UNITS = {"B": 1, "kB": 1e3, "MB": 1e6, "GB": 1e9, "TB": 1e12}


def run(solver, case, overrides, out):
    cmd = [str(solver), "run", case, "-o", str(out), "--threads", "1"]
    for o in overrides:
        cmd += ["--set", o]
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr[-2000:]}")
    m = ESTIMATE.search(p.stderr + p.stdout)
    if not m:
        sys.exit(f"{' '.join(cmd)}: no memory estimate in the log")
    value, unit = m.group(1).split()
    counts = {"type": COUNTS["elements"].search(m.group(2)).group(2)}
    for k, rx in COUNTS.items():
        c = rx.search(m.group(2))
        counts[k] = int(c.group(1)) if c else 0
    peak = json.loads((out / "summary.json").read_text())["memory_peak_bytes"]
    return counts, float(value) * UNITS[unit], peak


def fit(rows):
    import numpy as np
    fe = [(c, p) for _, _, c, _, p, fitted in rows if fitted and c["des"] == 0 and not c["packed"]]
    a = np.array([[c["elements"] * (c["type"] == "H8"), c["elements"] * (c["type"] == "T4"),
                   c["nodes"], 1.0] for c, _ in fe])
    b = np.array([p for _, p in fe])
    # Relative least squares: each run weighs by its own size.
    x, *_ = np.linalg.lstsq(a / b[:, None], np.ones(len(b)), rcond=None)
    print(f"fit: H8 element {x[0]:.0f} B, T4 element {x[1]:.0f} B, node {x[2]:.0f} B, "
          f"base {x[3] / 1e6:.1f} MB")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--solver", default=str(REPO / "build/release/bin/solver"))
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--fit", action="store_true")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        print("| run | overrides | elements | nodes | DEs | beams | packed | measured peak | "
              "estimate | estimate / peak | fitted |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for k, (name, case, overrides, fitted) in enumerate(runs(tmp)):
            if args.only and not any(o in name for o in args.only):
                continue
            counts, estimate, peak = run(args.solver, case, overrides, tmp / f"out{k}")
            rows.append((name, overrides, counts, estimate, peak, fitted))
            shown = " ".join(f"`{o}`" for o in overrides if not o.startswith("mesh.file="))
            print(f"| {name} | {case} {shown} | {counts['elements']:,} {counts['type']} | "
                  f"{counts['nodes']:,} | {counts['des']:,} | {counts['beams']:,} | "
                  f"{counts['packed']:,} | {peak / 1e6:.0f} MB | {estimate / 1e6:.0f} MB | "
                  f"{estimate / peak:.2f} | {'yes' if fitted else 'no'} |", flush=True)
    if args.fit:
        fit(rows)


if __name__ == "__main__":
    main()
