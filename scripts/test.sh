#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: install, build, run every test.
# The `fault-injection` feature adds a test-only property that makes the tracker panic on
# purpose, so tests/safety_net.rs can prove that the element survives it; it is inert otherwise.
set -euo pipefail
case "${1:-}" in
  -h|--help)
    echo "usage: scripts/test.sh"
    echo "  installs the apt packages, builds, and runs every test"
    exit 0 ;;
esac
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --release --features fault-injection
