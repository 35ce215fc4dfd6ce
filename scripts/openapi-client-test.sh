#!/usr/bin/env bash
# Generates a Python client from the committed openapi/openapi.json (openapi-python-client)
# and drives a running `trilab serve` with it (scripts/openapi_client_test.py): methods,
# triangulation, an experiment preset job polled to its result, a reconstruction job, the
# datasets. Fails if the generator drops an endpoint or the server answers off-spec.
#
#   scripts/openapi-client-test.sh     # builds target/debug/trilab if TRILAB_BIN is unset
# Needs openapi-python-client (scripts/requirements-ci.txt) in .venv or on PATH.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/lib-serve.sh
source scripts/lib-serve.sh

ensure_trilab_bin
VENV=${VENV:-.venv}
GENERATOR="$VENV/bin/openapi-python-client"
PYTHON="$VENV/bin/python"
[ -x "$GENERATOR" ] || { GENERATOR=openapi-python-client; PYTHON=python3; }

client_dir=$(mktemp -d)
log="$client_dir/generate.log"
"$GENERATOR" generate --path openapi/openapi.json --meta none \
    --output-path "$client_dir/trilab_client" >"$log" 2>&1 || { cat "$log"; exit 1; }
if grep -q "Endpoint will not be generated\|Unable to" "$log"; then
    echo "the generator could not use parts of openapi/openapi.json:"
    cat "$log"
    exit 1
fi

start_server --workers 2
status=0
TRILAB_URL=$BASE_URL PYTHONPATH=$client_dir "$PYTHON" scripts/openapi_client_test.py || status=$?
rm -rf "$client_dir"
exit "$status"
