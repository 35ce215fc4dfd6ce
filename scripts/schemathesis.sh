#!/usr/bin/env bash
# Property-based API fuzzing (schemathesis) of a running `trilab serve` against the spec it
# serves: no 5xx, and every response (status, content type, headers, body) conforms to the
# spec. Seeded (the same cases in the same order) and bounded: at most
# SCHEMATHESIS_MAX_EXAMPLES cases per operation and round, rounds until SCHEMATHESIS_MAX_TIME
# seconds are spent (default 180).
#
#   scripts/schemathesis.sh            # builds target/debug/trilab if TRILAB_BIN is unset
# Needs schemathesis (scripts/requirements-ci.txt) in .venv or on PATH.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/lib-serve.sh
source scripts/lib-serve.sh

ensure_trilab_bin
SCHEMATHESIS=${SCHEMATHESIS:-$PWD/.venv/bin/schemathesis}
[ -x "$SCHEMATHESIS" ] || SCHEMATHESIS=schemathesis

# workers 0: jobs are accepted and stored but never run, so fuzzed sweeps cost nothing and
# every job stays queued (results are 409; an event stream is the one queued event).
start_server --workers 0 --max-queued-jobs 100000
# Run from a temporary directory: schemathesis keeps a cache in ./.schemathesis.
work=$(mktemp -d)
(cd "$work" && timeout 900 "$SCHEMATHESIS" run "$BASE_URL/openapi.json" \
    --checks not_a_server_error,status_code_conformance,content_type_conformance,response_headers_conformance,response_schema_conformance \
    --phases examples,coverage,fuzzing \
    --max-examples "${SCHEMATHESIS_MAX_EXAMPLES:-40}" \
    --max-time "${SCHEMATHESIS_MAX_TIME:-180}" \
    --seed "${SCHEMATHESIS_SEED:-20261215}" \
    --workers 2 \
    --request-timeout 30 \
    --suppress-health-check too_slow,filter_too_much) || status=$?
rm -rf "$work"
exit "${status:-0}"
