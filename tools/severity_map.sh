#!/usr/bin/env bash
# The failure-severity map (docs/model.md §5, RESULTS "Does conditioning on λ matter, and when?"):
# the MLP, FiLM + HC and LoRA 64 trained and flown at each level of configs/env/severity/, then
# the map's table and figure (tools/severity_map.py) and a held-out check at the hardest level.
#   tools/severity_map.sh [--seeds K] [--jobs J] [--episodes E] [--levels 0,1,2,3] [--out DIR]
# Resumable: tools/reproduce_paper.sh skips runs already trained. Level 0 is the shipped
# configuration; its runs may be the paper study's (`--level0 DIR`: a tools/reproduce_paper.sh
# --out folder with these variants' runs and eval/ at level 0), else they are trained here.
# Out of distribution, beside the reported static and flutter sets: each level's flutter with its
# hold times halved (`fast_flutter`, 1000 episodes, faster jumps than any run trained or was
# selected on; each level's runs at their own level) and the static episodes whose λ̄ is not in
# Λ_train (`static_interp`, a subset of the reported static set).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${HYPERRL:-$root/build/src/cli/hyperrl}
out=severity_map seeds=5 jobs=2 episodes=1000 levels=0,1,2,3 level0=''
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --levels) levels=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --level0) level0=$2; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "severity_map: unknown option $1" >&2; exit 2 ;;
  esac
done
variants=mlp,film_hc,lora64
mkdir -p "$out"
map_args=()
IFS=, read -r -a lv <<<"$levels"
for L in "${lv[@]}"; do
  file=$root/configs/env/severity/level$L.yaml
  [ -f "$file" ] || { echo "severity_map: no level $L ($file)" >&2; exit 2; }
  if [ "$L" = 0 ] && [ -n "$level0" ]; then
    dir=$level0
  else
    "$root/tools/reproduce_paper.sh" --variants "$variants" --seeds "$seeds" --jobs "$jobs" \
      --episodes "$episodes" --protocols static,flutter,nominal --env "$file" --eval-only \
      --out "$out/level$L"
    dir=$out/level$L
  fi
  map_args+=(--level "$L=$dir/eval/episodes.csv")
  # the fast flutter: the level's own hold times, halved
  ood=$out/level${L}_fast_flutter
  if [ ! -f "$ood/episodes.csv" ]; then
    holds=$("$bin" config "$file" | awk '$1 == "hold_min_s:" || $1 == "hold_max_s:" {print $2}')
    read -r hmin hmax <<<"$(echo $holds)"
    runs=()
    for v in ${variants//,/ }; do for s in $(seq 1 "$seeds"); do runs+=("$dir/runs/${v}_s$s"); done; done
    "$bin" eval "${runs[@]}" --env "$file" --protocol flutter --episodes "$episodes" --no-traces \
      --set "env.scenario.flutter.hold_min_s=$(awk -v h="$hmin" 'BEGIN {print h / 2}')" \
      --set "env.scenario.flutter.hold_max_s=$(awk -v h="$hmax" 'BEGIN {print h / 2}')" \
      --out "$ood" > "$ood.log" 2>&1
  fi
  map_args+=(--level "$L=$ood/episodes.csv:fast_flutter")
done
/usr/bin/python3 "$root/tools/severity_map.py" "${map_args[@]}" --seeds "$(seq -s, 1 "$seeds")" \
  --protocols static,flutter,nominal,fast_flutter,static_interp \
  --csv "$out/map.csv" --figure "$out/map.png" > "$out/map.md"
# held-out: the hardest level's runs on an episode seed no training, selection or report used
hard=${lv[-1]}
runs=()
for v in ${variants//,/ }; do for s in $(seq 1 "$seeds"); do runs+=("$out/level$hard/runs/${v}_s$s"); done; done
"$bin" eval "${runs[@]}" --env "$root/configs/env/severity/level$hard.yaml" --seed 424242 \
  --protocol static,flutter --episodes "$episodes" --no-traces --out "$out/level${hard}_heldout"
/usr/bin/python3 "$root/tools/severity_map.py" --level "$hard=$out/level${hard}_heldout/episodes.csv" \
  --protocols static,flutter --seeds "$(seq -s, 1 "$seeds")" > "$out/heldout.md"
echo "severity_map: $out/map.md, $out/map.png, $out/heldout.md"
