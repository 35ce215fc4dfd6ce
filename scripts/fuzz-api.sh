#!/usr/bin/env bash
# A long run of the HTTP fuzz of every request body, query and path id (tests/api/fuzz.rs):
# the CI test's inputs with many more cases.
#
#   scripts/fuzz-api.sh                       # 2000 inputs per target and strategy, fixed seed
#   FUZZ_CASES=20000 FUZZ_SEED=7 scripts/fuzz-api.sh
#
# Ends with the number of requests sent and the wall time; fails, showing the input, on the
# first 5xx or error that is not a problem document.
set -euo pipefail
cd "$(dirname "$0")/.."

export FUZZ_CASES=${FUZZ_CASES:-2000}
export TRILAB_SKIP_POSTGRES_TESTS=${TRILAB_SKIP_POSTGRES_TESTS:-1}
log=$(mktemp)
trap 'rm -f "$log"' EXIT
start=$(date +%s)
status=0
cargo test --all-features --test api -- --nocapture fuzz:: 2>&1 | tee "$log" || status=$?
grep '^api fuzz: ' "$log" || { echo "api fuzz: no report (the build or the filter failed)"; status=1; }
echo "fuzz-api: $(($(date +%s) - start)) s in all"
exit "$status"
