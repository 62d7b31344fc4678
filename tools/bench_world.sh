#!/usr/bin/env bash
# tools/bench_world.sh [EXPERIMENT] [ROUNDS] [STEPS]: training throughput of one process with 1 and
# with 2 threads (run.threads = run.torch_threads = 2) against a world of 2 ranks x 1 thread over
# loopback (tools/launch_local.sh), in interleaved rounds on this machine; prints env-steps/s per
# run (progress.csv's time/fps of the last iteration), the medians, and each 2-rank run's share of
# its update spent in the gradient all-reduces. docs/distributed.md.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${HYPERRL:-$root/build/src/cli/hyperrl}
exp=${1:-$root/experiments/film_hc.yaml}
rounds=${2:-3}
steps=${3:-327680}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
common=(--set run.out_dir="$out" --set ppo.total_timesteps="$steps" --set ppo.eval_every=0
  --set ppo.checkpoint_every=0)
fps() { tail -1 "$1/progress.csv" | cut -d, -f3; }
declare -A all
for r in $(seq "$rounds"); do
  for cfg in 1x1 1x2 2x1; do
    name=$cfg-$r
    case $cfg in
      1x1) "$bin" train "$exp" "${common[@]}" --set run.name="$name" --set run.threads=1 \
             --set run.torch_threads=1 > "$out/$name.log" 2>&1 ;;
      1x2) "$bin" train "$exp" "${common[@]}" --set run.name="$name" --set run.threads=2 \
             --set run.torch_threads=2 > "$out/$name.log" 2>&1 ;;
      2x1) "$root/tools/launch_local.sh" 2 "$bin" train "$exp" "${common[@]}" --set run.name="$name" \
             --set run.threads=1 --set run.torch_threads=1 > "$out/$name.log" 2>&1 ;;
    esac
    f=$(fps "$out/$name")
    all[$cfg]="${all[$cfg]:-} $f"
    extra=$(grep -o "distributed: .* all-reduces ([0-9.]* %)" "$out/$name.log" | sed 's/distributed: //' || true)
    printf "round %d  %s  %10.0f env-steps/s  %s\n" "$r" "$cfg" "$f" "$extra"
  done
done
for cfg in 1x1 1x2 2x1; do
  med=$(printf "%s\n" ${all[$cfg]} | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}')
  printf "median %s  %10.0f env-steps/s\n" "$cfg" "$med"
done
