#!/usr/bin/env bash
# Flakiness check: the whole test suite RUNS times in a row (default 20) under ctest -j4 with a
# CPU hog beside it (one busy loop per core), stopping at the first failing run. Timing-dependent
# tests (a race, a deadline, a shared folder) fail here first. docs/robustness.md.
#   bash scripts/stress.sh [RUNS] [BUILD_DIR (default build)]
# Environment: STRESS_HOGS (default: the number of cores), STRESS_JOBS (default 4).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-20}
build=${2:-build}
hogs=${STRESS_HOGS:-$(nproc)}
jobs=${STRESS_JOBS:-4}
log=$(realpath -m "$build/stress")
mkdir -p "$log"
pids=()
stop_hogs() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap stop_hogs EXIT
for _ in $(seq "$hogs"); do
  ( while :; do :; done ) &
  pids+=($!)
done
echo "stress: $runs runs of ctest -j$jobs in $build with $hogs busy loops beside (logs in $log)"
start=$(date +%s)
for i in $(seq "$runs"); do
  t0=$(date +%s)
  if ctest --test-dir "$build" -j "$jobs" --output-on-failure > "$log/run$i.log" 2>&1; then
    echo "run $i/$runs: passed ($(grep -Eo 'out of [0-9]+' "$log/run$i.log" | tail -1) tests, $(( $(date +%s) - t0 )) s)"
  else
    echo "run $i/$runs: FAILED ($(( $(date +%s) - t0 )) s):"
    grep -E "^\s*[0-9]+ - |\(Failed\)|\(Timeout\)|\(SEGFAULT\)|Exception" "$log/run$i.log" | head -20
    echo "stress: failed in run $i (log $log/run$i.log)"
    exit 1
  fi
done
echo "stress: all $runs runs passed in $(( $(date +%s) - start )) s"
