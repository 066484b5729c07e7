#!/usr/bin/env bash
# Network stream (RTSP H.264 from a drone or camera), tracked and shown; documented, not run
# in CI beyond its dry run. The rtspsrc jitter buffer absorbs network jitter; on this live
# source sparsetracker passes frames that arrive more than max-lateness (100 ms) late on
# untracked rather than fall behind; sync=false on the display shows as fast as possible.
USAGE='usage: pipelines/network-stream.sh URL ["x,y,w,h"] [OUT.csv]
  Tracks an RTSP H.264 stream, e.g. rtsp://192.168.1.10:8554/main, and shows it. Without a
  box, select the target with a mouse drag in the window. OUT.csv receives one row per frame.
  SINK defaults to autovideosink with a display and fakesink without one.
  DRY_RUN=1 prints the gst-launch-1.0 line instead of running it.'
set -eu
. "$(dirname "$0")/common.sh"
[ $# -ge 1 ] || usage_error "need a stream URL"
case "$1" in
  -*) usage_error "unknown option: $1" ;;
esac
URL="$1"; BOX="${2:-}"; CSV="${3:-}"
SINK="$(display_sink sync=false)"
# an empty init-box= would swallow the next word on the gst-launch line: leave it out
set --
[ -z "$BOX" ] || set -- "$@" init-box="$BOX"
[ -z "$CSV" ] || { out_dir "$CSV"; set -- "$@" results-location="$CSV"; }
# shellcheck disable=SC2086  # SINK is an element description with properties
launch -e rtspsrc location="$URL" latency=200 ! rtph264depay ! h264parse ! avdec_h264 \
  ! sparsetracker strict=true "$@" draw=true draw-label=true ! videoconvert ! $SINK
if [ -z "${DRY_RUN:-}" ] && [ -n "$CSV" ]; then echo "results: $CSV"; fi
