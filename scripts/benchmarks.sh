#!/usr/bin/env bash
# Runs every benchmark program of bench/ (Google Benchmark) and keeps the results, as text and
# JSON, in OUT (default results/benchmarks), and redraws docs/images/work_precision.png from
# bench_mujoco_race's runs (scripts/work_precision.sh). Build first (scripts/setup.sh or
# `cmake --build build -j2`). docs/benchmarks.md reports these figures as ratios against the
# baseline each program measures in the same run. About 15 minutes on the 2-core machine.
#   bash scripts/benchmarks.sh [OUT]        BUILD_DIR (default build)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
OUT=${1:-results/benchmarks}
mkdir -p "$OUT"
for b in bench_dynamics bench_simulate bench_fit bench_sweep bench_rosenbrock bench_mujoco_race; do
  [ -x "$BUILD_DIR/bench/$b" ] || { echo "== $b: not built (MuJoCo missing?), skipped" >&2; continue; }
  reps=()
  case $b in bench_dynamics|bench_simulate|bench_rosenbrock) reps=(--benchmark_repetitions=3 --benchmark_report_aggregates_only=true) ;; esac
  echo "== $b" >&2
  "$BUILD_DIR/bench/$b" "${reps[@]}" --benchmark_out="$OUT/$b.json" --benchmark_out_format=json | tee "$OUT/$b.txt"
done
# the work-precision plot of docs/benchmarks.md from the race's runs
if [ -f "$OUT/bench_mujoco_race.json" ]; then bash scripts/work_precision.sh "$OUT/bench_mujoco_race.json"; fi
