#!/usr/bin/env bash
# Builds the plugin, strips it and installs it where GStreamer looks for a user's plugins, so that
# gst-launch-1.0 and gst-inspect-1.0 find sparsetracker without GST_PLUGIN_PATH.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: scripts/install.sh [--dir DIR] [--lib FILE]
  Builds the plugin (cargo build --release --lib), strips it and copies it to
  ${XDG_DATA_HOME:-$HOME/.local/share}/gstreamer-1.0/plugins, then checks that
  gst-inspect-1.0 sparsetracker finds it without GST_PLUGIN_PATH.
  --dir DIR   install into DIR instead (GStreamer then needs GST_PLUGIN_PATH=DIR)
  --lib FILE  install this already built libgstsparsetrack.so instead of building
              (also SPARSETRACK_LIB=FILE)
  -h, --help  this text
EOF
}

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
DEFAULT_DIR="${XDG_DATA_HOME:-$HOME/.local/share}/gstreamer-1.0/plugins"
DIR="$DEFAULT_DIR"
LIB="${SPARSETRACK_LIB:-}"
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --dir|--prefix) [ $# -ge 2 ] || { usage >&2; exit 2; }; DIR="$2"; shift 2 ;;
    --dir=*|--prefix=*) DIR="${1#*=}"; shift ;;
    --lib) [ $# -ge 2 ] || { usage >&2; exit 2; }; LIB="$2"; shift 2 ;;
    --lib=*) LIB="${1#*=}"; shift ;;
    *) echo "unknown argument: $1" >&2; usage >&2; exit 2 ;;
  esac
done

if [ -z "$LIB" ]; then
  (cd "$ROOT" && cargo build --release --lib)
  LIB="$ROOT/target/release/libgstsparsetrack.so"
fi
[ -f "$LIB" ] || { echo "no plugin at $LIB" >&2; exit 1; }
command -v strip >/dev/null || { echo "strip not found: install binutils (apt-get install binutils)" >&2; exit 1; }

mkdir -p "$DIR"
DEST="$DIR/libgstsparsetrack.so"
# strip into a new file and rename it over the old one: a process that has the old plugin
# mapped keeps its copy, and a new scan never sees a half-written file
strip --strip-unneeded -o "$DEST.tmp" "$LIB"
chmod 0644 "$DEST.tmp"
mv -f "$DEST.tmp" "$DEST"
size=$(stat -c %s "$DEST")
echo "installed $DEST ($(( (size + 524288) / 1048576 )) MB)"

# The check runs without GST_PLUGIN_PATH, so it sees what a new shell sees. GStreamer rescans a
# plugin directory whose files changed; a registry that still misses the plugin is rebuilt once.
check() {
  env -u GST_PLUGIN_PATH -u GST_PLUGIN_PATH_1_0 gst-inspect-1.0 sparsetracker >/dev/null 2>&1
}
if [ "$DIR" != "$DEFAULT_DIR" ]; then
  if GST_PLUGIN_PATH="$DIR" gst-inspect-1.0 sparsetracker >/dev/null 2>&1; then
    echo "sparsetracker loads from $DIR; it is not a default plugin directory: export GST_PLUGIN_PATH=$DIR"
    exit 0
  fi
  echo "gst-inspect-1.0 does not load $DEST" >&2
  exit 1
fi
if ! check; then
  registry="${GST_REGISTRY:-${XDG_CACHE_HOME:-$HOME/.cache}/gstreamer-1.0/registry.$(uname -m).bin}"
  echo "gst-inspect-1.0 does not find sparsetracker yet: rebuilding the registry $registry" >&2
  rm -f "$registry"
  check || { echo "gst-inspect-1.0 still does not find sparsetracker in $DIR" >&2; exit 1; }
fi
echo "gst-inspect-1.0 sparsetracker finds it (no GST_PLUGIN_PATH needed)"
if [ -n "${GST_PLUGIN_PATH:-}" ]; then
  echo "note: GST_PLUGIN_PATH=$GST_PLUGIN_PATH is set in this shell; a sparsetracker found there may be loaded instead"
fi
