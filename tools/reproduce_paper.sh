#!/usr/bin/env bash
# Trains the nine paper variants (or --variants a,b,...), evaluates them on the identical
# 1000-episode static and flutter sets (or --protocols ...), writes Tables I–IV and the figures.
#   tools/reproduce_paper.sh [--seeds K] [--episodes E] [--jobs J] [--out DIR] [--set k=v]...
#                            [--variants mlp,film_hc] [--protocols static,flutter,nominal]
#                            [--validation V] [--env FILE] [--eval-only]
# Besides the reported sets it flies a validation set apart from them (V episodes per protocol of
# seed 1, default 500; 0: none) for the paper's best-run-per-variant selection, the failures with λ
# shown as nominal, and ‖∂a/∂λ‖ on 200 episodes; `hyperrl report` then decides each claim
# (docs/statistics.md). Study v2 is `--seeds 5 --jobs 2 --protocols static,flutter,nominal`.
# Every --set goes to training; the env.* ones also go to the evaluation (through
# configs/env/default.yaml), so an A/B row is evaluated in the environment it was trained in.
# --eval-only stops after the reported sets (no validation, λ-hidden, sensitivity or report).
# --env FILE (e.g. a failure-severity level, configs/env/severity/) does the same for every key of
# the file's env: section: each goes to training as a --set and the file to every evaluation.
# --jobs J trains J runs at once, each with one env worker (run.threads=1; results are identical at
# any thread count). On 2 cores --jobs 2 is ~1.6x faster: PPO's update is single-threaded.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${HYPERRL:-$root/build/src/cli/hyperrl}
seeds=1 episodes=1000 jobs=1 out=reproduction protocols=static,flutter validation=500
variants=(mlp film film_hc lora8 lora16 lora16_hc lora32 lora48 lora64)
sets=() env_sets=() env_file='' eval_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --set) sets+=(--set "$2"); [[ "$2" == env.* ]] && env_sets+=(--set "$2"); shift 2 ;;
    --variants) IFS=, read -r -a variants <<<"$2"; shift 2 ;;
    --protocols) protocols=$2; shift 2 ;;
    --validation) validation=$2; shift 2 ;;
    --env) env_file=$2; shift 2 ;;
    --eval-only) eval_only=1; shift ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "reproduce_paper: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "reproduce_paper: --jobs must be a positive integer, got '$jobs'" >&2; exit 2; }
mkdir -p "$out"
[ -x "$bin" ] || { echo "reproduce_paper: $bin not found; build first" >&2; exit 2; }
[ "$jobs" -gt 1 ] && sets=(--set run.threads=1 "${sets[@]}")
if [ -n "$env_file" ]; then  # the file's keys first, so a --set given here still wins
  kvs=$(/usr/bin/python3 "$root/tools/env_sets.py" "$env_file") || exit 2
  file_sets=()
  while IFS= read -r kv; do [ -n "$kv" ] && file_sets+=(--set "$kv"); done <<<"$kvs"
  sets=("${file_sets[@]}" "${sets[@]}")
fi
mkdir -p "$out/runs"
runs=() pids=() failed=0
trap 'kill $(jobs -rp) 2>/dev/null; exit 130' INT TERM  # stop the runs and the loop
for v in "${variants[@]}"; do
  for s in $(seq 1 "$seeds"); do
    name="${v}_s${s}"
    runs+=("$out/runs/$name")
    if [ -f "$out/runs/$name/policy.weights" ]; then echo "reproduce_paper: $name done, skipping"; continue; fi
    while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
    "$bin" train "$root/experiments/$v.yaml" --set run.seed="$s" --set run.name="$name" \
      --set run.out_dir="$out/runs" "${sets[@]}" >"$out/runs/$name.log" 2>&1 &
    pids+=($!)
    echo "reproduce_paper: training $name (log $out/runs/$name.log)"
  done
done
for p in "${pids[@]}"; do wait "$p" || failed=1; done  # every run's status, even one that ended early
[ "$failed" -eq 0 ] || { echo "reproduce_paper: a training run failed; see $out/runs/*.log" >&2; exit 1; }
env_args=()
[ ${#env_sets[@]} -gt 0 ] && env_args=(--env "$root/configs/env/default.yaml" "${env_sets[@]}")
[ -n "$env_file" ] && env_args=(--env "$env_file" "${env_sets[@]}")
# the reported sets are flown again only when a run was trained now (delete $out/eval to redo)
if [ ${#pids[@]} -gt 0 ] || [ ! -f "$out/eval/episodes.csv" ]; then
  "$bin" eval "${runs[@]}" --protocol "$protocols" --episodes "$episodes" --out "$out/eval" "${env_args[@]}"
else
  echo "reproduce_paper: every run trained and $out/eval there, not flown again"
fi
[ "$eval_only" -eq 1 ] && { echo "reproduce_paper: reported sets in $out/eval"; exit 0; }
report_args=()
if [ "$validation" -gt 0 ]; then
  "$bin" eval "${runs[@]}" --protocol static,flutter --episodes "$validation" --seed 1 --no-traces \
    --out "$out/validation" "${env_args[@]}"
  report_args+=(--validation "$out/validation")
fi
"$bin" eval "${runs[@]}" --protocol static,flutter --episodes "$episodes" --no-traces \
  --lambda nominal --out "$out/eval_lambda0" "${env_args[@]}"
"$bin" eval "${runs[@]}" --protocol static,flutter --episodes 200 --no-traces \
  --lambda-sensitivity --out "$out/sensitivity" "${env_args[@]}"
"$bin" report "${runs[@]}" --eval "$out/eval" --eval-nominal-lambda "$out/eval_lambda0" \
  "${report_args[@]}" --out "$out/report"
/usr/bin/python3 "$root/tools/plot_fig2.py" "$out/report/maxpe_by_deflection.csv" "$out/report/fig2_maxpe.png"
echo "reproduce_paper: tables in $out/report, figures beside them"
