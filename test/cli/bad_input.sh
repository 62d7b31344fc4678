#!/usr/bin/env bash
# Bad command-line input gets a clear error and a non-zero exit, never a silent default or a
# pooled result: each case must fail and name the problem.
set -u
source "$(dirname "$0")/common.sh"
# expect_error NAME SUBSTRING CMD...: CMD exits non-zero and its output contains SUBSTRING
expect_error() {
  local name=$1 want=$2
  shift 2
  n=$((n + 1))
  out=$("$@" 2>&1)
  rc=$?
  if [ "$rc" -eq 0 ]; then echo "FAIL $name: exit 0"; fail=$((fail + 1)); return; fi
  if ! grep -qF -- "$want" <<<"$out"; then
    echo "FAIL $name: no '$want' in: $out"; fail=$((fail + 1)); return
  fi
  echo "ok   $name"
}
# kept_on_failure NAME DIR FILE CMD...: CMD fails, DIR/FILE is as it was and no staging folder of
# DIR is left (an output set, docs/hardening.md)
kept_on_failure() {
  local name=$1 dir=$2 file=$3
  shift 3
  local before
  before=$(md5sum "$dir/$file")
  n=$((n + 1))
  if ! "$@" > /dev/null 2>&1 && [ "$(md5sum "$dir/$file")" = "$before" ] &&
    [ -z "$(ls -d "$(dirname "$dir")/.$(basename "$dir").staging."* 2> /dev/null)" ]; then
    echo "ok   $name"
  else
    echo "FAIL $name: $dir/$file changed, or a staging folder was left"; fail=$((fail + 1))
  fi
}
# refused_while_locked NAME WANT DIR CMD...: while another process holds DIR's lock, CMD fails
# naming WANT
refused_while_locked() {
  local name=$1 want=$2 dir=$3
  shift 3
  exec 7> "$(dirname "$dir")/.$(basename "$dir").lock/.lock"
  flock -n 7
  expect_error "$name" "$want" "$@"
  exec 7>&-
}
mlp=$src/models/mlp.weights
ev=("$bin" eval "$mlp" --protocol static --episodes 2 --rows 2 --no-traces --out "$tmp/e")
expect_error "eval --seed -7" "--seed" "${ev[@]}" --seed -7
expect_error "eval --rows 0" "--rows" "${ev[@]}" --rows 0
expect_error "eval --episodes 0" "--episodes" "$bin" eval "$mlp" --episodes 0 --out "$tmp/e"
expect_error "eval --threads 0" "--threads" "${ev[@]}" --threads 0
# two different policies whose labels agree (both files are named policy.*)
mkdir -p "$tmp/a" "$tmp/b"
cp "$src/models/mlp.weights" "$tmp/a/policy.weights"; cp "$src/models/mlp.weights.bin" "$tmp/a/policy.weights.bin"
cp "$src/models/film.weights" "$tmp/b/policy.weights"; cp "$src/models/film.weights.bin" "$tmp/b/policy.weights.bin"
expect_error "eval: one label for two policies" "both labelled 'policy'" \
  "$bin" eval "$tmp/a/policy.weights" "$tmp/b/policy.weights" --protocol static --episodes 2 \
  --rows 2 --no-traces --out "$tmp/e"
[ -e "$tmp/e/episodes.csv" ] && { echo "FAIL: a refused eval wrote episodes.csv"; fail=$((fail + 1)); }
# the paper's selection needs a validation set apart from the reported one (sets.csv says which)
"$bin" eval "$mlp" --protocol static --episodes 3 --rows 3 --no-traces --out "$tmp/rep" > /dev/null 2>&1
"$bin" eval "$mlp" --protocol static --episodes 3 --rows 3 --no-traces --seed 5 --out "$tmp/val" \
  > /dev/null 2>&1
expect_error "report --validation on the reported set" "flew the reported static set" \
  "$bin" report "$mlp" --eval "$tmp/rep" --validation "$tmp/rep" --out "$tmp/r1"
cp -r "$tmp/val" "$tmp/val_old" && rm "$tmp/val_old/sets.csv"
expect_error "report --validation without sets.csv" "sets.csv" \
  "$bin" report "$mlp" --eval "$tmp/rep" --validation "$tmp/val_old" --out "$tmp/r2"
