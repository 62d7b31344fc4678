#!/usr/bin/env bash
# Defaults in one home, one option set for the environment, a readable console:
# configs/env/default.yaml is the binary's `config --defaults env`; every experiment file resolves;
# the experimental switches' former keys still read (old run files) and refuse a second value;
# eval/fly/simulate/turbulence/bench env take --env/--set/--seed alike, --set without --env too;
# a short training on a non-terminal prints a few lines and a summary; `info` sizes a fresh policy
# by the experiment's task.
set -u
source "$(dirname "$0")/common.sh"
cd "$src"
check() {  # check NAME CONDITION-EXIT-CODE MESSAGE
  n=$((n + 1))
  if [ "$2" -ne 0 ]; then echo "FAIL $1: $3"; fail=$((fail + 1)); fi
}

"$bin" config --defaults env > "$tmp/default.yaml" 2> "$tmp/err"
diff -u configs/env/default.yaml "$tmp/default.yaml" > "$tmp/diff"
check defaults_file $? "configs/env/default.yaml differs from 'hyperrl config --defaults env' (regenerate it): $(head -20 "$tmp/diff")"

# the file, read back, is the defaults (and the defaults printed as an experiment agree)
"$bin" config --defaults experiment > "$tmp/exp.yaml" 2> "$tmp/err"
check defaults_experiment $? "config --defaults experiment failed: $(cat "$tmp/err")"
for f in experiments/*.yaml; do
  "$bin" config "$f" > /dev/null 2> "$tmp/err"
  check "resolve_$(basename "$f")" $? "$f does not resolve: $(cat "$tmp/err")"
done

# an experimental switch under its former name is read into its new home
out=$("$bin" config experiments/mlp.yaml --set env.virtual_vehicle.roll_in_s=1.5 2> "$tmp/err")
grep -A4 '^  experimental:' <<<"$out" | grep -A3 'virtual_vehicle:' | grep -q 'roll_in_s: 1.5'
check moved_alias $? "env.virtual_vehicle.roll_in_s did not reach env.experimental.virtual_vehicle.roll_in_s: $(cat "$tmp/err")"
! grep -A12 '^  virtual_vehicle:' <<<"$out" | grep -q roll_in_s
check moved_written_once $? "the resolved config still writes env.virtual_vehicle.roll_in_s"
"$bin" config experiments/mlp.yaml --set env.envelope.alpha_limit_rad=0.1 \
  --set env.experimental.envelope.alpha_limit_rad=0.2 > /dev/null 2> "$tmp/err"
[ $? -ne 0 ] && grep -q 'also set as env.envelope' "$tmp/err"
check moved_twice $? "a switch set under both names was not refused: $(cat "$tmp/err")"

# --set without --env applies to the defaults; the same three options on every env subcommand
"$bin" eval models/mlp.pt --protocol static --episodes 3 --set env.wind.enabled=false --seed 5 \
  --no-traces --out "$tmp/eval" > "$tmp/out" 2> "$tmp/err"
check eval_set_without_env $? "eval --set without --env failed: $(cat "$tmp/err")"
"$bin" fly models/mlp.pt --scenario nominal --episode 1 --seed 5 --set env.wind.enabled=false \
  > "$tmp/out" 2> "$tmp/err"
check fly_options $? "fly --seed/--set failed: $(cat "$tmp/err")"
"$bin" simulate --scenario nominal --episode 1 --seed 5 --env configs/env/default.yaml \
  --set env.noise.enabled=false --trace "$tmp/sim.csv" > "$tmp/out" 2> "$tmp/err"
check simulate_options $? "simulate --env/--set/--seed failed: $(cat "$tmp/err")"
"$bin" turbulence --seconds 1 --seed 3 --env configs/env/default.yaml --set env.dryden.w20_kt=10 \
  --out "$tmp/g.csv" > "$tmp/out" 2> "$tmp/err"
check turbulence_options $? "turbulence --env/--set/--seed failed: $(cat "$tmp/err")"
"$bin" bench env --envs 8 --steps 5 --warmup 1 --seed 2 --set env.noise.enabled=false \
  > "$tmp/out" 2> "$tmp/err"
check bench_env_options $? "bench env --seed/--set failed: $(cat "$tmp/err")"

# the console of a short training on a non-terminal: a few lines, then the summary
"$bin" train experiments/quick.yaml --set ppo.total_timesteps=8192 --set ppo.eval_every=1 \
  --set eval.episodes=2 --set run.out_dir="$tmp/runs" > "$tmp/train.log" 2>&1
check train_runs $? "the short training failed: $(tail -5 "$tmp/train.log")"
lines=$(wc -l < "$tmp/train.log")
[ "$lines" -lt 20 ]
check train_quiet $? "a 2-iteration training printed $lines lines"
grep -q 'best validation: MaxPE [0-9.e+]* m at' "$tmp/train.log" && grep -q 'done: ' "$tmp/train.log"
check train_summary $? "no summary at the end: $(tail -5 "$tmp/train.log")"
! grep -qE 'MPE [0-9]+\.[0-9]{4,}' "$tmp/train.log"
check train_digits $? "the console prints path errors to more than 3 significant digits"

# Pendulum's 64-64 MLP: actor and critic (3·64 + 64) + (64·64 + 64) + (64 + 1) each, log σ 1
"$bin" info experiments/pendulum.yaml > "$tmp/info" 2> "$tmp/err"
grep -q 'parameters  *8,963 ours' "$tmp/info"
check info_pendulum $? "info sizes Pendulum's policy by another task: $(cat "$tmp/info" "$tmp/err")"
finish
