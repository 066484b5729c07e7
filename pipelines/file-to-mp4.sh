#!/bin/sh
# Any video file -> annotated MP4 (box and occlusion gauge drawn in place).
#   pipelines/file-to-mp4.sh IN.mp4 "x,y,w,h" [OUT.mp4]
set -e
cd "$(dirname "$0")/.."
export GST_PLUGIN_PATH="${GST_PLUGIN_PATH:-$PWD/target/release}"
IN="${1:?input video}"; BOX="${2:?init box x,y,w,h}"; OUT="${3:-target/pipelines/annotated.mp4}"
mkdir -p "$(dirname "$OUT")"
gst-launch-1.0 -e filesrc location="$IN" ! decodebin ! videoconvert ! sparsetracker init-box="$BOX" draw=true draw-mask=true results-location="${OUT%.mp4}.csv" ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT"
