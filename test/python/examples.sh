#!/usr/bin/env bash
# The two Python examples as the README runs them (docs/python.md):
#  - eval_torchscript.py flies models/film_hc.pt on 200 static episodes through the module; its
#    Table I rows must equal `hyperrl eval` of the same file on the same set (1e-6 m);
#  - ppo_cleanrl_style.py trains 200 k steps in plain PyTorch; the mean return of its last fifth of
#    iterations must beat its first fifth by 1.2x;
#  - sb3_ppo.py (where SB3 is importable) trains SB3's PPO 200 k steps, the same check.
# usage: examples.sh PYTHON BUILD_PYTHON_DIR HYPERRL_BINARY SOURCE_DIR
set -euo pipefail
PY=$1
export PYTHONPATH=$2${PYTHONPATH:+:$PYTHONPATH}
BIN=$3
cd "$4"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$BIN" eval models/film_hc.pt --module-forward --protocol static --episodes 200 --rows 200 --no-traces --out "$T/ev" > "$T/eval.log"
"$PY" examples/python/eval_torchscript.py --model models/film_hc.pt --protocol static \
  --episodes 200 --rows 200 --compare "$T/ev/table1.csv"
"$PY" examples/python/ppo_cleanrl_style.py --total-timesteps 200000 --check | tail -4
# Stable-Baselines3's PPO on hyperrl.sb3 with the shipped settings, where SB3 is importable (Debian
# 12 has no package: put its and Gymnasium's sources on PYTHONPATH)
if "$PY" -c "import stable_baselines3" 2>/dev/null; then
  "$PY" examples/python/sb3_ppo.py --total-timesteps 200000 --check | tail -1
else
  echo "examples: sb3_ppo.py skipped (stable_baselines3 is not importable)"
fi
