#!/bin/sh
# Regenerates the synthetic measurements measured_<P>W.csv from truth.toml with `tcpfinger
# simulate`, keeping t (s), q1..q3 converted to degrees, T (deg C) and P (W), as a lab's data
# logger might write them. Usage: examples/fit/make_data.sh [path/to/tcpfinger]
set -e
here=$(dirname "$0")
tcpfinger=${1:-tcpfinger}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for p in 0.5 1.0 1.5; do
  "$tcpfinger" simulate "$here/truth.toml" --set input.value=$p -o "$tmp/sim.csv"
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; print "t,q1,q2,q3,T,P"; next }
           { d = 180 / 3.14159265358979324
             printf "%s,%.10g,%.10g,%.10g,%.10g,%s\n", $c["t"], $c["q1"] * d, $c["q2"] * d, $c["q3"] * d, $c["T"], $c["P"] }' \
      "$tmp/sim.csv" > "$here/measured_${p}W.csv"
done
