#!/usr/bin/env bash
# Soak test: one tof-server under mixed, faulty load for a while.
#   scripts/soak.sh [minutes] [--build-dir build] [--keep]
# The load (tests/soak/soak_driver.cc): 16 streams of 64x64 to 256x256 frames
# through the matrix pencil, IDFT, baseline and SC, about 1 % malformed
# frames, random client cancels and deadlines, a calibration write every
# 3 s, and one stream that sends but never reads. Every 10 s the server's
# RSS, open file descriptors and threads are sampled and printed with the
# frame counts. Fails on a lost frame (sent and neither answered nor
# abandoned by its own client), a crash, an unclean SIGTERM exit, or growth
# after the warm-up (the first third of the run, at least 20 s) beyond:
# RSS +128 MiB and +50 %, fds +16, threads +8. The RSS bound is loose
# because glibc's per-thread arenas keep freed heap for reuse (each up to
# the 128 MiB trim threshold the server sets) and reach their size step by
# step; a leak of one frame buffer (16 KiB to 1 MiB) or one result per
# frame at this load (about 250 frames/s) crosses it within a minute.
set -euo pipefail
cd "$(dirname "$0")/.."

MINUTES=1
BUILD_DIR=${TOF_BUILD_DIR:-build}
KEEP=0
while (($#)); do
  case "$1" in
    --build-dir) BUILD_DIR=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    [0-9]*) MINUTES=$1; shift ;;
    *) echo "soak: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$MINUTES" =~ ^[0-9]+$ ]] && ((MINUTES >= 1)) ||
  { echo "soak: minutes must be a positive integer" >&2; exit 2; }
SERVER=$BUILD_DIR/server/tof-server
DRIVER=$BUILD_DIR/tests/soak/tof-soak-driver
for b in "$SERVER" "$DRIVER"; do
  [[ -x $b ]] || { echo "soak: $b not built (cmake --build $BUILD_DIR)" >&2; exit 2; }
done

work=$(mktemp -d /tmp/tof-soak-XXXXXX)
server_pid=0
cleanup() {
  local rc=$?
  ((server_pid > 0)) && kill -KILL "$server_pid" 2>/dev/null || true
  if ((KEEP)); then echo "soak: kept $work"; else rm -rf "$work"; fi
  exit "$rc"
}
trap cleanup EXIT
fail() { echo "SOAK FAIL: $*" >&2; exit 1; }

head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$work/token"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
"$SERVER" --listen "127.0.0.1:$port" --metrics-listen "" \
  --calibration-store "dir:$work/calibrations" --token-file "$work/token" \
  --grace-period-s 5 --log-level warn >"$work/server.log" 2>&1 &
server_pid=$!
sleep 0.5
kill -0 "$server_pid" 2>/dev/null || fail "tof-server did not start: $(cat "$work/server.log")"

duration=$((MINUTES * 60))
"$DRIVER" --target "127.0.0.1:$port" --token-file "$work/token" \
  --duration-s "$duration" --report-s 10 >"$work/driver.out" 2>"$work/driver.err" &
driver_pid=$!

sample() {  # prints "rss_kib fds threads"
  local rss threads fds
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$server_pid/status")
  threads=$(awk '/^Threads:/ {print $2}' "/proc/$server_pid/status")
  fds=$(ls "/proc/$server_pid/fd" | wc -l)
  echo "$rss $fds $threads"
}
echo "t_s rss_mib fds threads | driver"
: >"$work/samples"
t=0
while kill -0 "$driver_pid" 2>/dev/null; do
  sleep 10
  t=$((t + 10))
  kill -0 "$server_pid" 2>/dev/null || fail "tof-server died at t=${t}s: $(tail -5 "$work/server.log")"
  read -r rss fds threads < <(sample)
  echo "$t $rss $fds $threads" >>"$work/samples"
  printf '%4d %7.1f %4d %4d | %s\n' "$t" "$(awk -v r="$rss" 'BEGIN {print r / 1024}')" "$fds" "$threads" \
    "$(tail -n1 "$work/driver.out")"
done
driver_rc=0
wait "$driver_pid" || driver_rc=$?
tail -n1 "$work/driver.out"
[[ -s $work/driver.err ]] && sed 's/^/driver: /' "$work/driver.err" | head -20

kill -TERM "$server_pid"
server_rc=0
wait "$server_pid" || server_rc=$?
server_pid=0
((server_rc == 0)) || fail "tof-server exited with $server_rc after SIGTERM"
((driver_rc == 0)) || fail "the driver saw lost frames or failures (exit $driver_rc)"

python3 - "$work/samples" "$duration" <<'PY' || fail "resources grew after the warm-up (see above)"
import sys
rows = [list(map(int, l.split())) for l in open(sys.argv[1]) if l.strip()]
duration = int(sys.argv[2])
warm = max(20, duration // 3)
after = [r for r in rows if r[0] >= warm]
if len(after) < 2:
    print("soak: too short to judge growth after the warm-up"); sys.exit(0)
first, last = after[0], after[-1]
peak = max(r[1] for r in after)
print(f"soak rss_mib start={rows[0][1]/1024:.1f} after_warmup={first[1]/1024:.1f} "
      f"end={last[1]/1024:.1f} peak={peak/1024:.1f}; fds {rows[0][2]}/{first[2]}/{last[2]}; "
      f"threads {rows[0][3]}/{first[3]}/{last[3]} (start/after warm-up/end)")
bad = []
if last[1] - first[1] > max(128 * 1024, first[1] // 2):
    bad.append("RSS")
if last[2] - first[2] > 16:
    bad.append("file descriptors")
if last[3] - first[3] > 8:
    bad.append("threads")
if bad:
    print("soak: grew after the warm-up:", ", ".join(bad)); sys.exit(1)
PY
echo "soak: PASS"
