#!/usr/bin/env bash
# Memory soak of the element (not a CI test): 720p, re-targeted every few frames, for
# MINUTES minutes (default 30); reports the resident memory growth in MB/min after the
# first 20 % (warm-up).
#   scripts/soak.sh [MINUTES] [EVERY_N_FRAMES]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --release --example soak -- --minutes "${1:-30}" --every "${2:-5}"
