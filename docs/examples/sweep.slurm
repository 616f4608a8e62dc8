#!/bin/bash
# A sweep on a Slurm cluster: one array task per row of the table, one GPU each.
#   sbatch --array=0-$(( $(grep -cv '^\s*\(#\|$\)' table.csv) - 2 )) docs/examples/sweep.slurm study.toml table.csv
# Each task writes <out>/task-<hash of its resolved study>/ (docs/study.md); a task that is re-run
# skips its finished stages and resumes an interrupted run from its checkpoint, so a requeued or
# timed-out task loses nothing. Afterwards: pelletbpm --aggregate <out> [--metric COL --by COL].
#SBATCH --job-name=pelletbpm
#SBATCH --gres=gpu:1
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
#SBATCH --signal=B:INT@120          # SIGINT 2 min before the limit: bpm-run writes its checkpoint
#SBATCH --requeue
set -euo pipefail
study=$1; table=$2
exec build/release/apps/pelletbpm "$study" --sweep "$table" --task-id "$SLURM_ARRAY_TASK_ID"
