#!/usr/bin/env bash
# SLURM example: one LoRA training job per array task, then a dependent evaluation + report.
#   jobs=$(tools/rank_sweep.sh --seeds 3 --list 8 16 32 48 64 | tail -1 | cut -d' ' -f1)
#   id=$(sbatch --parsable --array=0-$((jobs - 1)) tools/rank_sweep.slurm --seeds 3 8 16 32 48 64)
#   sbatch --dependency=afterok:$id --wrap "tools/rank_sweep.sh --seeds 3 --collect 8 16 32 48 64"
# Each task's training is `hyperrl train` inside an srun step, the entry point of
# tools/train_ddp.slurm: with --ntasks=K every job of the sweep is itself a data-parallel world of
# K ranks (ppo.n_envs a multiple of K); with one task (the default) it is one process.
#SBATCH --job-name=hyperrl-rank
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=04:00:00
set -euo pipefail
exec srun --kill-on-bad-exit=1 tools/rank_sweep.sh --task "${SLURM_ARRAY_TASK_ID}" "$@"
