#!/usr/bin/env bash
# Runs the element in real pipelines on every shared sequence (OTB layout: img/NNNN.jpg and
# groundtruth_rect.txt, whose first line is the initial box) at seeds 1-10 with the uav and
# paper presets, and counts panics: tracker failures caught by the element (sparsetracker-error
# messages and their warnings), pipeline errors, crashes (the process killed by a signal) and
# hangs. Not a CI test (about 2 CPU-hours for all sequences).
#
#   scripts/panic-count.sh [SEQ_DIR ...]        default: ../shared/data/sequences/*/
#   SEEDS="1 2" PRESETS="uav" TIMEOUT=900 scripts/panic-count.sh ../shared/data/sequences/Car4
#   EXTRA="fault-frames=5" ...   extra sparsetracker properties; with a build made by
#                                `cargo build --release --features fault-injection` this checks
#                                that injected panics are counted
#
# Frames are decoded by avdec_mjpeg, which also reads grey JPEGs (Car4), which jpegdec drops.
# Prints one line per run and a summary; exits 1 when any panic was counted.
set -uo pipefail
case "${1:-}" in
  -h|--help)
    echo "usage: scripts/panic-count.sh [SEQ_DIR ...]   (SEEDS, PRESETS, TIMEOUT, EXTRA: see the script's header)"
    echo "  runs the element on every sequence (default: the shared ones) and counts panics; exits 1 on any"
    exit 0 ;;
esac
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
export GST_PLUGIN_PATH="${GST_PLUGIN_PATH:-$ROOT/target/release}"
SEEDS="${SEEDS:-1 2 3 4 5 6 7 8 9 10}"
PRESETS="${PRESETS:-uav paper}"
TIMEOUT="${TIMEOUT:-900}"
if [ $# -eq 0 ]; then
  set -- "${SPARSETRACK_SEQUENCES:-$ROOT/../shared/data/sequences}"/*/
fi
[ -f "$GST_PLUGIN_PATH/libgstsparsetrack.so" ] || (cd "$ROOT" && cargo build --release) || exit 2
gst-inspect-1.0 sparsetracker >/dev/null || { echo "sparsetracker not found in $GST_PLUGIN_PATH" >&2; exit 2; }

runs=0; caught=0; errors=0; crashes=0; hangs=0
log="$(mktemp)"; trap 'rm -f "$log"' EXIT
for seq in "$@"; do
  seq="${seq%/}"; name="$(basename "$seq")"
  first="$(ls "$seq/img" | grep -iE '\.jpe?g$' | sort | head -1)"
  [ -n "$first" ] && [ -f "$seq/groundtruth_rect.txt" ] || { echo "skip $name: not an OTB folder"; continue; }
  digits="${first%.*}"; digits="${#digits}"; ext="${first##*.}"
  start="$((10#${first%.*}))"
  box="$(head -1 "$seq/groundtruth_rect.txt" | tr -s ' \t;' ',,,' | tr -d '\r' | sed 's/^,//; s/,$//')"
  for preset in $PRESETS; do
    for seed in $SEEDS; do
      timeout "$TIMEOUT" gst-launch-1.0 -m multifilesrc location="$seq/img/%0${digits}d.$ext" index="$start" \
        caps=image/jpeg,framerate=30/1 ! jpegparse ! avdec_mjpeg ! sparsetracker init-box="$box" \
        preset="$preset" seed="$seed" post-messages=false ${EXTRA:-} ! fakesink sync=false >"$log" 2>&1
      rc=$?
      c="$(grep -c 'sparsetracker-error' "$log")"
      e="$(grep -c '^ERROR: from element' "$log")"
      k=0; h=0
      if [ "$rc" -eq 124 ]; then h=1; elif [ "$rc" -ge 128 ]; then k=1; fi
      runs=$((runs + 1)); caught=$((caught + c)); errors=$((errors + e)); crashes=$((crashes + k)); hangs=$((hangs + h))
      printf '%-12s %-6s seed %-3s exit %-4s tracker errors %s, pipeline errors %s%s%s\n' \
        "$name" "$preset" "$seed" "$rc" "$c" "$e" "$([ $k -eq 1 ] && echo ', CRASH')" "$([ $h -eq 1 ] && echo ', HANG')"
      [ "$c$e$k$h" = "0000" ] || grep -E 'sparsetracker-error|^ERROR|panicked' "$log" | head -5 | sed 's/^/    /'
    done
  done
done
panics=$((caught + errors + crashes + hangs))
echo "$runs runs: $panics panics (tracker errors caught $caught, pipeline errors $errors, crashes $crashes, hangs $hangs)"
[ "$panics" -eq 0 ]
