#!/usr/bin/env bash
# The server's resident set against the number of slow streams: for each
# count a fresh tof-server gets that many streams of 1024 x 1024 four-tap
# float32 frames (16 MiB each) whose results are never read; prints one
# markdown row per count (idle, peak and settled VmRSS, frames taken).
#
# Usage: scripts/memory-test.sh [--help] [--build-dir build] [--server BINARY]
#                               [--streams 1,2,4,8,64] [-- tof-server flags...]
#   --server   the tof-server to measure (default BUILD_DIR/server/tof-server);
#              any build works, so two commits can be compared
#   --streams  comma-separated stream counts
# Flags after -- go to tof-server, e.g. -- --max-in-flight-bytes 268435456.
# The load generator is BUILD_DIR/tests/service/slow-streams-rss. Exit status
# non-zero when a server exited during its run.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${TOF_BUILD_DIR:-build}
SERVER=""
STREAMS=1,2,4,8,64
while (($#)); do
  case "$1" in
    --build-dir) BUILD_DIR=$2; shift 2 ;;
    --server) SERVER=$2; shift 2 ;;
    --streams) STREAMS=$2; shift 2 ;;
    --) shift; break ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "memory-test: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
SERVER=${SERVER:-$BUILD_DIR/server/tof-server}
LOAD=$BUILD_DIR/tests/service/slow-streams-rss
for b in "$SERVER" "$LOAD"; do
  [[ -x $b ]] || { echo "memory-test: $b not built (cmake --build $BUILD_DIR)" >&2; exit 2; }
done
exec "$LOAD" --server "$SERVER" --streams "$STREAMS" -- "$@"
