#!/usr/bin/env bash
# Smoke test of the container images with podman (no Docker engine, no
# registry), on a Debian 12 base made from Debian's own packages.
#
# dir store (--store dir or both): builds deploy/Dockerfile, starts the image
# with its default store kind (--calibration-store dir:...), checks its health
# through grpc.health.v1 (the host's tof-client and the image's own
# HEALTHCHECK), streams frames to it with tof-client, scrapes /metrics and
# requires the frame counter to equal the frames sent, then stops it with
# SIGTERM and requires a clean exit.
#
# PostgreSQL store (--store postgres or both): builds deploy/postgres/Dockerfile,
# starts the database (host network, a free port, a random password given as
# a podman secret file), requires password logins to work and wrong ones to
# fail, then starts TWO tof-server containers on it
# (--calibration-store postgresql://tof@127.0.0.1:PORT/tof, the password in
# PGPASSWORD through `-e`, never on a command line). A calibration built
# through replica 1 must be listed by replica 2 and used by streams through
# both; a delete through replica 2 must reach replica 1. With the database
# stopped, both must report tof.v1.CalibrationService NOT_SERVING while the
# server as a whole stays SERVING and streams still reconstruct with the
# cached calibration; once it is back, both must be SERVING again. Then the
# Deployment of deploy/k8s runs under `podman kube play` (its two replicas,
# rendered by deploy/podman_kube.py, on the same database): both pods must be
# SERVING as uid 10001 with a read-only root and the 1Gi limit, stream with a
# calibration written through replica 1, share tof-loadgen's round-robin
# streams, and exit 0 on SIGTERM. Every container stops cleanly on SIGTERM. --db-only checks the database image alone (no tof-server
# image is built).
#
# Not part of ctest: it needs root, podman and a few minutes (the tof-server
# image build is the long part). Run as root:
#   deploy/smoke.sh [--build-dir build] [--frames 20] [--keep-image] [--worktree]
#                   [--store dir|postgres|both] [--db-only] [--reuse-images]
# The images are built from the committed tree (git archive HEAD), or with
# --worktree from the working tree as it is; --reuse-images skips the builds
# of images that exist already (and keeps them), for iterating on this
# script. The host build (for tof-client and tof-loadgen) comes from
# --build-dir (default ./build); without one, the image's own tof-client is
# used.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${TOF_BUILD_DIR:-build}
FRAMES=20
KEEP_IMAGE=0
WORKTREE=0
STORE=both
DB_ONLY=0
REUSE_IMAGES=0
while (($#)); do
  case "$1" in
    --build-dir) BUILD_DIR=$2; shift 2 ;;
    --frames) FRAMES=$2; shift 2 ;;
    --keep-image) KEEP_IMAGE=1; shift ;;
    --worktree) WORKTREE=1; shift ;;
    --store) STORE=$2; shift 2 ;;
    --db-only) DB_ONLY=1; STORE=postgres; shift ;;
    --reuse-images) REUSE_IMAGES=1; KEEP_IMAGE=1; shift ;;
    -h|--help) sed -n '2,39p' "$0"; exit 0 ;;
    *) echo "smoke: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$FRAMES" =~ ^[1-9][0-9]*$ ]] || { echo "smoke: --frames must be a positive integer" >&2; exit 2; }
[[ "$STORE" =~ ^(dir|postgres|both)$ ]] || { echo "smoke: --store must be dir, postgres or both" >&2; exit 2; }

BASE_IMAGE=localhost/debian:bookworm-slim
IMAGE=localhost/tof-server:smoke
PG_IMAGE=localhost/tof-postgres:smoke
NAME=tof-smoke-$$
VOLUME=tof-smoke-calibrations-$$
PG_NAME=tof-smoke-pg-$$
PG_VOLUME=tof-smoke-pgdata-$$
PG_SECRET=tof-smoke-pgpw-$$
R1=tof-smoke-r1-$$
R2=tof-smoke-r2-$$
# Work-arounds for this sandbox (see shared notes on containers): runc instead
# of crun, explicit ulimits at or below the current ones, host networking.
P=(podman --runtime runc)
LIM=(--network host --ulimit nproc=1000:1000 --ulimit nofile=1024:1024)

