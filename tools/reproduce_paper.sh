#!/usr/bin/env bash
# Trains all nine paper variants, evaluates them on the identical 1000-episode static and flutter
# sets, writes Tables I–IV and the figures.
#   tools/reproduce_paper.sh [--seeds K] [--episodes E] [--out DIR] [--set k=v]...
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${HYPERRL:-$root/build/src/cli/hyperrl}
seeds=1 episodes=1000 out=reproduction
sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,4p' "$0"; exit 0 ;;
    *) echo "reproduce_paper: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -x "$bin" ] || { echo "reproduce_paper: $bin not found; build first" >&2; exit 2; }
variants=(mlp film film_hc lora8 lora16 lora16_hc lora32 lora48 lora64)
runs=()
for v in "${variants[@]}"; do
  for s in $(seq 1 "$seeds"); do
    name="${v}_s${s}"
    if [ -f "$out/runs/$name/policy.weights" ]; then echo "reproduce_paper: $name done, skipping"; else
      "$bin" train "$root/experiments/$v.yaml" --set run.seed="$s" --set run.name="$name" \
        --set run.out_dir="$out/runs" "${sets[@]}"
    fi
    runs+=("$out/runs/$name")
  done
done
"$bin" eval "${runs[@]}" --protocol static,flutter --episodes "$episodes" --out "$out/eval"
"$bin" report "${runs[@]}" --eval "$out/eval" --out "$out/report"
/usr/bin/python3 "$root/tools/plot_fig2.py" "$out/eval/maxpe_by_deflection.csv" "$out/report/fig2_maxpe.png"
echo "reproduce_paper: tables in $out/report, figures beside them"
