#!/usr/bin/env bash
# Chaos test of scale-out and failover on loopback: three tof-server replicas
# sharing one calibration store, tof-loadgen streaming 8 paced streams round
# robin over them, and one fault on each replica mid-run:
#   replica 1  SIGKILL, restarted 2 s later on the same port
#   replica 2  SIGTERM (graceful drain), restarted once it has exited
#   replica 3  SIGSTOP for 3 s, then SIGCONT
# Asserts that every frame was answered exactly once, in order per stream, OK,
# under the calibration version the run built, with no frame lost; prints
# frames sent / answered / resent / lost, each fault's recovery time (per
# stream, the longest it went without a result across the fault; p50, p99
# and max over the streams) and the p99 latency of
# the results in the 5 s after each fault against the steady state before
# the first one.
#
#   scripts/chaos.sh [--build-dir build] [--duration-s 36] [--rate-hz 20]
#                    [--store dir|postgres] [--keep]
# --store postgres runs the replicas on a throw-away PostgreSQL 15 cluster
# (Debian's postgresql; as root the server runs as the postgres user).
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${TOF_BUILD_DIR:-build}
DURATION=36
RATE=20
STORE=dir
KEEP=0
while (($#)); do
  case "$1" in
    --build-dir) BUILD_DIR=$2; shift 2 ;;
    --duration-s) DURATION=$2; shift 2 ;;
    --rate-hz) RATE=$2; shift 2 ;;
    --store) STORE=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) echo "chaos: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$DURATION" =~ ^[0-9]+$ ]] && ((DURATION >= 30)) ||
  { echo "chaos: --duration-s must be an integer >= 30 (the faults need it)" >&2; exit 2; }
[[ "$STORE" == dir || "$STORE" == postgres ]] ||
  { echo "chaos: --store is dir or postgres" >&2; exit 2; }
SERVER=$BUILD_DIR/server/tof-server
CLIENT=$BUILD_DIR/client/tof-client
LOADGEN=$BUILD_DIR/client/tof-loadgen
for b in "$SERVER" "$CLIENT" "$LOADGEN"; do
  [[ -x $b ]] || { echo "chaos: $b not built (cmake --build $BUILD_DIR)" >&2; exit 2; }
done

work=$(mktemp -d /tmp/tof-chaos-XXXXXX)
pids=(0 0 0)
pg_ctl=/usr/lib/postgresql/15/bin/pg_ctl
as_pg() { if (($(id -u) == 0)); then runuser -u postgres -- "$@"; else "$@"; fi; }
cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do
    ((p > 0)) && { kill -CONT "$p" 2>/dev/null; kill -KILL "$p" 2>/dev/null; } || true
  done
  wait 2>/dev/null || true
  if [[ -d $work/pg ]]; then as_pg "$pg_ctl" -D "$work/pg/data" -m immediate stop >/dev/null 2>&1 || true; fi
  if ((KEEP)); then echo "chaos: kept $work"; else rm -rf "$work"; fi
  exit "$rc"
}
trap cleanup EXIT
fail() { echo "CHAOS FAIL: $*" >&2; exit 1; }
now() { date +%s.%N; }
free_port() {
  python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
}

head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$work/token"
chmod 600 "$work/token"
chmod 711 "$work"  # the postgres user reaches its own directory below
if [[ $STORE == postgres ]]; then
  mkdir -p "$work/pg"
  (($(id -u) == 0)) && chown postgres "$work/pg"
  pg_port=$(free_port)
  as_pg /usr/lib/postgresql/15/bin/initdb -D "$work/pg/data" -A trust -U tof >/dev/null
  as_pg "$pg_ctl" -D "$work/pg/data" -l "$work/pg/log" -w \
    -o "-p $pg_port -k $work/pg -c listen_addresses=127.0.0.1" start >/dev/null
  psql -h 127.0.0.1 -p "$pg_port" -U tof -d postgres -qc 'CREATE DATABASE tof'
  store="postgresql://tof@127.0.0.1:$pg_port/tof"
else
  store="dir:$work/calibrations"
fi

ports=("$(free_port)" "$(free_port)" "$(free_port)")
start_replica() {  # index
  local i=$1
  "$SERVER" --listen "127.0.0.1:${ports[$i]}" --metrics-listen "" \
    --calibration-store "$store" --token-file "$work/token" --workers 1 \
    --grace-period-s 3 --log-level warn >>"$work/replica$i.log" 2>&1 &
  pids[$i]=$!
}
wait_healthy() {  # index
  for _ in $(seq 1 100); do
    "$CLIENT" --target "127.0.0.1:${ports[$1]}" health --deadline-s 1 >/dev/null 2>&1 && return 0
    sleep 0.1
  done
  fail "replica $(($1 + 1)) did not become healthy"
}
for i in 0 1 2; do start_replica "$i"; done
for i in 0 1 2; do wait_healthy "$i"; done
target="ipv4:127.0.0.1:${ports[0]},127.0.0.1:${ports[1]},127.0.0.1:${ports[2]}"
echo "chaos: replicas on ports ${ports[*]}, store $store"

TOF_TOKEN=$(cat "$work/token") "$CLIENT" --target "127.0.0.1:${ports[0]}" \
  calib build --id chaos --steps 64 >"$work/calib.out" || fail "calib build: $(cat "$work/calib.out")"
