# Sourced by the pipeline scripts (bash). Paths a user gives are taken relative to the directory
# the script is run from (no cd into the repository); the plugin is found in the repository's
# target/release unless GST_PLUGIN_PATH says otherwise. Each script sets USAGE (its usage line,
# then a few lines of help) before sourcing this file.
REPO="$(cd "$(dirname "$0")/.." && pwd)"

# --help answers before anything else, so it works without a built plugin
case "${1:-}" in
  -h|--help) printf '%s\n' "$USAGE"; exit 0 ;;
esac
# the first line of USAGE, on stderr, exit 2: for a missing or bad argument
usage_error() {
  [ -z "${1:-}" ] || echo "$1" >&2
  printf '%s\n' "$USAGE" | head -n1 >&2
  exit 2
}

# An installed plugin (scripts/install.sh) is found without GST_PLUGIN_PATH; otherwise the
# repository's build is used.
if [ -z "${GST_PLUGIN_PATH:-}" ] && [ -f "$REPO/target/release/libgstsparsetrack.so" ]; then
  export GST_PLUGIN_PATH="$REPO/target/release"
fi
if ! gst-inspect-1.0 sparsetracker >/dev/null 2>&1; then
  echo "sparsetracker not found (GST_PLUGIN_PATH=${GST_PLUGIN_PATH:-}): run scripts/install.sh, or 'cargo build --release --lib' in $REPO" >&2
  exit 1
fi

# A window when there is a display, else fakesink with a note: a video sink without a display
# fails or crashes. SINK=... overrides either.
display_sink() {
  if [ -n "${SINK:-}" ]; then
    echo "$SINK"
  elif [ -n "${DISPLAY:-}" ] || [ -n "${WAYLAND_DISPLAY:-}" ]; then
    echo "autovideosink${1:+ $1}"
  else
    echo "no display (DISPLAY and WAYLAND_DISPLAY are unset): frames go to fakesink (set SINK=... to choose)" >&2
    echo "fakesink${1:+ $1}"
  fi
}

# DRY_RUN=1 prints the gst-launch-1.0 command line, shell-quoted so it can be pasted, instead
# of running it.
launch() {
  if [ -n "${DRY_RUN:-}" ]; then
    printf 'gst-launch-1.0'
    for a in "$@"; do
      # words the shell takes as they are print as they are (printf %q would escape the
      # commas of a box); any other word is quoted
      if [[ "$a" =~ ^[A-Za-z0-9_./:=,+%@!-]+$ ]]; then
        printf ' %s' "$a"
      else
        printf ' %q' "$a"
      fi
    done
    printf '\n'
  else
    gst-launch-1.0 "$@"
  fi
}

# OTB folder helpers: the multifilesrc pattern for img/ (4- or 5-digit names, from the first
# file) and a JPEG decoder that can read it (jpegdec 1.22 silently drops grey JPEGs with 2x2
# sampled luma, such as OTB's Car4; avdec_mjpeg reads them).
otb_pattern() {
  first="$(ls "$1/img" 2>/dev/null | grep -iE '^[0-9]+\.jpe?g$' | sort | head -n1)"
  [ -n "$first" ] || { echo "$1/img holds no numbered .jpg frames" >&2; exit 1; }
  stem="${first%.*}"
  digits=${#stem}
  ext="${first##*.}"
  echo "$1/img/%0${digits}d.$ext"
}

jpeg_decoder() {
  if [ -n "${DECODER:-}" ]; then echo "$DECODER"; return; fi
  # -v prints a "chain" line for every buffer that reaches fakesink (-q would hide it)
  if gst-launch-1.0 filesrc location="$1" ! jpegdec ! fakesink silent=false -v 2>/dev/null | grep -q chain; then
    echo jpegdec
  else
    echo avdec_mjpeg
  fi
}

# The first ground-truth line as x,y,w,h (commas, tabs or spaces in the file).
otb_box() {
  [ -f "$1/groundtruth_rect.txt" ] || { echo "$1/groundtruth_rect.txt is missing: give the initial box as BOX=x,y,w,h" >&2; exit 1; }
  head -n1 "$1/groundtruth_rect.txt" | tr -s '\t ' ',,' | tr -d '\r'
}

# Creates the folder of an output prefix (not in a dry run).
out_dir() {
  [ -n "${DRY_RUN:-}" ] || mkdir -p "$(dirname "$1")"
}

# An output prefix without a trailing .csv or .mp4 (so OUT=x.csv does not give x.csv.csv).
strip_ext() {
  case "$1" in
    *.csv|*.mp4) echo "${1%.*}" ;;
    *) echo "$1" ;;
  esac
}
