#!/usr/bin/env bash
# End-to-end metrics test with a real Prometheus (Debian package prometheus).
#
#   1. starts tof-server on free loopback ports (gRPC, /metrics), with a
#      bearer token file, and waits until grpc.health.v1 says SERVING to a
#      client that sends no token (as Kubernetes' probes do);
#   2. starts Prometheus with a generated config scraping it every second;
#   3. streams FRAMES frames with `tof-client stream`;
#   4. asks Prometheus' HTTP API for the frame counter and requires it to equal
#      the frames sent (status="ok"), the histogram counts to match, no error
#      frames, and the target to be up with no scrape error;
#   5. runs every Grafana dashboard and alert expression against this
#      Prometheus (deploy/validate.py --prometheus --expect-data);
#   6. sends SIGTERM and requires the server to exit 0 within its grace period.
# All processes are stopped by a trap, whatever happens.
#
# Usage: prometheus_e2e.sh --server BIN --client BIN [--prometheus BIN]
#                          [--python BIN] [--validate deploy/validate.py]
#                          [--frames N]
set -euo pipefail

SERVER="" CLIENT="" PROMETHEUS=prometheus PYTHON=python3 VALIDATE="" FRAMES=24
while (($#)); do
  case "$1" in
    --server) SERVER=$2; shift 2 ;;
    --client) CLIENT=$2; shift 2 ;;
    --prometheus) PROMETHEUS=$2; shift 2 ;;
    --python) PYTHON=$2; shift 2 ;;
    --validate) VALIDATE=$2; shift 2 ;;
    --frames) FRAMES=$2; shift 2 ;;
    -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
    *) echo "prometheus_e2e: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

fail() { echo "FAIL: $*" >&2; exit 1; }
[[ -x "$SERVER" ]] || fail "--server '$SERVER' is not an executable tof-server"
[[ -x "$CLIENT" ]] || fail "--client '$CLIENT' is not an executable tof-client"
SERVER=$(realpath "$SERVER") CLIENT=$(realpath "$CLIENT")
command -v "$PROMETHEUS" >/dev/null ||
  fail "'$PROMETHEUS' not found: install the Debian package prometheus (scripts/setup.sh)"
command -v curl >/dev/null || fail "curl not found"
[[ "$FRAMES" =~ ^[1-9][0-9]*$ ]] || fail "--frames must be a positive integer, got '$FRAMES'"

WORK=$(mktemp -d /tmp/tof-prom-e2e.XXXXXX)
SERVER_PID="" PROM_PID=""
cleanup() {
  local rc=$?
  for pid in $PROM_PID $SERVER_PID; do
    kill "$pid" 2>/dev/null || true
  done
  for pid in $PROM_PID $SERVER_PID; do
    wait "$pid" 2>/dev/null || true
  done
  if ((rc != 0)); then
    echo "---- tof-server log (tail) ----" >&2; tail -n 40 "$WORK/server.log" >&2 || true
    echo "---- prometheus log (tail) ----" >&2; tail -n 20 "$WORK/prometheus.log" >&2 || true
  fi
  rm -rf "$WORK"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Three distinct free loopback ports: bound by the kernel (port 0), then
# released; the window before our servers bind them is small.
read -r GRPC_PORT METRICS_PORT PROM_PORT < <("$PYTHON" - <<'EOF'
import socket
socks = [socket.socket() for _ in range(3)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in socks])
EOF
)
TARGET=127.0.0.1:$GRPC_PORT
echo "ports: grpc $GRPC_PORT, metrics $METRICS_PORT, prometheus $PROM_PORT"

mkdir -p "$WORK/calibrations" "$WORK/prom-data"
head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$WORK/token"
"$SERVER" --listen "$TARGET" --metrics-listen "127.0.0.1:$METRICS_PORT" \
  --calibration-store "dir:$WORK/calibrations" --token-file "$WORK/token" \
  --workers 2 --grace-period-s 10 --log-format json \
  > "$WORK/server.log" 2>&1 &
SERVER_PID=$!

# Health without a token, as a kubelet gRPC probe asks.
for i in $(seq 1 100); do
  if env -u TOF_TOKEN "$CLIENT" health --target "$TARGET" > "$WORK/health.out" 2>&1; then
    break
  fi
  kill -0 "$SERVER_PID" 2>/dev/null || fail "tof-server exited during start-up"
  ((i < 100)) || fail "tof-server not SERVING after 20 s: $(cat "$WORK/health.out")"
  sleep 0.2
done
echo "health: $(tr '\n' ' ' < "$WORK/health.out")"

cat > "$WORK/prometheus.yml" <<EOF
global:
  scrape_interval: 1s
  scrape_timeout: 900ms
  evaluation_interval: 1s
scrape_configs:
  - job_name: tof-server
    static_configs:
      - targets: ["127.0.0.1:$METRICS_PORT"]
EOF
"$PROMETHEUS" --config.file="$WORK/prometheus.yml" \
  --storage.tsdb.path="$WORK/prom-data" \
  --web.listen-address="127.0.0.1:$PROM_PORT" \
  --log.level=warn > "$WORK/prometheus.log" 2>&1 &
PROM_PID=$!
PROM=http://127.0.0.1:$PROM_PORT

