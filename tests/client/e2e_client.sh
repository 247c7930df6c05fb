#!/usr/bin/env bash
# End-to-end tests of tof-client and tof-loadgen against the real tof-server.
#   e2e_client.sh <scenario> <tof-server> <tof-client> <tof-loadgen>
# Scenarios: stream, replay, loadgen, health, calib, tls. Each starts its own
# server on a free loopback port (the kernel picks it: --listen
# 127.0.0.1:0, the port is read from the server's start-up log line) with a
# temporary calibration directory and a generated bearer token, waits for
# grpc.health.v1 to say SERVING, runs the scenario and stops the server on
# any exit (SIGTERM, then SIGKILL after 15 s).
set -euo pipefail

scenario=$1
SERVER=$2
CLIENT=$3
LOADGEN=$4

tmp=$(mktemp -d "${TMPDIR:-/tmp}/tof_client_e2e.XXXXXX")
server_pid=""
target=""

cleanup() {
  local rc=$?
  if [[ -n $server_pid ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    for _ in $(seq 1 150); do
      kill -0 "$server_pid" 2>/dev/null || break
      sleep 0.1
    done
    if kill -0 "$server_pid" 2>/dev/null; then
      echo "e2e: server did not stop on SIGTERM; killing it" >&2
      kill -KILL "$server_pid" 2>/dev/null || true
    fi
    wait "$server_pid" 2>/dev/null || true
  fi
  if [[ $rc -ne 0 && -f $tmp/server.log ]]; then
    echo "---- server log ----" >&2
    tail -n 40 "$tmp/server.log" >&2
  fi
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT

fail() {
  echo "e2e FAIL [$scenario]: $*" >&2
  exit 1
}

start_server() {
  head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$tmp/token"
  "$SERVER" --listen 127.0.0.1:0 --metrics-listen 127.0.0.1:0 \
    --calibration-store "dir:$tmp/calibrations" --token-file "$tmp/token" \
    --grace-period-s 2 "$@" >"$tmp/server.log" 2>&1 &
  server_pid=$!
  local port=""
  for _ in $(seq 1 200); do
    port=$(grep -o 'listening on [^ ]* (port [0-9]*' "$tmp/server.log" |
      grep -o '[0-9]*$' | head -n 1 || true)
    [[ -n $port ]] && break
    kill -0 "$server_pid" 2>/dev/null || fail "tof-server exited at start-up"
    sleep 0.05
  done
  [[ -n $port ]] || fail "tof-server did not report its port"
  target="127.0.0.1:$port"
  for _ in $(seq 1 100); do
    if "$CLIENT" --target "$target" health --deadline-s 1 >/dev/null 2>&1; then
      return 0
    fi
    sleep 0.1
  done
  fail "tof-server on $target never became SERVING"
}

# The value of key=<v> on the first stdout line starting with `prefix`.
field() {  # field <file> <line prefix regex> <key>
  grep -E "^$2" "$1" | head -n 1 | tr ' ' '\n' | sed -n "s/^$3=//p"
}

# Asserts a < b for decimals.
less_than() {  # less_than <a> <b> <what>
  awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }' ||
    fail "$3: $1 is not < $2"
}

case $scenario in
  stream)
    start_server
    # The realistic sensor (harmonic distortion, driver low-pass and
    # per-subpixel skew: a frequency-dependent IRF, plus shot/read noise and
    # the ADC) on the two-bounce scene; the calibration is built from a
    # simulated sweep of the same sensor.
    TOF_TOKEN=$(cat "$tmp/token") "$CLIENT" --target "$target" calib build \
      --id default --correlation realistic >"$tmp/build.out" ||
      fail "calib build failed"
    grep -q '^calibration id=default version=1 .* irf=1 sc=1 ' "$tmp/build.out" ||
      fail "calib build printed: $(cat "$tmp/build.out")"
    "$CLIENT" --target "$target" stream --scene two-bounce --frames 5 \
      --rate-hz 20 --correlation realistic --refine sc \
      --calibration-id default --max-paths 2 \
      --out-dir "$tmp/out" --progress never >"$tmp/stream.out" ||
      fail "stream (sc) failed: $(cat "$tmp/stream.out")"
    cat "$tmp/stream.out"
    grep -q '^frames sent=5 received=5 ok=5 errors=none' "$tmp/stream.out" ||
      fail "not all frames came back OK"
    grep -q '^result method=METHOD_MATRIX_PENCIL calibration=default v1' \
      "$tmp/stream.out" || fail "result does not name the calibration"
    rmse1=$(field "$tmp/stream.out" "rmse path=1 " m)
    rmse2=$(field "$tmp/stream.out" "rmse path=2 " m)
    pixels1=$(field "$tmp/stream.out" "rmse path=1 " pixels)
    missing1=$(field "$tmp/stream.out" "rmse path=1 " missing)
    # Measured on this set-up: path 1 RMSE 0.6 cm, path 2 4.1 cm with SC
    # (11.4 cm / 11.4 cm without it); the paper's Table II gives 2.24 cm /
    # 15.31 cm for the matrix pencil on two paths. The bounds leave a 3x
    # margin for other seeds and platforms.
    less_than "$rmse1" "${TOF_E2E_SC_PATH1_MAX_M:-0.02}" "path 1 RMSE (sc)"
    less_than "$rmse2" "${TOF_E2E_SC_PATH2_MAX_M:-0.10}" "path 2 RMSE (sc)"
    # 128 x 128 subpixels = 32 x 32 macro-pixels, 5 frames, every pixel has
    # a first path.
    [[ $((pixels1 + missing1)) -eq 5120 ]] ||
      fail "path 1 counts $pixels1 + $missing1 != 5120"
    less_than "$missing1" 52 "path 1 missing pixel-frames"
    # The same frames without self-compensation: the IRF biases every depth.
    "$CLIENT" --target "$target" stream --scene two-bounce --frames 2 \
      --rate-hz 0 --correlation realistic --max-paths 2 --save none \
      --progress never >"$tmp/raw.out" || fail "stream (no sc) failed"
    less_than 0.05 "$(field "$tmp/raw.out" "rmse path=1 " m)" \
      "path 1 RMSE without SC should exceed 5 cm"
    for f in depth_m.npy amplitude.npy path1.png path2.png truth_depth_m.npy \
      truth_path1.png truth_path2.png; do
      [[ -s $tmp/out/$f ]] || fail "missing output $f"
    done
    # The differential readout's signed ADC codes (int16, a quarter of the
    # float32 four-tap bytes) with SC: the same accuracy bounds.
    "$CLIENT" --target "$target" stream --scene two-bounce --frames 2 \
      --rate-hz 0 --correlation realistic --refine sc \
      --calibration-id default --max-paths 2 --layout differential \
      --sample-type int16 --save none --progress never >"$tmp/int16.out" ||
      fail "stream (int16 differential) failed: $(cat "$tmp/int16.out")"
    grep -q '^frames sent=2 received=2 ok=2 errors=none' "$tmp/int16.out" ||
      fail "int16: not all frames came back OK"
    less_than "$(field "$tmp/int16.out" "rmse path=1 " m)" \
      "${TOF_E2E_SC_PATH1_MAX_M:-0.02}" "path 1 RMSE (sc, int16 differential)"
    less_than "$(field "$tmp/int16.out" "rmse path=2 " m)" \
      "${TOF_E2E_SC_PATH2_MAX_M:-0.10}" "path 2 RMSE (sc, int16 differential)"
    # Noise-free ideal sensor without refinement: the matrix pencil is exact.
    "$CLIENT" --target "$target" stream --scene two-bounce --frames 2 \
      --rate-hz 0 --correlation ideal --noise ideal --max-paths 2 \
      --save none --progress never >"$tmp/ideal.out" ||
      fail "stream (ideal) failed"
    less_than "$(field "$tmp/ideal.out" "rmse path=1 " m)" 0.001 \
      "path 1 RMSE (ideal)"
    less_than "$(field "$tmp/ideal.out" "rmse path=2 " m)" 0.01 \
      "path 2 RMSE (ideal)"
    # Polishing tuned from the flags, as plain local descent (no residual
    # restarts): accepted, and still exact on the noise-free frames.
    "$CLIENT" --target "$target" stream --scene two-bounce --frames 2 \
      --rate-hz 0 --correlation ideal --noise ideal --max-paths 2 \
      --refine polish --polish-restarts 0 --polish-iterations 4 \
      --save none --progress never >"$tmp/polish.out" ||
      fail "stream (polish, no restarts) failed: $(cat "$tmp/polish.out")"
    grep -q '^frames sent=2 received=2 ok=2 errors=none' "$tmp/polish.out" ||
      fail "polish: not all frames came back OK"
    less_than "$(field "$tmp/polish.out" "rmse path=1 " m)" 0.001 \
      "path 1 RMSE (ideal, polish)"
    # A polish flag without polish in --refine is refused before connecting.
    if "$CLIENT" --target "$target" stream --frames 1 --polish-restarts 0 \
      --save none --progress never >/dev/null 2>"$tmp/unused.err"; then
      fail "a polish flag without --refine polish was accepted"
    fi
    grep -q 'config.polish: set, but config.refinements does not include polish' \
      "$tmp/unused.err" || fail "unused polish flag message: $(cat "$tmp/unused.err")"
    ;;
  replay)
    start_server
    "$CLIENT" record "$tmp/rec.pb" --scene two-bounce --frames 4 \
      --correlation ideal --snr-db 60 --max-paths 2 \
      --truth-out "$tmp/truth.npy" >"$tmp/record.out" || fail "record failed"
    grep -q "^recorded file=$tmp/rec.pb frames=4 " "$tmp/record.out" ||
      fail "record printed: $(cat "$tmp/record.out")"
    "$CLIENT" --target "$target" replay "$tmp/rec.pb" --truth "$tmp/truth.npy" \
      --rate-hz 50 --out-dir "$tmp/out" --progress never >"$tmp/replay.out" ||
      fail "replay failed: $(cat "$tmp/replay.out")"
    cat "$tmp/replay.out"
    grep -q '^frames sent=4 received=4 ok=4 errors=none' "$tmp/replay.out" ||
      fail "replay: not all frames OK"
    less_than "$(field "$tmp/replay.out" "rmse path=1 " m)" 0.02 \
      "replay path 1 RMSE"
    [[ -s $tmp/out/path1.png ]] || fail "replay wrote no depth image"
    # A damaged recording is refused with a message, not a crash.
    head -c 3000 "$tmp/rec.pb" >"$tmp/cut.pb"
    if "$CLIENT" --target "$target" replay "$tmp/cut.pb" --save none \
      --progress never >"$tmp/cut.out" 2>"$tmp/cut.err"; then
      fail "replay of a truncated recording succeeded"
    fi
    grep -q 'truncated' "$tmp/cut.err" || fail "no truncation message: $(cat "$tmp/cut.err")"
    ;;
  loadgen)
    start_server
    "$LOADGEN" --target "$target" --streams 2 --frames 30 --rate-hz 0 \
      --duration-s 60 --rows 64 --cols 64 --max-paths 2 --progress never \
      --json "$tmp/load.json" >"$tmp/load.out" || fail "loadgen failed: $(cat "$tmp/load.out")"
    cat "$tmp/load.out"
    python3 - "$tmp/load.json" <<'PY' || fail "loadgen JSON check failed"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["frames_sent"] == 60, r["frames_sent"]
