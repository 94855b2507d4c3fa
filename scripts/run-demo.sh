#!/usr/bin/env bash
# The README's main job: installs what is missing (with the plotting packages), builds the
# release preset, then runs
#   1. the paper's coupled bar (sec. 6.1): FE only, DE only, half/half coupled, and plots
#      the reaction histories and the interface displacements (out/demo/coupled_bar.png);
#   2. the Kalthoff-Winkler impact (sec. 6.3) at 16.5 m/s with adaptive FE -> DE
#      substitution (data/cases/03_kalthoff_16p5.yaml; at the paper's 10 m/s this beam
#      model, adaptive or fully DEM, breaks a few beams at the tip but no crack), and plots
#      the FE/DE regions with the crack, the energy budget and the crack-angle fit
#      (out/demo/kalthoff/figure_*.png).
#   3. where ParaView is installed (scripts/install-deps.sh --paraview), 3D pictures of the
#      Kalthoff run and a ParaView state for it (scripts/render.py).
# Each run leaves results.h5, the .xdmf files ParaView opens and summary.json in its
# folder under out/demo/. Extra arguments go to every solver run (e.g. --threads 2).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --figures
cmake --preset release >/dev/null
cmake --build --preset release
solver=build/release/bin/solver
mkdir -p out/demo
for run in 01_coupled_bar_fe 01_coupled_bar_de 01_coupled_bar; do
  "$solver" run "data/cases/$run.yaml" -o "out/demo/$run" "$@"
done
/usr/bin/python3 scripts/plot_coupled_bar.py out/demo/01_coupled_bar out/demo/01_coupled_bar_fe \
  out/demo/01_coupled_bar_de -o out/demo/coupled_bar.png --json out/demo/coupled_bar.json
"$solver" run data/cases/03_kalthoff_16p5.yaml -o out/demo/kalthoff "$@"
/usr/bin/python3 scripts/plot_case.py out/demo/kalthoff --crack-tip 0.05 0.025 --reaction impact \
  --times 3e-5 6e-5 9e-5 --json out/demo/kalthoff/measured.json >/dev/null
# 3D pictures and a ParaView state of the Kalthoff run, where ParaView is installed.
if command -v pvbatch >/dev/null && command -v xvfb-run >/dev/null; then
  xvfb-run -a pvbatch scripts/render.py out/demo/kalthoff --times 3e-5 6e-5 9e-5 \
    --out out/demo/kalthoff/render --state out/demo/kalthoff/view_in_paraview.py
  echo "demo: 3D pictures out/demo/kalthoff/render_t*.png; in ParaView, File > Load State >"
  echo "      out/demo/kalthoff/view_in_paraview.py"
else
  echo "demo: no 3D pictures (ParaView is not installed: scripts/install-deps.sh --paraview)"
fi
echo "demo: figures in out/demo/coupled_bar.png and out/demo/kalthoff/figure_*.png;"
echo "      open out/demo/*/results_{fe,de,beams}.xdmf in ParaView (docs/results_format.md)"
