#!/usr/bin/env bash
# Checks the "replicas" deployment files without a Docker engine:
#
# 1. docker/compose.yaml against the Compose schema (Debian's docker-compose 1.29, whose
#    schema predates the top-level `name`, so that key is dropped for it), for the default
#    and the replicas profile;
# 2. its structure (docker/check_compose.py): the default profile is the single service on
#    the file store; the replicas profile is PostgreSQL with a named volume and healthcheck,
#    three replicas on DATABASE_URL and nginx in front of exactly those;
# 3. docker/nginx.conf with `nginx -t` (Debian's nginx), the replica names resolving to
#    loopback addresses in a private mount and network namespace (and /tmp a private tmpfs);
# 4. nginx running that configuration (its listen port moved off the replicas' 8080) in
#    front of stand-ins for replica-1 and replica-2, the others down: requests still
#    succeed, spread over the two live ones, the proxied headers arrive, and a slow
#    server-sent event stream arrives event by event (not buffered until the end).
#
# Usage: sudo docker/check-replicas-config.sh   (root: apt-get, unshare; about 5 s once
# docker-compose and nginx-light are installed)
set -euo pipefail

docker_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
log() { printf '[replicas-config] %s\n' "$*"; }
fail() {
    printf '[replicas-config] FAIL: %s\n' "$*" >&2
    exit 1
}

[[ $(id -u) -eq 0 ]] || fail "run as root (apt-get, unshare)"
missing=()
command -v docker-compose >/dev/null || missing+=(docker-compose)
command -v nginx >/dev/null || [[ -x /usr/sbin/nginx ]] || missing+=(nginx-light)
python3 -c 'import yaml' 2>/dev/null || missing+=(python3-yaml)
if ((${#missing[@]})); then
    log "installing ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        "${missing[@]}" >/dev/null
fi
nginx=$(command -v nginx || echo /usr/sbin/nginx)

# Not under /tmp: the namespaces below mount a private tmpfs there, for what nginx writes.
# Everything they read is copied here first, and they run with this as their working
# directory (a command that resolves its working directory by path, such as a pyenv shim,
# would otherwise fail in a checkout the tmpfs hides), so the checkout may live anywhere,
# under /tmp too.
work=$(mktemp -d /var/tmp/trilab-replicas-config.XXXXXX)
trap 'rm -rf "$work"' EXIT
cp "$docker_dir/check_nginx_proxy.py" "$work/check_nginx_proxy.py"

log "== compose schema"
grep -v '^name:' "$docker_dir/compose.yaml" >"$work/compose.yaml"
cp "$docker_dir/nginx.conf" "$work/nginx.conf"
for profile in "" replicas; do
    (cd "$work" && docker-compose -f compose.yaml ${profile:+--profile "$profile"} config -q) ||
        fail "compose.yaml does not validate${profile:+ with profile $profile}"
done
log "compose.yaml validates (default and replicas profiles)"

log "== compose structure"
python3 "$docker_dir/check_compose.py" "$docker_dir" || fail "compose.yaml or nginx.conf structure"

# The replicas (replica-N) as loopback addresses 127.0.1.N, in a namespace with its own
# /etc/hosts and network.
{
    echo "127.0.0.1 localhost"
    python3 -c 'import re, sys, yaml
for name in yaml.safe_load(open(sys.argv[1]))["services"]:
    if re.fullmatch(r"replica-\d+", name):
        print("127.0.1." + name[len("replica-"):], name)' "$docker_dir/compose.yaml"
} >"$work/hosts"

log "== nginx -t"
unshare --mount --net sh -c '
    cd "$1" && mount --bind "$1/hosts" /etc/hosts && mount -t tmpfs tmpfs /tmp &&
    ip link set lo up &&
    "$2" -t -q -c "$1/nginx.conf" -p "$1"' sh "$work" "$nginx" ||
    fail "nginx -t rejects nginx.conf"
log "nginx.conf passes nginx -t ($("$nginx" -v 2>&1 | sed 's/.*: //'))"

log "== nginx in front of stand-in replicas"
sed 's/listen 8080;/listen 127.0.0.1:18080;/' "$docker_dir/nginx.conf" >"$work/nginx-run.conf"
grep -q 'listen 127.0.0.1:18080;' "$work/nginx-run.conf" || fail "no 'listen 8080;' in nginx.conf"
unshare --mount --net sh -c '
    cd "$1" && mount --bind "$1/hosts" /etc/hosts && mount -t tmpfs tmpfs /tmp &&
    ip link set lo up &&
    exec python3 "$2" "$1" "$3"' \
    sh "$work" "$work/check_nginx_proxy.py" "$nginx" ||
    fail "nginx does not proxy as configured"
log "all checks passed"