n=$((n + 1))
if "$bin" report "$mlp" --eval "$tmp/rep" --validation "$tmp/val" --out "$tmp/r3" > /dev/null 2>&1 &&
  grep -q "^mlp,mlp," "$tmp/r3/selection.csv"; then
  echo "ok   report --validation on another set selects"
else
  echo "FAIL report --validation on another set"; fail=$((fail + 1))
fi
# report writes its folder as one set, as eval does: a later report without --validation leaves no
# selection of the earlier one; a failed report leaves the earlier set whole; one report at a time
n=$((n + 1))
if "$bin" report "$mlp" --eval "$tmp/rep" --out "$tmp/r3" > /dev/null 2>&1 &&
  [ -f "$tmp/r3/claims.md" ] && [ ! -e "$tmp/r3/selection.csv" ]; then
  echo "ok   report: nothing of an older set survives a newer one"
else
  echo "FAIL report: leftovers of the older set: $(ls "$tmp/r3")"; fail=$((fail + 1))
fi
kept_on_failure "report: a failed report leaves the previous set whole and no staging folder" \
  "$tmp/r3" claims.md "$bin" report "$mlp" --eval "$tmp/rep" --validation "$tmp/rep" --out "$tmp/r3"
refused_while_locked "report: a second report into a folder in use" \
  "is in use by another hyperrl report" "$tmp/r3" "$bin" report "$mlp" --eval "$tmp/rep" --out "$tmp/r3"
ac=$src/configs/aircraft/cz150_surrogate.yaml
printf 'evn:\n  dt: 0.02\n' > "$tmp/evn.yaml"
expect_error "simulate --env FILE without env:" "no env: section (top-level keys: evn)" \
  "$bin" simulate --env "$tmp/evn.yaml" --scenario nominal
expect_error "trim --gamma 3" "--gamma" "$bin" trim --aircraft "$ac" --airspeed 21 --gamma 3
expect_error "trim --kappa 5" "--kappa" "$bin" trim --aircraft "$ac" --airspeed 21 --kappa 5
expect_error "trim --airspeed -1" "--airspeed" "$bin" trim --aircraft "$ac" --airspeed -1
expect_error "turbulence --seconds 1e15" "--seconds" "$bin" turbulence --seconds 1e15 \
  --out "$tmp/gusts.csv"
[ -e "$tmp/gusts.csv" ] && { echo "FAIL: a refused turbulence wrote its CSV"; fail=$((fail + 1)); }
expect_error "eval --out FILE" "is a file, not a folder" "$bin" eval "$mlp" --protocol static \
  --episodes 2 --rows 2 --no-traces --out "$src/README.md"
# a folder or a device is not a config file (a folder used to train the default MLP)
expect_error "train FOLDER" "not a regular file" "$bin" train "$src/experiments" --iterations 1
expect_error "config /dev/zero" "not a regular file" "$bin" config /dev/zero
# a training that diverges to NaN stops with an error: no policy.pt, no best.weights of NaNs
expect_error "train: a diverging run" "training diverged at iteration" "$bin" train \
  --set run.out_dir="$tmp/runs" --set run.name=nan --set ppo.ent_coef=1e308 \
  --set ppo.total_timesteps=200000
for f in policy.pt policy.weights best.weights; do
  [ -e "$tmp/runs/nan/$f" ] && { echo "FAIL: a diverged run wrote $f"; fail=$((fail + 1)); }
done
# a TorchScript whose forward returns the wrong shape or dtype is refused before any copy (a [B, 1]
# output was read past its end)
if /usr/bin/python3 - "$tmp" > /dev/null 2>&1 <<'PY'
import sys, torch
class One(torch.nn.Module):
    def forward(self, obs, lam):
        return obs[:, :1]
class F64(torch.nn.Module):
    def forward(self, obs, lam):
        return obs[:, :4].double()
x = (torch.zeros(3, 34), torch.zeros(3, 6))  # traced: a script read from stdin has no source
torch.jit.trace(One(), x).save(sys.argv[1] + "/one.pt")
torch.jit.trace(F64(), x).save(sys.argv[1] + "/f64.pt")
PY
then
  expect_error "eval: TorchScript returning [B, 1]" "must return [1, 4] actions, got [1, 1]" \
    "$bin" eval "$tmp/one.pt" --protocol static --episodes 2 --rows 2 --no-traces --out "$tmp/e1"
  expect_error "eval: TorchScript returning float64" "must return float32 actions, got Double" \
    "$bin" eval "$tmp/f64.pt" --protocol static --episodes 2 --rows 2 --no-traces --out "$tmp/e2"
