#!/usr/bin/env bash
# Builds the tests of one sanitizer stage in a build directory of its own
# (TOF_SANITIZE, cmake/TofSanitize.cmake) and runs them.
#
# Usage: scripts/test-sanitized.sh [--help] asan|tsan [--compiler clang|gcc]
#                                  [ctest options...]
#   asan  AddressSanitizer + LeakSanitizer + UndefinedBehaviorSanitizer over
#         the unit and e2e tests (ctest -L 'unit|e2e'; not accuracy, deploy,
#         database, memory, chaos; no benchmarks), the fuzz regression
#         replays included. Default compiler clang++-14 with TOF_FUZZ=ON, so
#         the same directory also holds the libFuzzer binaries for
#         `TOF_BUILD_DIR=build-asan scripts/fuzz.sh all 30`.
#   tsan  ThreadSanitizer over the tests whose threads synchronise through
#         this project's code: core's pipeline, fast pipeline and worker
#         pool, the directory calibration store, the in-flight budget.
#         Default compiler g++.
# Environment: TOF_BUILD_DIR (default build-asan / build-tsan). Needs the
# packages scripts/setup.sh installs; installs clang-14 itself if missing.
# Sanitizer options (tests/sanitize/README.md says why each is there):
#   ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:suppressions=tests/sanitize/lsan.supp
#   UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
#   TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=tests/sanitize/tsan.supp
# Prints the wall time of configure+build and of the test run. Exit status:
# ctest's (non-zero on any failure or sanitizer report), 2 on a usage error.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

usage() { sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; }

stage=""
compiler=""
ctest_args=()
while (($#)); do
  case "$1" in
    -h | --help) usage; exit 0 ;;
    asan | tsan) stage="$1" ;;
    --compiler) compiler="${2:-}"; shift ;;
    *) ctest_args+=("$1") ;;
  esac
  shift
done
if [[ -z "$stage" ]]; then
  usage >&2
  exit 2
fi
[[ -z "$compiler" ]] && { [[ "$stage" == asan ]] && compiler=clang || compiler=gcc; }
case "$compiler" in
  clang) cxx=clang++-14 ;;
  gcc) cxx=g++ ;;
  *) echo "test-sanitized.sh: --compiler clang|gcc, not '$compiler'" >&2; exit 2 ;;
esac

# The project's packages come from scripts/setup.sh (scripts/test.sh runs it
# first); clang and its sanitizer/libFuzzer runtimes are installed here.
if [[ "$compiler" == clang ]]; then
  scripts/install-packages.sh test-sanitized.sh clang-14 libclang-rt-14-dev
fi

BUILD_DIR=${TOF_BUILD_DIR:-build-$stage}
cmake_args=(-DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DTOF_BUILD_BENCHMARKS=OFF)
if [[ "$stage" == asan ]]; then
  cmake_args+=(-DTOF_SANITIZE=address,undefined)
  [[ "$compiler" == clang ]] && cmake_args+=(-DTOF_FUZZ=ON)
else
  cmake_args+=(-DTOF_SANITIZE=thread)
fi

start=$(date +%s)
cmake -S . -B "$BUILD_DIR" "${cmake_args[@]}" >/dev/null
known=$(cmake --build "$BUILD_DIR" --target help | sed -n 's/^\.\.\. \([^ ]*\).*/\1/p')

if [[ "$stage" == asan ]]; then
  # Every test binary but those whose tests carry none of the labels run
  # here, plus the binaries the e2e tests start.
  mapfile -t targets < <(printf '%s\n' "$known" |
    grep -E '(_test|^fuzz_[a-z_]+)$' |
    grep -vE '^(postgres_.*|crlb_efficiency_test|accuracy_trends_test|server_memory_test|soak.*)$')
  targets+=(tof-server tof-client tof-loadgen tof-sim tof-fuzz-seeds)
  labels='unit|e2e'
  # KeepMessageBuffersResident reads glibc's mallinfo2, which ASan replaces.
  exclude='^KeepMessageBuffersResident\.'
  export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:suppressions=$ROOT/tests/sanitize/lsan.supp"
  export LSAN_OPTIONS="suppressions=$ROOT/tests/sanitize/lsan.supp"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  select=(-L "$labels" -LE 'accuracy|deploy|database|memory|chaos|soak' -E "$exclude")
else
  # The tests whose threads synchronise through this project's own code
  # (std::mutex, std::condition_variable, atomics). Tests that run gRPC
  # reactors or handlers are left out: Debian's gRPC is not built with
  # TSan, so the ordering its completion queues give is invisible and every
  # one of them reports races inside gRPC's inline headers
  # (tests/sanitize/README.md has the review).
  targets=(core_pipeline_test core_fast_pipeline_test
    directory_calibration_store_test in_flight_budget_test)
  suites='Pipeline|WorkerPool|FastPipeline|DirectoryCalibrationStore|InFlightBudgetTest'
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$ROOT/tests/sanitize/tsan.supp"
  select=(-R "^($suites)\\.")
fi
existing=()
for t in "${targets[@]}"; do
  grep -qx -- "$t" <<<"$known" && existing+=("$t")
done
cmake --build "$BUILD_DIR" -j"$(nproc)" --target "${existing[@]}"
built=$(date +%s)

set +e
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$(nproc)" \
  "${select[@]}" "${ctest_args[@]}"
rc=$?
set -e
done_at=$(date +%s)
echo "test-sanitized.sh $stage ($compiler): configure+build $((built - start)) s, tests $((done_at - built)) s"
exit $rc