version=$(grep -o 'version=[0-9]*' "$work/calib.out" | head -n1 | cut -d= -f2)
[[ -n $version ]] || fail "no version in: $(cat "$work/calib.out")"

"$LOADGEN" --target "$target" --streams 8 --rate-hz "$RATE" --duration-s "$DURATION" \
  --rows 256 --cols 256 \
  --window 8 --refine sc,polish --calibration-id chaos --max-reconnects 50 \
  --reconnect-backoff-s 0.02 --keepalive-s 2 --progress never \
  --frame-log "$work/frames.csv" --json "$work/load.json" >"$work/load.out" 2>&1 &
loadgen=$!
for _ in $(seq 1 200); do [[ -s $work/frames.csv ]] && break; sleep 0.05; done

faults=()
sleep 6
faults+=("kill $(now)"); kill -KILL "${pids[0]}"; wait "${pids[0]}" 2>/dev/null || true
sleep 2; start_replica 0
sleep 6
faults+=("drain $(now)"); kill -TERM "${pids[1]}"; wait "${pids[1]}" 2>/dev/null || true
start_replica 1
sleep 6
faults+=("stop $(now)"); kill -STOP "${pids[2]}"; sleep 3; kill -CONT "${pids[2]}"

rc=0
wait "$loadgen" || rc=$?
cat "$work/load.out"
printf '%s\n' "${faults[@]}" >"$work/faults.txt"
python3 - "$work/frames.csv" "$work/load.json" "$work/faults.txt" "$version" "$RATE" <<'PY' ||
import csv, json, sys
frames_path, report_path, faults_path, version, rate = sys.argv[1:]
version, rate = int(version), float(rate)
with open(frames_path) as f:
    start = float(f.readline().split("=")[1])
    rows = list(csv.DictReader(f))
report = json.load(open(report_path))
faults = [(l.split()[0], float(l.split()[1]) - start) for l in open(faults_path)]
problems = []
by_stream = {}
for r in rows:
    by_stream.setdefault(int(r["stream"]), []).append(r)
for s, rs in sorted(by_stream.items()):
    ids = [int(r["frame_id"]) for r in rs]
    if ids != list(range(len(ids))):
        dup = len(ids) - len(set(ids))
        problems.append(f"stream {s}: frame ids not 0..{len(ids)-1} in order ({dup} duplicates)")
    bad = [r for r in rs if int(r["status_code"]) != 0]
    if bad:
        problems.append(f"stream {s}: {len(bad)} results not OK")
    wrong = [r for r in rs if int(r["calibration_version"]) != version]
    if wrong:
        problems.append(f"stream {s}: {len(wrong)} results under another calibration than v{version}")
if len(by_stream) != 8:
    problems.append(f"{len(by_stream)} streams delivered results, not 8")
sent, answered = report["frames_sent"], report["frames_received"]
fo = report["failover"]
if report["frames_lost"] != 0 or sent != answered or answered != len(rows):
    problems.append(f"sent {sent}, answered {answered}, logged {len(rows)}, lost {report['frames_lost']}")
if report["failed_streams"]:
    problems.append(f"{report['failed_streams']} streams failed: {report['stream_errors']}")

def p99(values):
    values = sorted(values)
    return values[int(0.99 * (len(values) - 1))] if values else float("nan")

steady = [float(r["latency_s"]) for r in rows if 1.0 <= float(r["received_s"]) < faults[0][1]]
print(f"chaos frames sent={sent} answered={answered} resent={fo['frames_resent']} "
      f"lost={report['frames_lost']} reconnects={fo['reconnects']} "
      f"duplicates_dropped={fo['duplicates_dropped']}")
print(f"chaos steady state before the faults: p99 latency {1e3 * p99(steady):.1f} ms")
def p50(values):
    values = sorted(values)
    return values[len(values) // 2] if values else float("nan")

for name, t in faults:
    # Each stream's recovery: its longest wait for a result across the
    # fault (from the fault, or from its last result before it).
    stalls = []
    for rs in by_stream.values():
        times = [float(r["received_s"]) for r in rs]
        worst = 0.0
        for a, b in zip(times, times[1:]):
            if b >= t and a <= t + 5.0:
                worst = max(worst, b - max(a, t))
        stalls.append(worst)
    during = [float(r["latency_s"]) for r in rows if t <= float(r["received_s"]) < t + 5.0]
    print(f"chaos fault={name} at {t:.1f} s: recovery over the {len(stalls)} streams "
          f"p50 {p50(stalls):.2f} s, p99 {p99(stalls):.2f} s, max {max(stalls):.2f} s; "
          f"p99 latency in the 5 s after {1e3 * p99(during):.1f} ms")
after = [float(r["latency_s"]) for r in rows if float(r["received_s"]) >= faults[-1][1] + 5.0]
print(f"chaos after the last fault: p99 latency {1e3 * p99(after):.1f} ms ({len(after)} results)")
for p in problems:
    print("CHAOS PROBLEM:", p)
sys.exit(1 if problems else 0)
PY
  fail "the run broke a promise (see above)"
((rc == 0)) || fail "tof-loadgen exited with $rc"
echo "chaos: PASS"