else
  echo "FAIL: python3-torch could not write the TorchScript fixtures"; fail=$((fail + 1))
fi
# artefacts of the wrong kind: a checkpoint, a Pendulum policy (internal errors before)
"$bin" train "$src/experiments/pendulum.yaml" --set run.out_dir="$tmp/runs" --set run.name=pend \
  --set ppo.total_timesteps=4096 > /dev/null 2>&1
expect_error "eval a checkpoint" "torch archive without forward(obs, lam)" \
  "$bin" eval "$tmp/runs/pend/checkpoint.pt" --protocol static --episodes 2 --rows 2 --no-traces \
  --out "$tmp/e3"
expect_error "fly a Pendulum TorchScript" "is not a CZ-150 path-following policy" \
  "$bin" fly "$tmp/runs/pend/policy.pt" --scenario static --episode 1
expect_error "eval Pendulum weights" "is not a CZ-150 path-following policy" \
  "$bin" eval "$tmp/runs/pend/policy.weights" --protocol static --episodes 2 --rows 2 --out "$tmp/e4"
# export RUN_OR_CHECKPOINT: the checkpoint's weights, the same policy as the run's
n=$((n + 1))
if "$bin" export "$tmp/runs/pend/checkpoint.pt" --out "$tmp/ck.pt" > /dev/null 2>&1 &&
  "$bin" export "$tmp/runs/pend/policy.weights" --out "$tmp/pw.pt" > /dev/null 2>&1 &&
  cmp -s "$tmp/ck.weights.bin" "$tmp/pw.weights.bin"; then
  echo "ok   export a checkpoint"
else
  echo "FAIL export a checkpoint"; fail=$((fail + 1))
fi
# a symlink loop in place of each kind of artefact: the path and the OS's reason, exit 2
mkdir -p "$tmp/loops"
for f in loop.pt loop.weights checkpoint.pt; do ln -s "$f" "$tmp/loops/$f"; done
for f in loop.pt loop.weights; do
  expect_error "fly a symlink loop ($f)" "cannot use '$tmp/loops/$f': Too many levels of symbolic links" \
    "$bin" fly "$tmp/loops/$f" --scenario static --episode 1
  expect_error "eval a symlink loop ($f)" "Too many levels of symbolic links" \
    "$bin" eval "$tmp/loops/$f" --protocol static --episodes 2 --rows 2 --out "$tmp/e5"
done
expect_error "eval a checkpoint symlink loop" "Too many levels of symbolic links" \
  "$bin" eval "$tmp/loops/checkpoint.pt" --protocol static --episodes 2 --rows 2 --out "$tmp/e5"
n=$((n + 1))
out=$("$bin" eval "$tmp/loops/loop.pt" --episodes 2 --out "$tmp/e5" 2>&1)
if [ $? -eq 2 ] && ! grep -q "internal error" <<<"$out"; then echo "ok   symlink loop: exit 2"; else
  echo "FAIL symlink loop: $out"; fail=$((fail + 1)); fi
# names are data: a comma, a quote, '|' or a newline would break the CSV and Markdown tables
for name in 'a,b' 'a"b' 'a|b' '"a\nb"'; do  # the last: YAML's escape for a newline
  expect_error "config: run.name $name" "may not hold a comma" \
    "$bin" config "$src/experiments/mlp.yaml" --set "run.name=$name"
done
cp "$src/models/mlp.weights" "$tmp/a,b.weights" && cp "$src/models/mlp.weights.bin" "$tmp/a,b.weights.bin"
expect_error "eval: a policy file whose label holds a comma" "rename it" \
  "$bin" eval "$tmp/a,b.weights" --protocol static --episodes 2 --rows 2 --no-traces --out "$tmp/e6"
