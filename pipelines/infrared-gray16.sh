#!/bin/sh
# Infrared: 16-bit grey (GRAY16_LE, as radiometric cameras deliver) tracked natively; the
# demo source is the bundled clip turned into GRAY16_LE, then 8-bit for the annotated video.
#   pipelines/infrared-gray16.sh [OTB_DIR]
set -e
cd "$(dirname "$0")/.."
export GST_PLUGIN_PATH="${GST_PLUGIN_PATH:-$PWD/target/release}"
SEQ="${1:-tests/data/carchase2}"
OUT="target/pipelines/$(basename "$SEQ")-gray16"
mkdir -p target/pipelines
BOX="$(head -n1 "$SEQ/groundtruth_rect.txt" | tr '\t ' ',,')"
gst-launch-1.0 -e multifilesrc location="$SEQ/img/%04d.jpg" index=1 caps=image/jpeg,framerate=30/1 ! jpegdec ! videoconvert ! video/x-raw,format=GRAY16_LE ! sparsetracker init-box="$BOX" draw=true results-location="$OUT.csv" ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
echo "results: $OUT.csv  video: $OUT.mp4"
