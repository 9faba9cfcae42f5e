#!/usr/bin/env bash
# The long soak of issue 10: FRAMES random and simulated frames (default
# 100000, 160x120) through the runner and the RavenVision pipeline with
# resident memory sampled; prints the latency and RSS figures and writes the
# samples to build/soak_rss.csv. Uses the release build (scripts/build.sh).
#   scripts/soak.sh [FRAMES]
set -euo pipefail
cd "$(dirname "$0")/.."
frames="${1:-100000}"
build="${RAVEN_BUILD_DIR:-build}"
cmake --build "$build" -j"${RAVEN_JOBS:-$(nproc)}" --target raven_robustness_soak_test >/dev/null
RAVEN_SOAK_FRAMES="$frames" RAVEN_SOAK_CSV="$build/soak_rss.csv" \
  "$build/tests/raven/robustness/raven_robustness_soak_test"
echo "soak: samples in $build/soak_rss.csv"