step() { printf '\n== %s\n' "$*"; }
fail() { echo "SMOKE FAIL: $*" >&2; exit 1; }
# Random printable secrets, never echoed.
random_secret() { head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n'; }
free_ports() {
  python3 - "$1" <<'EOF'
import socket, sys
socks = [socket.socket() for _ in range(int(sys.argv[1]))]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])
EOF
}

# -------------------------------------------------------------- tools ----
# catatonit: the pause process of the pods `podman kube play` creates.
if ! command -v podman >/dev/null || ! command -v runc >/dev/null ||
  ! command -v debootstrap >/dev/null || ! command -v catatonit >/dev/null; then
  step "installing podman, runc, debootstrap, catatonit"
  [[ $(id -u) -eq 0 ]] || fail "run as root (apt-get install podman runc debootstrap catatonit)"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq podman runc debootstrap catatonit
fi
step "tools"
"${P[@]}" --version
runc --version | head -n1

# ------------------------------------------------------------ cleanup ----
CONTEXT=""
KUBE_DIR=""
cleanup() {
  local rc=$?
  [[ -n "$CONTEXT" ]] && rm -rf "$CONTEXT"
  if [[ -n "$KUBE_DIR" ]]; then
    "${P[@]}" kube play --down "$KUBE_DIR/deployment.yaml" >/dev/null 2>&1 || true
    rm -rf "$KUBE_DIR"
  fi
  local c
  for c in "$NAME" "$R1" "$R2" "$PG_NAME"; do
    "${P[@]}" rm -f -v -t 0 "$c" >/dev/null 2>&1 || true
  done
  "${P[@]}" volume rm -f "$VOLUME" "$PG_VOLUME" >/dev/null 2>&1 || true
  "${P[@]}" secret rm "$PG_SECRET" >/dev/null 2>&1 || true
  ((KEEP_IMAGE)) || "${P[@]}" rmi -f "$IMAGE" "$PG_IMAGE" >/dev/null 2>&1 || true
  exit "$rc"
}
trap cleanup EXIT

