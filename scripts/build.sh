#!/usr/bin/env bash
# Configures and builds one build tree.
#   scripts/build.sh [release|asan] [cmake --build args...]
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-release}"
shift || true
jobs="${RAVEN_JOBS:-$(nproc)}"
case "$kind" in
  release)
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
    cmake --build build -j"$jobs" "$@"
    ;;
  asan)
    # The test suite under AddressSanitizer + UBSan (no benchmarks). -O1 -g1:
    # line numbers in the reports at a fraction of -O2 -g's compile and link
    # time (the CI machine has two cores).
    cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRAVEN_SANITIZE=ON \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DRAVEN_BUILD_BENCH=OFF >/dev/null
    cmake --build build-asan -j"$jobs" "$@"
    ;;
  *)
    echo "usage: scripts/build.sh [release|asan] [cmake --build args...]" >&2
    exit 2
    ;;
esac
