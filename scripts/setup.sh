#!/usr/bin/env bash
# Installs the Debian packages the project needs (only those missing), then
# configures and builds it in ./build. Idempotent: a second run only rebuilds
# what changed. Usage: scripts/setup.sh [extra cmake -D options...]
# Environment: TOF_BUILD_DIR (default build); TOF_BUILD_TARGETS, a
# space-separated list of targets to build instead of everything (the demos
# build only what they run).
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config git
  libeigen3-dev                                  # core linear algebra
  libgtest-dev libgmock-dev libbenchmark-dev     # tests and benchmarks
  libcli11-dev                                   # command-line flags
  libpng-dev                                     # PNG previews and depth images
  libprotobuf-dev protobuf-compiler              # wire format
  libgrpc++-dev libgrpc-dev protobuf-compiler-grpc  # RPC framework
  libspdlog-dev                                  # logging
  prometheus-cpp-dev                             # metrics endpoint
  nlohmann-json3-dev                             # JSON config files and reports
  libpq-dev                                      # PostgreSQL calibration store
  postgresql                                     # real PostgreSQL 15 for the store tests
  openssl                                        # test certificates (TLS tests)
  prometheus                                     # real Prometheus for the metrics test
  python3-yaml docker-compose                    # deploy/validate.py: manifests, Compose schema
  python3 python3-numpy python3-matplotlib       # plots in docs/
)

scripts/install-packages.sh setup "${PACKAGES[@]}"

BUILD_DIR=${TOF_BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
read -r -a targets <<<"${TOF_BUILD_TARGETS:-}"
if ((${#targets[@]})); then
  cmake --build "$BUILD_DIR" -j"$(nproc)" --target "${targets[@]}"
else
  cmake --build "$BUILD_DIR" -j"$(nproc)"
fi
