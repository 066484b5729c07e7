#!/bin/sh
# OTB image folder -> results CSV + annotated MP4.
#   pipelines/otb-to-csv.sh [OTB_DIR] [OUT_PREFIX]
# OTB_DIR holds img/NNNN.jpg (4 digits; set DIGITS=5 for 00001.jpg) and groundtruth_rect.txt;
# the first ground-truth line is the initial box.
set -e
cd "$(dirname "$0")/.."
export GST_PLUGIN_PATH="${GST_PLUGIN_PATH:-$PWD/target/release}"
SEQ="${1:-tests/data/carchase2}"
OUT="${2:-target/pipelines/$(basename "$SEQ")}"
DIGITS="${DIGITS:-4}"
mkdir -p "$(dirname "$OUT")"
BOX="$(head -n1 "$SEQ/groundtruth_rect.txt" | tr '\t ' ',,')"
gst-launch-1.0 -e multifilesrc location="$SEQ/img/%0${DIGITS}d.jpg" index=1 caps=image/jpeg,framerate=30/1 ! jpegdec ! sparsetracker init-box="$BOX" results-location="$OUT.csv" draw=true post-messages=false ! videoconvert ! x264enc speed-preset=veryfast ! mp4mux ! filesink location="$OUT.mp4"
echo "results: $OUT.csv  video: $OUT.mp4"
