#!/usr/bin/env bash
# tools/slurm_local.sh [HYPERRL]: a real one-node SLURM cluster on this machine, in a temporary
# directory (its own slurm.conf, loopback only, its own ports), running hyperrl's two SLURM
# examples and checking what they wrote; the cluster is stopped and removed afterwards.
#   1. tools/train_ddp.slurm with 2 tasks: one data-parallel training run of 2 ranks (srun), whose
#      run directory `hyperrl eval` then reads;
#   2. tools/rank_sweep.slurm as an array of 2 tiny tasks (LoRA ranks 4 and 8), then its collect.
# Needs Debian's slurm-wlm (slurmctld, slurmd, sbatch; tools/install_deps.sh) and root (slurmd
# starts the jobs' processes); exits 77 (CTest: skipped) without them. Authentication is
# auth/none: nothing leaves 127.0.0.1. HYPERRL defaults to build/src/cli/hyperrl. Used by the
# `cluster.slurm` test (label cluster); docs/distributed.md.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
hyperrl=$(realpath "${1:-$root/build/src/cli/hyperrl}")
for tool in slurmctld slurmd sbatch sinfo; do
  command -v "$tool" > /dev/null || { echo "slurm_local: $tool not found (apt install slurm-wlm)" >&2; exit 77; }
done
[ "$(id -u)" -eq 0 ] || { echo "slurm_local: slurmd needs root" >&2; exit 77; }
[ -x "$hyperrl" ] || { echo "slurm_local: $hyperrl not found; build first" >&2; exit 2; }

d=$(mktemp -d /tmp/hyperrl-slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2> /dev/null; done
  [ -n "${KEEP:-}" ] && { echo "slurm_local: kept $d"; return; }
  rm -rf "$d"
}
trap cleanup EXIT
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
host=$(hostname -s)
mkdir -p "$d/state" "$d/spool" "$d/jobs"
cat > "$d/slurm.conf" <<EOF
ClusterName=hyperrl-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
AuthType=auth/none
CredType=cred/none
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/slurmctld.log
SlurmdLogFile=$d/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
SwitchType=switch/none
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 RealMemory=1000 State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$d/slurm.conf
slurmctld -D -c -f "$SLURM_CONF" > "$d/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$host" > "$d/slurmd.out" 2>&1 &
pids+=($!)
up=""
for _ in $(seq 150); do
  state=$(sinfo -h -o %T 2> /dev/null | head -1)
  [ "$state" = "idle" ] && { up=1; break; }
  sleep 0.2
done
if [ -z "$up" ]; then
  echo "slurm_local: the node did not come up (state '${state:-none}')" >&2
  tail -5 "$d/slurmctld.log" "$d/slurmd.log" "$d/slurmctld.out" "$d/slurmd.out" >&2
  exit 1
fi
echo "slurm_local: cluster up in $d ($(sinfo -h -o '%P %D node(s) %c CPUs %T'))"

fail=0 n=0
ok() { n=$((n + 1)); echo "ok   $1"; }
bad() { n=$((n + 1)); fail=$((fail + 1)); echo "FAIL $1"; shift; for f in "$@"; do tail -15 "$f"; done; }
export HYPERRL=$hyperrl
cd "$root"

# 1. One data-parallel training of 2 ranks (the example's 2 nodes become 2 tasks on this node).
tiny=(--set run.out_dir="$d/jobs/runs" --set run.name=ddp --set ppo.n_envs=16 --set ppo.batch_size=256
  --set ppo.total_timesteps=2048 --set ppo.eval_every=1 --set eval.episodes=4)
sbatch --wait --quiet --nodes=1 --ntasks=2 --ntasks-per-node=2 --cpus-per-task=1 \
  --output="$d/ddp.out" tools/train_ddp.slurm "${tiny[@]}"
rc=$?
run=$d/jobs/runs/ddp
if [ "$rc" -eq 0 ] && grep -q "distributed: rank 0 of 2 (SLURM" "$d/ddp.out" &&
  [ "$(wc -l < "$run/progress.csv")" -eq 3 ] && [ -f "$run/policy.pt" ] && [ -f "$run/best.weights" ]; then
  ok "train_ddp.slurm: 2 SLURM ranks trained 2 iterations into one run directory"
else
  bad "train_ddp.slurm (sbatch exit $rc)" "$d/ddp.out" "$d/slurmd.log"
fi
if "$hyperrl" eval "$run" --episodes 4 --rows 4 --protocol nominal --no-traces --out "$d/jobs/eval" \
  > "$d/eval.out" 2>&1; then
  ok "hyperrl eval reads the SLURM run directory"
else
  bad "hyperrl eval of the SLURM run" "$d/eval.out"
fi

# 2. The rank sweep as an array of 2 tiny tasks, then its collect step.
sweep=(--seeds 1 --out "$d/jobs/sweep" --episodes 4 --set ppo.n_envs=8 --set ppo.batch_size=256
  --set ppo.total_timesteps=1024 --set ppo.eval_every=0 4 8)
sbatch --wait --quiet --array=0-1 --ntasks=1 --cpus-per-task=1 --mem=400M --output="$d/sweep-%a.out" \
  tools/rank_sweep.slurm "${sweep[@]}"
rc=$?
if [ "$rc" -eq 0 ] && [ -f "$d/jobs/sweep/runs/lora4_s1/policy.weights" ] &&
  [ -f "$d/jobs/sweep/runs/lora8_s1/policy.weights" ]; then
  ok "rank_sweep.slurm: the 2 array tasks trained lora4_s1 and lora8_s1"
else
  bad "rank_sweep.slurm (sbatch exit $rc)" "$d"/sweep-*.out
fi
if tools/rank_sweep.sh "${sweep[@]}" --collect > "$d/collect.out" 2>&1 &&
  [ -f "$d/jobs/sweep/report/table3.md" ]; then
  ok "rank_sweep.sh --collect: Table III from the array's runs"
else
  bad "rank_sweep.sh --collect" "$d/collect.out"
fi

echo "$((n - fail)) passed, $fail failed"
[ "$fail" -eq 0 ]
