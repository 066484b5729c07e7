#!/bin/sh
# Network stream (RTSP from a drone or camera), tracked and shown; documented, not run in CI.
#   pipelines/network-stream.sh rtsp://192.168.1.10:8554/main "x,y,w,h"
# The rtspsrc jitter buffer absorbs network jitter; qos stays off on sparsetracker so every frame
# is tracked; the display sink may drop late frames instead (sync=false shows as fast as possible).
set -e
cd "$(dirname "$0")/.."
export GST_PLUGIN_PATH="${GST_PLUGIN_PATH:-$PWD/target/release}"
URL="${1:?rtsp url}"; BOX="${2:-}"
gst-launch-1.0 rtspsrc location="$URL" latency=200 ! rtph264depay ! h264parse ! avdec_h264 ! sparsetracker init-box="$BOX" draw=true ! videoconvert ! autovideosink sync=false
