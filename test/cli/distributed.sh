#!/usr/bin/env bash
# Data-parallel training over loopback (docs/distributed.md): a world of 2 ranks collects
# the same episodes as one process with all the envs and makes the same update to within float
# summation order; world size 1 is the single process bit for bit; --resume of a 2-rank run is
# exact; the run directory is one that `hyperrl eval` reads; a rank that dies or hangs ends the run
# on the other rank with a clear error within the timeout, the last checkpoint intact; bad worlds
# are refused before anyone waits; ranks that disagree on the configuration, or one that never
# joins, are named. The checkpoints are compared by tools/check_world.py with
# Python's torch.
set -u
source "$(dirname "$0")/common.sh"
py=/usr/bin/python3
launch="$src/tools/launch_local.sh"
cd "$tmp"
ok() { n=$((n + 1)); echo "ok   $1"; }
bad() { n=$((n + 1)); fail=$((fail + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && tail -20 "$2"; }
# the non-timing columns of a progress.csv (timing/* and time/fps, time/time_elapsed vary)
learning_columns() { cut -d, -f1,2,5-19,24- "$1"; }

pend="$src/experiments/pendulum.yaml"
pset=(--set run.out_dir=runs --set ppo.n_steps=256 --set ppo.n_epochs=3 --set ppo.checkpoint_every=1)
# flight: the built-in quick experiment, 16 envs, with validation on rank 0 every iteration
fset=(--set run.out_dir=runs --set run.threads=1 --set ppo.n_envs=16 --set ppo.batch_size=256
  --set ppo.checkpoint_every=1 --set ppo.eval_every=1 --set eval.episodes=4)

# 1. Equivalence: 1 process x N envs against 2 ranks x N/2 envs, one iteration each.
"$bin" train "$pend" "${pset[@]}" --set run.name=p1 --iterations 1 > p1.log 2>&1
"$launch" 2 "$bin" train "$pend" "${pset[@]}" --set run.name=p2 --iterations 1 > p2.log 2>&1
if $py "$src/tools/check_world.py" runs/p1/checkpoint.pt runs/p2/checkpoint.pt --tol 1e-5 > pc.log 2>&1; then
  ok "pendulum: 2 ranks collect the same episodes and update to within 1e-5 ($(grep -o 'max |diff| [^ ]*' pc.log))"
else
  bad "pendulum: 2 ranks against 1 process" pc.log
fi
"$bin" train "${fset[@]}" --set run.name=f1 --iterations 1 > f1.log 2>&1
"$launch" 2 "$bin" train "${fset[@]}" --set run.name=f2 --iterations 1 > f2.log 2>&1
if $py "$src/tools/check_world.py" runs/f1/checkpoint.pt runs/f2/checkpoint.pt --tol 1e-5 > fc.log 2>&1; then
  ok "flight: 2 ranks collect the same episodes and update to within 1e-5 ($(grep -o 'max |diff| [^ ]*' fc.log))"
else
  bad "flight: 2 ranks against 1 process" fc.log
fi
# the world's logs are one process's: same returns, lengths, losses to print precision
if [ "$(cut -d, -f1,2,5,6 runs/f1/progress.csv)" = "$(cut -d, -f1,2,5,6 runs/f2/progress.csv)" ] &&
  [ -f runs/f2/best.weights ] && [ -f runs/f2/policy.pt ]; then
  ok "flight: rank 0 writes the world's progress.csv (episode columns identical), best.weights, policy.pt"
else
  bad "flight: the 2-rank run directory" f2.log
fi

# 2. World size 1 given by flags is the plain single process, bit for bit.
"$bin" train "${fset[@]}" --set run.name=f1flags --iterations 1 --world-size 1 --rank 0 > f1f.log 2>&1
if $py "$src/tools/check_world.py" --exact runs/f1/checkpoint.pt runs/f1flags/checkpoint.pt > f1c.log 2>&1; then
  ok "world size 1 (--world-size 1 --rank 0) is the single process bit for bit"
else
  bad "world size 1 against the plain run" f1c.log
fi

# 3. --resume of a 2-rank run is exact: 2 iterations straight against 1 + resume 1.
"$launch" 2 "$bin" train "${fset[@]}" --set run.name=f2b --iterations 2 > f2b.log 2>&1
"$launch" 2 "$bin" train --resume runs/f2 --iterations 1 > f2r.log 2>&1
if $py "$src/tools/check_world.py" --exact runs/f2b/checkpoint.pt runs/f2/checkpoint.pt > rc.log 2>&1 &&
  [ "$(learning_columns runs/f2b/progress.csv)" = "$(learning_columns runs/f2/progress.csv)" ]; then
  ok "--resume of a 2-rank run continues exactly (checkpoint and progress.csv)"
else
  bad "--resume of a 2-rank run" rc.log
fi
# ... and `hyperrl eval` reads the run directory
if "$bin" eval runs/f2 --episodes 4 --rows 4 --protocol nominal --no-traces --out ev > ev.log 2>&1 &&
  grep -q "nominal" ev.log; then
  ok "hyperrl eval reads the 2-rank run directory"
else
  bad "hyperrl eval of the 2-rank run" ev.log
fi

# 4. Refused before anyone waits: an uneven split, a resume with another world size, half a flag pair.
expect() {  # expect NAME WANT CMD...: CMD fails within 60 s naming WANT
  local name=$1 want=$2
  shift 2
  local out rc
  out=$(timeout 60 "$@" 2>&1)
  rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ] && grep -qF -- "$want" <<<"$out"; then
    ok "$name"
  else
    bad "$name (exit $rc)"
    echo "$out" | tail -5
  fi
}
expect "ppo.n_envs not a multiple of the world size" "does not split evenly over 3 ranks" \
  "$launch" 3 "$bin" train "${fset[@]}" --set run.name=uneven --iterations 1
expect "a 2-rank checkpoint resumed by one process" "written by a world of 2 rank(s), this run has 1" \
  "$bin" train --resume runs/f2 --iterations 1
expect "--rank without --world-size" "--world-size and --rank go together" \
  "$bin" train "${fset[@]}" --rank 1
expect "RANK without WORLD_SIZE" "RANK and WORLD_SIZE must be set together" \
  env RANK=0 "$bin" train "${fset[@]}"

# 5. A rank that dies, and one that hangs: the other ends with a clear error within the timeout,
# and the last checkpoint is intact (it resumes).
long=(--set ppo.total_timesteps=100000000 --set ppo.eval_every=0)
port=$($py -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
for how in KILL STOP; do
  name=lost_$how
  "$bin" train "${fset[@]}" "${long[@]}" --set run.name=$name --world-size 2 --rank 0 \
    --master-port "$port" --dist-timeout 5 > $name.0.log 2>&1 &
  r0=$!
  "$bin" train "${fset[@]}" "${long[@]}" --set run.name=$name --world-size 2 --rank 1 \
    --master-port "$port" --dist-timeout 5 > $name.1.log 2>&1 &
  r1=$!
  for _ in $(seq 1200); do  # until two iterations are checkpointed (≤ 120 s: ASan builds are slow)
    [ "$(wc -l 2> /dev/null < runs/$name/progress.csv || echo 0)" -ge 3 ] && break
    sleep 0.1
  done
  kill -s "$how" $r1
  t0=$SECONDS
  wait $r0
  rc=$?
  dt=$((SECONDS - t0))
  kill -KILL $r1 2> /dev/null
  wait $r1 2> /dev/null
  if [ "$rc" -ne 0 ] && [ "$dt" -le 15 ] &&
    grep -q "distributed: rank 0 of 2 .*failed: another rank exited or did not answer within 5 s" $name.0.log &&
    "$launch" 2 "$bin" train --resume runs/$name --iterations 1 > $name.resume.log 2>&1; then
    ok "rank 1 sent SIG$how: rank 0 ends in ${dt} s naming the lost collective; the checkpoint resumes"
  else
    bad "rank 1 sent SIG$how: rank 0 exit $rc after ${dt} s" $name.0.log
  fi
  port=$((port + 1))
done

# 6. One world, one configuration: a rank with another setting is refused on every rank, naming the
# key; a rank that never starts is named within the timeout (docs/distributed.md).
port=$((port + 1))
"$bin" train "${fset[@]}" --set run.name=mixed --world-size 2 --rank 0 --master-port "$port" \
  --dist-timeout 20 --iterations 1 > mixed.0.log 2>&1 &
r0=$!
"$bin" train "${fset[@]}" --set run.name=mixed --set ppo.lr=0.001 --set run.threads=2 --world-size 2 \
  --rank 1 --master-port "$port" --dist-timeout 20 --iterations 1 > mixed.1.log 2>&1
rc1=$?
wait $r0
rc0=$?
want="rank 1's configuration differs from rank 0's: ppo.lr is 0.0003 on rank 0 and 0.001 on rank 1"
if [ "$rc0" -eq 2 ] && [ "$rc1" -eq 2 ] && grep -qF "$want" mixed.0.log && grep -qF "$want" mixed.1.log &&
  [ ! -f runs/mixed/progress.csv ]; then
  ok "a rank with another ppo.lr: both ranks exit 2 naming the key and both values (run.threads may differ)"
else
  bad "ranks that disagree on ppo.lr (exit $rc0 / $rc1)" mixed.0.log
  tail -3 mixed.1.log
fi
port=$((port + 1))
t0=$SECONDS
"$bin" train "${fset[@]}" --set run.name=alone --world-size 2 --rank 0 --master-port "$port" \
  --dist-timeout 5 --iterations 1 > alone.log 2>&1
rc=$?
dt=$((SECONDS - t0))
if [ "$rc" -eq 2 ] && [ "$dt" -le 12 ] && grep -qF "rank 1 of 2 did not join within 5 s" alone.log; then
  ok "a rank that never starts: rank 0 names it after ${dt} s (--dist-timeout 5)"
else
  bad "a missing rank (exit $rc after ${dt} s)" alone.log
fi

finish
