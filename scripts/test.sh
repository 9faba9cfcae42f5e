#!/usr/bin/env bash
# README command 2: set up, build, and run every test: the release build,
# then the same suite under AddressSanitizer + UndefinedBehaviorSanitizer,
# the threaded tests under ThreadSanitizer, and the fuzzers for a bounded
# time (RAVEN_FUZZ_SECONDS per target, default 20).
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

# Issue 10: the threaded parts under ThreadSanitizer (only their targets are
# built in build-tsan), then every fuzz target for a bounded time.
echo "== ThreadSanitizer build (the threaded tests)"
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRAVEN_SANITIZE_THREAD=ON \
  -DRAVEN_BUILD_BENCH=OFF >/dev/null
# The dense worker pool and matcher threads (tests/raven/robustness) and the
# pipelined runtime, camera faults and recorder (tests/raven/live).
tsan_targets=(raven_robustness_threads_test raven_live_test)
tsan_tests='^(WorkerPoolThreads|DenseMatcherThreads|PipelinedRuntime|CameraFaults|SequenceRecorder)\.'
cmake --build build-tsan -j"$jobs" --target "${tsan_targets[@]}"
echo "== ThreadSanitizer tests"
TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/scripts/tsan.supp" \
  ctest --test-dir build-tsan --output-on-failure -j"$jobs" -R "$tsan_tests"

echo "== fuzzing (${RAVEN_FUZZ_SECONDS:-20} s per target)"
scripts/fuzz.sh "${RAVEN_FUZZ_SECONDS:-20}"
