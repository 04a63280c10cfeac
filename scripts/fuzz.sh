#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (CMake preset fuzz: build-fuzz/) and runs each: first
# once over its regressions (tests/data/fuzz/<target>), then fuzzing for SECONDS from its seed
# corpus (fuzz/corpus/<target>, read-only: new inputs go to the work folder). Any crash, hang
# (-timeout), leak, sanitizer report or broken invariant is a finding: the input is kept in
# the work folder's findings/ and the script fails. docs/robustness.md.
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET (default 30)] [TARGET ...]   (default: every target)
# Environment: FUZZ_WORK (default build-fuzz/work): corpus/<target> and findings/;
#   FUZZ_JOBS (default 2) for the build; FUZZ_TIMEOUT (default 10) s per input.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(config csv experiment run_table result set mat); fi
work=$(realpath -m "${FUZZ_WORK:-build-fuzz/work}")
cmake --preset fuzz > /dev/null
cmake --build --preset fuzz -j "${FUZZ_JOBS:-2}"
mkdir -p "$work/findings"
status=0
for t in "${targets[@]}"; do
  bin=build-fuzz/fuzz/fuzz_$t
  mkdir -p "$work/corpus/$t"
  opts=(-timeout="${FUZZ_TIMEOUT:-10}" -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1
        -artifact_prefix="$work/findings/$t-")
  if [ -f "fuzz/$t.dict" ]; then opts+=(-dict="fuzz/$t.dict"); fi
  if [ -d "tests/data/fuzz/$t" ]; then
    echo "== $t: regressions"
    "$bin" "${opts[@]}" -runs=0 "tests/data/fuzz/$t" > "$work/$t.regressions.log" 2>&1 ||
      { status=1; tail -40 "$work/$t.regressions.log"; echo "FAIL: $t: a regression input fails again"; }
  fi
  echo "== $t: fuzzing for $seconds s"
  if "$bin" "${opts[@]}" -max_total_time="$seconds" "$work/corpus/$t" "fuzz/corpus/$t" > "$work/$t.log" 2>&1; then
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|#[0-9]+ *DONE" "$work/$t.log" | tr '\n' ' '; echo
  else
    status=1
    tail -60 "$work/$t.log"
    echo "FAIL: $t: a finding (input in $work/findings/, log $work/$t.log)"
  fi
done
exit $status
