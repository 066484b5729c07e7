#!/usr/bin/env bash
# Any video file -> annotated MP4 (box, label and occlusion gauge drawn in place) + results CSV.
USAGE='usage: pipelines/file-to-mp4.sh IN "x,y,w,h" [OUT.mp4]
  Tracks the box (frame pixels of IN, top-left origin) through IN and writes OUT.mp4 with the
  box drawn and OUT.csv beside it (default ./annotated.mp4 and ./annotated.csv).
  Exits non-zero, without writing "results:", when the box cannot be tracked (strict=true).
  DRY_RUN=1 prints the gst-launch-1.0 line instead of running it.'
set -eu
. "$(dirname "$0")/common.sh"
[ $# -ge 2 ] || usage_error "need an input file and a box"
IN="$1"; BOX="$2"
OUT="$(strip_ext "${3:-annotated.mp4}")"
# filesink would truncate the input while filesrc reads it
if [ -e "$IN" ] && [ "$(realpath -m "$IN")" = "$(realpath -m "$OUT.mp4")" ]; then
  usage_error "the output $OUT.mp4 is the input: give another OUT.mp4"
fi
out_dir "$OUT"
launch -e filesrc location="$IN" ! decodebin ! videoconvert \
  ! sparsetracker strict=true init-box="$BOX" draw=true draw-label=true draw-mask=true \
    results-location="$OUT.csv" \
  ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
[ -n "${DRY_RUN:-}" ] || echo "results: $OUT.csv  video: $OUT.mp4"
