#!/usr/bin/env bash
# Fuzzes every file reader: builds the libFuzzer targets of tests/fuzz
# (preset `fuzz`: clang, ASan + UBSan, asserts on) and runs each for a bounded
# time from its seed corpus, tests/fuzz/corpus/<target>/, plus the regression
# inputs of its reader.
#
#   scripts/fuzz.sh [seconds-per-target] [target ...]      (default: 60 s, all)
#
# Targets: fuzz_shell_stl fuzz_shell_obj fuzz_shell_off fuzz_gmsh fuzz_case_file
# fuzz_packing. Work goes to out/fuzz/<target>/: corpus/ (what the run found
# interesting; it seeds the next run) and crashes/ (each input that crashed,
# hung, ran out of memory or broke the reader contract, kept). A finding stops
# that target; the others still run. Exit status 1 if anything was found.
# To keep a finding as a regression test, fix the reader, then copy the file to
# tests/fuzz/regressions/<reader>/ (test_malformed_inputs feeds it to the reader).
#
# FDEM_FUZZ_BUILD_DIR overrides the build directory (default build/fuzz).
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-60}"
shift || true
case "$seconds" in '' | *[!0-9]*)
  echo "fuzz.sh: seconds-per-target must be a whole number, got '$seconds'" >&2
  exit 2
  ;;
esac
all=(fuzz_shell_stl fuzz_shell_obj fuzz_shell_off fuzz_gmsh fuzz_case_file fuzz_packing
     fuzz_calibration_cache fuzz_checkpoint)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all[@]}")
for t in "${targets[@]}"; do
  case " ${all[*]} " in *" $t "*) ;; *)
    echo "fuzz.sh: unknown target '$t' (allowed: ${all[*]})" >&2
    exit 2
    ;;
  esac
done

# The reader whose regression folder seeds each target.
reader_of() {
  case "$1" in
  fuzz_shell_*) echo shell ;;
  fuzz_gmsh) echo gmsh ;;
  fuzz_case_file) echo case_file ;;
  fuzz_packing) echo packing ;;
  fuzz_calibration_cache) echo calibration_cache ;;
  fuzz_checkpoint) echo checkpoint ;;
  esac
}

build="${FDEM_FUZZ_BUILD_DIR:-build/fuzz}"
scripts/install-deps.sh --fuzz
cmake --preset fuzz -B "$build" >/dev/null
cmake --build "$build" -j2 --target "${targets[@]}"

# Bounds of the contract: a single input may take 10 s and 2 GB (ASan's
# overhead included); one allocation of more than 1 GB is a finding by itself.
# Leak checking stays on (libFuzzer's default under ASan), except for leaks
# inside third-party libraries listed in tests/fuzz/lsan_suppressions.txt.
flags=(-max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024
  -print_final_stats=1)
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$PWD/tests/fuzz/lsan_suppressions.txt}"

found=0
summary=()
for t in "${targets[@]}"; do
  work="out/fuzz/$t"
  mkdir -p "$work/corpus" "$work/crashes"
  seeds=("tests/fuzz/corpus/$t")
  # The regressions seed the run too, except those that trip a known memory bug
  # inside HDF5 (named *hdf5_bug*, see tests/fuzz/README.md): ASan stops on them.
  regressions="tests/fuzz/regressions/$(reader_of "$t")"
  if [ -d "$regressions" ]; then
    rm -rf "$work/regressions"
    mkdir -p "$work/regressions"
    for f in "$regressions"/*; do
      case "$f" in *hdf5_bug*) ;; *) [ -f "$f" ] && cp "$f" "$work/regressions/" ;; esac
    done
    seeds+=("$work/regressions")
  fi
  log="$work/last_run.log"
  echo "fuzz.sh: $t for ${seconds} s (log: $log)"
  # HDF5 allocates sizes it reads from the file and fails cleanly when malloc
  # returns NULL (a normal build then reports an InputError); here an allocation
  # over 2 GB fails the same way instead of counting as a finding. The RSS limit
  # still holds.
  target_flags=()
  asan="$ASAN_OPTIONS"
  case "$t" in fuzz_packing | fuzz_calibration_cache | fuzz_checkpoint) # the HDF5 readers
    target_flags=(-malloc_limit_mb=1000000)
    asan="$asan:allocator_may_return_null=1:max_allocation_size_mb=2048"
    ;;
  esac
  status=0
  ASAN_OPTIONS="$asan" "$build/bin/$t" "${flags[@]}" "${target_flags[@]}" \
    -artifact_prefix="$work/crashes/" "$work/corpus" "${seeds[@]}" >"$log" 2>&1 || status=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  if [ "$status" -eq 0 ]; then
    summary+=("$t: ok, ${runs:-?} runs, ${rate:-?} exec/s")
  else
    found=1
    artifact=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tail -1)
    summary+=("$t: FINDING (exit $status) after ${runs:-?} runs: ${artifact:-see $log}")
    grep -m3 -E 'ERROR: |SUMMARY: |contract broken|runtime error' "$log" | sed 's/^/    /' || true
  fi
done

echo "fuzz.sh: summary (${seconds} s per target)"
printf '  %s\n' "${summary[@]}"
exit "$found"
