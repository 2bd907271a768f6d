#!/bin/bash
# Nightly design-space scan as a Slurm job array: task K of N runs the K-th
# deterministic slice of the plan; all tasks write one dataset folder on a
# shared filesystem. Requeued or re-submitted tasks resume where they stopped.
#
#   sbatch --array=0-15 scripts/cluster/slurm-array.sbatch sweeps/nightly.toml /shared/rotorsweep
#
# Arguments: SPEC [OUT]. The array must be 0-(N-1): N = the task count is the
# number of shards. Submit again with the same --array after failures (tasks
# whose baselines are complete finish at once), or rerun some tasks of an
# N-task array with SHARDS=N in the environment:
#   SHARDS=16 sbatch --array=3,7 scripts/cluster/slurm-array.sbatch SPEC OUT
# Options on the sbatch command line override the lines below (e.g.
# --cpus-per-task, which becomes --threads). docs/cluster.md has the rest.
#SBATCH --job-name=rotorsweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=8
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=rotorsweep-%A_%a.log
set -euo pipefail
spec="${1:?usage: sbatch slurm-array.sbatch SPEC [OUT]}"
out="${2:-out}"
task="${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-(N-1)}"
if [ -n "${SHARDS:-}" ]; then
  shards="$SHARDS"
else
  shards="$SLURM_ARRAY_TASK_COUNT"
  if [ "$SLURM_ARRAY_TASK_MIN" != 0 ] || [ "$SLURM_ARRAY_TASK_MAX" != $((shards - 1)) ]; then
    echo "slurm-array.sbatch: error: --array=$SLURM_ARRAY_TASK_MIN-$SLURM_ARRAY_TASK_MAX" \
      "($shards tasks) is not 0-$((shards - 1)); to rerun some tasks of an N-task array," \
      "set SHARDS=N (e.g. SHARDS=16 sbatch --array=3,7 ...)" >&2
    exit 2
  fi
fi
exec rotorsweep run "$spec" \
  --out "$out" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" \
  --shard "$task/$shards" \
  --resume --quiet
