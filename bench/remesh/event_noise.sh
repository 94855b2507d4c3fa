#!/usr/bin/env bash
# Non-affine velocity noise of the DEs after remeshing events (scripts/de_noise.py) on the
# impact block: fully DEM, one event only, and the adaptive run at relax depths 0 and 4.
# Prints the median and rms over the block's DEs in the last frame (8 us).
#   bench/remesh/event_noise.sh [out_dir]      (default out/bench_event_noise; ~1 min)
set -euo pipefail
cd "$(dirname "$0")/../.."
solver=build/release/bin/solver
[ -x "$solver" ] || { echo "event_noise.sh: build the release preset first ($solver missing)" >&2; exit 2; }
out="${1:-out/bench_event_noise}"
mkdir -p "$out"
case_file=bench/remesh/impact_block.yaml
run() {
  local name=$1; shift
  "$solver" run "$case_file" -o "$out/$name" --threads 1 "$@" > "$out/$name.log" 2>&1
  local row
  row=$(/usr/bin/python3 scripts/de_noise.py "$out/$name" --frames 40 | tail -1)
  echo "$name: $row"
}
run full_dem --set de.initial_region=all --set remesh.enabled=false
run one_event --set remesh.max_events=1
run depth0 --set remesh.relax_depth=0
run depth4
