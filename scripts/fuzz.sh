#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz (clang++-14, ASan + UBSan) and
# runs one or all of them for a time each, then prints per target the
# executions, libFuzzer's final coverage (cov: edges, ft: features), the
# corpus size and the findings.
#
# Usage: scripts/fuzz.sh [--help] [TARGET|all] [SECONDS]
#   TARGET   reconstruct_stream | reconstruct_frame | calibration |
#            build_from_sweep | server_options | npy | recording
#            (default: all, one after the other)
#   SECONDS  run time per target (default 60)
# Environment: TOF_BUILD_DIR (default build-fuzz), TOF_FUZZ_FLAGS (extra
# libFuzzer flags, e.g. -jobs=2).
#
# Each run uses -timeout=1 (an input taking > 1 s is a finding),
# -rss_limit_mb=2048 (so is > 2 GiB), the target's dictionary where
# tests/fuzz/dictionaries has one, and reads
#   $TOF_BUILD_DIR/tests/fuzz/corpus/<target>  (kept between runs; new inputs go here)
#   $TOF_BUILD_DIR/tests/fuzz/seeds/<target>   (tof-fuzz-seeds, rewritten each run)
#   tests/fuzz/regressions/<target>            (inputs of past findings)
# A finding is written to $TOF_BUILD_DIR/tests/fuzz/artifacts/<target>/ and
# the log to $TOF_BUILD_DIR/tests/fuzz/logs/<target>.log. Fix it, then copy
# the input to tests/fuzz/regressions/<target>/ (ctest replays it there).
# Exit status: 0 without findings, 1 with any, 2 on a usage error.
set -euo pipefail
cd "$(dirname "$0")/.."

TARGETS=(reconstruct_stream reconstruct_frame calibration build_from_sweep
  server_options npy recording)

usage() { sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; }

which="all"
seconds=60
for arg in "$@"; do
  case "$arg" in
    -h | --help) usage; exit 0 ;;
    all) which="all" ;;
    [0-9]*) seconds="$arg" ;;
    *)
      if [[ " ${TARGETS[*]} " == *" $arg "* ]]; then
        which="$arg"
      else
        echo "fuzz.sh: unknown target or argument '$arg'" >&2
        usage >&2
        exit 2
      fi
      ;;
  esac
done
selected=("${TARGETS[@]}")
[[ "$which" != all ]] && selected=("$which")

# clang and libFuzzer's runtime (libclang-rt-14-dev) on top of what
# scripts/setup.sh installs.
scripts/install-packages.sh fuzz.sh clang-14 libclang-rt-14-dev

BUILD_DIR=${TOF_BUILD_DIR:-build-fuzz}
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DTOF_FUZZ=ON -DTOF_BUILD_BENCHMARKS=OFF >/dev/null
fi
cmake --build "$BUILD_DIR" -j"$(nproc)" --target tof-fuzz-seeds \
  "${selected[@]/#/fuzz_}"

FUZZ_DIR="$BUILD_DIR/tests/fuzz"
"$FUZZ_DIR/tof-fuzz-seeds" "$FUZZ_DIR/seeds" >/dev/null

# Largest input per target: room for the seeds (16 x 16 subpixel frames,
# 16-harmonic calibrations) and some growth, small enough to stay fast.
max_len() {
  case "$1" in
    reconstruct_stream | recording | calibration | build_from_sweep) echo 16384 ;;
    reconstruct_frame) echo 8192 ;;
    *) echo 4096 ;;
  esac
}
dictionary() {
  case "$1" in
    reconstruct_stream | reconstruct_frame | recording) echo reconstruct ;;
    *) echo "$1" ;;
  esac
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
declare -A result
status=0
for t in "${selected[@]}"; do
  corpus="$FUZZ_DIR/corpus/$t"
  artifacts="$FUZZ_DIR/artifacts/$t"
  log="$FUZZ_DIR/logs/$t.log"
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  inputs=("$corpus" "$FUZZ_DIR/seeds/$t")
  [[ -d tests/fuzz/regressions/$t ]] && inputs+=("tests/fuzz/regressions/$t")
  flags=(-max_total_time="$seconds" -timeout=1 -rss_limit_mb=2048
    -max_len="$(max_len "$t")" -print_final_stats=1
    -artifact_prefix="$artifacts/")
  dict="tests/fuzz/dictionaries/$(dictionary "$t").dict"
  [[ -f "$dict" ]] && flags+=(-dict="$dict")
  before=$(find "$artifacts" -type f | wc -l)
  echo "fuzz.sh: $t for ${seconds}s (log: $log)"
  # shellcheck disable=SC2086
  "$FUZZ_DIR/fuzz_$t" "${flags[@]}" ${TOF_FUZZ_FLAGS:-} "${inputs[@]}" >"$log" 2>&1 || true
  after=$(find "$artifacts" -type f | wc -l)
  findings=$((after - before))
  ((findings > 0)) && status=1
  last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(find "$corpus" -type f | wc -l)
  result[$t]="${execs:-?} ${cov:-?} ${ft:-?} $corp $findings"
  if ((findings > 0)); then
    echo "fuzz.sh: $t: FINDING, see $log and $artifacts/" >&2
    grep -m3 -E 'ERROR: |runtime error|SUMMARY' "$log" >&2 || true
  fi
done

printf '\n%-20s %12s %8s %8s %8s %9s\n' target executions cov ft corpus findings
for t in "${selected[@]}"; do
  read -r execs cov ft corp findings <<<"${result[$t]}"
  printf '%-20s %12s %8s %8s %8s %9s\n' "$t" "$execs" "$cov" "$ft" "$corp" "$findings"
done
exit "$status"
