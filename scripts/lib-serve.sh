# Sourced by the scripts that test a running server: `start_server` runs `trilab serve` on a
# free loopback port with a temporary data directory and sets BASE_URL; `stop_server` stops
# it (SIGTERM, graceful) and removes the directory. `ensure_trilab_bin` builds
# target/debug/trilab when TRILAB_BIN (a built binary) is unset.

ensure_trilab_bin() {
    if [ -z "${TRILAB_BIN:-}" ]; then
        cargo build --all-features --locked --bin trilab
        TRILAB_BIN=target/debug/trilab
    fi
}

start_server() {
    DATA_DIR=$(mktemp -d)
    SERVER_LOG="$DATA_DIR/server.log"
    RUST_LOG=${RUST_LOG:-warn,trilab=info} "$TRILAB_BIN" serve --bind 127.0.0.1:0 \
        --data-dir "$DATA_DIR/data" "$@" >"$SERVER_LOG" 2>&1 &
    SERVER_PID=$!
    trap stop_server EXIT
    local address=""
    for _ in $(seq 1 300); do
        address=$(grep -o 'address=127\.0\.0\.1:[0-9]*' "$SERVER_LOG" | head -n 1 | cut -d= -f2 || true)
        [ -n "$address" ] && break
        kill -0 "$SERVER_PID" 2>/dev/null || { cat "$SERVER_LOG"; return 1; }
        sleep 0.1
    done
    [ -n "$address" ] || { echo "server did not start:"; cat "$SERVER_LOG"; return 1; }
    BASE_URL="http://$address"
    export BASE_URL
}

stop_server() {
    if [ -n "${SERVER_PID:-}" ] && kill -0 "$SERVER_PID" 2>/dev/null; then
        kill -TERM "$SERVER_PID"
        wait "$SERVER_PID" || true
    fi
    SERVER_PID=""
    if [ -n "${DATA_DIR:-}" ]; then
        # The server's errors reach the test's output (5xx details are only logged), and the
        # whole log is kept under target/ci-logs.
        if [ -f "$SERVER_LOG" ]; then
            grep -E ' ERROR ' "$SERVER_LOG" | tail -n 50 >&2 || true
            mkdir -p target/ci-logs
            cp "$SERVER_LOG" "target/ci-logs/$(basename "$0" .sh)-$$-server.log"
        fi
        rm -rf "$DATA_DIR"
        DATA_DIR=""
    fi
}
