#!/usr/bin/env bash
# The speed table of docs/build_and_speed.md in one run: each figure measured ROUNDS times,
# interleaved, the median printed. With --base, the same figures of a second binary (the one
# before a change) are measured in the same rounds, interleaved with this one's, and their ratio
# printed. Numbers, not tests: run it on a quiet machine.
#   tools/speed_table.sh [--rounds K] [--bin PATH] [--base PATH] [--sb3 PYTHONPATH]
# Rows: end-to-end training env-steps/s (`bench train`, FiLM + HC at 5 and 10 epochs, LoRA 64 at
# 5), Pendulum in RLtools' configuration (the training loop of `bench ppo --pendulum`, and
# `hyperrl train` as a whole process: start-up, training, export), `bench env` and `bench sim`
# (N = 4096, 2 threads), the process start (`hyperrl --version`), and the nine shipped policies on
# the three 1000-episode reported sets (`hyperrl eval`). Each binary runs with its own defaults
# (the update's threads among them). With --sb3 (SB3's and Gymnasium's source trees, ':'-joined),
# Stable-Baselines3 trains the same Pendulum once (tools/sb3_pendulum.py; it takes ~20 s).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=3
bin=./build/src/cli/hyperrl
base=""
sb3=""
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --base) base=$2; shift 2 ;;
    --sb3) sb3=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "speed_table: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "speed_table: --rounds must be a positive integer" >&2; exit 2; }
for b in "$bin" $base; do
  [ -x "$b" ] || { echo "speed_table: no hyperrl binary at $b (build first, or --bin/--base)" >&2; exit 2; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
V="mlp film film_hc lora8 lora16 lora16_hc lora32 lora48 lora64"
# RLtools' Pendulum: 4 envs x 1024 steps, 300 k steps, batch 256, 2 epochs, lr 1e-3, γ 0.9
PENDULUM=(--set ppo.n_epochs=2 --set ppo.eval_every=0 --set ppo.checkpoint_every=0)

# one figure per row and round, appended to $tmp/<tag>/<row>
measure() {  # TAG BIN
  local tag=$1 b=$2 d="$tmp/$1"
  mkdir -p "$d"
  train() {  # ROW EXPERIMENT [--set ...]: the end-to-end env-steps/s bench train prints
    local row=$1 exp=$2
    shift 2
    "$b" bench train "experiments/$exp.yaml" --iterations 5 --warmup 1 "$@" 2>/dev/null |
      grep -oE '[0-9.]+ k? ?env-steps/s' | head -1 >> "$d/$row"
  }
  seconds() {  # ROW CMD...: wall seconds of CMD
    local row=$1
    shift
    local t0 t1
    t0=$(date +%s.%N)
    "$@" > /dev/null 2>&1
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc -l >> "$d/$row"
  }
  train film_hc_5 film_hc
  train film_hc_10 film_hc --set ppo.n_epochs=10
  train lora64_5 lora64
  # the fused learner's loop; the last line is the most threads the binary offers
  "$b" bench ppo --pendulum --arch mlp --batch 256 --reps 1 --update fused 2>/dev/null |
    grep '^pendulum' | tail -1 | grep -oE 'in [0-9.]+ s' | grep -oE '[0-9.]+' >> "$d/pendulum_loop"
  rm -rf "$d/run"
  seconds pendulum_process "$b" train experiments/pendulum.yaml "${PENDULUM[@]}" --set run.out_dir="$d/run"
  "$b" bench env --envs 4096 --threads 2 2>/dev/null | grep -oE '[0-9.]+ ?[kM]? env-steps/s' | head -1 >> "$d/env"
  "$b" bench sim --envs 4096 --threads 2 2>/dev/null | grep 'aircraft-steps/s (median)' |
    awk '{printf "%.1f M aircraft-steps/s\n", $3 / 1e6}' >> "$d/sim"
  seconds start "$b" --version
  seconds eval9 "$b" eval $(for v in $V; do echo "models/$v.pt"; done) \
    --protocol static,flutter,nominal --episodes 1000 --no-traces --out "$d/eval"
}
for ((k = 1; k <= rounds; k++)); do
  echo "speed_table: round $k of $rounds" >&2
  measure now "$bin"
  [ -n "$base" ] && measure base "$base"
done

sb3_row=""
if [ -n "$sb3" ]; then
  echo "speed_table: Stable-Baselines3's Pendulum (once)" >&2
  t0=$(date +%s.%N)
  PYTHONPATH="$sb3" /usr/bin/python3 tools/sb3_pendulum.py > "$tmp/sb3" 2>&1 ||
    { echo "speed_table: tools/sb3_pendulum.py failed: $(tail -2 "$tmp/sb3")" >&2; exit 1; }
  t1=$(date +%s.%N)
  sb3_row=$(printf "Stable-Baselines3 on the same Pendulum, whole process (once): %.2f s (%s)" \
    "$(echo "$t1 - $t0" | bc -l)" "$(grep -o 'mean return .*' "$tmp/sb3")")
fi

median() {  # FILE: the median line's first number and whatever unit followed it
  sort -g "$1" | awk '{a[NR] = $0} END {print a[int((NR + 1) / 2)]}'
}
value() {  # FILE: the median as a plain number (k and M expanded)
  median "$1" | awk '{v = $1; if ($2 == "k") v *= 1e3; if ($2 == "M") v *= 1e6; print v}'
}
rows=(film_hc_5 film_hc_10 lora64_5 pendulum_loop pendulum_process env sim start eval9)
declare -A what=(
  [film_hc_5]="FiLM + HC, 5 epochs, end to end (bench train)"
  [film_hc_10]="FiLM + HC, 10 epochs"
  [lora64_5]="LoRA64, 5 epochs"
  [pendulum_loop]="Pendulum (RLtools' config), training loop (bench ppo --pendulum), s"
  [pendulum_process]="Pendulum (RLtools' config), whole process (train), s"
  [env]="bench env, N = 4096, 2 threads"
  [sim]="bench sim, N = 4096, 2 threads"
  [start]="process start (hyperrl --version), s"
  [eval9]="nine policies x static, flutter, nominal x 1000 episodes, s"
)
fmt() {  # ROW FILE
  case "$1" in
    pendulum_*|start) printf '%.2f' "$(median "$2")" ;;
    eval9) printf '%.1f' "$(median "$2")" ;;
    *) median "$2" ;;
  esac
}
if [ -z "$base" ]; then
  echo "| what | median of $rounds |"
  echo "|---|---:|"
  for r in "${rows[@]}"; do echo "| ${what[$r]} | $(fmt "$r" "$tmp/now/$r") |"; done
else
  echo "| what | before ($base) | after ($bin) | after / before |"
  echo "|---|---:|---:|---:|"
  for r in "${rows[@]}"; do
    ratio=$(echo "$(value "$tmp/now/$r") / $(value "$tmp/base/$r")" | bc -l)
    printf '| %s | %s | %s | %.2f |\n' "${what[$r]}" "$(fmt "$r" "$tmp/base/$r")" \
      "$(fmt "$r" "$tmp/now/$r")" "$ratio"
  done
fi
if [ -n "$sb3_row" ]; then echo; echo "$sb3_row"; fi
