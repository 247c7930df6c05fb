#!/usr/bin/env bash
# The main job: installs what is missing, builds, starts a local tof-server
# with a default calibration built from a simulated sweep, streams a
# multipath scene through it and writes per-path depth maps to ./out/
# (see scripts/demo-service.sh). `scripts/demo.sh --core` runs the
# network-free core demo (tof-demo) instead.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ ${1:-} == --core ]]; then
  shift
  TOF_BUILD_TARGETS=tof-demo scripts/setup.sh
  exec "${TOF_BUILD_DIR:-build}"/core/tof-demo "$@"
fi
exec scripts/demo-service.sh "$@"
