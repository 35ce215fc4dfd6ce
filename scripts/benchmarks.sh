#!/usr/bin/env bash
# The one command behind docs/benchmarks.md: every criterion benchmark, the OpenCV
# comparison, the scale-out benchmark, the wrk load test and the ten-minute soak test, then
# the page (scripts/benchmarks-page.py). Run it on a quiet machine: the page states the
# machine and the time of the run, and every figure on it comes from this run.
#
#   scripts/benchmarks.sh                  # everything (about 40 minutes on 2 cores)
#   scripts/benchmarks.sh --quick          # criterion's --quick mode: checks the page, noisy figures
#   scripts/benchmarks.sh --no-opencv --no-scale-out --no-load-test --no-soak   # criterion only
#   scripts/benchmarks.sh -- --bench triangulation   # arguments after -- go to `cargo bench`
#
# Needs: the OpenCV comparison installs its pinned wheels (tests/fixtures/opencv/
# requirements.txt) into target/benchmarks/venv; the scale-out benchmark starts a throwaway
# PostgreSQL cluster (scripts/ci-postgres.sh, which installs the server when missing, as
# root); the load test needs wrk (installed with apt-get when missing); the soak test
# (scripts/soak.sh) needs python3 only. A soak that fails (an error, memory that grows) does
# not stop the run: the page says it failed and why. Intermediate outputs go to
# target/benchmarks/.
set -euo pipefail
cd "$(dirname "$0")/.."

command="scripts/benchmarks.sh${*:+ $*}"
quick=() opencv=1 scale_out=1 load_test=1 soak=1 cargo_args=()
while [ "$#" -gt 0 ]; do
    case "$1" in
        --quick) quick=(--quick) ;;
        --no-opencv) opencv=0 ;;
        --no-scale-out) scale_out=0 ;;
        --no-load-test) load_test=0 ;;
        --no-soak) soak=0 ;;
        --) shift; cargo_args=("$@"); break ;;
        *) echo "unknown option: $1 (see the header of $0)" >&2; exit 2 ;;
    esac
    shift
done

out=target/benchmarks
mkdir -p "$out"
rm -f "$out/opencv.json" "$out/scale-out.json" "$out/load-test.txt" "$out/soak.json" \
    "$out/soak.txt"
load=$(cut -d' ' -f1-3 /proc/loadavg)
echo "load average before: $load"

# Criterion writes target/criterion/<group>/<bench>/new/{benchmark,estimates}.json. Results
# of earlier runs go first, so that a benchmark since removed or renamed leaves the page.
rm -rf target/criterion
cargo bench --all-features --locked "${cargo_args[@]}" -- "${quick[@]}"

page_args=()
if [ "$opencv" = 1 ]; then
    python3 -m venv "$out/venv"
    "$out/venv/bin/pip" install --quiet --disable-pip-version-check \
        -r tests/fixtures/opencv/requirements.txt
    "$out/venv/bin/python" scripts/bench_opencv.py --correct-points 5000 --json "$out/opencv.json"
    page_args+=(--opencv "$out/opencv.json")
fi
if [ "$scale_out" = 1 ]; then
    scripts/bench_scale_out.py --json "$out/scale-out.json"
    page_args+=(--scale-out "$out/scale-out.json")
fi
if [ "$load_test" = 1 ]; then
    scripts/load-test.sh | tee "$out/load-test.txt"
    page_args+=(--load-test "$out/load-test.txt")
fi
if [ "$soak" = 1 ]; then
    scripts/soak.sh --json "$out/soak.json" | tee "$out/soak.txt" \
        || echo "the soak test failed: the page says why ($out/soak.txt)" >&2
    page_args+=(--soak "$out/soak.json")
fi

python3 scripts/benchmarks-page.py --command "$command" --load "$load" "${page_args[@]}"
