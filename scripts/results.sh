#!/bin/sh
# Regenerates docs/RESULTS.md and docs/plots/*.png on the eleven shared sequences:
# sparsetracker (the paper preset's Models A-D and the default uav preset, seeds 1-3) and
# cvtracker CSRT through real pipelines, the OpenCV 5.1 CSRT boxes from ../shared/data/peers
# scored as a stored result, the core speed profile; then the ablation of the uav preset
# (the default minus each added part, seeds 1-3, all sequences) with examples/track_core,
# whose frames and boxes are the pipeline's (same decoder, same reporting).
#
#   scripts/results.sh                      # everything (1-2 hours on 2 idle cores; 56 min with
#                                           # PAPER_MODELS=A on 18 Dec 2026)
#   PAPER_MODELS=A scripts/results.sh       # only Model A of the paper preset (quicker)
#   ABLATION=new scripts/results.sh         # ablate only the parts added for issue 9
#   SEEDS=1 scripts/results.sh              # one seed (no spread)
#   SPARSETRACK_SEQUENCES=/path scripts/results.sh
#   STEP=docs scripts/results.sh            # only rebuild docs/RESULTS.md from out/results/
#
# Raw outputs (boxes per frame, results.md, results.json, all plots) stay in out/results/.
# Hand-kept parts, kept across regenerations: docs/results-updates.md (the dated updates, placed
# after the header) and docs/results-notes.md (placed after the ablation).
set -eu
case "${1:-}" in
  -h|--help)
    echo "usage: scripts/results.sh   (PAPER_MODELS, ABLATION, SEEDS, SPARSETRACK_SEQUENCES, STEP, OUT: see the script's header)"
    echo "  regenerates docs/RESULTS.md and docs/plots/ on the eleven shared sequences (1-2 hours)"
    exit 0 ;;
esac
cd "$(dirname "$0")/.."
SEQ_ROOT=${SPARSETRACK_SEQUENCES:-../shared/data/sequences}
PEERS=${PEERS:-$SEQ_ROOT/../peers/csrt-opencv-5.1}
SEEDS=${SEEDS:-1,2,3}
OUT=${OUT:-out/results}
PAPER_MODELS=${PAPER_MODELS:-ABCD}
ABLATION=${ABLATION:-all}
STEP=${STEP:-all}
SEQS="Car4 jogging CarChase2 person11 truck2 S0601 horse Gull1 boat1 truck4_2 wakeboard4"
DIRS=""
for s in $SEQS; do
    [ -d "$SEQ_ROOT/$s" ] || { echo "missing sequence $SEQ_ROOT/$s" >&2; exit 1; }
    DIRS="$DIRS $SEQ_ROOT/$s"
done
PAPER="--tracker paper-A=sparse:full@paper"
case $PAPER_MODELS in
*B*) PAPER="$PAPER --tracker paper-B=sparse:l1@paper" ;;
esac
case $PAPER_MODELS in
*C*) PAPER="$PAPER --tracker paper-C=sparse:temporal@paper" ;;
esac
case $PAPER_MODELS in
*D*) PAPER="$PAPER --tracker paper-D=sparse:occlusion@paper" ;;
esac
PEER=""
[ -d "$PEERS" ] && PEER="--peer csrt-5.1=$PEERS"
ABL="$OUT/ablation.md"
if [ "$STEP" != docs ]; then
rm -rf "$OUT"
# shellcheck disable=SC2086
cargo run --release --example evaluate -- \
    $PAPER --tracker "uav=sparse:full@uav" --tracker cv:CSRT $PEER --seeds "$SEEDS" \
    --profile --out "$OUT" $DIRS

# core-level ablation: the uav preset minus each part (one markdown row each)
rm -f "$ABL"
core() { # LABEL ARGS...
    label=$1; shift
    # shellcheck disable=SC2086
    ./target/release/examples/track_core --seeds "$SEEDS" --table "$ABL" --label "$label" "$@" $DIRS >/dev/null
}
cargo build --release --example track_core
core "paper preset" --preset paper
core "uav preset (default)" --preset uav
# parts added for issue 9
while read -r label setting; do
    [ -n "$label" ] && core "uav − $label" --preset uav --set "$setting"
done <<'OPTIONS'
camera-motion camera-motion=false
camera-follow camera-follow=false
correlation-filter cf-weight=0
cf-proposal cf-proposal=0
cf-position cf-position=0
cf-relative-psr cf-relative-psr=0
scale-filter scale-filter=false
redetect redetect=false
redetect-unsure redetect-unsure=0
redetect-confirm redetect-confirm=false
rival-margin rival-margin=0
coasting coast-below=0
exact-coding exact-coding=false
OPTIONS
if [ "$ABLATION" = all ]; then
    while read -r label setting; do
        [ -n "$label" ] && core "uav − $label" --preset uav --set "$setting"
    done <<'OPTIONS'
