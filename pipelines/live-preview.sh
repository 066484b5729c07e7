#!/bin/sh
# Live preview: drag a box with the left mouse button in the window to (re)select the target.
# SOURCE defaults to the first V4L2 camera (e.g. SOURCE="videotestsrc pattern=ball is-live=true");
# SINK defaults to autovideosink when there is a display, and must be given otherwise
# (e.g. SINK="fpsdisplaysink video-sink=fakesink text-overlay=false").
# No videoscale between the tracker and the sink keeps mouse coordinates in frame pixels
# (videoconvert/videoscale would rescale them correctly anyway).
set -e
. "$(dirname "$0")/common.sh"
SOURCE="${SOURCE:-v4l2src}"
if [ -z "${SINK:-}" ]; then
  if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ]; then
    echo "no display (DISPLAY and WAYLAND_DISPLAY are unset): set SINK, e.g. SINK=\"fpsdisplaysink video-sink=fakesink text-overlay=false\"" >&2
    exit 1
  fi
  SINK=autovideosink
fi
# shellcheck disable=SC2086  # SOURCE and SINK are element descriptions with properties
# a camera's YUY2, UYVY, NV12 or I420 reaches the tracker as it is (videoconvert passes it
# through); videoconvert converts only what the element does not take
launch $SOURCE ! videoconvert ! sparsetracker draw=true ! videoconvert ! $SINK
