#!/usr/bin/env bash
# LoRA rank study (paper §V-C, Table III): trains LoRA at each rank and seed, evaluates all of them on
# the identical static and flutter sets, and writes Table III with the Lipschitz bounds.
#
#   tools/rank_sweep.sh [--seeds K] [--episodes E] [--out DIR] [--set k=v]... RANKS...
#   tools/rank_sweep.sh ... --task I RANKS...     # only training job I (0-based; rank-major, seed-minor)
#   tools/rank_sweep.sh ... --collect RANKS...    # only evaluation + report (after all tasks ran)
#   tools/rank_sweep.sh ... --list RANKS...       # print the jobs and their count
#
# Each training job is an independent process, so a scheduler can spread them: see
# tools/rank_sweep.slurm for a SLURM array that runs one job per array task and a dependent collect.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${HYPERRL:-$root/build/src/cli/hyperrl}
seeds=1 episodes=1000 out=sweep task="" mode=all base=$root/experiments/lora16.yaml
sets=() ranks=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --base) base=$2; shift 2 ;;
    --task) task=$2; mode=task; shift 2 ;;
    --collect) mode=collect; shift ;;
    --list) mode=list; shift ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    -*) echo "rank_sweep: unknown option $1" >&2; exit 2 ;;
    *) [[ "$1" =~ ^[0-9]+$ ]] || { echo "rank_sweep: rank must be a positive integer, got '$1'" >&2; exit 2; }
       ranks+=("$1"); shift ;;
  esac
done
[ ${#ranks[@]} -gt 0 ] || { echo "rank_sweep: give at least one rank (e.g. 8 16 32 64)" >&2; exit 2; }
[ -x "$bin" ] || { echo "rank_sweep: $bin not found; build first (cmake --build build)" >&2; exit 2; }

jobs=()
for r in "${ranks[@]}"; do for s in $(seq 1 "$seeds"); do jobs+=("$r:$s"); done; done

train_job() {
  local r=${1%:*} s=${1#*:}
  "$bin" train "$base" --set model.kind=lora --set model.lora_rank="$r" --set run.seed="$s" \
    --set run.name="lora${r}_s${s}" --set run.out_dir="$out/runs" "${sets[@]}"
}

case $mode in
  list) for i in "${!jobs[@]}"; do echo "$i ${jobs[$i]}"; done; echo "${#jobs[@]} jobs"; exit 0 ;;
  task) [ "$task" -ge 0 ] && [ "$task" -lt ${#jobs[@]} ] || { echo "rank_sweep: --task out of range" >&2; exit 2; }
        train_job "${jobs[$task]}"; exit 0 ;;
  all) for j in "${jobs[@]}"; do train_job "$j"; done ;;
esac

runs=()
for j in "${jobs[@]}"; do runs+=("$out/runs/lora${j%:*}_s${j#*:}"); done
"$bin" eval "${runs[@]}" --protocol static,flutter --episodes "$episodes" --out "$out/eval"
"$bin" report "${runs[@]}" --eval "$out/eval" --out "$out/report"
echo "rank_sweep: Table III in $out/report/table3.md"
