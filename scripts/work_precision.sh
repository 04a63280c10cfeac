#!/usr/bin/env bash
# The work-precision plot of docs/benchmarks.md (docs/images/work_precision.png): CPU time
# against the largest joint-angle error, for rk45, bdf and rosenbrock over their tolerances and
# MuJoCo 2.2.2's RK4 over its steps, on the 500 s heating/cooling race of bench_mujoco_race.
#   bash scripts/work_precision.sh [RACE.json]
# RACE.json: the benchmark's JSON output (scripts/benchmarks.sh writes
# results/benchmarks/bench_mujoco_race.json); without it the benchmark's runs are made first
# (BUILD_DIR, default build; a few minutes). Needs gnuplot (gnuplot-nox). The data plotted is
# kept next to the JSON as work_precision.dat.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
json=${1:-}
if [ -z "$json" ]; then
  mkdir -p results/benchmarks
  json=results/benchmarks/bench_mujoco_race.json
  "$BUILD_DIR/bench/bench_mujoco_race" --benchmark_filter='BM_Race_(Tcpfinger|Mujoco)/' \
    --benchmark_out="$json" --benchmark_out_format=json >&2
fi
dat="$(dirname "$json")/work_precision.dat"
# Google Benchmark's JSON has one "key": value per line; one block per method of
# "cpu_s max_dq_err" lines, blank lines between (gnuplot's index)
awk '
  function flush() {
    if (method != "" && err != "" && cpu != "" && err + 0 > 0 && err !~ /inf/)
      rows[method] = rows[method] sprintf("%s %s\n", cpu, err)
    method = ""; err = ""; cpu = ""
  }
  /"name":/ {
    flush()
    name = $0; sub(/.*"name": *"/, "", name); sub(/".*/, "", name)
    if (name ~ /^BM_Race_Tcpfinger\/0\//) method = "rk45"
    else if (name ~ /^BM_Race_Tcpfinger\/1\//) method = "bdf"
    else if (name ~ /^BM_Race_Tcpfinger\/2\//) method = "rosenbrock"
    else if (name ~ /^BM_Race_Mujoco\/[0-9]+\//) method = "MuJoCo RK4"
  }
  /"max_dq_err":/ { err = $2; sub(/,$/, "", err) }
  /"cpu_s":/ { cpu = $2; sub(/,$/, "", cpu) }
  END {
    flush()
    n = split("rk45,bdf,rosenbrock,MuJoCo RK4", order, ",")
    for (k = 1; k <= n; ++k) printf "# %s\n%s\n\n", order[k], rows[order[k]]
  }' "$json" > "$dat"
mkdir -p docs/images
gnuplot <<EOF
set terminal pngcairo size 900,600 font ",11"
set output "docs/images/work_precision.png"
set title "500 s heating/cooling race of the reference finger (bench\\\\_mujoco\\\\_race)"
set xlabel "CPU time, s"
set ylabel "max |q - q_{ref}| over 50,001 samples, rad"
set logscale xy
set format y "10^{%L}"
set format x "10^{%L}"
set grid
set key top right box opaque
set yrange [1e-13:1e-1]
set arrow from graph 0, first 1e-6 to graph 1, first 1e-6 nohead dt 2 lc rgb "gray40"
set label "1e-6 rad (the race's accuracy)" at graph 0.02, first 1.6e-6 tc rgb "gray40"
plot "$dat" index 0 using 1:2 with linespoints pt 7 title "rk45 (rtol 1e-4 .. 1e-10)", \
     "" index 1 using 1:2 with linespoints pt 5 title "bdf (rtol 1e-3 .. 1e-10)", \
     "" index 2 using 1:2 with linespoints pt 9 lw 2 title "rosenbrock (rtol 1e-2 .. 1e-10)", \
     "" index 3 using 1:2 with linespoints pt 13 title "MuJoCo 2.2.2 RK4 (h 0.77 .. 0.2 ms)"
EOF
echo "wrote docs/images/work_precision.png from $dat" >&2
