#!/usr/bin/env bash
# The service demo (README main job): builds, starts a local tof-server on a
# free loopback port with a temporary calibration directory and a generated
# bearer token, builds a default calibration from a simulated sweep, streams
# the two-bounce multipath scene through matrix pencil + self-compensation,
# writes the per-path depth maps to ./out/ (depth_m.npy, path1.png,
# path2.png, and the ground truth as truth_*), prints the per-path RMSE and
# stops the server.
#
# Usage: scripts/demo-service.sh [extra tof-client stream flags...]
#   e.g. scripts/demo-service.sh --frames 30 --snr-db 40
# Environment: TOF_BUILD_DIR (default build), TOF_DEMO_OUT (default ./out),
# TOF_DEMO_SKIP_SETUP=1 to skip scripts/setup.sh (already built).
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ ${TOF_DEMO_SKIP_SETUP:-0} != 1 ]]; then
  # The service is what this demo runs: on even where the build directory
  # was configured without it.
  TOF_BUILD_TARGETS="tof-server tof-client" scripts/setup.sh -DTOF_BUILD_SERVICE=ON
fi
BUILD_DIR=${TOF_BUILD_DIR:-build}
OUT_DIR=${TOF_DEMO_OUT:-out}
SERVER=$BUILD_DIR/server/tof-server
CLIENT=$BUILD_DIR/client/tof-client
for bin in "$SERVER" "$CLIENT"; do
  [[ -x $bin ]] || { echo "demo: $bin is not built" >&2; exit 1; }
done

work=$(mktemp -d "${TMPDIR:-/tmp}/tof-demo.XXXXXX")
server_pid=""
stop_server() {
  if [[ -n $server_pid ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    for _ in $(seq 1 150); do
      kill -0 "$server_pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -0 "$server_pid" 2>/dev/null && kill -KILL "$server_pid" 2>/dev/null
    wait "$server_pid" 2>/dev/null || true
  fi
  server_pid=""
}
cleanup() {
  local rc=$?
  stop_server
  if [[ $rc -ne 0 && -f $work/server.log ]]; then
    echo "---- tof-server log ----" >&2
    tail -n 30 "$work/server.log" >&2
  fi
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT INT TERM

# A fresh bearer token for calibration writes, readable only by us.
umask 077
head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$work/token"
umask 022

echo "demo: starting tof-server (calibrations in $work/calibrations)"
"$SERVER" --listen 127.0.0.1:0 --metrics-listen 127.0.0.1:0 \
  --calibration-store "dir:$work/calibrations" --token-file "$work/token" \
  --grace-period-s 2 >"$work/server.log" 2>&1 &
server_pid=$!
port=""
for _ in $(seq 1 200); do
  port=$(grep -o 'listening on [^ ]* (port [0-9]*' "$work/server.log" |
    grep -o '[0-9]*$' | head -n 1 || true)
  [[ -n $port ]] && break
  kill -0 "$server_pid" 2>/dev/null || { echo "demo: tof-server exited" >&2; exit 1; }
  sleep 0.05
done
[[ -n $port ]] || { echo "demo: tof-server did not report its port" >&2; exit 1; }
target=127.0.0.1:$port
for _ in $(seq 1 100); do
  "$CLIENT" --target "$target" health --deadline-s 1 >/dev/null 2>&1 && break
  sleep 0.1
done
"$CLIENT" --target "$target" health

# The simulated sensor: harmonic distortion, driver low-pass and routing
# skew (a frequency-dependent IRF), shot/read noise, 12-bit ADC.
SENSOR=(--correlation realistic)
echo "demo: building calibration 'default' from a simulated sweep (sensor-sim)"
"$CLIENT" --target "$target" --token-file "$work/token" calib build --id default \
  "${SENSOR[@]}"

echo "demo: streaming the two-bounce scene (matrix pencil + self-compensation)"
mkdir -p "$OUT_DIR"
"$CLIENT" --target "$target" stream --scene two-bounce --frames 10 --rate-hz 10 \
  "${SENSOR[@]}" --method matrix-pencil --max-paths 2 --refine sc \
  --calibration-id default --out-dir "$OUT_DIR" "$@"

stop_server
echo "demo: per-path depth images are in $OUT_DIR/ (path1.png = nearest path," \
  "path2.png = second path; truth_*.png = ground truth)"
