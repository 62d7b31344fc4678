#!/usr/bin/env bash
# SLURM example: one data-parallel training run (docs/distributed.md) over several nodes. srun starts
# one `hyperrl train` per task; each is one rank of the world (SLURM_PROCID, SLURM_STEP_NUM_TASKS,
# the master is the first node of the allocation, its port 29500 + job id % 10000 unless
# MASTER_PORT is set). ppo.n_envs must be a multiple of the task count. Rank 0 writes the run
# directory (run.out_dir/run.name, on a file system every node sees for --resume).
#
#   sbatch tools/train_ddp.slurm experiments/film_hc.yaml [--set k=v]...
#   sbatch tools/train_ddp.slurm --resume runs/film_hc            # same task count as before
#   HYPERRL=/opt/hyperrl/bin/hyperrl sbatch --nodes=4 tools/train_ddp.slurm experiments/mlp.yaml
#
# SLURM sends SIGTERM before the time limit: every rank finishes its iteration and rank 0 writes
# the checkpoint (resume with --resume). A rank that fails ends the step (--kill-on-bad-exit).
#SBATCH --job-name=hyperrl-ddppo
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --signal=TERM@120
#SBATCH --output=%x-%j.out
set -euo pipefail
hyperrl=${HYPERRL:-hyperrl}
threads=${SLURM_CPUS_PER_TASK:-1}
# the thread counts of each rank follow the allocation (they do not change the result)
if [ "${1:-}" = "--resume" ]; then
  exec srun --kill-on-bad-exit=1 "$hyperrl" train "$@"
fi
exec srun --kill-on-bad-exit=1 "$hyperrl" train "$@" --set run.threads="$threads"
