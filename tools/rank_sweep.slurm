#!/usr/bin/env bash
# SLURM example: one LoRA training job per array task, then a dependent evaluation + report.
#   jobs=$(tools/rank_sweep.sh --seeds 3 --list 8 16 32 48 64 | tail -1 | cut -d' ' -f1)
#   id=$(sbatch --parsable --array=0-$((jobs - 1)) tools/rank_sweep.slurm --seeds 3 8 16 32 48 64)
#   sbatch --dependency=afterok:$id --wrap "tools/rank_sweep.sh --seeds 3 --collect 8 16 32 48 64"
#SBATCH --job-name=hyperrl-rank
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=04:00:00
set -euo pipefail
exec tools/rank_sweep.sh --task "${SLURM_ARRAY_TASK_ID}" "$@"
