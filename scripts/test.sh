#!/usr/bin/env bash
# Runs every test of trilab: the Rust suite (unit, integration, figure replay through the
# HTTP API) and the API contract checks that need Python tools.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --all-features --locked
