#!/usr/bin/env bash
# The harder-failure sensitivity study (docs/assumptions.md, "The harder-failure airframe"; not a fidelity claim):
# MLP, FiLM + HC and LoRA 64 trained and evaluated on the airframe of configs/env/hard_rudder.yaml
# (tools/reproduce_paper.sh with its aircraft_set), then an out-of-distribution flutter set whose
# centres reach |λ̄| = 0.75 (training sees |λ| ≤ 0.5).
#   tools/hard_failure.sh [--seeds K] [--jobs J] [--episodes E] [--out DIR] [--set k=v]...
# (--set goes to training, as tools/reproduce_paper.sh takes it)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${HYPERRL:-$root/build/src/cli/hyperrl}
out=hard_failure seeds=3 jobs=2 episodes=1000 sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "hard_failure: unknown option $1" >&2; exit 2 ;;
  esac
done
# the airframe's one home is the env file: its aircraft_set goes to training and evaluation
airframe=$(/usr/bin/python3 -c 'import sys, yaml
print("[" + ", ".join(yaml.safe_load(open(sys.argv[1]))["env"]["aircraft_set"]) + "]")' \
  "$root/configs/env/hard_rudder.yaml")
"$root/tools/reproduce_paper.sh" --variants mlp,film_hc,lora64 --seeds "$seeds" --jobs "$jobs" \
  --episodes "$episodes" --protocols static,flutter,nominal --out "$out" \
  --set "env.aircraft_set=$airframe" "${sets[@]}"
runs=()
for v in mlp film_hc lora64; do for s in $(seq 1 "$seeds"); do runs+=("$out/runs/${v}_s$s"); done; done
"$bin" eval "${runs[@]}" --env "$root/configs/env/hard_rudder.yaml" \
  --set "env.scenario.lambda_eval=[-0.75, -0.625, -0.5, -0.375, -0.25, -0.125, 0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75]" \
  --protocol flutter --episodes "$episodes" --no-traces --out "$out/eval_ood"
"$bin" report "${runs[@]}" --eval "$out/eval_ood" --out "$out/report_ood"
echo "hard_failure: $out/report (in-distribution sets), $out/report_ood (flutter |λ̄| ≤ 0.75)"
