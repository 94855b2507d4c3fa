#!/usr/bin/env bash
# The README's main job: installs what is missing, builds the release preset and
# packs the shipped bracket shell. Results land in out/demo/ (open
# out/demo/bracket.xdmf in ParaView).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release
mkdir -p out/demo
build/release/bin/cooker --shell data/shells/bracket.stl --radius-mean 0.6e-3 \
  --radius-spread 0.25 --seed 1 -o out/demo/bracket.h5 "$@"
echo "demo: wrote out/demo/bracket.h5 and out/demo/bracket.xdmf"
