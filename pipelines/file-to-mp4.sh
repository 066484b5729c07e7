#!/bin/sh
# Any video file -> annotated MP4 (box and occlusion gauge drawn in place) + results CSV.
#   pipelines/file-to-mp4.sh IN "x,y,w,h" [OUT.mp4]
# OUT defaults to ./annotated.mp4 in the current directory; the CSV sits beside it.
set -e
. "$(dirname "$0")/common.sh"
IN="${1:?input video}"; BOX="${2:?initial box x,y,w,h}"
OUT="$(strip_ext "${3:-annotated.mp4}")"
out_dir "$OUT"
launch -e filesrc location="$IN" ! decodebin ! videoconvert \
  ! sparsetracker init-box="$BOX" draw=true draw-mask=true results-location="$OUT.csv" \
  ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
[ -n "${DRY_RUN:-}" ] || echo "results: $OUT.csv  video: $OUT.mp4"