# value QUERY -> the first sample's value, "" when the result is empty.
value() {
  curl -fsS --max-time 5 "$PROM/api/v1/query" --data-urlencode "query=$1" |
    "$PYTHON" -c '
import json, sys
body = json.load(sys.stdin)
assert body["status"] == "success", body
r = body["data"]["result"]
print(r[0]["value"][1] if r else "")'
}
# wait_for QUERY EXPECTED SECONDS -> waits until value(QUERY) == EXPECTED.
wait_for() {
  local got="" deadline=$((SECONDS + $3))
  while ((SECONDS < deadline)); do
    got=$(value "$1" 2>/dev/null || true)
    [[ "$got" == "$2" ]] && return 0
    sleep 0.5
  done
  fail "Prometheus: '$1' is '$got', expected '$2' (waited $3 s)"
}

for i in $(seq 1 60); do
  curl -fsS --max-time 2 "$PROM/-/ready" >/dev/null 2>&1 && break
  kill -0 "$PROM_PID" 2>/dev/null || fail "prometheus exited during start-up"
  ((i < 60)) || fail "prometheus not ready after 30 s"
  sleep 0.5
done
wait_for 'up{job="tof-server"}' 1 20
echo "prometheus: target up"

before=$(value 'sum(tof_frames_total{job="tof-server",status="ok"})')
[[ -z "$before" || "$before" == 0 ]] || fail "frames counted before any stream: $before"

# 64 x 64 subpixels = 16 x 16 macro-pixels of 4 x 4 per frame.
ROWS=64 COLS=64
MACROPIXELS_PER_FRAME=$(((ROWS / 4) * (COLS / 4)))
(cd "$WORK" && env -u TOF_TOKEN "$CLIENT" stream --target "$TARGET" --scene two-bounce \
  --rows "$ROWS" --cols "$COLS" --frames "$FRAMES" --save none) > "$WORK/stream.out" 2>&1 ||
  fail "tof-client stream failed: $(tail -n 20 "$WORK/stream.out")"
echo "stream: $(tail -n 3 "$WORK/stream.out" | tr '\n' ' ')"

wait_for 'sum(tof_frames_total{job="tof-server",status="ok"})' "$FRAMES" 20
echo "prometheus: tof_frames_total{status=\"ok\"} = $FRAMES"
errors=$(value 'sum(tof_frames_total{job="tof-server",status="error"})')
[[ -z "$errors" || "$errors" == 0 ]] || fail "error frames counted: $errors"
for stage in decode refine estimate total; do
  wait_for "sum(tof_stage_duration_seconds_count{job=\"tof-server\",stage=\"$stage\"})" "$FRAMES" 5
done
echo "prometheus: tof_stage_duration_seconds_count = $FRAMES for decode, refine, estimate, total"
wait_for 'sum(tof_queue_wait_seconds_count{job="tof-server"})' "$FRAMES" 5
wait_for 'sum(tof_macropixels_total{job="tof-server",status="ok"})' $((FRAMES * MACROPIXELS_PER_FRAME)) 5
echo "prometheus: tof_macropixels_total{status=\"ok\"} = $((FRAMES * MACROPIXELS_PER_FRAME)) ($MACROPIXELS_PER_FRAME per frame)"
wait_for 'sum(tof_active_streams{job="tof-server"})' 0 5
wait_for 'sum(tof_frames_in_flight{job="tof-server"})' 0 5
wait_for 'count(tof_build_info{job="tof-server"})' 1 5
p50=$(value 'histogram_quantile(0.5, sum by (le) (rate(tof_stage_duration_seconds_bucket{job="tof-server",stage="total"}[1m])))')
"$PYTHON" -c "import math,sys; v=float('$p50' or 'nan'); sys.exit(0 if math.isfinite(v) and v > 0 else 1)" ||
  fail "p50 of the total stage is '$p50', not a positive number"
echo "prometheus: p50 frame time over the last minute = ${p50} s"

# Prometheus' own view of the scrape: healthy, no error.
curl -fsS "$PROM/api/v1/targets" | "$PYTHON" -c '
import json, sys
t = [t for t in json.load(sys.stdin)["data"]["activeTargets"] if t["labels"]["job"] == "tof-server"]
assert len(t) == 1 and t[0]["health"] == "up" and not t[0]["lastError"], t
print("prometheus: scrape health", t[0]["health"], "in", round(t[0]["lastScrapeDuration"] * 1000, 2), "ms")'

if [[ -n "$VALIDATE" ]]; then
  "$PYTHON" "$VALIDATE" --live-only --prometheus "$PROM" --expect-data > "$WORK/live.out" 2>&1 ||
    { cat "$WORK/live.out" >&2; fail "dashboard or alert expressions rejected by Prometheus"; }
  tail -n 1 "$WORK/live.out"
fi

# Graceful shutdown on SIGTERM within the grace period.
kill -TERM "$SERVER_PID"
deadline=$((SECONDS + 15))
while kill -0 "$SERVER_PID" 2>/dev/null && ((SECONDS < deadline)); do sleep 0.2; done
kill -0 "$SERVER_PID" 2>/dev/null && fail "tof-server still running 15 s after SIGTERM"
rc=0; wait "$SERVER_PID" || rc=$?
SERVER_PID=""
((rc == 0)) || fail "tof-server exited with $rc after SIGTERM"
echo "shutdown: tof-server exited 0 after SIGTERM"
echo "prometheus_e2e: PASS ($FRAMES frames counted through Prometheus)"
