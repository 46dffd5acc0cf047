#!/usr/bin/env bash
# Detected-box training data for the scene classifier: renders frames the 2D detector
# never trained on, runs the committed perception pipeline (2D detector + Frustum
# PointNet) on every split, and writes its 3D detections as a labels-only dataset, so
# `train.py --extra` can teach the GRU what detected rooms look like (misses, false
# positives, label flips) beside the ground-truth rooms.
#
#   training/soor/detected_labels.sh [OUT] [SEED] [FRAMES]
#   python training/soor/train.py --data data/soor-sim-25000 --extra data/detected-9000 ...
#
# Defaults: OUT=data/detected-9000, SEED=9000, FRAMES=8000 (the committed model's data:
# about 70 s to render and 2 minutes to detect on 2 cores). The rendered frames go to
# data/sim-perception-SEED (images and depth, about 1 GB; delete them afterwards if you like).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-data/detected-9000}
seed=${2:-9000}
frames=${3:-8000}
frames_dir=data/sim-perception-$seed
cargo build --release --bin garvey
# Where cargo put it: CARGO_TARGET_DIR may move the target folder.
target_dir=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
garvey=${GARVEY_BIN:-$target_dir/release/garvey}
if [ ! -f "$frames_dir/test.txt" ]; then
  "$garvey" sim export --format sunrgbd --frames "$frames" --seed "$seed" --width 320 --height 240 \
    --depth-points 12000 --image-format png --out "$frames_dir"
fi
for split in train val test; do
  # --labels-min-score 0.3 (the default): the detections the scene plugin keeps.
  "$garvey" perception eval --data "$frames_dir" --split "$split" --write-labels "$out" > /dev/null
  echo "$split: $(wc -l < "$out/$split.txt") frames of detections in $out"
done