velocity velocity-gain=0
size-relative-spread motion-translation-rel=0
position-prior position-prior=0
scale-prior scale-prior=0
freeze-when-lost freeze-when-lost=false
lost-widen lost-widen=1
OPTIONS
fi
fi

mkdir -p docs/plots
rm -f docs/plots/*.png
cp "$OUT"/plots/*.png docs/plots/
HEAD_ROW="| configuration |"
SEP_ROW="|---|"
for s in $SEQS; do HEAD_ROW="$HEAD_ROW $s |"; SEP_ROW="$SEP_ROW---:|"; done
{
    cat <<HEADER
# Results

sparsetracker (the paper preset, Model(s) $PAPER_MODELS, and the default \`uav\` preset), GStreamer's own
\`cvtracker\` CSRT (OpenCV 4.6, Debian 12 package gstreamer1.0-opencv) and the stored boxes of
OpenCV 5.1's CSRT (\`../shared/data/peers/csrt-opencv-5.1\`, scored as any OTB result file) on the
eleven shared sequences, one-pass evaluation, every tracker in a real pipeline on the same
decoded frames:

    appsrc (image/jpeg, 30/1) ! jpegdec ! sparsetracker init-box=... model=... seed=... ! appsink
    appsrc (image/jpeg, 30/1) ! jpegdec ! videoconvert ! video/x-raw,format=RGB
        ! cvtracker algorithm=CSRT object-initial-x/y/width/height=... draw-rect=false qos=false ! appsink

Regenerate everything (tables, JSON, plots):

    scripts/results.sh            # = cargo run --release --example evaluate -- --tracker ... \\
                                  #     --peer csrt-5.1=... --seeds $SEEDS --profile --out $OUT SEQ_DIR...
                                  #   then examples/track_core for the ablation

- paper-A..D: the \`paper\` preset (Table III, no extensions) with Model A = full (L1 + temporal
  + occlusion), B = l1, C = temporal, D = occlusion; uav: the default preset. Sparse rows are
  the mean over seeds $SEEDS; the seed spread (max − min AUC) is in brackets in the AUC table
  and per seed in each sequence's second table.
- Boxes start from the first ground-truth box, rounded. A frame where a tracker reports no box
  (sparsetracker while \`lost\`) keeps the previous box and counts as a failure (cvtracker's
  first frame carries no box by design: the initial box is used there).
- frames/s is the whole pipeline (file read, JPEG decode, conversion, tracking) on this 2-core
  machine, which other builds shared while this ran: take the speeds from docs/speed.md
  (measured idle), not from here.
- Car4 is a grey JPEG with 2x2-sampled luma, which jpegdec 1.22 cannot decode: the tool uses
  avdec_mjpeg (gstreamer1.0-libav) for it.
- Core and pipeline see the same pixels: the core tests, \`track_core\` and the profile decode
  with the same GStreamer decoder and keep plane 0, and report boxes as the element does
  (rounded, none while lost); the boxes are identical to the pipeline's (checked per file).
- Raw per-frame boxes: \`$OUT/TRACKER/SEQUENCE.txt\` (OTB format), numbers also in
  \`$OUT/results.json\`.

HEADER
    # the dated updates, newest first, hand-kept (kept across regenerations)
    [ -f docs/results-updates.md ] && cat docs/results-updates.md
    cat <<PLOTS
Overall plots (mean of the per-sequence curves; legend: precision at 20 px / success AUC):

![overall precision](plots/overall_precision.png) ![overall success](plots/overall_success.png)

PLOTS
    # the generated report without its title and command line
    sed -e '1,/^## Average/{/^## Average/!d}' "$OUT/results.md"
    echo
    cat <<ABLATION
## Ablation of the uav preset (tracker core, all sequences)

Success AUC, mean over seeds $SEEDS, tracker core (\`examples/track_core\`: the pipeline's frames
and box reporting, so the same numbers as the pipeline), the default preset minus one part per
row. Removing the correlation filter also removes what rests on it (its proposal, the centre
towards its peak, the scale filter, re-detection, the second peak).

$HEAD_ROW mean |
$SEP_ROW---:|
ABLATION
    cat "$ABL"
    echo
    # hand-kept notes of the exploration (kept across regenerations)
    [ -f docs/results-notes.md ] && cat docs/results-notes.md
    echo "## Per-sequence plots"
    echo
    for s in $SEQS; do
        echo "$s: ![$s precision](plots/${s}_precision.png) ![$s success](plots/${s}_success.png)"
        echo
    done
} > docs/RESULTS.md
echo "wrote docs/RESULTS.md and docs/plots/"
