#!/usr/bin/env bash
# README command 2: set up, build, and run every test: the release build,
# then the same suite under AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
# Real data the tests measure on (OpenCV's chessboard pairs, Middlebury Aloe).
scripts/fetch_samples.sh
jobs="${RAVEN_JOBS:-$(nproc)}"

echo "== release build"
scripts/build.sh release
echo "== release tests"
ctest --test-dir build --output-on-failure -j"$jobs"

echo "== sanitizer build (ASan + UBSan)"
scripts/build.sh asan
echo "== sanitizer tests"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$jobs"
