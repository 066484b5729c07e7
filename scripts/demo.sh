#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: install, build, then run the element on the bundled
# clip, writing an annotated MP4 and a CSV (their paths are printed at the end).
set -euo pipefail
case "${1:-}" in
  -h|--help)
    echo "usage: scripts/demo.sh"
    echo "  installs the apt packages, builds, and runs the element on the bundled clip (annotated MP4 + CSV)"
    exit 0 ;;
esac
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release --example demo
