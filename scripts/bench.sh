#!/usr/bin/env bash
# Builds the Google Benchmark binaries (Release, portable flags; the fast
# kernels pick AVX2/AVX-512 at run time) and runs them.
#
# Usage: scripts/bench.sh [estimators|pipeline|all] [benchmark options...]
#   estimators (default)  tof-bench-estimators: macro-pixels/s per method, P, N
#   pipeline              tof-bench-pipeline: decode, SC, Cadzow, Pipeline::Run
#   all                   both
# Environment: TOF_BUILD_DIR (default build-bench), TOF_FAST_MP_ISA
# (generic|avx2: cap the fast kernel's instruction set).
# Example: scripts/bench.sh estimators --benchmark_filter='MatrixPencil.*16>'
set -euo pipefail
cd "$(dirname "$0")/.."

which="estimators"
case "${1:-}" in
  estimators | pipeline | all)
    which="$1"
    shift
    ;;
  -h | --help)
    sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
    ;;
esac

BUILD_DIR=${TOF_BUILD_DIR:-build-bench}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DTOF_BUILD_BENCHMARKS=ON \
  -DTOF_BUILD_SERVICE=OFF >/dev/null
targets=()
[[ "$which" != pipeline ]] && targets+=(tof-bench-estimators)
[[ "$which" != estimators ]] && targets+=(tof-bench-pipeline)
cmake --build "$BUILD_DIR" --target "${targets[@]}" -j"$(nproc)"

echo "# $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
if [[ "$which" != pipeline ]]; then
  "$BUILD_DIR/bench/tof-bench-estimators" "$@"
fi
if [[ "$which" != estimators ]]; then
  "$BUILD_DIR/bench/tof-bench-pipeline" "$@"
fi
