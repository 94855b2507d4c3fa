#!/usr/bin/env bash
# Installs the Debian packages the toolchain builds against, only those that are
# missing: a machine that has them all is left untouched (no apt-get update).
# usage: scripts/install-deps.sh [--figures] [--fuzz] [--paraview]
set -euo pipefail

packages=(
  build-essential cmake clang-format
  libeigen3-dev            # dense/sparse linear algebra, geometry types
  libnlopt-cxx-dev         # derivative-free fits in calibrate
  libcgal-dev libgmp-dev libmpfr-dev  # shell IO + repair/validation, Delaunay
  libboost-dev             # Boost.Geometry R-trees
  libembree-dev            # ray casts and closest-point queries against shells
  libhdf5-dev              # packing files, calibration cache, results
  libgtest-dev libgmock-dev googletest
  libyaml-cpp-dev          # case files
  libgmsh-dev              # reading .msh volume meshes
  libbenchmark-dev         # bench/
  libomp-dev               # OpenMP runtime headers (GCC uses libgomp)
  python3-h5py python3-numpy  # scripts/compare_results.py (a CTest runs it with /usr/bin/python3)
)
# `install-deps.sh --figures`: also what the plotting scripts need (scripts/plot_*.py,
# run with /usr/bin/python3; h5py and numpy are in the list above).
# `--fuzz`: clang and its libFuzzer/sanitizer runtimes (scripts/fuzz.sh).
# `--paraview`: ParaView (pvpython, pvbatch) to view results, make pictures
# (scripts/render.py) and run the reader test; xvfb gives pvbatch a display on a
# machine without one (xvfb-run).
for arg in "$@"; do
  case "$arg" in
  --figures) packages+=(python3-matplotlib) ;;
  --fuzz) packages+=(clang libclang-rt-14-dev) ;;
  --paraview) packages+=(paraview python3-paraview xvfb xauth) ;;
  *) echo "install-deps: unknown option '$arg' (allowed: --figures, --fuzz, --paraview)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
if ! $SUDO apt-get install -y --no-install-recommends "${missing[@]}"; then
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
