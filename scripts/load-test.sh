#!/usr/bin/env bash
# Throughput and latency of one-point `POST /v1/triangulate` requests, measured with wrk
# against the release binary (scripts/benchmarks.sh puts the summary on docs/benchmarks.md).
#
# Usage: scripts/load-test.sh [duration_s] [connections] [wrk_threads]
#        (TRILAB_BIN=path to use a binary already built; default: cargo build --release)
# Needs wrk (Debian package `wrk`; installed if missing and apt-get is available). Client
# and server share the machine: on 2 cores wrk's threads take CPU from the server, so the
# figure is a lower bound of what the server does with its own cores.
set -euo pipefail
cd "$(dirname "$0")/.."

duration=${1:-20}
connections=${2:-32}
threads=${3:-1}

if ! command -v wrk >/dev/null; then
    apt-get install -y wrk >/dev/null
fi
if [ -z "${TRILAB_BIN:-}" ]; then
    cargo build --release --locked --quiet --bin trilab
    TRILAB_BIN=target/release/trilab
fi

data_dir=$(mktemp -d)
body_file="$data_dir/request.lua"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
cat >"$body_file" <<'EOF'
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = [==[{"cameras":[{"intrinsics":{"fx":800,"fy":800,"cx":640,"cy":480},"rotation":[[1,0,0],[0,1,0],[0,0,1]],"center":[0,0,0]},{"intrinsics":{"fx":800,"fy":800,"cx":640,"cy":480},"rotation":[[1,0,0],[0,1,0],[0,0,1]],"center":[1,0,0]}],"points":[{"observations":[{"camera":0,"pixel":[720.0,520.0]},{"camera":1,"pixel":[586.7,520.0]}]}],"methods":["midpoint"]}]==]
response = function(status, headers, body)
    if status ~= 200 then
        io.stderr:write("unexpected status " .. status .. "\n")
        os.exit(1)
    end
end
EOF

RUST_LOG=warn "$TRILAB_BIN" serve --bind "127.0.0.1:$port" --data-dir "$data_dir/store" &
server=$!
trap 'kill $server 2>/dev/null; rm -rf "$data_dir"' EXIT
for _ in $(seq 100); do
    curl -fs "http://127.0.0.1:$port/health" >/dev/null && break
    sleep 0.1
done

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
# Warm-up, then the measured run.
wrk -t "$threads" -c "$connections" -d 3 -s "$body_file" "http://127.0.0.1:$port/v1/triangulate" >/dev/null
wrk -t "$threads" -c "$connections" -d "$duration" --latency -s "$body_file" \
    "http://127.0.0.1:$port/v1/triangulate"
