#!/usr/bin/env bash
# Memory soak of the element (not a CI test): 720p, re-targeted every few frames, for
# MINUTES minutes (default 30); reports the resident memory growth in MB/min after the
# first 20 % (warm-up).
#   scripts/soak.sh [MINUTES] [EVERY_N_FRAMES]
set -euo pipefail
case "${1:-}" in
  -h|--help)
    echo "usage: scripts/soak.sh [MINUTES] [EVERY_N_FRAMES]   (default 30 minutes, re-targeting every 5 frames)"
    exit 0 ;;
esac
cd "$(dirname "$0")/.."
cargo run --release --example soak -- --minutes "${1:-30}" --every "${2:-5}"
