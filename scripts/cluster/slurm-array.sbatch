#!/bin/bash
# Nightly design-space scan as a Slurm job array: task K of N runs the K-th
# deterministic slice of the plan; all tasks write one dataset folder on a
# shared filesystem. Requeued or re-submitted tasks resume where they stopped.
#
#   sbatch --array=0-15 scripts/cluster/slurm-array.sbatch sweeps/nightly.toml /shared/rotorsweep
#
# Arguments: SPEC [OUT]. Submit again with the same --array after failures:
# tasks whose baselines are complete finish at once.
#SBATCH --job-name=rotorsweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=8
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --output=rotorsweep-%A_%a.log
set -euo pipefail
spec="${1:?usage: sbatch slurm-array.sbatch SPEC [OUT]}"
out="${2:-out}"
exec rotorsweep run "$spec" \
  --out "$out" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
  --resume --quiet
