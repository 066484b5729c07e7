#!/usr/bin/env bash
# OTB image folder -> results CSV + annotated MP4.
USAGE='usage: pipelines/otb-to-csv.sh [OTB_DIR] [OUT_PREFIX]
  OTB_DIR holds img/NNNN.jpg (or 5-digit names) and groundtruth_rect.txt, whose first line is
  the initial box (or give BOX=x,y,w,h). Default: the bundled clip tests/data/carchase2.
  Writes OUT_PREFIX.csv and OUT_PREFIX.mp4, by default ./NAME.csv and ./NAME.mp4.
  DRY_RUN=1 prints the gst-launch-1.0 line instead of running it.'
set -eu
. "$(dirname "$0")/common.sh"
SEQ="${1:-$REPO/tests/data/carchase2}"
OUT="$(strip_ext "${2:-$(basename "$SEQ")}")"
BOX="${BOX:-$(otb_box "$SEQ")}"
PATTERN="$(otb_pattern "$SEQ")"
# shellcheck disable=SC2059  # the pattern is a printf format (%04d)
DEC="$(jpeg_decoder "$(printf "$PATTERN" 1)")"
out_dir "$OUT"
launch -e multifilesrc location="$PATTERN" index=1 caps=image/jpeg,framerate=30/1 ! "$DEC" \
  ! sparsetracker strict=true init-box="$BOX" results-location="$OUT.csv" draw=true draw-label=true \
  ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
[ -n "${DRY_RUN:-}" ] || echo "results: $OUT.csv  video: $OUT.mp4"
