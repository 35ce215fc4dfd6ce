#!/usr/bin/env bash
# trilab's writers (src/io) read back by readers that are not trilab's: builds and runs
# examples/io_export.rs on the COLMAP fixture of tests/colmap_io.rs, then
# scripts/io_roundtrip.py reads its output with pycolmap, plyfile and Python's csv module
# and fails on any mismatch with the model pycolmap reads from the fixture.
#
#   scripts/io-roundtrip.sh              # uses .venv/bin/python (scripts/requirements-ci.txt)
#   PYTHON=python3 scripts/io-roundtrip.sh
set -euo pipefail
cd "$(dirname "$0")/.."

python=${PYTHON:-.venv/bin/python}
fixture=tests/fixtures/colmap/synthetic
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

cargo run --quiet --locked --no-default-features --example io_export -- "$fixture/binary" "$out"
"$python" scripts/io_roundtrip.py "$fixture/text" "$out"
