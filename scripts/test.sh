#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, integration,
# end-to-end, quick accuracy). Usage: scripts/test.sh [ctest options...]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
BUILD_DIR=${TOF_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$(nproc)" "$@"
