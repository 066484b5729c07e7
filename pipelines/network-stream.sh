#!/bin/sh
# Network stream (RTSP H.264 from a drone or camera), tracked and shown; documented, not run in CI.
#   pipelines/network-stream.sh rtsp://192.168.1.10:8554/main ["x,y,w,h"]
# Without a box, select the target with a mouse drag in the window. The rtspsrc jitter buffer
# absorbs network jitter; on this live source sparsetracker passes frames that arrive more than
# max-lateness (100 ms) late on untracked rather than fall behind; sync=false on the display
# shows as fast as possible. SINK as in live-preview.sh.
set -e
. "$(dirname "$0")/common.sh"
URL="${1:?rtsp url}"; BOX="${2:-}"
SINK="${SINK:-autovideosink sync=false}"
# an empty init-box= would swallow the next argument on the gst-launch line: leave it out
if [ -n "$BOX" ]; then set -- init-box="$BOX"; else set --; fi
# shellcheck disable=SC2086
launch rtspsrc location="$URL" latency=200 ! rtph264depay ! h264parse ! avdec_h264 \
  ! sparsetracker "$@" draw=true ! videoconvert ! $SINK