# eval's outputs are one set: a newer eval leaves nothing of an older one, a failed one leaves the
# older one whole, and a second eval into a folder in use is refused
n=$((n + 1))
"$bin" eval "$mlp" --protocol static --episodes 2 --rows 2 --lambda-sensitivity --out "$tmp/set" > /dev/null 2>&1
"$bin" eval "$mlp" --protocol static --episodes 2 --rows 2 --no-traces --out "$tmp/set" > /dev/null 2>&1
if [ -f "$tmp/set/episodes.csv" ] && [ ! -e "$tmp/set/sensitivity.csv" ] && [ -z "$(ls -A "$tmp/set/traces")" ]; then
  echo "ok   eval: a newer set replaces the older one whole"
else
  echo "FAIL eval: leftovers of the older set: $(ls -R "$tmp/set")"; fail=$((fail + 1))
fi
kept_on_failure "eval: a failed eval leaves the older set as it was" "$tmp/set" episodes.csv \
  "$bin" eval "$mlp" "$tmp/nope.weights" --protocol static --episodes 2 --out "$tmp/set"
refused_while_locked "eval: a second eval into a folder in use" "is in use by another hyperrl eval" \
  "$tmp/set" "$bin" eval "$mlp" --protocol static --episodes 2 --rows 2 --no-traces --out "$tmp/set"
# a YAML alias bomb (9^12 nodes expanded) is refused, not walked for ever
/usr/bin/python3 - "$tmp/bomb.yaml" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    for k in range(12):
        f.write(f"a{k}: &a{k} [" + ", ".join(["l" if k == 0 else f"*a{k - 1}"] * 9) + "]\n")
    f.write("run:\n  name: bomb\n")
PY
expect_error "config: an alias bomb" "expands to more than 100000 YAML nodes" \
  timeout 60 "$bin" config "$tmp/bomb.yaml"
# resource bounds (docs/hardening.md): sizes are bounded in the config, and what they multiply to is
# estimated before anything is allocated and refused above the machine's memory or
# HYPERRL_MEMORY_LIMIT_GB
xp=$src/experiments/mlp.yaml
expect_error "model.hidden wider than 65536" "must be in [1, 65536], got 1000000000" \
  "$bin" info "$xp" --set 'model.hidden=[1000000000]'
expect_error "model.hidden with 65 layers" "must have at most 64 entries, got 65" \
  "$bin" config "$xp" --set "model.hidden=[$(seq -s, 1 65)]"
expect_error "n_envs x n_steps beyond 2^31" "steps per rollout is more than 2^31" \
  "$bin" config "$xp" --set ppo.n_envs=1048576 --set ppo.n_steps=1048576
expect_error "train: n_envs 1048576 refused before it allocates" "training would need about" \
  timeout 60 "$bin" train "$xp" --set ppo.n_envs=1048576 --set run.out_dir="$tmp/mem"
expect_error "info: a 3 x 65536 network refused before it allocates" "info would need about" \
  timeout 60 "$bin" info "$xp" --set 'model.hidden=[65536,65536,65536]'
expect_error "eval: 10^8 episodes refused" "eval would need about" \
  timeout 60 "$bin" eval "$mlp" --episodes 100000000 --no-traces --out "$tmp/mem_eval"
expect_error "HYPERRL_MEMORY_LIMIT_GB lowers the limit" "(HYPERRL_MEMORY_LIMIT_GB=0.001)" \
  env HYPERRL_MEMORY_LIMIT_GB=0.001 "$bin" train "$xp" --set run.out_dir="$tmp/mem"
expect_error "a malformed HYPERRL_MEMORY_LIMIT_GB" "is not a positive number of gigabytes" \
  env HYPERRL_MEMORY_LIMIT_GB=lots "$bin" train "$xp" --set run.out_dir="$tmp/mem"
n=$((n + 1))
if est=$("$bin" config "$xp" --set ppo.n_envs=1048576 2>&1 > /dev/null) &&
  grep -q "training needs about .* GB (network .*rollout .* GB.*train would refuse it" <<<"$est" &&
  [ ! -e "$tmp/mem" ] && [ ! -e "$tmp/mem_eval" ]; then
  echo "ok   config prints the estimate; nothing refused left a folder"
else
  echo "FAIL config's estimate: $est"; fail=$((fail + 1))
