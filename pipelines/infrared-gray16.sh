#!/usr/bin/env bash
# Infrared: 16-bit grey (GRAY16_LE, as radiometric cameras deliver) tracked natively; the demo
# source is an OTB folder turned into GRAY16_LE, then 8-bit for the annotated video.
USAGE='usage: pipelines/infrared-gray16.sh [OTB_DIR] [OUT_PREFIX]
  Tracks an OTB folder (default: the bundled clip) converted to GRAY16_LE; the box is the
  first line of groundtruth_rect.txt (or BOX=x,y,w,h).
  Writes OUT_PREFIX.csv and OUT_PREFIX.mp4, by default ./NAME-gray16.csv and ./NAME-gray16.mp4.
  DRY_RUN=1 prints the gst-launch-1.0 line instead of running it.'
set -eu
. "$(dirname "$0")/common.sh"
SEQ="${1:-$REPO/tests/data/carchase2}"
OUT="$(strip_ext "${2:-$(basename "$SEQ")-gray16}")"
BOX="${BOX:-$(otb_box "$SEQ")}"
PATTERN="$(otb_pattern "$SEQ")"
# shellcheck disable=SC2059  # the pattern is a printf format (%04d)
DEC="$(jpeg_decoder "$(printf "$PATTERN" 1)")"
out_dir "$OUT"
launch -e multifilesrc location="$PATTERN" index=1 caps=image/jpeg,framerate=30/1 ! "$DEC" \
  ! videoconvert ! video/x-raw,format=GRAY16_LE \
  ! sparsetracker strict=true init-box="$BOX" draw=true draw-label=true results-location="$OUT.csv" \
  ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
[ -n "${DRY_RUN:-}" ] || echo "results: $OUT.csv  video: $OUT.mp4"
