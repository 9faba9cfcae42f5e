#!/usr/bin/env bash
# README command 1: set up, build, and run the main job on built-in data.
# Renders the thesis-conditions drive (160x120, poor optics, misalignment,
# noise) with ground truth, and writes a preview video of it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release --target raven
out="${RAVEN_DEMO_OUT:-out/demo}"
mkdir -p "$(dirname "$out")"
./build/raven simulate --scenario raven --out "$out/raven" --force --preview "$out/raven-preview.mp4"
echo
echo "demo: sequence in $out/raven (rig.yml, left/, right/, truth.jsonl), preview video $out/raven-preview.mp4"
