#!/usr/bin/env bash
# trilab's writers (src/io) read back by readers that are not trilab's: builds and runs
# examples/io_export.rs on the COLMAP fixture of tests/colmap_io.rs, then
# scripts/io_roundtrip.py reads its output with pycolmap, plyfile and Python's csv module
# and fails on any mismatch with the model pycolmap reads from the fixture. Then the same
# model through the CLI (`trilab import colmap` and `trilab triangulate --format ...`),
# checked by scripts/cli_roundtrip.py.
#
#   TRILAB_BIN=target/debug/trilab      # the binary to run (built when missing)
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

# The same model through the CLI: import, triangulate with l2, every output format.
trilab=${TRILAB_BIN:-target/debug/trilab}
[ -x "$trilab" ] || cargo build --quiet --locked --all-features --bin trilab
"$trilab" import colmap "$fixture/binary" --out "$out/request.json"
for format in json colmap ply csv; do
    case $format in json) file=result.json ;; colmap) file=model.zip ;; *) file=points.$format ;; esac
    "$trilab" triangulate "$out/request.json" --methods l2 --format $format --out "$out/$file"
done
"$python" scripts/cli_roundtrip.py "$fixture/text" "$out"
