#!/bin/sh
# Regenerates docs/RESULTS.md and docs/plots/*.png: sparsetracker (the paper preset's Models
# A-D and the default uav preset, over seeds) and cvtracker CSRT, KCF, MOSSE, MedianFlow on every
# shared sequence, through real pipelines; then the core-level ablation of the uav preset's
# extensions (the default minus each one) with examples/track_core.
#
#   scripts/results.sh                      # all shared sequences, seeds 1,2,3
#   SEEDS=1 scripts/results.sh              # quicker: one seed
#   SPARSETRACK_SEQUENCES=/path scripts/results.sh
#
# Raw outputs (boxes per frame, results.md, results.json, all plots) stay in out/results/.
set -eu
cd "$(dirname "$0")/.."
SEQ_ROOT=${SPARSETRACK_SEQUENCES:-../shared/data/sequences}
SEEDS=${SEEDS:-1,2,3}
OUT=${OUT:-out/results}
SEQS="Car4 jogging CarChase2 person11 truck2 S0601 horse"
DIRS=""
for s in $SEQS; do
    [ -d "$SEQ_ROOT/$s" ] || { echo "missing sequence $SEQ_ROOT/$s" >&2; exit 1; }
    DIRS="$DIRS $SEQ_ROOT/$s"
done
rm -rf "$OUT"
# shellcheck disable=SC2086
cargo run --release --example evaluate -- \
    --tracker "paper-A=sparse:full@paper" --tracker "paper-B=sparse:l1@paper" \
    --tracker "paper-C=sparse:temporal@paper" --tracker "paper-D=sparse:occlusion@paper" \
    --tracker "uav=sparse:full@uav" --cv-baselines --seeds "$SEEDS" \
    --profile --out "$OUT" $DIRS

# core-level ablation: the uav preset minus each extension (one markdown row each)
ABL="$OUT/ablation.md"
rm -f "$ABL"
core() { # LABEL ARGS...
    label=$1; shift
    # shellcheck disable=SC2086
    ./target/release/examples/track_core --seeds "$SEEDS" --table "$ABL" --label "$label" "$@" $DIRS >/dev/null
}
cargo build --release --example track_core
core "paper preset" --preset paper
core "uav preset (default)" --preset uav
while read -r label setting; do
    [ -n "$label" ] && core "uav − $label" --preset uav --set "$setting"
done <<'OPTIONS'
velocity velocity-gain=0
size-relative-spread motion-translation-rel=0
wide-particles wide-fraction=0
position-prior position-prior=0
scale-prior scale-prior=0
freeze-when-lost freeze-when-lost=false
lost-widen lost-widen=1
OPTIONS

mkdir -p docs/plots
rm -f docs/plots/*.png
cp "$OUT"/plots/*.png docs/plots/
{
    cat <<HEADER
# Results

sparsetracker (the paper preset's Models A-D and the default \`uav\` preset) and GStreamer's own \`cvtracker\` (OpenCV 4.6, Debian 12
package gstreamer1.0-opencv) on the shared sequences, one-pass evaluation, every tracker in a
real pipeline on the same decoded frames:

    appsrc (image/jpeg, 30/1) ! jpegdec ! sparsetracker init-box=... model=... seed=... ! appsink
    appsrc (image/jpeg, 30/1) ! jpegdec ! videoconvert ! video/x-raw,format=RGB
        ! cvtracker algorithm=... object-initial-x/y/width/height=... draw-rect=false qos=false ! appsink

Regenerate everything (tables, JSON, plots; about 15-40 minutes on 2 cores, depending on seeds):

    scripts/results.sh            # = cargo run --release --example evaluate -- --tracker ... \\
                                  #     --cv-baselines --seeds $SEEDS --profile --out $OUT SEQ_DIR...
                                  #   then examples/track_core for the extension ablation

- paper-A..D: the \`paper\` preset (Table III, no extensions) with Model A = full (L1 + temporal
  + occlusion), B = l1, C = temporal, D = occlusion (the paper's Table VII/VIII ablation);
  uav: the default preset. Sparse rows are the mean over seeds $SEEDS.
- Boxes start from the first ground-truth box, rounded. A frame where a tracker reports no box
  keeps the previous box and counts as a failure (cvtracker's first frame carries no box by
  design: the initial box is used there).
- frames/s is the whole pipeline (file read, JPEG decode, conversion, tracking) on this 2-core
  machine; "Speed profile" below times the tracker core alone.
- Car4 is a grey JPEG with 2x2-sampled luma, which jpegdec 1.22 cannot decode (every frame
  dropped, "Buffer passed to JPEG library is too small"): the tool uses avdec_mjpeg
  (gstreamer1.0-libav) for it.
- Raw per-frame boxes: \`$OUT/TRACKER/SEQUENCE.txt\` (OTB format), numbers also in
  \`$OUT/results.json\`.

Overall plots (mean of the per-sequence curves; legend: precision at 20 px / success AUC):

![overall precision](plots/overall_precision.png) ![overall success](plots/overall_success.png)

HEADER
    # the generated report without its title and command line
    sed -e '1,/^## Average/{/^## Average/!d}' "$OUT/results.md"
    echo
    cat <<ABLATION
## Ablation of the uav preset's extensions (tracker core)

Success AUC, mean over seeds $SEEDS, tracker core alone (\`examples/track_core\`, same frames
decoded once with the \`image\` crate), the default preset minus one extension per row:

| configuration | Car4 | jogging | CarChase2 | person11 | truck2 | S0601 | horse | mean |
|---|---:|---:|---:|---:|---:|---:|---:|---:|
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
