#!/usr/bin/env bash
# End-to-end check of docker/Dockerfile on a machine without a Docker engine or registry.
#
# 1. Installs podman, buildah, runc and debootstrap from Debian's packages when missing.
# 2. Builds local stand-ins for the base images under the official names the Dockerfile
#    uses (read from its FROM lines), since they cannot be pulled here:
#      debian:<release>-slim  a debootstrap'd minbase rootfs of that release, trimmed of docs,
#      rust:<x.y>-<release>   that rootfs plus gcc/libc6-dev and this machine's own Rust
#                             toolchain laid out like the official image (/usr/local/rustup,
#                             /usr/local/cargo, RUSTUP_HOME, CARGO_HOME, PATH).
#    They are kept in podman's image store (and the rootfs as a tarball in the cache), so
#    reruns skip this step.
# 3. Builds the image with --pull=never (the Dockerfile itself unchanged), --format docker
#    (OCI images drop HEALTHCHECK) and the host CA bundle mounted so cargo reaches crates.io.
# 4. Checks the image config, starts the container on a named volume, waits for its
#    HEALTHCHECK, checks it runs as non-root, triangulates a point, runs a small experiment,
#    restarts the container and checks the job is still there, replaces the container (an
#    upgrade) and checks again, then stops it and checks the shutdown was graceful.
#
# Usage: sudo docker/smoke-test.sh            (run from anywhere; needs root)
# Environment:
#   TRILAB_SMOKE_CACHE=/var/cache/trilab-smoke   rootfs tarballs
#   TRILAB_SMOKE_PORT=18080                      host port (published on 127.0.0.1 only)
#   TRILAB_SMOKE_IMAGE=localhost/trilab:smoke    tag of the image under test
#   TRILAB_SMOKE_REBUILD_BASES=1                 rebuild the stand-ins even if present
#   TRILAB_SMOKE_KEEP=1                          keep the container and volume at the end
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dockerfile="$repo/docker/Dockerfile"
cache=${TRILAB_SMOKE_CACHE:-/var/cache/trilab-smoke}
port=${TRILAB_SMOKE_PORT:-18080}
image=${TRILAB_SMOKE_IMAGE:-localhost/trilab:smoke}
name=trilab-smoke
volume=trilab-smoke-data
token=smoke-test-token
base_url="http://127.0.0.1:$port"
ca_bundle=/etc/ssl/certs/ca-certificates.crt
started=$SECONDS
step_started=$SECONDS

log() { printf '[smoke %4ds] %s\n' "$((SECONDS - started))" "$*"; }
fail() {
    printf '[smoke %4ds] FAIL: %s\n' "$((SECONDS - started))" "$*" >&2
    if podman container exists "$name" 2>/dev/null; then
        echo '--- container logs (last 40 lines) ---' >&2
        podman logs --tail 40 "$name" >&2 || true
    fi
    exit 1
}
# podman logs an error for every healthcheck timer it cannot create or remove without
# systemd; pm runs podman with those lines filtered out.
quiet_podman() { grep -v 'systemd connection' || true; }
pm() { podman "$@" 2> >(quiet_podman >&2); }
step() {
    log "done in $((SECONDS - step_started))s"
    step_started=$SECONDS
    log "== $*"
}

[[ $(id -u) -eq 0 ]] || fail "run as root (podman's rootful store, debootstrap)"

# This sandbox refuses to raise rlimits as podman's defaults do (nofile and nproc 1048576;
# seen here: nofile up to the hard limit and nproc up to 32768 are accepted), so pin them.
# The healthcheck timers need systemd, absent here: the script runs the check itself.
run_flags=(--runtime runc --cgroup-manager=cgroupfs --health-interval disable)
nofile=$(ulimit -Hn) nproc=$(ulimit -Hu)
[[ $nofile == unlimited ]] && nofile=1048576
[[ $nproc == unlimited || $nproc -gt 32768 ]] && nproc=32768
run_flags+=(--ulimit "nofile=$nofile:$nofile" --ulimit "nproc=$nproc:$nproc")

