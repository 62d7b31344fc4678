#!/usr/bin/env bash
# `hyperrl trim --grid` on the surrogate must print the report's §4.2 table (the CZ-150 surrogate report; test/data/sim/README.md),
# cell for cell, except the solver-specific residual column.
set -u
bin=$1
src=$2
out=$("$bin" trim --aircraft "$src/configs/aircraft/cz150_surrogate.yaml" --grid) || { echo "trim failed"; exit 1; }
strip() { grep '^| [-0-9]' | sed -E 's/\| [^|]* \|$//'; }
if diff <(strip <<<"$out") <(strip < "$src/test/data/sim/cz150_trim_table.md"); then
  echo "1 passed, 0 failed"
else
  echo "0 passed, 1 failed"; exit 1
fi
