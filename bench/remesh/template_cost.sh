#!/usr/bin/env bash
# What the packing template costs, made on demand against packed whole (docs/remeshing.md,
# "A template made on demand"), in one sitting, one run at a time, on 1 thread:
#   - the Kalthoff plate at r = 0.3 mm over its first 25 us, both ways: packing seconds,
#     peak memory, DEs at the end, largest energy jump, template spheres packed;
#   - the shipped cases with a template, as they run and in tiles: template spheres packed
#     against the DEs the run holds at its end (DEs only grow in extend events).
# Per run it prints the 1-minute load average before it, so a reader can tell the load.
#
# usage: bench/remesh/template_cost.sh OUT_DIR SOLVER [--quick]
#   OUT_DIR   where the runs go (one folder per run)
#   SOLVER    the solver binary (e.g. build/release/bin/solver)
#   --quick   the r = 0.3 mm runs only
# Run from the repository root on an otherwise idle machine.
set -euo pipefail
if [[ $# -lt 2 ]]; then
  sed -n 2,15p "$0" >&2
  exit 2
fi
out=$1
solver=$2
quick=${3:-}
[[ -x "$solver" ]] || { echo "template_cost: solver binary '$solver' is not an executable file" >&2; exit 2; }
[[ -z "$quick" || "$quick" == "--quick" ]] || { echo "template_cost: unexpected argument '$quick'" >&2; exit 2; }
mkdir -p "$out"

row() { # label run_dir load
  /usr/bin/python3 - "$@" <<'PY'
import json, sys
label, run, load = sys.argv[1:4]
s = json.load(open(f"{run}/summary.json"))
w = s["wall_time_s"]
de = s["n_de_final"]
t = s.get("template_des_packed", 0)
print(f"| {label} | {load} | {w['total']:.2f} | {w['packing']:.2f} | "
      f"{s.get('memory_peak_bytes', 0) / 2**20:.0f} | {de} | {t} | "
      f"{(t / de if de else 0):.2f} | {100 * s['max_energy_jump']:.2f} |")
PY
}

echo "| run | load before | wall (s) | packing (s) | peak memory (MiB) | DEs at the end | template spheres | template / DEs | largest energy jump (%) |"
echo "|---|---|---|---|---|---|---|---|---|"
for mode in whole on_demand; do
  load=$(cut -d' ' -f1 /proc/loadavg)
  dir="$out/kalthoff_r0.3_$mode"
  "$solver" run data/cases/03_kalthoff.yaml --set de.radius_mean=0.3e-3 \
    --set time.end_time=2.5e-5 --set remesh.template=$mode -o "$dir" --threads 1 \
    >"$dir.log" 2>&1
  row "03_kalthoff.yaml, r = 0.3 mm, 25 us, template $mode" "$dir" "$load"
done
[[ "$quick" == "--quick" ]] && exit 0
# The shipped cases as they run (bodies of at most 150,000 DEs and T4 meshes are one tile),
# then the Kalthoff plate and the notched plate in tiles (three element sizes: 15.3 mm and
# 0.3 m), seeds 1 and 2 for Kalthoff.
runs=("03_kalthoff_16p5" "02_notched_plate" "04_charpy_t4" "03_kalthoff"
      "03_kalthoff_16p5 --set remesh.template_tile_size=0.0153"
      "03_kalthoff_16p5 --set remesh.template_tile_size=0.0153 --set de.seed=2"
      "02_notched_plate --set remesh.template_tile_size=0.3")
for k in "${!runs[@]}"; do
  read -r -a args <<<"${runs[$k]}"
  c=${args[0]}
  load=$(cut -d' ' -f1 /proc/loadavg)
  dir="$out/run$k-$c"
  "$solver" run "data/cases/$c.yaml" "${args[@]:1}" -o "$dir" --threads 1 >"$dir.log" 2>&1
  row "${runs[$k]}" "$dir" "$load"
done
