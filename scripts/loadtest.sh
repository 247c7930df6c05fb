#!/usr/bin/env bash
# End-to-end load test on loopback: builds tof-server, tof-client and
# tof-loadgen (Release), starts a server on 127.0.0.1 (or several replicas
# sharing one calibration directory, balanced round robin by tof-loadgen),
# builds an SC calibration on it from a simulated sweep (`tof-client calib
# build`), then
# runs tof-loadgen for each case and prints one table row per case: frames/s,
# p50 / p95 / p99 latency, frames lost, the server's CPU time per frame
# (utime + stime from /proc/PID/stat over the run / frames answered, summed
# over the replicas) and the
# load generator's own (its cpu_ms_per_frame: getrusage user + system over
# the run / frames answered). The load generator shares the machine's cores
# with the server. The header names the fast-kernel variant the server runs
# and, when the build directory has the benchmarks, a speed probe taken
# before and after the cases (this VM's speed drifts by tens of percent):
# one polished 128 x 128 frame on one thread in tof-bench-pipeline, with
# the same kernel variant as the server (both follow TOF_FAST_MP_ISA).
#
# Usage: scripts/loadtest.sh [case...]
#   case = SIZE:STREAMS:REFINE:SAMPLES, e.g. 1024:1:sc,polish:uint16
#   (SIZE x SIZE subpixels, REFINE as tof-loadgen --refine, SAMPLES float32
#   or uint16 (four-tap), or int16 (the differential readout's signed
#   codes, --layout differential)). Default: the docs/performance.md table.
# Environment: TOF_BUILD_DIR (default build-loadtest), TOF_LOADTEST_SECONDS
# (per case, default 10), TOF_LOADTEST_PORT (default 50071; replica i
# listens on PORT + i), TOF_LOADTEST_REPLICAS (default 1; the replicas share
# the machine's cores),
# TOF_LOADGEN_FLAGS (more tof-loadgen flags for every case, e.g.
# "--polish-restarts 0"), TOF_SERVER_FLAGS (more tof-server flags, e.g.
# "--inline-frame-subpixels 0" for the worker-pool path of every frame).
set -euo pipefail
cd "$(dirname "$0")/.."

case "${1:-}" in
  -h | --help)
    # The header comment, whatever its length.
    awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"
    exit 0
    ;;
esac

