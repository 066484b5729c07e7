#!/usr/bin/env bash
# Live preview: a camera, tracked and shown; drag a box with the left mouse button in the
# window to (re)select the target.
USAGE='usage: pipelines/live-preview.sh ["x,y,w,h"] [OUT.csv]
  Tracks the first V4L2 camera (SOURCE="videotestsrc pattern=ball is-live=true" for a test
  picture) and shows it. The box starts the track at once; without one, drag a box in the
  window. OUT.csv receives one row per frame. SINK defaults to autovideosink with a display
  and fakesink without one (then give a box: there is no mouse to select with).
  DRY_RUN=1 prints the gst-launch-1.0 line instead of running it.'
set -eu
. "$(dirname "$0")/common.sh"
case "${1:-}" in
  -*) usage_error "unknown option: $1" ;;
esac
BOX="${1:-}"; CSV="${2:-}"
SOURCE="${SOURCE:-v4l2src}"
SINK="$(display_sink)"
if [ -z "$BOX" ] && [ -z "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  echo "no box and no display: nothing is tracked until a box is given (pipelines/live-preview.sh \"x,y,w,h\")" >&2
fi
# an empty init-box= would swallow the next word on the gst-launch line: leave it out
set --
[ -z "$BOX" ] || set -- "$@" init-box="$BOX"
[ -z "$CSV" ] || { out_dir "$CSV"; set -- "$@" results-location="$CSV"; }
# a camera's YUY2, UYVY, NV12 or I420 reaches the tracker as it is (videoconvert passes it
# through); no videoscale between the tracker and the sink keeps mouse coordinates in frame
# pixels (videoconvert/videoscale would rescale them correctly anyway)
# shellcheck disable=SC2086  # SOURCE and SINK are element descriptions with properties
launch -e $SOURCE ! videoconvert ! sparsetracker strict=true "$@" draw=true draw-label=true \
  ! videoconvert ! $SINK
if [ -z "${DRY_RUN:-}" ] && [ -n "$CSV" ]; then echo "results: $CSV"; fi
