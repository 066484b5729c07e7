#!/usr/bin/env bash
# Installs what building, the demo and the tests need on Debian 12 (GStreamer 1.22).
# Runs apt-get only when a package is missing; uses sudo when not root. It does not build:
# demo.sh and test.sh each build exactly what they run (a plain `cargo build` here would build
# the library with other dependency features than the examples and tests, and each would then
# rebuild it, every run).
set -euo pipefail
case "${1:-}" in
  -h|--help)
    echo "usage: scripts/setup.sh"
    echo "  installs the Debian 12 packages that building, the demo and the tests need (apt-get, via sudo when not root)"
    exit 0 ;;
esac
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential pkg-config
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev libgstreamer-plugins-bad1.0-dev
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good
  gstreamer1.0-plugins-bad gstreamer1.0-plugins-ugly gstreamer1.0-libav
  gstreamer1.0-opencv fonts-dejavu-core
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  echo "installing: ${missing[*]}"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi

if ! command -v cargo >/dev/null; then
  echo "cargo not found: install Rust >= 1.92 with rustup (https://rustup.rs) and run . \"\$HOME/.cargo/env\", then run this again" >&2
  exit 1
fi
