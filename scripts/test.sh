#!/usr/bin/env bash
# The README's test command: installs what is missing, builds a preset
# (default: release) and runs the whole CTest suite.
#   scripts/test.sh [release|debug|asan] [extra ctest args]
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
case "$preset" in release|debug|asan) ;; *) echo "test.sh: unknown preset '$preset' (allowed: release, debug, asan)" >&2; exit 2;; esac

scripts/install-deps.sh
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
ctest --preset "$preset" "$@"