log "== tools"
missing=()
for tool in podman:podman buildah:buildah runc:runc debootstrap:debootstrap curl:curl; do
    command -v "${tool%%:*}" >/dev/null || missing+=("${tool#*:}")
done
if ((${#missing[@]})); then
    log "installing ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi
command -v python3 >/dev/null || fail "python3 is needed to read JSON responses"

# --- base image stand-ins -------------------------------------------------------------
mapfile -t bases < <(awk 'toupper($1) == "FROM" { print $2 }' "$dockerfile")
rust_image='' slim_image=''
for base in "${bases[@]}"; do
    case $base in
        docker.io/library/rust:*) rust_image=$base ;;
        docker.io/library/debian:*-slim) slim_image=$base ;;
        *) fail "no stand-in recipe for base image $base" ;;
    esac
done
[[ -n $rust_image && -n $slim_image ]] || fail "expected a rust builder and a debian slim runtime"
release=${slim_image##*:}
release=${release%-slim}
rust_tag=${rust_image##*:}
[[ ${rust_tag#*-} == "$release" ]] || fail "builder ($rust_image) and runtime ($slim_image) differ in release"
rust_minor=${rust_tag%%-*}

mirror=$(grep -rhoE 'https?://[^ ]+/debian/?( |$)' /etc/apt/sources.list /etc/apt/sources.list.d 2>/dev/null |
    head -n 1 | tr -d ' ' || true)
mirror=${mirror:-http://deb.debian.org/debian}

have_image() { [[ ${TRILAB_SMOKE_REBUILD_BASES:-0} != 1 ]] && podman image exists "$1"; }

step "stand-in $slim_image"
if have_image "$slim_image"; then
    log "present, reused"
else
    rootfs_tar="$cache/$release-minbase.tar"
    if [[ ! -s $rootfs_tar ]]; then
        mkdir -p "$cache"
        rootfs=$(mktemp -d "$cache/rootfs.XXXXXX")
        log "debootstrap $release from $mirror (about a minute)"
        debootstrap --variant=minbase "$release" "$rootfs" "$mirror" >"$cache/debootstrap.log" 2>&1 ||
            fail "debootstrap failed, see $cache/debootstrap.log"
        # Trim like the official slim image: no docs, man pages, locales or apt lists.
        rm -rf "$rootfs"/usr/share/{doc,man,info,locale}/* "$rootfs"/var/lib/apt/lists/* \
            "$rootfs"/var/cache/apt/*.bin "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/log/*.log
        printf 'deb %s %s main\ndeb %s %s-updates main\n' "$mirror" "$release" "$mirror" "$release" \
            >"$rootfs/etc/apt/sources.list"
        tar -C "$rootfs" -cf "$rootfs_tar.part" . && mv "$rootfs_tar.part" "$rootfs_tar"
        rm -rf "$rootfs"
    fi
    podman import --quiet \
        --change 'CMD ["bash"]' \
        --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
        --change 'LABEL org.trilab.stand-in=debootstrap' \
        "$rootfs_tar" "$slim_image" >/dev/null
fi

step "stand-in $rust_image"
if have_image "$rust_image"; then
    log "present, reused"
else
    sysroot=$(rustc --print sysroot) || fail "no host Rust toolchain to copy into the builder"
    host_version=$(rustc --version | awk '{print $2}')
    [[ $host_version == "$rust_minor" || $host_version == "$rust_minor".* ]] ||
        fail "host rustc $host_version does not match $rust_image"
    rustup_bin=$(command -v rustup) || fail "no rustup binary to copy into the builder"
    toolchain="$host_version-$(rustc -vV | awk '/^host:/ {print $2}')"
    context=$(mktemp -d)
    cp "$rustup_bin" "$context/rustup"
    cat >"$context/Containerfile" <<EOF
FROM $slim_image
RUN apt-get update \\
    && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \\
        ca-certificates curl gcc git libc6-dev make pkg-config \\
    && rm -rf /var/lib/apt/lists/*
ENV RUSTUP_HOME=/usr/local/rustup CARGO_HOME=/usr/local/cargo \\
    PATH=/usr/local/cargo/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \\
    RUST_VERSION=$host_version
COPY rustup /usr/local/cargo/bin/rustup
RUN mkdir -p /usr/local/rustup/toolchains/$toolchain \\
    && cp -a /mnt/toolchain/bin /mnt/toolchain/lib /mnt/toolchain/libexec /mnt/toolchain/etc \\
        /usr/local/rustup/toolchains/$toolchain/ \\
    && for tool in cargo rustc rustdoc cargo-clippy clippy-driver rustfmt cargo-fmt; do \\
        ln /usr/local/cargo/bin/rustup /usr/local/cargo/bin/\$tool; done \\
    && printf 'version = "12"\\ndefault_toolchain = "$toolchain"\\nprofile = "minimal"\\n' \\
        > /usr/local/rustup/settings.toml \\
    && chmod -R a+w /usr/local/rustup /usr/local/cargo \\
    && rustc --version && cargo --version
LABEL org.trilab.stand-in=host-toolchain
EOF
    podman build --isolation=chroot --pull=never --quiet \
        -v "$sysroot:/mnt/toolchain:ro" -t "$rust_image" -f "$context/Containerfile" "$context" >/dev/null ||
        fail "building the $rust_image stand-in failed"
    rm -rf "$context"
fi

# --- the image under test -------------------------------------------------------------
step "build $image"
build_flags=(--isolation=chroot --pull=never --format docker -f "$dockerfile" -t "$image")
[[ -r $ca_bundle ]] && build_flags+=(-v "$ca_bundle:$ca_bundle:ro")
podman build "${build_flags[@]}" "$repo" >"$cache/build.log" 2>&1 || {
    tail -n 40 "$cache/build.log" >&2
    fail "image build failed, full log in $cache/build.log"
}
grep -E 'Finished .release' "$cache/build.log" | sed 's/^ */[cargo] /' || log "every layer from the cache"
size_bytes=$(podman image inspect --format '{{.Size}}' "$image")
log "image size: $((size_bytes / 1000000)) MB ($size_bytes bytes)"

step "image config"
inspect() { podman image inspect --format "$1" "$image"; }
[[ $(inspect '{{.Config.User}}') == 10001:10001 ]] || fail "image user is not 10001:10001"
[[ $(inspect '{{json .Config.ExposedPorts}}') == *8080/tcp* ]] || fail "port 8080 not exposed"
[[ $(inspect '{{json .Config.Volumes}}') == *'"/data"'* ]] || fail "/data is not a volume"
[[ $(inspect '{{json .Config.Healthcheck}}') == *healthcheck* ]] || fail "no HEALTHCHECK in the image"
pm run --rm "${run_flags[@]}" --no-healthcheck "$image" --version || fail "the binary does not start"

# --- running it -----------------------------------------------------------------------
compose_project=trilab-smoke-compose
cleanup() {
    [[ ${TRILAB_SMOKE_KEEP:-0} == 1 ]] && return
    podman rm -f -t 0 "$name" >/dev/null 2>&1 || true
    podman volume rm -f "$volume" >/dev/null 2>&1 || true
    podman ps -aq --filter "label=io.podman.compose.project=$compose_project" |
        xargs -r podman rm -f -t 0 >/dev/null 2>&1 || true
    podman volume rm -f "${compose_project}_trilab-data" >/dev/null 2>&1 || true
}
trap 'cleanup; rm -f "$response"' EXIT
cleanup
podman volume create "$volume" >/dev/null

# The same hardening as docker/compose.yaml: read-only root, no capabilities.
start_container() {
    pm run -d --name "$name" "${run_flags[@]}" \
        --read-only --tmpfs /tmp --cap-drop ALL --security-opt no-new-privileges \
        -p "127.0.0.1:$port:8080" -v "$volume:/data" \
        -e TRILAB_API_TOKEN="$token" -e RUST_LOG=info \
        "$image" >/dev/null || fail "container did not start"
}
wait_healthy() { # [container]
    local container=${1:-$name} deadline=$((SECONDS + 60))
    until podman healthcheck run "$container" >/dev/null 2>&1; do
        [[ $(podman inspect --format '{{.State.Running}}' "$container") == true ]] || fail "container exited"
        ((SECONDS < deadline)) || fail "not healthy after 60 s"
        sleep 1
    done
    log "healthy (HEALTHCHECK passed)"
}
# http METHOD PATH [BODY [extra curl args...]]: sets $status and $body (not in a subshell)
response=$(mktemp)
http() {
    local method=$1 path=$2 data=${3:-}
    shift $(($# < 3 ? $# : 3))
    local args=(-sS -o "$response" -w '%{http_code}' -X "$method" "$@")
    [[ -n $data ]] && args+=(-H 'Content-Type: application/json' --data-binary "$data")
    status=$(curl "${args[@]}" "$base_url$path") || status=000
    body=$(<"$response")
}
json() { python3 -c "import json, sys; d = json.load(sys.stdin); $1"; }

step "start container on volume $volume"
start_container
wait_healthy
uid=$(podman exec "$name" id -u)
[[ $uid == 10001 ]] || fail "process runs as uid $uid, expected 10001"
log "runs as uid $uid"

step "API: health and triangulation"
http GET /health
[[ $status == 200 ]] || fail "GET /health: $status $body"
# Two cameras 1 m apart looking down +z (fx = fy = 800, principal point (320, 240)); the point
# X = (0.5, 0.2, 5) projects to (400, 272) and (240, 272). Midpoint must return X exactly.
camera() { # rotation identity, translation $1
    printf '{"intrinsics": {"fx": 800, "fy": 800, "cx": 320, "cy": 240, "skew": 0},
      "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "translation": %s}' "$1"
}
triangulate=$(printf '{"cameras": [%s, %s], "methods": ["midpoint"], "points": [{"id": "p",
  "observations": [{"camera": 0, "pixel": [400, 272]}, {"camera": 1, "pixel": [240, 272]}]}]}' \
    "$(camera '[0, 0, 0]')" "$(camera '[-1, 0, 0]')")
http POST /v1/triangulate "$triangulate"
[[ $status == 401 ]] || fail "POST without the API token: expected 401, got $status"
http POST /v1/triangulate "$triangulate" -H "Authorization: Bearer $token"
[[ $status == 200 ]] || fail "POST /v1/triangulate: $status $body"
json 'p = d["results"][0]["points"][0]["position"]; e = max(abs(a - b) for a, b in zip(p, [0.5, 0.2, 5.0]))
assert e < 1e-9, f"position {p} is {e} from (0.5, 0.2, 5)"; print("triangulated", p)' <<<"$body" ||
    fail "wrong triangulation: $body"

step "API: experiment job"
headers=$(mktemp)
http POST /v1/experiments '{"preset": "fig3-position", "trials": 3, "seed": 7}' \
    -H "Authorization: Bearer $token" -D "$headers"
[[ $status == 202 ]] || fail "POST /v1/experiments: $status $body"
location=$(awk 'tolower($1) == "location:" { print $2 }' "$headers" | tr -d '\r')
rm -f "$headers"
[[ $location == /v1/jobs/* ]] || fail "no Location header for the job: '$location'"
log "job at $location"
wait_job() {
    local deadline=$((SECONDS + 180)) state
    while :; do
        http GET "$location"
        [[ $status == 200 ]] || fail "GET $location: $status $body"
        state=$(json 'print(d["status"])' <<<"$body")
        case $state in
            succeeded) return ;;
            failed | cancelled) fail "job $state: $body" ;;
        esac
        ((SECONDS < deadline)) || fail "job still $state after 180 s"
        sleep 1
    done
}
wait_job
http GET "$location/result"
[[ $status == 200 ]] || fail "GET $location/result: $status"
result_sum=$(sha256sum <<<"$body")
log "job succeeded, result $(wc -c <<<"$body") bytes"

check_job_kept() {
    http GET "$location"
    [[ $status == 200 ]] || fail "job lost: GET $location: $status $body"
    [[ $(json 'print(d["status"])' <<<"$body") == succeeded ]] || fail "job no longer succeeded: $body"
    http GET "$location/result"
    [[ $status == 200 && $(sha256sum <<<"$body") == "$result_sum" ]] || fail "job result changed or lost"
    log "job and its result still there"
}
stop_gracefully() {
    pm stop -t 20 "$name" >/dev/null
    local code
    code=$(podman inspect --format '{{.State.ExitCode}}' "$name")
    [[ $code == 0 ]] || fail "exit code $code after SIGTERM (not a graceful shutdown)"
}

step "restart container"
stop_gracefully
pm start "$name" >/dev/null
wait_healthy
check_job_kept

step "replace container (upgrade) on the same volume"
stop_gracefully
pm rm "$name" >/dev/null
start_container
wait_healthy
check_job_kept
owner=$(stat -c %u "$(podman volume inspect --format '{{.Mountpoint}}' "$volume")")
[[ $owner == 10001 ]] || fail "volume owned by uid $owner, expected 10001"

step "stop"
stop_gracefully
log "stopped gracefully (exit code 0)"
pm rm "$name" >/dev/null

step "compose: docker/compose.yaml under podman-compose"
if ! command -v podman-compose >/dev/null; then
    log "installing podman-compose from PyPI"
    python3 -m pip install --quiet --disable-pip-version-check podman-compose
fi
# podman-compose cannot pass the run flags above, so give them as podman's defaults.
CONTAINERS_CONF=$(mktemp)
export CONTAINERS_CONF
printf '[containers]\ndefault_ulimits = ["nofile=%s:%s", "nproc=%s:%s"]\n[engine]\nruntime = "runc"\ncgroup_manager = "cgroupfs"\n' \
    "$nofile" "$nofile" "$nproc" "$nproc" >"$CONTAINERS_CONF"
compose() {
    TRILAB_IMAGE=$image TRILAB_PUBLISH=127.0.0.1:$port TRILAB_API_TOKEN=$token \
        podman-compose -p "$compose_project" -f "$repo/docker/compose.yaml" "$@"
}
compose up -d --no-build >"$cache/compose.log" 2>&1 || fail "compose up failed, see $cache/compose.log"
service=$(podman ps -q --filter "label=io.podman.compose.project=$compose_project")
[[ -n $service ]] || fail "compose started no container"
wait_healthy "$service"
http GET /health
[[ $status == 200 ]] || fail "compose: GET /health: $status $body"
http POST /v1/triangulate "$triangulate"
[[ $status == 401 ]] || fail "compose: the API token did not reach the service (POST gave $status)"
http POST /v1/triangulate "$triangulate" -H "Authorization: Bearer $token"
[[ $status == 200 ]] || fail "compose: POST /v1/triangulate: $status $body"
[[ $(podman exec "$service" id -u) == 10001 ]] || fail "compose: service not running as uid 10001"
compose down -v >>"$cache/compose.log" 2>&1 || fail "compose down failed, see $cache/compose.log"
rm -f "$CONTAINERS_CONF"
unset CONTAINERS_CONF
log "compose service healthy, token passed through, removed with its volume"
step "summary"
log "PASS in $((SECONDS - started))s (image $image, $((size_bytes / 1000000)) MB)"
