#!/bin/sh
# OTB image folder -> results CSV + annotated MP4.
#   pipelines/otb-to-csv.sh [OTB_DIR] [OUT_PREFIX]
# OTB_DIR holds img/NNNN.jpg or img/NNNNN.jpg and groundtruth_rect.txt, whose first line is the
# initial box (or give BOX=x,y,w,h). Default: the bundled clip; output: OUT_PREFIX.csv and
# OUT_PREFIX.mp4, by default ./NAME.csv and ./NAME.mp4 in the current directory.
set -e
. "$(dirname "$0")/common.sh"
SEQ="${1:-$REPO/tests/data/carchase2}"
OUT="$(strip_ext "${2:-$(basename "$SEQ")}")"
BOX="${BOX:-$(otb_box "$SEQ")}"
PATTERN="$(otb_pattern "$SEQ")"
DEC="$(jpeg_decoder "$(printf "$PATTERN" 1)")"
out_dir "$OUT"
launch -e multifilesrc location="$PATTERN" index=1 caps=image/jpeg,framerate=30/1 ! "$DEC" \
  ! sparsetracker init-box="$BOX" results-location="$OUT.csv" draw=true post-messages=false \
  ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
[ -n "${DRY_RUN:-}" ] || echo "results: $OUT.csv  video: $OUT.mp4"
