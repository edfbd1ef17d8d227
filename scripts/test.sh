#!/usr/bin/env bash
# The test command: set up, run every test (with the test-only crash hooks compiled
# in), then every accuracy figure. Nothing here waits for a terminal.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export CARGO_TERM_COLOR=never
cargo test --workspace --features vilcap/test-hooks </dev/null
cargo run -q --bin vilcap -- --quiet bench all --accuracy </dev/null
