#!/usr/bin/env bash
# Tracking between sparse detections: an OTB folder's ground-truth box replayed as an upstream
# region-of-interest meta every N frames (a stand-in for a detector that runs every N frames)
# into sparsetracker max-targets=4, which tracks in between; writes a MOT Challenge CSV. The
# replay is examples/detector_replay.rs (appsrc with the metas attached).
USAGE='usage: pipelines/detector-replay.sh [OTB_DIR] [EVERY] [OUT]
  Replays the first box of each of EVERY frames (default 10) of OTB_DIR (default: the bundled
  clip) as a detection and writes the MOT rows to OUT (default ./NAME.mot.txt); prints the
  ids, losses and reacquisitions. Builds examples/detector_replay.rs when it is missing
  (cargo build --release --example detector_replay); DETECTOR_REPLAY=BIN uses another build.
  DRY_RUN=1 prints the command instead of running it.'
set -eu
REPO="$(cd "$(dirname "$0")/.." && pwd)"
case "${1:-}" in
  -h|--help) printf '%s\n' "$USAGE"; exit 0 ;;
  -*) echo "unknown option: $1" >&2; printf '%s\n' "$USAGE" | head -n1 >&2; exit 2 ;;
esac
SEQ="${1:-$REPO/tests/data/carchase2}"
EVERY="${2:-10}"
OUT="${3:-$(basename "$SEQ").mot.txt}"
BIN="${DETECTOR_REPLAY:-$REPO/target/release/examples/detector_replay}"
[ -f "$SEQ/groundtruth_rect.txt" ] || { echo "$SEQ/groundtruth_rect.txt is missing: the replayed detections come from it" >&2; exit 1; }
if [ -n "${DRY_RUN:-}" ]; then
  printf '%q ' "$BIN" "$SEQ" --every "$EVERY" --out "$OUT"; printf '\n'
  exit 0
fi
if [ ! -x "$BIN" ] && [ -z "${DETECTOR_REPLAY:-}" ]; then
  (cd "$REPO" && cargo build --release --example detector_replay)
fi
[ -x "$BIN" ] || { echo "$BIN is missing: run 'cargo build --release --example detector_replay' in $REPO" >&2; exit 1; }
case "$OUT" in */*) mkdir -p "$(dirname "$OUT")" ;; esac
"$BIN" "$SEQ" --every "$EVERY" --out "$OUT"
echo "results: $OUT"
