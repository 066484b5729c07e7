#!/bin/sh
# Live preview: drag a box with the left mouse button in the window to (re)select the target.
# Uses the first V4L2 camera, or SOURCE="videotestsrc pattern=ball is-live=true".
# No videoscale between the tracker and the sink keeps mouse coordinates in frame pixels
# (videoconvert/videoscale would rescale them correctly anyway).
set -e
cd "$(dirname "$0")/.."
export GST_PLUGIN_PATH="${GST_PLUGIN_PATH:-$PWD/target/release}"
SOURCE="${SOURCE:-v4l2src}"
gst-launch-1.0 $SOURCE ! videoconvert ! video/x-raw,format=I420 ! sparsetracker draw=true ! videoconvert ! autovideosink
