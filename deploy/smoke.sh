#!/usr/bin/env bash
# Smoke test of the container image with podman (no Docker engine, no
# registry): builds deploy/Dockerfile on a Debian 12 base made from Debian's
# own packages, starts the image, checks its health through grpc.health.v1
# (the host's tof-client and the image's own HEALTHCHECK), streams frames to
# it with tof-client, scrapes /metrics and requires the frame counter to equal
# the frames sent, then stops it with SIGTERM and requires a clean exit.
#
# Not part of ctest: it needs root, podman and a few minutes. Run as root:
#   deploy/smoke.sh [--build-dir build] [--frames 20] [--keep-image] [--worktree]
# The image is built from the committed tree (git archive HEAD), or with
# --worktree from the working tree as it is. The host build (for tof-client)
# comes from --build-dir (default ./build); without one, the image's own
# tof-client streams the frames.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${TOF_BUILD_DIR:-build}
FRAMES=20
KEEP_IMAGE=0
WORKTREE=0
while (($#)); do
  case "$1" in
    --build-dir) BUILD_DIR=$2; shift 2 ;;
    --frames) FRAMES=$2; shift 2 ;;
    --keep-image) KEEP_IMAGE=1; shift ;;
    --worktree) WORKTREE=1; shift ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
    *) echo "smoke: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$FRAMES" =~ ^[1-9][0-9]*$ ]] || { echo "smoke: --frames must be a positive integer" >&2; exit 2; }

BASE_IMAGE=localhost/debian:bookworm-slim
IMAGE=localhost/tof-server:smoke
NAME=tof-smoke-$$
VOLUME=tof-smoke-calibrations-$$
# Work-arounds for this sandbox (see shared notes on containers): runc instead
# of crun, explicit ulimits at or below the current ones, host networking.
P=(podman --runtime runc)
LIM=(--network host --ulimit nproc=1000:1000 --ulimit nofile=1024:1024)

step() { printf '\n== %s\n' "$*"; }
fail() { echo "SMOKE FAIL: $*" >&2; exit 1; }

# -------------------------------------------------------------- tools ----
if ! command -v podman >/dev/null || ! command -v runc >/dev/null || ! command -v debootstrap >/dev/null; then
  step "installing podman, runc, debootstrap"
  [[ $(id -u) -eq 0 ]] || fail "run as root (apt-get install podman runc debootstrap)"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq podman runc debootstrap
fi
step "tools"
"${P[@]}" --version
runc --version | head -n1

# ------------------------------------------------------------ cleanup ----
CONTEXT=""
cleanup() {
  local rc=$?
  [[ -n "$CONTEXT" ]] && rm -rf "$CONTEXT"
  "${P[@]}" rm -f -t 0 "$NAME" >/dev/null 2>&1 || true
  "${P[@]}" volume rm -f "$VOLUME" >/dev/null 2>&1 || true
  ((KEEP_IMAGE)) || "${P[@]}" rmi -f "$IMAGE" >/dev/null 2>&1 || true
  exit "$rc"
}
trap cleanup EXIT

# --------------------------------------------------------- base image ----
if ! "${P[@]}" image exists "$BASE_IMAGE"; then
  step "base image $BASE_IMAGE from debootstrap (once)"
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
fi
"${P[@]}" image ls "$BASE_IMAGE"

# -------------------------------------------------------------- build ----
if ((WORKTREE)); then
  SRC=.
  echo "build context: the working tree"
else
  CONTEXT=$(mktemp -d /tmp/tof-smoke-context.XXXXXX)
  git archive --format=tar HEAD | tar -x -C "$CONTEXT"
  SRC=$CONTEXT
  echo "build context: git archive of $(git rev-parse --short HEAD)"
fi
step "podman build -f deploy/Dockerfile (BASE=$BASE_IMAGE)"
t0=$SECONDS
# --format docker keeps HEALTHCHECK (the OCI format has no field for it).
"${P[@]}" build --format docker "${LIM[@]}" \
  --build-arg BASE="$BASE_IMAGE" -t "$IMAGE" -f "$SRC/deploy/Dockerfile" "$SRC" > /tmp/tof-smoke-build.log 2>&1 ||
  { tail -n 40 /tmp/tof-smoke-build.log; fail "image build failed (full log /tmp/tof-smoke-build.log)"; }
