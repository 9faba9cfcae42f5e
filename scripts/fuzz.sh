#!/usr/bin/env bash
# Fuzzing (issue 10): builds the libFuzzer targets of fuzz/ with clang in
# build-fuzz (-DRAVEN_FUZZ=ON: every library instrumented for coverage,
# ASan + UBSan), replays fuzz/regressions/<target>/, then fuzzes each target
# for a bounded time from its seed corpus fuzz/corpus/<target>/. Fails on
# any finding (crash, sanitizer report, leak, timeout, broken invariant);
# the input that caused it is left in build-fuzz/findings/<target>/ —
# fix the bug, then copy the file into fuzz/regressions/<target>/.
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
# SECONDS_PER_TARGET defaults to $RAVEN_FUZZ_SECONDS or 30; TARGETs default
# to all: rig_file truth_lines detection_lines image_source pipeline.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-${RAVEN_FUZZ_SECONDS:-30}}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(rig_file truth_lines detection_lines image_source pipeline)
fi
jobs="${RAVEN_JOBS:-$(nproc)}"
build=build-fuzz

echo "== fuzz build (clang, libFuzzer, ASan + UBSan) in $build"
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRAVEN_FUZZ=ON \
  -DRAVEN_BUILD_TESTS=OFF -DRAVEN_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"$jobs" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
failed=()
summary=()
for t in "${targets[@]}"; do
  binary="$build/fuzz/fuzz_$t"
  work="$build/corpus/$t"
  findings="$build/findings/$t"
  log="$build/fuzz_$t.log"
  mkdir -p "$work" "$findings"
  if [ -d "fuzz/regressions/$t" ] && [ -n "$(ls -A "fuzz/regressions/$t")" ]; then
    echo "== $t: replaying fuzz/regressions/$t"
    if ! "$binary" "fuzz/regressions/$t"/* >"$log.regressions" 2>&1; then
      tail -n 30 "$log.regressions"
      failed+=("$t (regression)")
      continue
    fi
  fi
  echo "== $t: fuzzing for ${seconds} s"
  # New inputs go to the work corpus (kept between runs in build-fuzz), the
  # seeds are read only. -timeout: an input taking 10 s is a hang.
  status=0
  "$binary" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -artifact_prefix="$findings/" -print_final_stats=1 "$work" "fuzz/corpus/$t" >"$log" 2>&1 ||
    status=$?
  # A crashed run leaves its scratch files (targets.cc) behind.
  rm -f /dev/shm/raven-fuzz-* "${TMPDIR:-/tmp}"/raven-fuzz-*
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | grep -o '[0-9]*' || echo "?")
  line="$t: $runs executions, $rate exec/s, coverage $cov edges, corpus $(ls "$work" | wc -l) files"
  if [ "$status" -ne 0 ]; then
    tail -n 40 "$log"
    line="$line: FINDING (exit $status), see $findings/"
    failed+=("$t")
  fi
  summary+=("$line")
  echo "$line"
done

echo "== fuzz summary"
printf '%s\n' "${summary[@]}"
if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz: findings in: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: no findings"
