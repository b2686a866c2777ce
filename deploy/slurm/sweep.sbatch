#!/bin/bash
# teleop sweep as a Slurm job array (docs/sweep.md §5): task i of an array of N runs shard
# i/N of the spec into $OUT/shard<i>; a job that depends on the array merges the shards.
#
#   export SPEC=/shared/teleop/config/sweeps/paper_delay_kb.json OUT=/shared/sweeps/paper
#   jid=$(sbatch --parsable --array=1-8 deploy/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$jid --wrap \
#     "teleop sweep merge --out $OUT/merged \$(ls -d $OUT/shard*)"
#   teleop report $OUT/merged
#
# SPEC and OUT must be paths every node sees (a shared file system); TELEOP the teleop
# program on the nodes (default: teleop on PATH). Each task uses the CPUs Slurm gives it
# (--cpus-per-task, below) as --jobs. A task that is requeued or resubmitted continues its
# shard (--resume keeps the rows it wrote). The array may start at any index: the shard
# number is the task's place in the array.
#
# deploy/slurm/run-single-node.sh runs it against a one-node Slurm on this machine.
#SBATCH --job-name=teleop-sweep
#SBATCH --cpus-per-task=2
#SBATCH --output=teleop-sweep_%A_%a.log
set -euo pipefail
: "${SPEC:?set SPEC to the sweep spec}" "${OUT:?set OUT to the output directory}"
: "${SLURM_ARRAY_TASK_ID:?run this with sbatch --array=1-N}"
n=${SLURM_ARRAY_TASK_COUNT:?}
k=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-1} + 1))
mkdir -p "$OUT"
exec "${TELEOP:-teleop}" sweep "$SPEC" --quiet --resume --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$k/$n" --out "$OUT/shard$k"
