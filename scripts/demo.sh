#!/usr/bin/env bash
# README command 1: set up, build, and run the main job on built-in data.
# `raven demo` renders the thesis-conditions drive (160x120, poor optics,
# misalignment, noise) with ground truth, runs the RavenVision pipeline over
# it, and scores the detections against the truth (thesis 4.4-4.5).
#   RAVEN_DEMO_OUT=DIR scripts/demo.sh   writes into DIR instead of out/demo
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release --target raven
out="${RAVEN_DEMO_OUT:-out/demo}"
./build/raven demo --out "$out"
echo
echo "demo: outputs in $out/"
echo "  sequence/         simulated drive: rig.yml, left/, right/, truth.jsonl, scenario.json"
echo "  detections.jsonl  the pipeline's detections, one JSON line per frame"
echo "  annotated.mp4     the right image with the object windows and ranges"
echo "  report/           metrics.json, report.html (open it in a browser) and the plots"
