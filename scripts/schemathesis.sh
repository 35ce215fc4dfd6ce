#!/usr/bin/env bash
# Property-based API fuzzing (schemathesis) of a running `trilab serve` against the spec it
# serves: no 5xx, and every response (status, content type, headers, body) conforms to the
# spec. Every phase runs, the stateful one included: it follows the OpenAPI links from each
# submission's 202 to the job, its result, figures, report, events, cancellation and
# deletion. scripts/schemathesis_hooks.py repairs the relational rules of the request bodies
# that the spec cannot state, so that most generated submissions are accepted and run (one
# worker; the hooks keep jobs to a few trials and points). At the end the share of accepted
# requests per operation and generation mode is printed (scripts/schemathesis_acceptance.py),
# and the run fails when fewer than half of the schema-valid triangulation, reconstruction
# and experiment submissions were accepted.
# One schemathesis worker: CPython 3.11's ast.parse is not thread-safe (CPython issue
# gh-106905: a SystemError "AST constructor recursion depth mismatch" when two threads
# build strategies that Hypothesis describes by their lambdas' source at once).
# Seeded (the same cases in the same order) and bounded: at most SCHEMATHESIS_MAX_EXAMPLES
# cases per operation and round, until SCHEMATHESIS_MAX_TIME seconds are spent (default 150).
#
#   scripts/schemathesis.sh              # the file store
#   scripts/schemathesis.sh --postgres   # the PostgreSQL store: a fresh database on the
#                                        # server of TRILAB_TEST_DATABASE_URL
# Builds target/debug/trilab if TRILAB_BIN is unset. Needs schemathesis
# (scripts/requirements-ci.txt) in .venv or on PATH, and psql for --postgres.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/lib-serve.sh
source scripts/lib-serve.sh

ensure_trilab_bin
SCHEMATHESIS=${SCHEMATHESIS:-$PWD/.venv/bin/schemathesis}
[ -x "$SCHEMATHESIS" ] || SCHEMATHESIS=schemathesis

store_args=()
if [ "${1:-}" = --postgres ]; then
    server_url=${TRILAB_TEST_DATABASE_URL:?"--postgres needs TRILAB_TEST_DATABASE_URL"}
    database="schemathesis_$$"
    psql -q "$server_url" -c "CREATE DATABASE $database"
    store_args=(--database-url "${server_url%/*}/$database")
fi

start_server --workers 1 --max-queued-jobs 100000 --webhook-allow 127.0.0.1 "${store_args[@]}"
# Run from a temporary directory: schemathesis keeps a cache in ./.schemathesis.
work=$(mktemp -d)
hooks_dir=$PWD/scripts
(cd "$work" && PYTHONPATH="$hooks_dir" SCHEMATHESIS_HOOKS=schemathesis_hooks \
    SCHEMATHESIS_ANSWERS="$work/answers.json" \
    timeout 900 "$SCHEMATHESIS" run "$BASE_URL/openapi.json" \
    --checks not_a_server_error,status_code_conformance,content_type_conformance,response_headers_conformance,response_schema_conformance \
    --phases examples,coverage,fuzzing,stateful \
    --max-examples "${SCHEMATHESIS_MAX_EXAMPLES:-40}" \
    --max-time "${SCHEMATHESIS_MAX_TIME:-150}" \
    --seed "${SCHEMATHESIS_SEED:-20261215}" \
    --workers 1 \
    --request-timeout 30 \
    --suppress-health-check too_slow,filter_too_much) || status=$?
python3 scripts/schemathesis_acceptance.py "$work/answers.json" || status=${status:-1}
rm -rf "$work"
exit "${status:-0}"