assert r["frames_received"] == 60, r["frames_received"]
assert r["frames_lost"] == 0, r["frames_lost"]
assert r["errors_by_status"] == {}, r["errors_by_status"]
assert r["throughput"]["frames_per_s"] > 0
assert r["throughput"]["macro_pixels_per_s"] == r["throughput"]["frames_per_s"] * 256
lat = r["latency_s"]
assert lat["count"] == 60
assert 0 < lat["p50"] <= lat["p95"] <= lat["p99"] <= lat["max"], lat
cpu = r["loadgen_cpu"]
assert cpu["cpu_s"] > 0, cpu
assert abs(cpu["ms_per_frame"] - 1e3 * cpu["cpu_s"] / 60) < 1e-9, cpu
PY
    grep -q '^loadgen frames_lost=0$' "$tmp/load.out" || fail "text report"
    grep -q '^loadgen cpu_s=[0-9.]* cpu_ms_per_frame=[0-9.]*$' "$tmp/load.out" ||
      fail "no loadgen CPU line in the text report"
    # Public targets are refused before any connection.
    if "$LOADGEN" --target 8.8.8.8:50051 --frames 1 --progress never \
      >/dev/null 2>"$tmp/refused.err"; then
      fail "loadgen accepted a public target"
    fi
    grep -q 'public address' "$tmp/refused.err" || fail "refusal message"
    ;;
  health)
    start_server
    "$CLIENT" --target "$target" health >"$tmp/health.out" ||
      fail "health exit code $? for a serving server"
    grep -q 'status=SERVING' "$tmp/health.out" || fail "health output"
    "$CLIENT" --target "$target" health --service tof.v1.Reconstruction \
      >/dev/null || fail "health of tof.v1.Reconstruction"
    # Stop the server: health must now fail.
    kill -TERM "$server_pid"
    wait "$server_pid" || true
    server_pid=""
    if "$CLIENT" --target "$target" health --deadline-s 2 >/dev/null 2>&1; then
      fail "health exit code 0 with no server"
    fi
    ;;
  calib)
    start_server
    # Writes need the token.
    if "$CLIENT" --target "$target" calib build --id nope --steps 32 \
      >/dev/null 2>"$tmp/noauth.err"; then
      fail "calib build without a token succeeded"
    fi
    grep -q 'UNAUTHENTICATED' "$tmp/noauth.err" || fail "no UNAUTHENTICATED: $(cat "$tmp/noauth.err")"
    echo wrong-token >"$tmp/wrong"
    if "$CLIENT" --target "$target" --token-file "$tmp/wrong" calib build \
      --id nope --steps 32 >/dev/null 2>"$tmp/denied.err"; then
      fail "calib build with a wrong token succeeded"
    fi
    grep -q 'PERMISSION_DENIED' "$tmp/denied.err" || fail "no PERMISSION_DENIED"
    "$CLIENT" --target "$target" --token-file "$tmp/token" calib build \
      --id lab-a --kind both --steps 201 >"$tmp/build.out" ||
      fail "calib build --kind both"
    grep -q '^calibration id=lab-a version=1 .* irf=1 sc=1 pdf_sc=1' \
      "$tmp/build.out" || fail "build printed $(cat "$tmp/build.out")"
    "$CLIENT" --target "$target" calib get lab-a --out "$tmp/lab-a.json" \
      >/dev/null || fail "calib get"
    "$CLIENT" --target "$target" --token-file "$tmp/token" calib put \
      "$tmp/lab-a.json" --id lab-b >"$tmp/put.out" || fail "calib put"
    grep -q '^calibration id=lab-b version=1 ' "$tmp/put.out" || fail "put output"
    "$CLIENT" --target "$target" --token-file "$tmp/token" calib put \
      "$tmp/lab-a.json" --id lab-b >"$tmp/put2.out" || fail "calib put v2"
    grep -q '^calibration id=lab-b version=2 ' "$tmp/put2.out" || fail "put v2 output"
    # Binary round trip: get -> file -> put under another id.
    "$CLIENT" --target "$target" calib get lab-b --version 1 --out "$tmp/b1.pb" \
      >/dev/null || fail "calib get binary"
    "$CLIENT" --target "$target" --token-file "$tmp/token" calib put \
      "$tmp/b1.pb" --id lab-c >"$tmp/put3.out" || fail "calib put binary"
    grep -q '^calibration id=lab-c version=1 .* irf=1 sc=1 pdf_sc=1' \
      "$tmp/put3.out" || fail "put binary output: $(cat "$tmp/put3.out")"
    "$CLIENT" --target "$target" calib get lab-b >"$tmp/b.json" || fail "get json"
    grep -q '"id": "lab-b"' "$tmp/b.json" || fail "JSON has no id"
    grep -q '"version": 2' "$tmp/b.json" || fail "latest is not version 2"
    "$CLIENT" --target "$target" calib list >"$tmp/list.out" || fail "calib list"
    grep -q '^calibrations count=4$' "$tmp/list.out" || fail "list: $(cat "$tmp/list.out")"
    grep -q '^calibration id=lab-b version=2 ' "$tmp/list.out" || fail "list lab-b v2"
    "$CLIENT" --target "$target" --token-file "$tmp/token" calib delete lab-b \
      >"$tmp/delete.out" || fail "calib delete"
    grep -q '^deleted id=lab-b versions=2$' "$tmp/delete.out" || fail "delete output"
    if "$CLIENT" --target "$target" calib get lab-b >/dev/null 2>&1; then
      fail "deleted calibration still readable"
    fi
    # A corrupt calibration file is refused locally with the file named.
    echo '{"id": "x", "irf_gains": {"shape": [3], "dtype": "DTYPE_COMPLEX128", "data": ""}}' \
      >"$tmp/bad.json"
    if "$CLIENT" --target "$target" --token-file "$tmp/token" calib put \
      "$tmp/bad.json" >/dev/null 2>"$tmp/bad.err"; then
      fail "bad calibration accepted"
    fi
    grep -q 'bad.json' "$tmp/bad.err" || fail "bad file not named: $(cat "$tmp/bad.err")"
    ;;
  tls)
    # A throw-away CA, a server certificate for 127.0.0.1 and a client one.
    cd "$tmp"
    openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.pem \
      -days 1 -subj /CN=tof-e2e-ca 2>/dev/null
    for who in server client; do
      openssl req -newkey rsa:2048 -nodes -keyout $who.key -out $who.csr \
        -subj /CN=tof-e2e-$who 2>/dev/null
      echo "subjectAltName=DNS:localhost,IP:127.0.0.1" >$who.ext
      openssl x509 -req -in $who.csr -CA ca.pem -CAkey ca.key -CAcreateserial \
        -out $who.pem -days 1 -extfile $who.ext 2>/dev/null
    done
    cd - >/dev/null
    TLS=(--tls-ca "$tmp/ca.pem" --tls-cert "$tmp/client.pem" --tls-key "$tmp/client.key")
    # start_server's health probe is plaintext; probe with TLS here instead.
    CLIENT_PLAIN=$CLIENT
    CLIENT="$tmp/client-tls"
    printf '#!/usr/bin/env bash\nexec %q "$@" %s\n' "$CLIENT_PLAIN" \
      "--tls-ca $tmp/ca.pem --tls-cert $tmp/client.pem --tls-key $tmp/client.key" >"$CLIENT"
    chmod +x "$CLIENT"
    start_server --tls-cert "$tmp/server.pem" --tls-key "$tmp/server.key" \
      --tls-client-ca "$tmp/ca.pem"
    "$CLIENT_PLAIN" --target "$target" "${TLS[@]}" health >/dev/null ||
      fail "mTLS health"
    "$CLIENT_PLAIN" --target "$target" "${TLS[@]}" stream --frames 2 \
      --rate-hz 0 --rows 32 --cols 32 --save none --progress never \
      >"$tmp/tls.out" || fail "mTLS stream"
    grep -q '^frames sent=2 received=2 ok=2' "$tmp/tls.out" || fail "mTLS stream output"
    # Without the client certificate, or in plaintext, the server refuses.
    if "$CLIENT_PLAIN" --target "$target" --tls-ca "$tmp/ca.pem" health \
      --deadline-s 3 >/dev/null 2>&1; then
      fail "TLS without a client certificate was accepted"
    fi
    if "$CLIENT_PLAIN" --target "$target" health --deadline-s 3 >/dev/null 2>&1; then
      fail "plaintext was accepted by a TLS server"
    fi
    # Half a client identity is a usage error, reported before connecting.
    if "$CLIENT_PLAIN" --target "$target" --tls-ca "$tmp/ca.pem" \
      --tls-cert "$tmp/client.pem" health 2>"$tmp/half.err"; then
      fail "--tls-cert without --tls-key accepted"
    fi
    grep -q 'go together' "$tmp/half.err" || fail "half identity message"
    ;;
  *)
    fail "unknown scenario $scenario"
    ;;
esac
echo "e2e PASS [$scenario]"