fi
# a flipped byte in each artefact (LibTorch once read a corrupt archive after freeing it): the seal
# reports it before LibTorch parses anything
mkdir -p "$tmp/flip"
flip() {  # flip FILE OUT: OUT is FILE with the bits of its middle byte inverted
  cp "$1" "$2"
  local at=$(($(stat -c %s "$2") / 2))
  local b
  b=$(od -An -tu1 -j "$at" -N1 "$2" | tr -d ' ')
  printf "$(printf '\\%03o' $((b ^ 255)))" | dd of="$2" bs=1 seek="$at" conv=notrunc status=none
}
flip "$tmp/runs/pend/policy.weights" "$tmp/flip/policy.weights"
flip "$tmp/runs/pend/policy.pt" "$tmp/flip/policy.pt"
expect_error "eval: a flipped byte in a weights file" "corrupt file (SHA-256 differs" \
  "$bin" eval "$tmp/flip/policy.weights" --protocol static --episodes 2 --rows 2 --out "$tmp/e5"
expect_error "eval: a flipped byte in a TorchScript file" "corrupt file (SHA-256 differs" \
  "$bin" eval "$tmp/flip/policy.pt" --protocol static --episodes 2 --rows 2 --out "$tmp/e6"
cp -r "$tmp/runs/pend" "$tmp/runs/pendflip"
flip "$tmp/runs/pend/checkpoint.pt" "$tmp/runs/pendflip/checkpoint.pt"
expect_error "train --resume: a flipped byte in the checkpoint" "corrupt file (SHA-256 differs" \
  "$bin" train --resume "$tmp/runs/pendflip" --iterations 1
# two trainings on one run directory: the second is refused while the first holds it; SIGTERM
# (SLURM's warning before a kill) checkpoints and exits with 128 + 15, as Ctrl-C does with 130
n=$((n + 1))
tr=("$bin" train --set run.out_dir="$tmp/runs" --set run.name=busy --set ppo.total_timesteps=100000000)
"${tr[@]}" > "$tmp/busy.log" 2>&1 &
first=$!
for _ in $(seq 1 240); do
  [ "$(wc -l < "$tmp/runs/busy/progress.csv" 2>/dev/null || echo 0)" -ge 2 ] && break
  sleep 0.25
done
out=$("${tr[@]}" 2>&1)
rc=$?
if [ "$rc" -ne 0 ] && grep -qF "in use by another hyperrl process (pid $first)" <<<"$out"; then
  echo "ok   train: a second writer on one run directory is refused"
else
  echo "FAIL train: second writer (exit $rc): $out"; fail=$((fail + 1))
fi
n=$((n + 1))
kill -TERM "$first"
wait "$first"
rc=$?
if [ "$rc" -eq 143 ] && [ -s "$tmp/runs/busy/checkpoint.pt" ] && [ -s "$tmp/runs/busy/policy.pt" ] &&
  "$bin" train --resume "$tmp/runs/busy" --iterations 1 > /dev/null 2>&1; then
  echo "ok   train: SIGTERM checkpoints, exports and exits 143; the run resumes"
else
  echo "FAIL train: SIGTERM exit $rc"; tail -3 "$tmp/busy.log"; fail=$((fail + 1))
fi
# --resume: a checkpoint copied in from another run is refused; a deleted progress.csv comes back
# with its header; config.yaml holds the resume's overrides
cp -r "$tmp/runs/busy" "$tmp/runs/mixed" && cp "$tmp/runs/pend/checkpoint.pt" "$tmp/runs/mixed/"
expect_error "train --resume with another run's checkpoint" "copied from another run" \
  "$bin" train --resume "$tmp/runs/mixed" --iterations 1
n=$((n + 1))
rm "$tmp/runs/busy/progress.csv"
if "$bin" train --resume "$tmp/runs/busy" --iterations 1 --set ppo.total_timesteps=123456789 \
  > /dev/null 2>&1 && head -1 "$tmp/runs/busy/progress.csv" | grep -q '^time/iterations,' &&
  [ "$(wc -l < "$tmp/runs/busy/progress.csv")" -eq 2 ] &&
  grep -q 'total_timesteps: 123456789' "$tmp/runs/busy/config.yaml"; then
  echo "ok   train --resume: progress.csv header restored, config.yaml has the overrides"
else
  echo "FAIL train --resume: header or config.yaml"; head -2 "$tmp/runs/busy/progress.csv"
  fail=$((fail + 1))
fi
finish
