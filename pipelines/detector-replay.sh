#!/bin/sh
# Tracking between sparse detections: an OTB folder's ground-truth box replayed as an upstream
# region-of-interest meta every N frames (a stand-in for a detector that runs every N frames)
# into sparsetracker max-targets=4, which tracks in between; writes a MOT Challenge CSV.
#   pipelines/detector-replay.sh [OTB_DIR] [EVERY] [OUT]
# Default: the bundled clip, every 10th frame, ./NAME.mot.txt. The replay is
# examples/detector_replay.rs (appsrc with the metas attached), built by
# `cargo build --release --examples` (or `cargo test --release`).
set -e
REPO="$(cd "$(dirname "$0")/.." && pwd)"
SEQ="${1:-$REPO/tests/data/carchase2}"
EVERY="${2:-10}"
OUT="${3:-$(basename "$SEQ").mot.txt}"
BIN="${DETECTOR_REPLAY:-$REPO/target/release/examples/detector_replay}"
[ -x "$BIN" ] || { echo "$BIN is missing: run 'cargo build --release --examples' in $REPO first" >&2; exit 1; }
[ -f "$SEQ/groundtruth_rect.txt" ] || { echo "$SEQ/groundtruth_rect.txt is missing: the replayed detections come from it" >&2; exit 1; }
case "$OUT" in */*) mkdir -p "$(dirname "$OUT")" ;; esac
if [ -n "${DRY_RUN:-}" ]; then
  echo "$BIN $SEQ --every $EVERY --out $OUT"
else
  "$BIN" "$SEQ" --every "$EVERY" --out "$OUT"
fi
