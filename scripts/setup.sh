#!/usr/bin/env bash
# Everything vilcap needs on a fresh Debian machine (root): system packages and the
# Python peers of the tests. Idempotent; safe to run before every command.
set -euo pipefail
cd "$(dirname "$0")/.."

# System packages the crates need (../shared/design/build-notes.md): serialport needs
# libudev; the AprilTag bindings need Debian's libapriltag and clang for bindgen; the
# headless projector renders on Mesa's software Vulkan (lavapipe); the SLF figures
# light the twin's object with a CC0 probe from blender-data (courtyard.exr); GigE
# Vision cameras go through Debian's libaravis (whose .pc needs libusb) and are tested
# against its fake camera (aravis-tools); board poses use Debian's OpenCV; the
# fullscreen projector window is tested under Xvfb (winit loads the X11 libraries at run
# time).
packages=(pkg-config glmark2-data libudev-dev clang libclang-dev libapriltag-dev apriltag mesa-vulkan-drivers libvulkan1 blender-data
  libaravis-dev libusb-1.0-0-dev aravis-tools aravis-tools-cli libopencv-dev
  xvfb x11-xkb-utils xfonts-base libx11-6 libx11-xcb1 libxcursor1 libxi6 libxrandr2 libxkbcommon-x11-0)
missing=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Python peers of the tests (the official ROBOTIS SDK over pyserial), in a venv.
venv=.venv
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import serial, dynamixel_sdk" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check pyserial==3.5 dynamixel-sdk==4.1.0
fi

command -v cargo >/dev/null || { echo "setup: cargo is not on PATH (install Rust with rustup)" >&2; exit 1; }
