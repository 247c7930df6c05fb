# Container image for the iToF reconstruction service.
#
# Build from the repository root (the build context is the whole source tree):
#   docker build -t tof-server -f deploy/Dockerfile .
# On machines without a registry, give a locally imported Debian 12 base:
#   podman build --format docker --build-arg BASE=localhost/debian:bookworm-slim \
#     -t localhost/tof-server -f deploy/Dockerfile .
# (`--format docker` keeps the HEALTHCHECK; the OCI image format has no field for it.)
#
# Two stages: `build` has the compilers and the -dev packages; the runtime
# stage has only the shared libraries the binaries load (checked with ldd
# below), the binaries, and a non-root user.

ARG BASE=debian:bookworm-slim

# ---------------------------------------------------------------- build ----
FROM ${BASE} AS build
ARG DEBIAN_FRONTEND=noninteractive
# The project's scripts/setup.sh list, less what only tests, benchmarks,
# docs and the metrics test use (GTest stays: the top-level CMakeLists.txt
# finds it unconditionally). libpq-dev: the PostgreSQL calibration store.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config \
      libeigen3-dev libgtest-dev libgmock-dev libcli11-dev libpng-dev \
      libprotobuf-dev protobuf-compiler \
      libgrpc++-dev libgrpc-dev protobuf-compiler-grpc \
      libspdlog-dev prometheus-cpp-dev nlohmann-json3-dev libpq-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# Build only the shipped binaries; then collect them into /out/bin.
ARG TOF_TARGETS="tof-server tof-client"
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=Release -DTOF_BUILD_BENCHMARKS=OFF \
 && cmake --build /build --target ${TOF_TARGETS} -j"$(nproc)" \
 && mkdir -p /out/bin \
 && for t in ${TOF_TARGETS}; do \
      f="$(find /build -type f -name "$t" -perm -u+x | head -n1)"; \
      test -n "$f" || { echo "binary $t not found under /build" >&2; exit 1; }; \
      install -m 0755 "$f" /out/bin/; \
    done \
 && strip --strip-unneeded /out/bin/*

# -------------------------------------------------------------- runtime ----
FROM ${BASE} AS runtime
ARG DEBIAN_FRONTEND=noninteractive
# Runtime libraries only: gRPC C++ (pulls libgrpc29, abseil, re2, c-ares,
# OpenSSL), protobuf, spdlog + fmt, prometheus-cpp (pull pulls civetweb),
# libpng, libpq (the PostgreSQL calibration store). ca-certificates for TLS
# to outside peers (a DSN's sslrootcert= may name their bundle,
# /etc/ssl/certs/ca-certificates.crt).
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libspdlog1.10 libfmt9 \
      libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 \
      libpng16-16 zlib1g libpq5 ca-certificates \
 && apt-get clean && rm -rf /var/lib/apt/lists/*

# A fixed numeric uid/gid so Kubernetes' runAsUser / fsGroup can match it.
RUN groupadd --system --gid 10001 tof \
 && useradd --system --uid 10001 --gid tof --home-dir /var/lib/tof \
      --no-create-home --shell /usr/sbin/nologin tof \
 && install -d -o tof -g tof -m 0750 /var/lib/tof /var/lib/tof/calibrations \
 && install -d -m 0755 /etc/tof

COPY --from=build /out/bin/ /usr/local/bin/
# Fail the build here, not at start-up, if a shared library is missing.
RUN ! ldd /usr/local/bin/* | grep -F 'not found' \
 && tof-server --help >/dev/null \
 && tof-client --help >/dev/null

USER 10001:10001
WORKDIR /var/lib/tof
# gRPC (Reconstruction, Calibration, grpc.health.v1) and Prometheus /metrics.
EXPOSE 50051 9464
# The default calibration store, dir:/var/lib/tof/calibrations, persists in
# this volume. A PostgreSQL store (--calibration-store postgresql://...,
# --calibration-store-file, or TOF_CALIBRATION_STORE) leaves it unused.
VOLUME ["/var/lib/tof/calibrations"]

# The health check asks grpc.health.v1 through the shipped client; set
# TOF_HEALTH_TARGET when the server listens elsewhere (e.g. host networking).
ENV TOF_HEALTH_TARGET=127.0.0.1:50051
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD tof-client health --target "$TOF_HEALTH_TARGET" || exit 1

# SIGTERM starts the server's graceful shutdown (--grace-period-s).
STOPSIGNAL SIGTERM
ENTRYPOINT ["tof-server"]
# Arguments replace this whole list (Kubernetes `args:`, `podman run IMAGE ...`).
CMD ["--listen", "0.0.0.0:50051", \
     "--metrics-listen", "0.0.0.0:9464", \
     "--calibration-store", "dir:/var/lib/tof/calibrations", \
     "--log-format", "json"]
