#!/usr/bin/env bash
# Everything vilcap needs on a fresh Debian machine (root): system packages and the
# Python peers of the tests. Idempotent; safe to run before every command.
set -euo pipefail
cd "$(dirname "$0")/.."

# System packages the current crates need (see docs/dependencies.md). The native
# device libraries (libudev, libapriltag, libaravis, libopencv, mesa) join this list
# with the drivers that use them.
packages=(pkg-config)
missing=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

command -v cargo >/dev/null || { echo "setup: cargo is not on PATH (install Rust with rustup)" >&2; exit 1; }