cases=("$@")
if [[ ${#cases[@]} -eq 0 ]]; then
  cases=(1024:1:sc:uint16 1024:1:sc:float32 1024:1:sc,polish:uint16
         128:4:sc:uint16 128:4:sc:float32 128:4:sc,polish:uint16)
fi
for c in "${cases[@]}"; do
  IFS=: read -r size streams refine samples <<<"$c"
  if ! [[ "$size" =~ ^[0-9]+$ && "$streams" =~ ^[0-9]+$ && -n "$refine" &&
          ( "$samples" == float32 || "$samples" == uint16 ||
            "$samples" == int16 ) ]]; then
    echo "loadtest: case '$c' is not SIZE:STREAMS:REFINE:SAMPLES" \
      "(e.g. 1024:1:sc,polish:uint16)" >&2
    exit 2
  fi
done

BUILD_DIR=${TOF_BUILD_DIR:-build-loadtest}
SECONDS_PER_CASE=${TOF_LOADTEST_SECONDS:-10}
PORT=${TOF_LOADTEST_PORT:-50071}
REPLICAS=${TOF_LOADTEST_REPLICAS:-1}
if ! [[ "$REPLICAS" =~ ^[1-9][0-9]?$ ]]; then
  echo "loadtest: TOF_LOADTEST_REPLICAS must be 1..99, got '$REPLICAS'" >&2
  exit 2
fi
TARGET="127.0.0.1:$PORT"   # replica 0: calibration writes and health
LOADGEN_TARGET=$TARGET
if ((REPLICAS > 1)); then
  LOADGEN_TARGET="ipv4:$(seq -s, -f "127.0.0.1:%.0f" "$PORT" $((PORT + REPLICAS - 1)))"
fi

# Release with the service; a new build directory also leaves the
# benchmarks out, an existing one (a developer's) keeps its other options.
lean=()
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then lean=(-DTOF_BUILD_BENCHMARKS=OFF); fi
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DTOF_BUILD_SERVICE=ON \
  "${lean[@]}" >/dev/null
cmake --build "$BUILD_DIR" --target tof-server tof-client tof-loadgen \
  -j"$(nproc)" >/dev/null

work=$(mktemp -d)
server_pids=()
cleanup() {
  local pid
  for pid in "${server_pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$work/calibrations"
head -c 32 /dev/urandom | base64 >"$work/token"

read -r -a server_flags <<<"${TOF_SERVER_FLAGS:-}"
for ((i = 0; i < REPLICAS; ++i)); do
  "$BUILD_DIR/server/tof-server" --listen "127.0.0.1:$((PORT + i))" --metrics-listen "" \
    --calibration-store "dir:$work/calibrations" --token-file "$work/token" \
    --max-message-bytes 67108864 "${server_flags[@]}" >"$work/server.$i.log" 2>&1 &
  server_pids+=($!)
done
# Ours must be the servers that answer: one already listening on a port
# would pass the health check in its place.
for ((i = 0; i < REPLICAS; ++i)); do
  for n in $(seq 50); do
    if ! kill -0 "${server_pids[$i]}" 2>/dev/null; then
      echo "loadtest: tof-server exited (port $((PORT + i)) in use?):" >&2
      cat "$work/server.$i.log" >&2
      exit 1
    fi
    if grep -q "listening on" "$work/server.$i.log" &&
       "$BUILD_DIR/client/tof-client" --target "127.0.0.1:$((PORT + i))" \
         health >/dev/null 2>&1; then
      break
    fi
    ((n < 50)) || { echo "loadtest: replica $i not SERVING after 10 s" >&2; exit 1; }
    sleep 0.2
  done
done
"$BUILD_DIR/client/tof-client" --target "$TARGET" --token-file "$work/token" \
  calib build --id default >/dev/null
# Every replica must have the calibration before the first stream asks.
for ((i = 0; i < REPLICAS; ++i)); do
  for n in $(seq 100); do
    "$BUILD_DIR/client/tof-client" --target "127.0.0.1:$((PORT + i))" calib list |
      grep -q '^calibration id=default ' && break
    ((n < 100)) || { echo "loadtest: replica $i does not list the calibration" >&2; exit 1; }
    sleep 0.1
  done
done

ticks_per_s=$(getconf CLK_TCK)
server_cpu_s() {
  local pid stats=()
  for pid in "${server_pids[@]}"; do stats+=("/proc/$pid/stat"); done
  awk -v hz="$ticks_per_s" '{ t += $14 + $15 } END { printf "%.3f", t / hz }' "${stats[@]}"
}

# The machine's speed now, as one number: ms per polished 128 x 128 frame
# on one thread (best of 3 repetitions), or "-" without the benchmarks.
speed_probe() {
  local bench="$BUILD_DIR/bench/tof-bench-pipeline"
  if [[ ! -x "$bench" ]]; then
    echo "-"
    return
  fi
  "$bench" --benchmark_filter='BM_PipelineScene/S:128/threads:0/estimate:1/polish:1/' \
    --benchmark_min_time=0.3 --benchmark_repetitions=3 2>/dev/null |
    awk '$1 ~ /real_time$/ && $3 == "ms" { if (best == "" || $2 < best) best = $2 }
         END { print (best == "" ? "-" : best " ms") }'
}
probe_before=$(speed_probe)
kernels=$(sed -n 's/.*fast kernels: \([a-z0-9]*\) variant.*/\1/p' "$work/server.0.log")

echo "# $(git describe --always --dirty 2>/dev/null || echo unknown)," \
  "$(date -u +%Y-%m-%dT%H:%M:%SZ), $(nproc) cores, ${SECONDS_PER_CASE} s per case," \
  "$REPLICAS replica(s), three-bounce scene, P <= 3 (count per pixel), ${kernels:-?} kernels${TOF_LOADGEN_FLAGS:+, tof-loadgen $TOF_LOADGEN_FLAGS}${TOF_SERVER_FLAGS:+, tof-server $TOF_SERVER_FLAGS}"
echo "| frame | streams | refine | samples | frames/s | p50 / p95 / p99 ms | lost | server CPU / frame | loadgen CPU / frame | streams per replica |"
echo "|---|---|---|---|---|---|---|---|---|---|"
read -r -a loadgen_flags <<<"${TOF_LOADGEN_FLAGS:-}"
for c in "${cases[@]}"; do
  IFS=: read -r size streams refine samples <<<"$c"
  extra=()
  if [[ "$size" -ge 512 ]]; then extra+=(--prerender 2); fi
  if [[ "$samples" == int16 ]]; then extra+=(--layout differential); fi
  extra+=("${loadgen_flags[@]}")
  before=$(server_cpu_s)
  "$BUILD_DIR/client/tof-loadgen" --target "$LOADGEN_TARGET" --token-file "$work/token" \
    --duration-s "$SECONDS_PER_CASE" --scene three-bounce --max-paths 3 \
    --calibration-id default --refine "$refine" --sample-type "$samples" \
    --streams "$streams" --rows "$size" --cols "$size" "${extra[@]}" \
    >"$work/loadgen.out" 2>&1 || {
    echo "loadtest: tof-loadgen failed for case $c:" >&2
    cat "$work/loadgen.out" >&2
    exit 1
  }
  after=$(server_cpu_s)
  awk -v size="$size" -v streams="$streams" -v refine="$refine" \
      -v samples="$samples" -v before="$before" -v after="$after" '
    # tof-loadgen prints key=value fields; "(n=318)" is the latency count;
    # "servers ipv4:a:p=N ..." the streams each replica answered.
    $1 == "servers" {
      for (i = 2; i <= NF; ++i) {
        n = split($i, kv, "=")
        spread = spread (spread == "" ? "" : " / ") kv[n]
      }
      next
    }
    {
      for (i = 2; i <= NF; ++i) {
        field = $i
        gsub(/[()]/, "", field)
        split(field, kv, "=")
        value[$1 "." kv[1]] = kv[2]
      }
    }
    END {
      frames = value["latency_ms.n"]
      per = frames > 0 ? 1000 * (after - before) / frames : 0
      printf "| %d x %d | %d | %s | %s | %.1f | %.1f / %.1f / %.1f | %s | %.2f ms | %.3f ms | %s |\n",
        size, size, streams, refine, samples,
        value["throughput.frames_per_s"], value["latency_ms.p50"],
        value["latency_ms.p95"], value["latency_ms.p99"],
        value["loadgen.frames_lost"], per, value["loadgen.cpu_ms_per_frame"], spread
    }' "$work/loadgen.out"
done
echo "# speed probe (one polished 128 x 128 frame, one thread):" \
  "$probe_before before the cases, $(speed_probe) after"