# --------------------------------------------------------- base image ----
if ! "${P[@]}" image exists "$BASE_IMAGE"; then
  step "base image $BASE_IMAGE from debootstrap (once)"
  t0=$SECONDS
  ROOTFS=$(mktemp -d /tmp/tof-rootfs.XXXXXX)
  debootstrap --variant=minbase bookworm "$ROOTFS" >/dev/null
  # The same package sources as the official debian:bookworm-slim image.
  rm -f "$ROOTFS/etc/apt/sources.list"
  cat > "$ROOTFS/etc/apt/sources.list.d/debian.sources" <<'EOF'
Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  chroot "$ROOTFS" apt-get clean
  rm -rf "$ROOTFS"/var/lib/apt/lists/*
  tar -C "$ROOTFS" -c . | "${P[@]}" import --change 'CMD ["bash"]' - "$BASE_IMAGE"
  rm -rf "$ROOTFS"
  echo "base image in $((SECONDS - t0)) s"
fi
"${P[@]}" image ls "$BASE_IMAGE"

if ((WORKTREE)); then
  SRC=.
  echo "build context: the working tree"
else
  CONTEXT=$(mktemp -d /tmp/tof-smoke-context.XXXXXX)
  git archive --format=tar HEAD | tar -x -C "$CONTEXT"
  SRC=$CONTEXT
  echo "build context: git archive of $(git rev-parse --short HEAD)"
fi

# build_image IMAGE DOCKERFILE LOG
build_image() {
  if ((REUSE_IMAGES)) && "${P[@]}" image exists "$1"; then
    step "reusing the existing image $1 (--reuse-images)"
    return 0
  fi
  step "podman build -f $2 (BASE=$BASE_IMAGE)"
  local t0=$SECONDS
  # --format docker keeps HEALTHCHECK and STOPSIGNAL (the OCI format has no field for them).
  "${P[@]}" build --format docker "${LIM[@]}" \
    --build-arg BASE="$BASE_IMAGE" -t "$1" -f "$SRC/$2" "$SRC" > "$3" 2>&1 ||
    { tail -n 40 "$3"; fail "image build failed (full log $3)"; }
  echo "built in $((SECONDS - t0)) s (log: $3)"
  "${P[@]}" image ls "$1"
}

# ------------------------------------------------------ server image ----
if ! ((DB_ONLY)); then
  build_image "$IMAGE" deploy/Dockerfile /tmp/tof-smoke-build.log
  "${P[@]}" image inspect "$IMAGE" --format \
    'user={{.Config.User}} entrypoint={{.Config.Entrypoint}} ports={{range $p, $_ := .Config.ExposedPorts}}{{$p}} {{end}}volumes={{range $v, $_ := .Config.Volumes}}{{$v}} {{end}}'
  "${P[@]}" image inspect "$IMAGE" --format 'healthcheck={{.Config.Healthcheck.Test}}'
  "${P[@]}" run --rm "${LIM[@]}" --entrypoint id "$IMAGE"
  # Whole output first: head closing the pipe early would fail podman.
  help=$("${P[@]}" run --rm "${LIM[@]}" "$IMAGE" --help) || fail "the image's tof-server --help failed"
  head -n 5 <<<"$help"

  CLIENT="$BUILD_DIR/client/tof-client"
  [[ -x "$CLIENT" ]] || CLIENT=$(find "$BUILD_DIR" -type f -name tof-client -perm -u+x 2>/dev/null | head -n1)
  if [[ -n "$CLIENT" && -x "$CLIENT" ]]; then
    echo "client: host build $CLIENT"
    client() { "$CLIENT" "$@"; }
  else
    echo "client: no host build under $BUILD_DIR; using the image's tof-client"
    # TOF_TOKEN (calibration writes) passes through when it is set.
    client() { "${P[@]}" run --rm "${LIM[@]}" -e TOF_TOKEN --entrypoint tof-client "$IMAGE" "$@"; }
  fi
fi

# wait_serving CONTAINER TARGET [SERVICE]: SERVING within 25 s, or fail.
wait_serving() {
  local i svc=()
  [[ -n "${3:-}" ]] && svc=(--service "$3")
  for i in $(seq 1 50); do
    if client health --target "$2" "${svc[@]}"; then return 0; fi
    [[ $("${P[@]}" inspect -f '{{.State.Running}}' "$1") == true ]] ||
      { "${P[@]}" logs "$1" 2>&1 | tail -n 20; fail "container $1 exited"; }
    ((i < 50)) || fail "$2 ${3:-(server)} not SERVING after 25 s"
    sleep 0.5
  done
}

# metric TEXT NAME: the sum of every series of NAME (0 when absent).
metric() { awk -v n="$2" '$1 == n || index($1, n "{") == 1 {s += $NF} END {print s + 0}' <<<"$1"; }
# scrape PORT | HOST:PORT: the /metrics text (host 127.0.0.1 by default).
scrape() {
  local at=$1
  [[ "$at" == *:* ]] || at=127.0.0.1:$at
  curl -fsS --max-time 5 "http://$at/metrics"
}
# ok_frames METRICS_TEXT: the sum of tof_frames_total{status="ok"}.
ok_frames() { awk '/^tof_frames_total\{.*status="ok"/ {s += $NF} END {print s + 0}' <<<"$1"; }

# stop_clean CONTAINER: SIGTERM (the image's STOPSIGNAL), exit code 0.
stop_clean() {
  local t0=$SECONDS code
  "${P[@]}" stop -t 20 "$1" >/dev/null
  code=$("${P[@]}" inspect -f '{{.State.ExitCode}}' "$1")
  echo "$1 stopped in $((SECONDS - t0)) s, exit code $code"
  [[ "$code" == 0 ]] || { "${P[@]}" logs "$1" 2>&1 | tail -n 10; fail "$1: exit code $code after its stop signal"; }
}

# ============================================================ dir store ====
if [[ "$STORE" == dir || "$STORE" == both ]]; then
  read -r GRPC_PORT METRICS_PORT < <(free_ports 2)
  TARGET=127.0.0.1:$GRPC_PORT

  step "podman run, dir store (gRPC $TARGET, metrics 127.0.0.1:$METRICS_PORT)"
  "${P[@]}" run -d --name "$NAME" "${LIM[@]}" \
    -v "$VOLUME:/var/lib/tof/calibrations" \
    -e TOF_HEALTH_TARGET="$TARGET" \
    "$IMAGE" \
    --listen "$TARGET" --metrics-listen "127.0.0.1:$METRICS_PORT" \
    --calibration-store dir:/var/lib/tof/calibrations --log-format json --grace-period-s 10

  step "health"
  wait_serving "$NAME" "$TARGET"
  # The image's HEALTHCHECK, run once by podman.
  if "${P[@]}" healthcheck run "$NAME"; then
    echo "podman healthcheck run: healthy"
  else
    fail "the image's HEALTHCHECK failed"
  fi
  "${P[@]}" exec "$NAME" id

  step "stream $FRAMES frames (scene two-bounce)"
  t0=$SECONDS
  client stream --target "$TARGET" --scene two-bounce --frames "$FRAMES" --save none
  echo "streamed in $((SECONDS - t0)) s"

  step "scrape http://127.0.0.1:$METRICS_PORT/metrics"
  METRICS=$(scrape "$METRICS_PORT")
  grep -E '^tof_(frames_total|macropixels_total|active_streams|frames_in_flight|calibrations|calibration_store_up|build_info)' <<<"$METRICS"
  grep -E '^tof_stage_duration_seconds_(count|sum)' <<<"$METRICS"
  ok=$(ok_frames "$METRICS")
  [[ "$ok" == "$FRAMES" ]] || fail "tof_frames_total{status=ok} = $ok, expected $FRAMES"
  echo "tof_frames_total{status=\"ok\"} = $ok == frames sent"
  if command -v promtool >/dev/null; then
    # Lints the exposition format (parse errors, naming conventions).
    promtool check metrics <<<"$METRICS" && echo "promtool check metrics: clean" ||
      echo "promtool check metrics: lint findings above"
  fi

  step "stop (SIGTERM, graceful)"
  stop_clean "$NAME"
  "${P[@]}" logs "$NAME" 2>&1 | tail -n 4
fi

# ===================================================== PostgreSQL store ====
if [[ "$STORE" == postgres || "$STORE" == both ]]; then
  build_image "$PG_IMAGE" deploy/postgres/Dockerfile /tmp/tof-smoke-postgres-build.log
  "${P[@]}" image inspect "$PG_IMAGE" --format \
    'user={{.Config.User}} entrypoint={{.Config.Entrypoint}} ports={{range $p, $_ := .Config.ExposedPorts}}{{$p}} {{end}}volumes={{range $v, $_ := .Config.Volumes}}{{$v}} {{end}}stopsignal={{.Config.StopSignal}}'
  "${P[@]}" image inspect "$PG_IMAGE" --format 'healthcheck={{.Config.Healthcheck.Test}}'

  read -r PG_PORT GRPC1 METRICS1 GRPC2 METRICS2 < <(free_ports 5)
  PGPW=$(random_secret)
  printf '%s' "$PGPW" | "${P[@]}" secret create "$PG_SECRET" - >/dev/null

  step "postgres (127.0.0.1:$PG_PORT, password from a podman secret file)"
  t0=$SECONDS
  "${P[@]}" run -d --name "$PG_NAME" "${LIM[@]}" \
    --secret "$PG_SECRET,target=postgres-password,uid=999,mode=0400" \
    -e POSTGRES_PASSWORD_FILE=/run/secrets/postgres-password \
    -e POSTGRES_USER=tof -e POSTGRES_DB=tof -e PGPORT="$PG_PORT" \
    -v "$PG_VOLUME:/var/lib/postgresql/data" \
    "$PG_IMAGE" >/dev/null
  # pg_isready_wait: accepting connections within 60 s, or fail.
  pg_isready_wait() {
    local i
    for i in $(seq 1 120); do
      "${P[@]}" exec "$PG_NAME" pg_isready -q -h 127.0.0.1 -p "$PG_PORT" 2>/dev/null && return 0
      [[ $("${P[@]}" inspect -f '{{.State.Running}}' "$PG_NAME") == true ]] ||
        { "${P[@]}" logs "$PG_NAME" 2>&1 | tail -n 20; fail "postgres exited"; }
      sleep 0.5
    done
    fail "postgres not accepting connections after 60 s"
  }
  pg_isready_wait
  echo "accepting connections after $((SECONDS - t0)) s"
  "${P[@]}" exec "$PG_NAME" pg_isready -h 127.0.0.1 -p "$PG_PORT"
  if "${P[@]}" healthcheck run "$PG_NAME"; then
    echo "podman healthcheck run: healthy"
  else
    fail "the postgres image's HEALTHCHECK failed"
  fi
  # psql: over TCP with the password from the environment (-e NAME copies it).
  # The host's psql when installed, else the image's.
  psql_as() {  # PASSWORD SQL
    if command -v psql >/dev/null; then
      PGPASSWORD=$1 psql -X -w -v ON_ERROR_STOP=1 -h 127.0.0.1 -p "$PG_PORT" -U tof -d tof -Atc "$2"
    else
      PGPASSWORD=$1 "${P[@]}" exec -e PGPASSWORD "$PG_NAME" \
        psql -X -w -v ON_ERROR_STOP=1 -h 127.0.0.1 -p "$PG_PORT" -U tof -d tof -Atc "$2"
    fi
  }
  psql_as "$PGPW" "select 'login ok: user=' || current_user || ' db=' || current_database() || ' ' || version()" ||
    fail "psql with the password failed"
  if psql_as "wrong-$PGPW" "select 1" 2>/dev/null; then fail "a wrong password was accepted"; fi
  echo "wrong password: rejected"
  if psql_as "" "select 1" 2>/dev/null; then fail "a login without password was accepted"; fi
  echo "no password: rejected"
  echo "postgres runs as uid $("${P[@]}" exec "$PG_NAME" id -u)"
  [[ $("${P[@]}" exec "$PG_NAME" id -u) == 999 ]] || fail "postgres does not run as uid 999"

  if ((DB_ONLY)); then
    step "stop postgres (SIGINT, fast shutdown)"
    stop_clean "$PG_NAME"
    step "SMOKE PASS (database image only)"
    exit 0
  fi

  # ------------------------------------------------- two replicas ----
  TOKEN=$(random_secret)
  DSN="postgresql://tof@127.0.0.1:$PG_PORT/tof?sslmode=disable&connect_timeout=3"
  step "two tof-server replicas on $DSN (password in PGPASSWORD via -e)"
  # Started together: both create or migrate the schema at the same time.
  for r in "$R1:$GRPC1:$METRICS1" "$R2:$GRPC2:$METRICS2"; do
    IFS=: read -r name grpc metrics <<<"$r"
    PGPASSWORD=$PGPW TOF_SERVER_TOKEN=$TOKEN "${P[@]}" run -d --name "$name" "${LIM[@]}" \
      -e PGPASSWORD -e TOF_SERVER_TOKEN -e TOF_HEALTH_TARGET="127.0.0.1:$grpc" \
      "$IMAGE" \
      --listen "127.0.0.1:$grpc" --metrics-listen "127.0.0.1:$metrics" \
      --calibration-store "$DSN" --log-format json --grace-period-s 10 >/dev/null
    echo "$name: gRPC 127.0.0.1:$grpc, metrics 127.0.0.1:$metrics"
  done
  # No process on this machine carries the password in its arguments (the
  # pattern comes from a file descriptor, so grep's own arguments do not).
  if ps -eo args= | grep -q -F -f <(printf '%s\n' "$PGPW"); then
    fail "the database password shows in a process's command line"
  fi
  echo "password on no command line (ps)"
  T1=127.0.0.1:$GRPC1
  T2=127.0.0.1:$GRPC2

  step "health of both replicas"
  for r in "$R1:$T1" "$R2:$T2"; do
    name=${r%%:*}; target=${r#*:}
    wait_serving "$name" "$target"
    wait_serving "$name" "$target" tof.v1.CalibrationService
    "${P[@]}" healthcheck run "$name" >/dev/null || fail "$name: the image's HEALTHCHECK failed"
  done
  for m in "$METRICS1" "$METRICS2"; do
    up=$(metric "$(scrape "$m")" tof_calibration_store_up)
    [[ "$up" == 1 ]] || fail "tof_calibration_store_up = $up on 127.0.0.1:$m, expected 1"
  done
  echo "tof_calibration_store_up = 1 on both"

  step "calib build through replica 1, calib list through replica 2"
  export TOF_TOKEN=$TOKEN
  client calib build --target "$T1" --id smoke-pg || fail "calib build through replica 1 failed"
  t0=$(date +%s%N)
  for i in $(seq 1 50); do
    LIST=$(client calib list --target "$T2")
    grep -q '^calibration id=smoke-pg ' <<<"$LIST" && break
    ((i < 50)) || { echo "$LIST"; fail "replica 2 does not list smoke-pg after 5 s"; }
    sleep 0.1
  done
  echo "$LIST"
  echo "replica 2 lists it after $(( ($(date +%s%N) - t0) / 1000000 )) ms"
  M2=$(scrape "$METRICS2")
  grep -E '^tof_calibration(s|_store_notify_lag_seconds_(count|sum)) ' <<<"$M2" || true
  [[ $(metric "$M2" tof_calibration_store_notify_lag_seconds_count) -ge 1 ]] ||
    fail "replica 2 observed no change notification (tof_calibration_store_notify_lag_seconds_count = 0)"
  M1=$(scrape "$METRICS1")
  grep -E '^tof_calibration_store_write_seconds_(count|sum) ' <<<"$M1" || true
  [[ $(metric "$M1" tof_calibration_store_write_seconds_count) -ge 1 ]] ||
    fail "replica 1 recorded no store write (tof_calibration_store_write_seconds_count = 0)"

  step "stream $FRAMES frames through each replica with the shared calibration (--refine sc)"
  for t in "$T1" "$T2"; do
    client stream --target "$t" --scene two-bounce --frames "$FRAMES" --save none \
      --refine sc --calibration-id smoke-pg || fail "stream through $t failed"
  done
  for m in "$METRICS1" "$METRICS2"; do
    ok=$(ok_frames "$(scrape "$m")")
    [[ "$ok" == "$FRAMES" ]] || fail "tof_frames_total{status=ok} = $ok on 127.0.0.1:$m, expected $FRAMES"
  done
  echo "tof_frames_total{status=\"ok\"} = $FRAMES on each replica"

  step "database down: writes refused, reconstruction goes on"
  "${P[@]}" stop -t 20 "$PG_NAME" >/dev/null
  for r in "$R1:$T1:$METRICS1" "$R2:$T2:$METRICS2"; do
    IFS=: read -r name host port metrics <<<"$r"
    target=$host:$port
    for i in $(seq 1 60); do
      client health --target "$target" --service tof.v1.CalibrationService >/dev/null 2>&1 || break
      ((i < 60)) || fail "$name: tof.v1.CalibrationService still SERVING 30 s after the database stopped"
      sleep 0.5
    done
    client health --target "$target" --service tof.v1.CalibrationService || true
    client health --target "$target" || fail "$name: the server is not SERVING while the database is down"
    client health --target "$target" --service tof.v1.Reconstruction ||
      fail "$name: tof.v1.Reconstruction is not SERVING while the database is down"
    up=$(metric "$(scrape "$metrics")" tof_calibration_store_up)
    [[ "$up" == 0 ]] || fail "$name: tof_calibration_store_up = $up with the database down"
  done
  echo "tof_calibration_store_up = 0 on both"
  client stream --target "$T2" --scene two-bounce --frames "$FRAMES" --save none \
    --refine sc --calibration-id smoke-pg || fail "stream with the cached calibration failed"
  if client calib build --target "$T1" --deadline-s 10 --id smoke-pg-2 >/dev/null 2>&1; then
    fail "a calibration write succeeded with the database down"
  fi
  echo "calibration write with the database down: refused"

  step "database back: both replicas reconnect"
  t0=$SECONDS
  "${P[@]}" start "$PG_NAME" >/dev/null
  pg_isready_wait
  for r in "$R1:$T1" "$R2:$T2"; do
    name=${r%%:*}; target=${r#*:}
    for i in $(seq 1 120); do
      client health --target "$target" --service tof.v1.CalibrationService >/dev/null 2>&1 && break
      ((i < 120)) || fail "$name: tof.v1.CalibrationService not SERVING 60 s after the database came back"
      sleep 0.5
    done
  done
  echo "both SERVING again $((SECONDS - t0)) s after the database restart"

  step "calib delete through replica 2 reaches replica 1"
  client calib delete --target "$T2" smoke-pg || fail "calib delete through replica 2 failed"
  for i in $(seq 1 50); do
    LIST=$(client calib list --target "$T1")
    grep -q '^calibration id=smoke-pg ' <<<"$LIST" || break
    ((i < 50)) || { echo "$LIST"; fail "replica 1 still lists smoke-pg 5 s after the delete"; }
    sleep 0.1
  done
  echo "$LIST"
  unset TOF_TOKEN

  # -------------------------------------- the Kubernetes Deployment ----
  # deploy/k8s/deployment.yaml itself (2 replicas), played by podman with the
  # changes deploy/podman_kube.py prints; each pod has its own IP on podman's
  # kube network and reaches the database at that network's gateway.
  step "podman kube play deploy/k8s/deployment.yaml (its 2 replicas, the same database)"
  KUBE_NET=podman-default-kube-network
  "${P[@]}" network exists "$KUBE_NET" || "${P[@]}" network create "$KUBE_NET" >/dev/null
  GATEWAY=$("${P[@]}" network inspect "$KUBE_NET" --format '{{range .Subnets}}{{.Gateway}}{{end}}')
  KUBE_DIR=$(mktemp -d /tmp/tof-smoke-kube.XXXXXX)
  # The Secrets of deploy/k8s/secrets.example.yaml: one directory per Secret,
  # one file per key, owned by the pods' uid with the manifest's mode 0440.
  mkdir -p "$KUBE_DIR/secrets/tof-calibration-store" "$KUBE_DIR/secrets/tof-server-token"
  printf 'postgresql://tof:%s@%s:%s/tof?sslmode=disable&connect_timeout=3' "$PGPW" "$GATEWAY" \
    "$PG_PORT" > "$KUBE_DIR/secrets/tof-calibration-store/dsn"
  printf '%s' "$TOKEN" > "$KUBE_DIR/secrets/tof-server-token/token"
  chown -R 10001:10001 "$KUBE_DIR/secrets"
  find "$KUBE_DIR/secrets" -type f -exec chmod 0440 {} +
  # kube play has no --ulimit: the sandbox's limits come from a containers.conf.
  printf '[containers]\ndefault_ulimits = ["nproc=1000:1000", "nofile=1024:1024"]\n' \
    > "$KUBE_DIR/containers.conf"
  python3 deploy/podman_kube.py --image "$IMAGE" --secrets-dir "$KUBE_DIR/secrets" \
    > "$KUBE_DIR/deployment.yaml" || fail "deploy/podman_kube.py failed"
  CONTAINERS_CONF=$KUBE_DIR/containers.conf "${P[@]}" kube play "$KUBE_DIR/deployment.yaml" \
    > "$KUBE_DIR/play.log" 2>&1 || { cat "$KUBE_DIR/play.log"; fail "podman kube play failed"; }
  KUBE_PODS=()
  KUBE_TARGETS=()
  for i in 0 1; do
    c=tof-server-pod-$i-tof-server
    ip=$("${P[@]}" inspect "$c" --format '{{range .NetworkSettings.Networks}}{{.IPAddress}}{{end}}')
    [[ -n "$ip" ]] || fail "$c: no IP on $KUBE_NET"
    KUBE_PODS+=("$c")
    KUBE_TARGETS+=("$ip:50051")
    echo "$c: $ip (args: $("${P[@]}" inspect "$c" --format '{{join .Args " "}}'))"
  done
  for i in 0 1; do
    c=${KUBE_PODS[$i]}
    wait_serving "$c" "${KUBE_TARGETS[$i]}"
    wait_serving "$c" "${KUBE_TARGETS[$i]}" tof.v1.CalibrationService
    [[ $("${P[@]}" exec "$c" id -u) == 10001 ]] || fail "$c does not run as uid 10001 (runAsUser)"
    if "${P[@]}" exec "$c" touch /smoke-write 2>/dev/null; then
      fail "$c: the root filesystem is writable (readOnlyRootFilesystem)"
    fi
    mem=$("${P[@]}" inspect "$c" --format '{{.HostConfig.Memory}}')
    [[ "$mem" == 1073741824 ]] || fail "$c: memory limit $mem bytes, the manifest says 1Gi"
  done
  echo "both pods SERVING, uid 10001, read-only root filesystem, memory limit 1Gi"

  step "calibration built through replica 1 (host), used by streams through each pod"
  export TOF_TOKEN=$TOKEN
  client calib build --target "$T1" --id smoke-kube || fail "calib build through replica 1 failed"
  for i in 0 1; do
    for n in $(seq 1 50); do
      client calib list --target "${KUBE_TARGETS[$i]}" | grep -q '^calibration id=smoke-kube ' && break
      ((n < 50)) || fail "${KUBE_PODS[$i]} does not list smoke-kube after 5 s"
      sleep 0.1
    done
  done
  unset TOF_TOKEN
  kube_ok_frames() { ok_frames "$(scrape "${1%:*}:9464")"; }  # pod's gRPC target
  for t in "${KUBE_TARGETS[@]}"; do
    client stream --target "$t" --scene two-bounce --frames "$FRAMES" --save none \
      --refine sc --calibration-id smoke-kube || fail "stream through pod $t failed"
    ok=$(kube_ok_frames "$t")
    [[ "$ok" == "$FRAMES" ]] || fail "tof_frames_total{status=ok} = $ok on pod $t, expected $FRAMES"
  done
  echo "tof_frames_total{status=\"ok\"} = $FRAMES on each pod"
  LOADGEN=$(dirname "${CLIENT:-}")/tof-loadgen
  if [[ -x "$LOADGEN" ]]; then
    step "tof-loadgen, 4 streams round robin over both pods"
    before=$(($(kube_ok_frames "${KUBE_TARGETS[0]}") + $(kube_ok_frames "${KUBE_TARGETS[1]}")))
    "$LOADGEN" --target "ipv4:${KUBE_TARGETS[0]},${KUBE_TARGETS[1]}" --allow-remote-test-host \
      --streams 4 --frames "$FRAMES" --progress never > "$KUBE_DIR/loadgen.txt" ||
      { cat "$KUBE_DIR/loadgen.txt"; fail "tof-loadgen over both pods failed"; }
    grep -E '^(frames|servers|loadgen frames_lost)' "$KUBE_DIR/loadgen.txt"
    after=$(($(kube_ok_frames "${KUBE_TARGETS[0]}") + $(kube_ok_frames "${KUBE_TARGETS[1]}")))
    ((after - before == 4 * FRAMES)) ||
      fail "the pods answered $((after - before)) frames, the loadgen sent $((4 * FRAMES))"
    for t in "${KUBE_TARGETS[@]}"; do
      ok=$(kube_ok_frames "$t")
      echo "pod $t: $((ok - FRAMES)) of the loadgen's $((4 * FRAMES)) frames"
      ((ok > FRAMES)) || fail "round robin sent no stream to pod $t"
    done
  else
    echo "no host tof-loadgen under $BUILD_DIR: round robin over the pods not exercised"
  fi

  step "stop the pods (SIGTERM, terminationGracePeriodSeconds)"
  t0=$SECONDS
  "${P[@]}" pod stop -t 40 tof-server-pod-0 tof-server-pod-1 >/dev/null
  for c in "${KUBE_PODS[@]}"; do
    code=$("${P[@]}" inspect -f '{{.State.ExitCode}}' "$c")
    [[ "$code" == 0 ]] || { "${P[@]}" logs "$c" 2>&1 | tail -n 10; fail "$c: exit code $code after SIGTERM"; }
  done
  echo "both pods stopped in $((SECONDS - t0)) s, exit code 0"
  "${P[@]}" kube play --down "$KUBE_DIR/deployment.yaml" >/dev/null
  echo "not played by podman 4.3: $(
    find deploy/k8s -name '*.yaml' ! -name kustomization.yaml -exec grep -h '^kind:' {} + | sort -u |
      grep -v -x 'kind: Deployment' | sed 's/kind: //' | tr '\n' ' ')"

  step "stop (SIGTERM to the replicas, then SIGINT to the database)"
  stop_clean "$R1"
  stop_clean "$R2"
  "${P[@]}" logs "$R2" 2>&1 | tail -n 3
  stop_clean "$PG_NAME"
fi

step "SMOKE PASS"
