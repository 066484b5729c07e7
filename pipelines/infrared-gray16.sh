#!/bin/sh
# Infrared: 16-bit grey (GRAY16_LE, as radiometric cameras deliver) tracked natively; the demo
# source is an OTB folder (default: the bundled clip) turned into GRAY16_LE, then 8-bit for the
# annotated video.
#   pipelines/infrared-gray16.sh [OTB_DIR] [OUT_PREFIX]     (default ./NAME-gray16.{csv,mp4})
set -e
. "$(dirname "$0")/common.sh"
SEQ="${1:-$REPO/tests/data/carchase2}"
OUT="$(strip_ext "${2:-$(basename "$SEQ")-gray16}")"
BOX="${BOX:-$(otb_box "$SEQ")}"
PATTERN="$(otb_pattern "$SEQ")"
DEC="$(jpeg_decoder "$(printf "$PATTERN" 1)")"
out_dir "$OUT"
launch -e multifilesrc location="$PATTERN" index=1 caps=image/jpeg,framerate=30/1 ! "$DEC" \
  ! videoconvert ! video/x-raw,format=GRAY16_LE \
  ! sparsetracker init-box="$BOX" draw=true results-location="$OUT.csv" \
  ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
[ -n "${DRY_RUN:-}" ] || echo "results: $OUT.csv  video: $OUT.mp4"
