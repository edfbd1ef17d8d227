#!/usr/bin/env bash
# Writes the still-camera fixtures (TIFF/DNG with real EXIF, JPEG, EXIF-less and
# half-written files, a bracketed sequence) with the crate's own tool. The tests make the
# same files in temporary folders through the same library function; nothing is committed.
# Usage: scripts/make-still-fixtures.sh [outdir]   (default: target/still-fixtures)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/still-fixtures}"
cargo run -q -p vilcap-still --bin vilcap-still-fixtures -- "$out" </dev/null
