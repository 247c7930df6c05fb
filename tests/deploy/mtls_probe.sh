#!/usr/bin/env bash
# Checks the Kubernetes mTLS overlay's probes against a real tof-server:
#   1. makes a CA, a server certificate for tof-server.tof.svc and a probe
#      client certificate (openssl), laid out as the overlay mounts them
#      (/etc/tof/tls/{tls.crt,tls.key,ca.crt}, /etc/tof/probe-tls/{tls.crt,tls.key});
#   2. starts tof-server with exactly the TLS flags the overlay adds;
#   3. runs exactly the exec probe command of deploy/k8s/overlays/mtls (paths
#      mapped into a temporary folder) and requires exit 0 (SERVING);
#   4. requires a plaintext health check (what kubelet's native gRPC probe
#      does) and a TLS check without a client certificate to fail: the
#      reason the overlay swaps the probes.
# Usage: mtls_probe.sh --server BIN --client BIN --python BIN --overlay FILE
set -euo pipefail

SERVER="" CLIENT="" PYTHON=python3 OVERLAY=""
while (($#)); do
  case "$1" in
    --server) SERVER=$(realpath "$2"); shift 2 ;;
    --client) CLIENT=$(realpath "$2"); shift 2 ;;
    --python) PYTHON=$2; shift 2 ;;
    --overlay) OVERLAY=$2; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "mtls_probe: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ -x "$SERVER" && -x "$CLIENT" ]] || fail "--server and --client must be executables"
[[ -f "$OVERLAY" ]] || fail "--overlay '$OVERLAY' is not a file"
command -v openssl >/dev/null || fail "openssl not found (Debian package openssl)"

WORK=$(mktemp -d /tmp/tof-mtls-probe.XXXXXX)
SERVER_PID=""
cleanup() {
  local rc=$?
  [[ -n "$SERVER_PID" ]] && { kill "$SERVER_PID" 2>/dev/null || true; wait "$SERVER_PID" 2>/dev/null || true; }
  ((rc == 0)) || { echo "---- tof-server log ----" >&2; tail -n 20 "$WORK/server.log" >&2 || true; }
  rm -rf "$WORK"
  exit "$rc"
}
trap cleanup EXIT

TLS=$WORK/etc/tof/tls PROBE=$WORK/etc/tof/probe-tls
mkdir -p "$TLS" "$PROBE"
ossl() { openssl "$@" 2>>"$WORK/openssl.log"; }
ossl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=tof test CA" \
  -keyout "$WORK/ca.key" -out "$TLS/ca.crt"
ossl req -newkey rsa:2048 -nodes -subj "/CN=tof-server.tof.svc" \
  -keyout "$TLS/tls.key" -out "$WORK/server.csr"
printf 'subjectAltName=DNS:tof-server.tof.svc,DNS:localhost,IP:127.0.0.1\nextendedKeyUsage=serverAuth\n' > "$WORK/server.ext"
ossl x509 -req -in "$WORK/server.csr" -CA "$TLS/ca.crt" -CAkey "$WORK/ca.key" -CAcreateserial \
  -days 2 -extfile "$WORK/server.ext" -out "$TLS/tls.crt"
ossl req -newkey rsa:2048 -nodes -subj "/CN=kubelet-probe" \
  -keyout "$PROBE/tls.key" -out "$WORK/probe.csr"
printf 'extendedKeyUsage=clientAuth\n' > "$WORK/probe.ext"
ossl x509 -req -in "$WORK/probe.csr" -CA "$TLS/ca.crt" -CAkey "$WORK/ca.key" -CAcreateserial \
  -days 2 -extfile "$WORK/probe.ext" -out "$PROBE/tls.crt"

# The overlay's TLS server flags and its readiness probe command, with the
# pod paths mapped under $WORK and the gRPC port replaced by a free one.
read -r PORT < <("$PYTHON" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
mapfile -t SERVER_TLS_FLAGS < <("$PYTHON" - "$OVERLAY" "$WORK" <<'EOF'
import sys, yaml
ops = yaml.safe_load(open(sys.argv[1]))
for op in ops:
    if op["path"].endswith("/args/-") and str(op["value"]).startswith("--tls"):
        print(op["value"].replace("=/etc/", "=" + sys.argv[2] + "/etc/"))
EOF
)
mapfile -t PROBE_CMD < <("$PYTHON" - "$OVERLAY" "$WORK" "$PORT" <<'EOF'
import sys, yaml
ops = yaml.safe_load(open(sys.argv[1]))
cmd = next(op["value"]["exec"]["command"] for op in ops if op["path"].endswith("/readinessProbe"))
for a in cmd:
    a = a.replace("=/etc/", "=" + sys.argv[2] + "/etc/")
    if a.startswith("--target="):
        a = "--target=127.0.0.1:" + sys.argv[3]
    print(a)
EOF
)
((${#SERVER_TLS_FLAGS[@]} == 3)) || fail "expected 3 TLS flags in the overlay, got: ${SERVER_TLS_FLAGS[*]}"
[[ "${PROBE_CMD[0]}" == tof-client && "${PROBE_CMD[1]}" == health ]] ||
  fail "the overlay's probe is not 'tof-client health ...': ${PROBE_CMD[*]}"
echo "server TLS flags: ${SERVER_TLS_FLAGS[*]//"$WORK"/}"

"$SERVER" --listen "127.0.0.1:$PORT" --metrics-listen "" --calibration-store "dir:$WORK/calibrations" \
  "${SERVER_TLS_FLAGS[@]}" > "$WORK/server.log" 2>&1 &
SERVER_PID=$!

probe=("$CLIENT" "${PROBE_CMD[@]:1}")
for i in $(seq 1 50); do
  "${probe[@]}" > "$WORK/probe.out" 2>&1 && break
  kill -0 "$SERVER_PID" 2>/dev/null || fail "tof-server exited: $(tail -n 5 "$WORK/server.log")"
  ((i < 50)) || fail "the overlay's probe never passed: $(cat "$WORK/probe.out")"
  sleep 0.2
done
echo "overlay exec probe: $(cat "$WORK/probe.out")"

if "$CLIENT" health --target "127.0.0.1:$PORT" --deadline-s 2 > "$WORK/plain.out" 2>&1; then
  fail "a plaintext health check passed against the TLS server"
fi
echo "plaintext check (as kubelet's native gRPC probe): fails as expected: $(head -c 160 "$WORK/plain.out")"
if "$CLIENT" health --target "127.0.0.1:$PORT" --tls-ca "$TLS/ca.crt" \
     --tls-server-name tof-server.tof.svc --deadline-s 2 > "$WORK/nocert.out" 2>&1; then
  fail "a TLS health check without a client certificate passed against the mTLS server"
fi
echo "TLS check without a client certificate: fails as expected"
echo "mtls_probe: PASS"
