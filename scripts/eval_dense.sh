#!/usr/bin/env bash
# Scores `raven disparity` on the Middlebury Aloe pair (full size, 256
# disparities, bad-2.0 with missing pixels counted as bad, KITTI D1) with and
# without hole filling, and writes the maps and colour PNGs to OUT.
# For the side-by-side with OpenCV (and half size) run
#   build/raven_bench --benchmark_filter=DenseAloeTable
# Usage: scripts/eval_dense.sh [RAVEN_BINARY]   (env: RAVEN_SAMPLES, OUT, THREADS)
set -euo pipefail
BIN=${1:-build/raven}
DATA=${RAVEN_SAMPLES:-data/opencv-samples}
OUT=${OUT:-out/dense}
THREADS=${THREADS:-1}
for f in aloeL.jpg aloeR.jpg aloeGT.png; do
  [[ -f "$DATA/$f" ]] || { echo "eval_dense.sh: $DATA/$f missing (run scripts/fetch_samples.sh)" >&2; exit 1; }
done
mkdir -p "$OUT"
for fill in background none; do
  echo "hole fill: $fill"
  "$BIN" disparity --left "$DATA/aloeL.jpg" --right "$DATA/aloeR.jpg" --max-disparity 255 \
    --out "$OUT/aloe-$fill.pfm" --png "$OUT/aloe-$fill.png" --hole-fill "$fill" --threads "$THREADS" \
    --truth "$DATA/aloeGT.png" --bad-threshold 2 | tail -1
done
