#!/usr/bin/env bash
# Every test of trilab, as CI runs it (README, "The two commands"):
#   1. the Python tools the tests drive (schemathesis, openapi-python-client,
#      openapi-spec-validator, pycolmap, plyfile, pyarrow; pinned in scripts/requirements-ci.txt) in
#      .venv, and the committed spec checked by openapi-spec-validator;
#   2. a throwaway PostgreSQL cluster (scripts/ci-postgres.sh: installs the server from
#      Debian's packages when missing, which needs root) for the PostgreSQL store and
#      replica tests, destroyed on exit;
#   3. `cargo test --all-features --locked`: unit, integration, peer fixtures, the API suite
#      on both stores, the replica tests, the figure replay through the HTTP API, the
#      reproduction-report check; then `cargo test --no-default-features --locked`, the
#      library without the service stack; trilab's file writers read back by pycolmap,
#      plyfile and Python's csv module (scripts/io-roundtrip.sh);
#   4. the running server against its own spec: schemathesis (seeded, bounded, stateful; on
#      the file store and on PostgreSQL) and two clients generated from
#      openapi/openapi.json driving it, one in Python and one in TypeScript
#      (scripts/ts-client-test.sh: node and npm); the Arrow example
#      (scripts/arrow-example.sh: pyarrow) checking Arrow results against the JSON;
#   5. report pages in headless Chromium (scripts/browser-check.sh: installs Debian's
#      chromium when missing, as root): no console error, no request to another origin,
#      every figure shown; screenshots in target/ci-logs.
set -euo pipefail
cd "$(dirname "$0")/.."

python3 -m venv .venv
.venv/bin/pip install --quiet --disable-pip-version-check -r scripts/requirements-ci.txt
# The committed spec is a valid OpenAPI 3.1 document.
.venv/bin/openapi-spec-validator openapi/openapi.json

pg_env=$(scripts/ci-postgres.sh)
eval "$pg_env"
trap 'scripts/ci-postgres.sh destroy "$TRILAB_TEST_PG_DIR"' EXIT

cargo test --all-features --locked

# The library alone (`default-features = false`: no service stack), as a user depending on
# it without the service builds it.
cargo test --no-default-features --locked

cargo build --all-features --locked --bin trilab
# trilab's COLMAP, PLY and CSV writers, and the CLI's import and export, read back by
# pycolmap, plyfile and Python's csv.
TRILAB_BIN=target/debug/trilab scripts/io-roundtrip.sh
TRILAB_BIN=target/debug/trilab scripts/schemathesis.sh
TRILAB_BIN=target/debug/trilab scripts/schemathesis.sh --postgres
TRILAB_BIN=target/debug/trilab scripts/openapi-client-test.sh
TRILAB_BIN=target/debug/trilab scripts/arrow-example.sh
TRILAB_BIN=target/debug/trilab scripts/ts-client-test.sh
TRILAB_BIN=target/debug/trilab scripts/browser-check.sh
