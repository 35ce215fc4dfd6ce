#!/usr/bin/env bash
# Renders report pages in headless Chromium (Debian's `chromium` package) and fails unless
# each loads with no console error and no request to another origin and shows every figure
# (scripts/browser_check.py): the page of an experiment job and of a triangulation job of a
# running server, and a committed page of the reproduction (docs/reproduction/). Saves a
# screenshot of each in $TRILAB_CI_LOG_DIR (default target/ci-logs).
#
#   scripts/browser-check.sh     # builds target/debug/trilab if TRILAB_BIN is unset
# Needs chromium (installed from Debian's packages when missing, which needs root) and
# websocket-client (scripts/requirements-ci.txt) in .venv.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/lib-serve.sh
source scripts/lib-serve.sh

ensure_trilab_bin
PYTHON=${VENV:-.venv}/bin/python
[ -x "$PYTHON" ] || PYTHON=python3
find_chromium() { command -v chromium || command -v chromium-browser || true; }
CHROMIUM=${CHROMIUM:-$(find_chromium)}
if [ -z "$CHROMIUM" ]; then
    [ "$(id -u)" -eq 0 ] || { echo "chromium is missing: apt-get install chromium (as root)"; exit 1; }
    echo "installing chromium" >&2
    apt-get update -qq >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null
    CHROMIUM=$(find_chromium)
    [ -n "$CHROMIUM" ] || { echo "the chromium package installed no chromium"; exit 1; }
fi
LOG_DIR=${TRILAB_CI_LOG_DIR:-target/ci-logs}

start_server --workers 2

# Submits a job (POST $1 with body $2), waits for it to succeed, prints its id and figure count.
job() {
    "$PYTHON" - "$BASE_URL" "$1" "$2" <<'PY'
import json, sys, time, urllib.request
base, path, body = sys.argv[1:]
request = urllib.request.Request(base + path, data=body.encode(),
                                 headers={"Content-Type": "application/json"})
job = json.load(urllib.request.urlopen(request))
for _ in range(600):
    job = json.load(urllib.request.urlopen(f"{base}/v1/jobs/{job['id']}"))
    if job["status"] in ("succeeded", "failed", "cancelled"):
        break
    time.sleep(0.1)
if job["status"] != "succeeded":
    sys.exit(f"job {job['id']} is {job['status']}: {job.get('error')}")
figures = json.load(urllib.request.urlopen(f"{base}/v1/jobs/{job['id']}/figures"))
print(job["id"], len(figures))
PY
}

read -r experiment experiment_figures < <(job /v1/experiments '{"preset": "fig3-position", "trials": 20}')
triangulation_body=$("$PYTHON" -c '
import json
cameras = [{"intrinsics": {"fx": 800, "fy": 800, "cx": 320, "cy": 240},
            "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "center": [x, 0, 0]}
           for x in (0, 1)]
points = [{"observations": [{"camera": 0, "pixel": [320 + 4 * i, 240]},
                            {"camera": 1, "pixel": [320 + 4 * i - 160, 240]}]}
          for i in range(20)]
print(json.dumps({"cameras": cameras, "points": points, "methods": ["midpoint", "l2"]}))')
read -r triangulation triangulation_figures < <(job /v1/triangulations "$triangulation_body")

committed=docs/reproduction/fig13-fountain-two-view-summary.html
committed_figures=$(grep -c '<figure id=' "$committed")
"$PYTHON" scripts/browser_check.py --chromium "$CHROMIUM" --out "$LOG_DIR" \
    "$BASE_URL/v1/jobs/$experiment/report=$experiment_figures" \
    "$BASE_URL/v1/jobs/$triangulation/report=$triangulation_figures" \
    "file://$PWD/$committed=$committed_figures"
