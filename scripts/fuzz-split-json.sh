#!/usr/bin/env bash
# A long run of the differential fuzz of the parallel JSON splitter against serde_json
# (src/api/split_json_fuzz.rs): the CI test's property with many more cases.
#
#   scripts/fuzz-split-json.sh                     # 200000 cases, the fixed seed
#   PROPTEST_CASES=1000000 FUZZ_SEED=7 scripts/fuzz-split-json.sh
#
# Ends with the number of inputs tried (cases plus any shrinking steps), how many requests
# the splitter parsed itself, and the wall time; fails, showing the smallest failing input,
# if a property does not hold.
set -euo pipefail
cd "$(dirname "$0")/.."

export PROPTEST_CASES=${PROPTEST_CASES:-200000}
test=api::split_json_fuzz::the_splitter_agrees_with_serde_json_on_valid_and_mutated_bodies
log=$(mktemp)
trap 'rm -f "$log"' EXIT

start=$(date +%s)
status=0
cargo test --lib -- --exact --nocapture "$test" 2>&1 | tee "$log" || status=$?
summary=$(grep '^split_json fuzz: ' "$log") || {
    summary="split_json fuzz: no report (the build or the test filter failed)"
    status=1
}
echo "fuzz-split-json: $summary; $(($(date +%s) - start)) s in all"
exit "$status"
