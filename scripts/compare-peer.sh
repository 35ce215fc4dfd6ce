#!/usr/bin/env bash
# trilab against a Python peer (scripts/peer_service: FastAPI, orjson, numpy, OpenCV) on the
# same POST /v1/triangulate requests: builds trilab's release binary, installs the peer's
# packages (scripts/peer_service/requirements.txt) in .venv-peer, starts both on loopback,
# measures both servers' resident memory, prints each median and the ratios, and writes the
# tables into docs/benchmarks.md (scripts/peer_service/compare.py). Not part of CI: a
# measurement, run by hand.
#
#   scripts/compare-peer.sh [--repeats N] [--no-write]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/lib-serve.sh
source scripts/lib-serve.sh

cargo build --release --locked --bin trilab
TRILAB_BIN=target/release/trilab
if [ -n "${CARGO_TARGET_DIR:-}" ]; then
    TRILAB_BIN=$CARGO_TARGET_DIR/release/trilab
fi
VENV=.venv-peer
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/pip" install --quiet --disable-pip-version-check -r scripts/peer_service/requirements.txt

start_server
peer_log=$(mktemp)
"$VENV/bin/uvicorn" --app-dir scripts/peer_service app:app --host 127.0.0.1 --port 0 \
    --log-level info >"$peer_log" 2>&1 &
PEER_PID=$!
trap 'kill -TERM "$PEER_PID" 2>/dev/null || true; rm -f "$peer_log"; stop_server' EXIT
peer=""
for _ in $(seq 1 100); do
    peer=$(grep -o 'http://127\.0\.0\.1:[0-9]*' "$peer_log" | head -n 1 || true)
    [ -n "$peer" ] && break
    kill -0 "$PEER_PID" 2>/dev/null || { cat "$peer_log"; exit 1; }
    sleep 0.1
done
[ -n "$peer" ] || { echo "the peer did not start:"; cat "$peer_log"; exit 1; }
"$VENV/bin/python" scripts/peer_service/compare.py "$BASE_URL" "$peer" \
    --trilab-pid "$SERVER_PID" --peer-pid "$PEER_PID" "$@"