echo "built in $((SECONDS - t0)) s (log: /tmp/tof-smoke-build.log)"
"${P[@]}" image ls "$IMAGE"
"${P[@]}" image inspect "$IMAGE" --format \
  'user={{.Config.User}} entrypoint={{.Config.Entrypoint}} ports={{range $p, $_ := .Config.ExposedPorts}}{{$p}} {{end}}volumes={{range $v, $_ := .Config.Volumes}}{{$v}} {{end}}'
"${P[@]}" image inspect "$IMAGE" --format 'healthcheck={{.Config.Healthcheck.Test}}'
"${P[@]}" run --rm "${LIM[@]}" --entrypoint id "$IMAGE"
"${P[@]}" run --rm "${LIM[@]}" "$IMAGE" --help | head -n 5

# -------------------------------------------------------------- ports ----
read -r GRPC_PORT METRICS_PORT < <(python3 - <<'EOF'
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])
EOF
)
TARGET=127.0.0.1:$GRPC_PORT

# --------------------------------------------------------------- run -----
step "podman run (gRPC $TARGET, metrics 127.0.0.1:$METRICS_PORT)"
"${P[@]}" run -d --name "$NAME" "${LIM[@]}" \
  -v "$VOLUME:/var/lib/tof/calibrations" \
  -e TOF_HEALTH_TARGET="$TARGET" \
  "$IMAGE" \
  --listen "$TARGET" --metrics-listen "127.0.0.1:$METRICS_PORT" \
  --calibration-dir /var/lib/tof/calibrations --log-format json --grace-period-s 10

CLIENT="$BUILD_DIR/client/tof-client"
[[ -x "$CLIENT" ]] || CLIENT=$(find "$BUILD_DIR" -type f -name tof-client -perm -u+x 2>/dev/null | head -n1)
if [[ -n "$CLIENT" && -x "$CLIENT" ]]; then
  echo "client: host build $CLIENT"
  client() { "$CLIENT" "$@"; }
else
  echo "client: no host build under $BUILD_DIR; using the image's tof-client"
  client() { "${P[@]}" run --rm "${LIM[@]}" --entrypoint tof-client "$IMAGE" "$@"; }
fi

step "health"
for i in $(seq 1 50); do
  if client health --target "$TARGET"; then break; fi
  [[ $("${P[@]}" inspect -f '{{.State.Running}}' "$NAME") == true ]] ||
    { "${P[@]}" logs "$NAME" | tail -n 20; fail "container exited"; }
  ((i < 50)) || fail "not SERVING after 25 s"
  sleep 0.5
done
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
METRICS=$(curl -fsS --max-time 5 "http://127.0.0.1:$METRICS_PORT/metrics")
grep -E '^tof_(frames_total|macropixels_total|active_streams|frames_in_flight|calibrations|build_info)' <<<"$METRICS"
grep -E '^tof_stage_duration_seconds_(count|sum)' <<<"$METRICS"
ok=$(awk '/^tof_frames_total\{.*status="ok"/ {s += $NF} END {print s + 0}' <<<"$METRICS")
[[ "$ok" == "$FRAMES" ]] || fail "tof_frames_total{status=ok} = $ok, expected $FRAMES"
echo "tof_frames_total{status=\"ok\"} = $ok == frames sent"
if command -v promtool >/dev/null; then
  # Lints the exposition format (parse errors, naming conventions).
  promtool check metrics <<<"$METRICS" && echo "promtool check metrics: clean" ||
    echo "promtool check metrics: lint findings above"
fi

step "stop (SIGTERM, graceful)"
t0=$SECONDS
"${P[@]}" stop -t 20 "$NAME" >/dev/null
code=$("${P[@]}" inspect -f '{{.State.ExitCode}}' "$NAME")
echo "stopped in $((SECONDS - t0)) s, exit code $code"
"${P[@]}" logs "$NAME" 2>&1 | tail -n 4
[[ "$code" == 0 ]] || fail "exit code $code after SIGTERM"

step "SMOKE PASS"
