#!/usr/bin/env bash
# The speed table of docs/build_and_speed.md in one run: each figure measured ROUNDS times,
# interleaved, the median printed, so that a before/after pair is two runs of this script on the
# same (quiet) machine. Numbers, not tests.
#   tools/speed_table.sh [--rounds K] [--bin PATH]
# Rows: end-to-end training env-steps/s (`bench train`, FiLM + HC at 5 and 10 epochs, LoRA 64 at
# 5), `bench env` and `bench sim` (N = 4096, 2 threads), the process start (`hyperrl --version`),
# and the nine shipped policies on the three 1000-episode reported sets (`hyperrl eval`).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=3
bin=./build/src/cli/hyperrl
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "speed_table: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "speed_table: --rounds must be a positive integer" >&2; exit 2; }
[ -x "$bin" ] || { echo "speed_table: no hyperrl binary at $bin (build first, or --bin)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
V="mlp film film_hc lora8 lora16 lora16_hc lora32 lora48 lora64"

# one figure per row and round, appended to $tmp/<row>
train() {  # ROW EXPERIMENT [--set ...]: the end-to-end env-steps/s bench train prints
  local row=$1 exp=$2
  shift 2
  "$bin" bench train "experiments/$exp.yaml" --iterations 5 --warmup 1 "$@" 2>/dev/null |
    grep -oE '[0-9.]+ k? ?env-steps/s' | head -1 >> "$tmp/$row"
}
seconds() {  # ROW CMD...: wall seconds of CMD
  local row=$1
  shift
  local t0 t1
  t0=$(date +%s.%N)
  "$@" > /dev/null 2>&1
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc -l >> "$tmp/$row"
}
for ((k = 1; k <= rounds; k++)); do
  echo "speed_table: round $k of $rounds" >&2
  train film_hc_5 film_hc
  train film_hc_10 film_hc --set ppo.n_epochs=10
  train lora64_5 lora64
  "$bin" bench env --envs 4096 --threads 2 2>/dev/null | grep -oE '[0-9.]+ ?[kM]? env-steps/s' | head -1 >> "$tmp/env"
  "$bin" bench sim --envs 4096 --threads 2 2>/dev/null | grep 'aircraft-steps/s (median)' |
    awk '{printf "%.1f M aircraft-steps/s\n", $3 / 1e6}' >> "$tmp/sim"
  seconds start "$bin" --version
  seconds eval9 "$bin" eval $(for v in $V; do echo "models/$v.pt"; done) \
    --protocol static,flutter,nominal --episodes 1000 --no-traces --out "$tmp/eval"
done

median() {  # FILE: the median line's first number, with whatever unit followed it
  sort -g "$1" | awk '{a[NR] = $0} END {print a[int((NR + 1) / 2)]}'
}
echo "| what | median of $rounds |"
echo "|---|---:|"
echo "| FiLM + HC, 5 epochs, end to end (bench train) | $(median "$tmp/film_hc_5") |"
echo "| FiLM + HC, 10 epochs | $(median "$tmp/film_hc_10") |"
echo "| LoRA64, 5 epochs | $(median "$tmp/lora64_5") |"
echo "| bench env, N = 4096, 2 threads | $(median "$tmp/env") |"
echo "| bench sim, N = 4096, 2 threads | $(median "$tmp/sim") |"
printf '| process start (hyperrl --version) | %.2f s |\n' "$(median "$tmp/start")"
printf '| nine policies x static, flutter, nominal x 1000 episodes | %.1f s |\n' "$(median "$tmp/eval9")"
