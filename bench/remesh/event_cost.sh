#!/usr/bin/env bash
# The cost of the substitution events against the whole run, for one or two solver
# binaries run one after the other in the same sitting (docs/remeshing.md, "Event cost by
# stage"). Cases: the Kalthoff plate at 16.5 m/s (seeds 1 and 2) and the Charpy T4 bar.
# Per run it prints the machine's load average before the run, the wall time, the events'
# share (summary.json wall_time_s.events; a binary that has no such field: the sum of the
# stages in /events/seconds_*, marked "stages"), the events, broken beams and, for
# Kalthoff, the crack's line and ray fits (scripts/plot_case.py).
#
# usage: bench/remesh/event_cost.sh OUT_DIR SOLVER [SOLVER_BEFORE] [--threads "1 2"]
#   OUT_DIR        where the runs go (one folder per case, binary, seed and thread count)
#   SOLVER         the solver binary to measure (e.g. build/release/bin/solver)
#   SOLVER_BEFORE  optional: a second binary (e.g. an older build) run in the same sitting
#   --threads      thread counts for SOLVER (default "1 2"); SOLVER_BEFORE runs on 1
# Run from the repository root on an otherwise idle machine; the load is printed so a
# reader can tell.
set -euo pipefail
if [[ $# -lt 2 ]]; then
  sed -n 2,16p "$0" >&2
  exit 2
fi
out=$1
new=$2
shift 2
old=""
threads="1 2"
while [[ $# -gt 0 ]]; do
  case "$1" in
  --threads) threads=$2; shift 2 ;;
  *) if [[ -z "$old" ]]; then old=$1; shift; else echo "event_cost: unexpected argument '$1'" >&2; exit 2; fi ;;
  esac
done
for b in "$new" ${old:+"$old"}; do
  [[ -x "$b" ]] || { echo "event_cost: solver binary '$b' is not an executable file" >&2; exit 2; }
done
mkdir -p "$out"
py=/usr/bin/python3

report() { # run_dir label case seed threads load
  "$py" - "$@" <<'PY'
import json, sys, subprocess, h5py
run, label, case, seed, threads, load = sys.argv[1:7]
s = json.load(open(f"{run}/summary.json"))
w = s["wall_time_s"]
with h5py.File(f"{run}/results.h5", "r") as f:
    stages = sum(float(f["events"][k][()].sum()) for k in f["events"] if k.startswith("seconds_"))
events, how = (w["events"], "events") if "events" in w else (stages, "stages")
angles = ""
if "kalthoff" in case:
    j = f"{run}/crack.json"
    subprocess.run(["/usr/bin/python3", "scripts/plot_case.py", run, "--crack-tip", "0.05", "0.025",
                    "--json", j, "--out-prefix", f"{run}/figure"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    c = json.load(open(j))
    angles = f"{c.get('crack_angle_deg', float('nan')):.1f} / {c.get('crack_ray_angle_deg', float('nan')):.1f}"
print(f"| {case} | {label} | {seed} | {threads} | {load} | {w['total']:.1f} | "
      f"{events:.1f} ({100 * events / w['total']:.0f} %, {how}) | {s['n_substitutions']} | "
      f"{s['n_de_final']} | {s['n_beams_broken']} | {angles} |")
PY
}

echo "| case | binary | seed | threads | load before | wall (s) | events (s, share) | events | DEs | broken | line / ray fit (deg) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
run_one() { # binary label case seed threads
  local bin=$1 label=$2 case=$3 seed=$4 th=$5
  local dir="$out/$(basename "$case" .yaml)_${label}_s${seed}_t${th}"
  local load
  load=$(cut -d' ' -f1 /proc/loadavg)
  "$bin" run "data/cases/$case" -o "$dir" --threads "$th" --set "de.seed=$seed" >"$dir.log" 2>&1 ||
    { echo "event_cost: $bin failed on $case (see $dir.log)" >&2; exit 1; }
  report "$dir" "$label" "$case" "$seed" "$th" "$load"
}
for case in 03_kalthoff_16p5.yaml 04_charpy_t4.yaml; do
  seeds="1"
  [[ "$case" == 03_* ]] && seeds="1 2"
  for seed in $seeds; do
    [[ -n "$old" ]] && run_one "$old" before "$case" "$seed" 1
    for th in $threads; do run_one "$new" after "$case" "$seed" "$th"; done
  done
done
