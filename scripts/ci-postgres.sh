#!/usr/bin/env bash
# A throwaway PostgreSQL cluster for the tests that need one (tests/scale_out*.rs and the API
# suite on the PostgreSQL store).
#
#   eval "$(scripts/ci-postgres.sh)"          # start a cluster in a new temporary directory
#   scripts/ci-postgres.sh start DIR          # ... in DIR (must be empty or missing)
#   scripts/ci-postgres.sh stop DIR           # stop it (fast shutdown: every commit kept)
#   scripts/ci-postgres.sh resume DIR         # start a stopped cluster again on its port
#   scripts/ci-postgres.sh destroy DIR        # stop it and remove DIR
#
# `start` installs PostgreSQL from Debian's packages when no server is installed, runs initdb
# (as the postgres user when run as root: the server refuses to run as root), starts the
# server on a free port of 127.0.0.1 (and a unix socket in DIR), and prints
#   export TRILAB_TEST_DATABASE_URL='postgres://postgres@127.0.0.1:PORT/postgres'
#   export TRILAB_TEST_PG_DIR='DIR'
# The tests create one database per test from that URL. fsync is off: the cluster is
# thrown away, and a clean stop (`stop`, `resume`) still keeps every committed row.
set -euo pipefail

log() { echo "ci-postgres: $*" >&2; }

server_bin() {
    local bin
    bin=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1)
    if [[ -n "$bin" && -x "$bin/initdb" && -x "$bin/postgres" ]]; then
        echo "$bin"
    fi
}

install_server() {
    if [[ -n "$(server_bin)" ]]; then
        return
    fi
    if [[ $(id -u) -ne 0 ]]; then
        log "no PostgreSQL server is installed; install the 'postgresql' package (as root)"
        exit 1
    fi
    log "installing PostgreSQL from Debian's packages"
    # Keep the package from creating and starting its own default cluster.
    mkdir -p /etc/postgresql-common
    echo "create_main_cluster = false" >/etc/postgresql-common/createcluster.conf
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2
    apt-get install -y -qq --no-install-recommends postgresql >&2
    if [[ -z "$(server_bin)" ]]; then
        log "the postgresql package installed no server binaries"
        exit 1
    fi
}

# Runs a server binary as the postgres user when we are root.
as_owner() {
    if [[ $(id -u) -eq 0 ]]; then
        runuser -u postgres -- "$@"
    else
        "$@"
    fi
}

free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

start_server() {
    local dir=$1 bin port
    bin=$(server_bin)
    port=$(cat "$dir/port")
    as_owner "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
        -o "-p $port -k $dir -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=300" \
        start >&2
}

start() {
    local dir=${1:-}
    install_server
    if [[ -z "$dir" ]]; then
        dir=$(mktemp -d /tmp/trilab-pg.XXXXXX)
    fi
    mkdir -p "$dir"
    if [[ -e "$dir/data" ]]; then
        log "$dir already holds a cluster (use resume)"
        exit 1
    fi
    if [[ $(id -u) -eq 0 ]]; then
        chown postgres: "$dir"
        if ! runuser -u postgres -- test -w "$dir"; then
            log "the postgres user cannot write $dir (is a parent directory private?)"
            exit 1
        fi
    fi
    local bin
    bin=$(server_bin)
    as_owner "$bin/initdb" -D "$dir/data" -U postgres -A trust -E UTF8 --locale=C.UTF-8 \
        --no-sync >"$dir/initdb.log" 2>&1 || {
        cat "$dir/initdb.log" >&2
        exit 1
    }
    free_port | as_owner tee "$dir/port" >/dev/null
    start_server "$dir"
    echo "export TRILAB_TEST_DATABASE_URL='postgres://postgres@127.0.0.1:$(cat "$dir/port")/postgres'"
    echo "export TRILAB_TEST_PG_DIR='$dir'"
}

stop() {
    as_owner "$(server_bin)/pg_ctl" -D "$1/data" -m fast -w stop >&2
}

case "${1:-start}" in
start) start "${2:-}" ;;
stop) stop "$2" ;;
resume) start_server "$2" ;;
destroy)
    stop "$2" || true
    rm -rf "$2"
    ;;
*)
    log "usage: $0 [start [DIR] | stop DIR | resume DIR | destroy DIR]"
    exit 2
    ;;
esac
