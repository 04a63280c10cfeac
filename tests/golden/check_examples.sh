#!/usr/bin/env bash
# Every bundled example, run by the CLI, against the SHA-256 of its outputs recorded in
# examples.sha256: the CSV of `simulate` for every example config, its run record (comment
# lines, which hold the command line and paths, left out), and the outputs of the sweep,
# sensitivity (one at a time and sobol), fit and tune examples. A refactor must leave every
# one bit-identical; a change that means to change results updates examples.sha256 (and
# numbers/) in the same commit and says why.
# Bit-identity is the pass criterion; for an output that is not, golden_diff.py compares it with
# the reference numbers in numbers/ (per column a hash, min, max and mean, every row's short
# hash, 41 stored rows; TOML outputs whole) and prints which columns and rows moved and by how
# much. --write rewrites examples.sha256 and numbers/ together.
#   check_examples.sh TCPFINGER_CLI SOURCE_DIR [--write]
set -euo pipefail
cli=$(realpath "$1") src=$(realpath "$2") mode=${3:-check}
ex="$src/examples"
sums="$src/tests/golden/examples.sha256"
refs="$src/tests/golden/numbers"
diff_tool="$src/tests/golden/golden_diff.py"
work=$(mktemp -d "${TMPDIR:-/tmp}/tcpfinger_golden.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work"
strip() { grep -v '^#' "$1" > "$1.body"; mv "$1.body" "$1"; }
for f in "$ex"/*.toml "$ex"/fit/*.toml; do
  n=$(basename "$f" .toml)
  "$cli" simulate "$f" -o "sim_$n.csv" 2>/dev/null
  strip "sim_$n.config.toml"
done
"$cli" sweep "$ex/sweep.toml" -o sweep.csv >/dev/null
"$cli" sensitivity "$ex/sensitivity.toml" -o sensitivity.csv >/dev/null
"$cli" sensitivity "$ex/sensitivity_sobol.toml" -o sensitivity_sobol.csv >/dev/null
"$cli" fit "$ex/fit/fit_power.toml" -o fitted.toml --residuals residuals.csv >/dev/null
strip fitted.toml
"$cli" tune "$ex/control_tune.toml" -o tuned.toml >/dev/null
strip tuned.toml
if [ "$mode" = --write ]; then
  sha256sum -- *.csv *.toml | sort -k2 > "$sums"
  rm -rf "$refs"
  python3 "$diff_tool" write "$refs" *.csv *.toml
  echo "wrote $sums and $refs/"
  exit 0
fi
sha256sum -- *.csv *.toml | sort -k2 > actual.sha256
if ! diff "$sums" actual.sha256; then
  echo "FAIL: example outputs differ from tests/golden/examples.sha256 (lines above: < recorded, > now)"
  # what moved, by how much: the outputs whose hash differs or that are new
  moved=$(diff <(sort "$sums") <(sort actual.sha256) | sed -n 's/^> [0-9a-f]*  //p' | sort -u)
  # shellcheck disable=SC2086  # the names are the CLI's own output files, without spaces
  [ -z "$moved" ] || python3 "$diff_tool" compare "$refs" $moved || true
  exit 1
fi
if ! python3 "$diff_tool" check-refs "$refs" "$sums"; then
  echo "FAIL: tests/golden/numbers/ does not hold the reference numbers of examples.sha256's outputs"
  exit 1
fi
echo "all $(wc -l < actual.sha256) example outputs bit-identical"
