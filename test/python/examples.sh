#!/usr/bin/env bash
# The two Python examples as the README runs them (docs/python.md):
#  - eval_torchscript.py flies models/film_hc.pt on 200 static episodes through the module; its
#    Table I rows must equal `hyperrl eval` of the same file on the same set (1e-6 m);
#  - ppo_cleanrl_style.py trains 200 k steps in plain PyTorch; the mean return of its last fifth of
#    iterations must beat its first fifth by 1.2x.
# usage: examples.sh PYTHON BUILD_PYTHON_DIR HYPERRL_BINARY SOURCE_DIR
set -euo pipefail
PY=$1
export PYTHONPATH=$2
BIN=$3
cd "$4"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$BIN" eval models/film_hc.pt --module-forward --protocol static --episodes 200 --rows 200 --no-traces --out "$T/ev" > "$T/eval.log"
"$PY" examples/python/eval_torchscript.py --model models/film_hc.pt --protocol static \
  --episodes 200 --rows 200 --compare "$T/ev/table1.csv"
"$PY" examples/python/ppo_cleanrl_style.py --total-timesteps 200000 --check | tail -4
