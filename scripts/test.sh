#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test, in stages:
#   0. format: every C++ source formatted per .clang-format
#      (scripts/check-format.sh, clang-format 14);
#   1. the regular build (./build): unit, integration, end-to-end, database,
#      deploy, memory, chaos, a 60 s soak and the quick accuracy tests;
#   2. asan: AddressSanitizer + UBSan over the unit and e2e tests and the fuzz
#      regression replays (scripts/test-sanitized.sh asan, ./build-asan);
#   3. fuzz: every libFuzzer target for TOF_FUZZ_SECONDS (default 30) each,
#      from the asan stage's build (scripts/fuzz.sh);
#   4. tsan: ThreadSanitizer over the tests that run threads
#      (scripts/test-sanitized.sh tsan, ./build-tsan).
# Usage: scripts/test.sh [--help] [ctest options...]
#   ctest options go to stage 1 only.
# Environment: TOF_TEST_STAGES (default "format regular asan fuzz tsan": which
# stages run), TOF_FUZZ_SECONDS. Prints each stage's wall time at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in -h | --help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac

STAGES=${TOF_TEST_STAGES:-format regular asan fuzz tsan}
times=()
run_stage() {  # name command...
  local name=$1 start
  shift
  start=$(date +%s)
  echo "== test stage: $name"
  "$@"
  times+=("$name $(($(date +%s) - start)) s")
}

for stage in $STAGES; do
  case "$stage" in
    format) run_stage format scripts/check-format.sh ;;
    regular)
      run_stage regular bash -c 'scripts/setup.sh &&
        ctest --test-dir "${TOF_BUILD_DIR:-build}" --output-on-failure -j"$(nproc)" "$@"' \
        -- "$@" ;;
    asan) run_stage asan scripts/test-sanitized.sh asan ;;
    fuzz)
      run_stage fuzz env TOF_BUILD_DIR=build-asan \
        scripts/fuzz.sh all "${TOF_FUZZ_SECONDS:-30}" ;;
    tsan) run_stage tsan scripts/test-sanitized.sh tsan ;;
    *) echo "test.sh: unknown stage '$stage' in TOF_TEST_STAGES" >&2; exit 2 ;;
  esac
done
printf 'test.sh: %s\n' "${times[@]}"
