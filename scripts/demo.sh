#!/usr/bin/env bash
# The main job on the embedded default: a dry run of the demo sequence against the
# simulated rig, in a release build. Run folders go to ./runs (or $VILCAP_RUNS_ROOT).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run -q --release --bin vilcap -- dry-run "$@"
