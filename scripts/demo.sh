#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the demo.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
BUILD_DIR=${TOF_BUILD_DIR:-build}
"$BUILD_DIR"/core/tof-demo "$@"
