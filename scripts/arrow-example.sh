#!/usr/bin/env bash
# Runs scripts/arrow_example.py (pyarrow, numpy; pinned in scripts/requirements-ci.txt)
# against a running `trilab serve`: the same request as JSON and as Arrow IPC streams, the
# numbers compared.
#
#   scripts/arrow-example.sh     # builds target/debug/trilab if TRILAB_BIN is unset
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/lib-serve.sh
source scripts/lib-serve.sh

ensure_trilab_bin
VENV=${VENV:-.venv}
PYTHON="$VENV/bin/python"
[ -x "$PYTHON" ] || PYTHON=python3

start_server --workers 2
TRILAB_URL=$BASE_URL "$PYTHON" scripts/arrow_example.py
