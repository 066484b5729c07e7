#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: install, build, then run the element on the bundled
# clip, writing an annotated MP4 and a CSV (their paths are printed at the end).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release --example demo
