#!/usr/bin/env bash
# One part of a scenario script's sweeps as a Slurm job array task. Copy it and
# submit one task per part; each writes its own results folder, then merge them:
#
#     sbatch --array=0-9 sweep.sbatch scenarios/overtaking/fig17_power.rhai results/fig17
#     runner merge results/fig17/shard-* --results results/fig17/merged
#
# (add --wait to sbatch to block until every task has ended; or chain the merge as a
# job of its own with --dependency=afterok:<array job id>). `runner run` reads its
# part from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (less SLURM_ARRAY_TASK_MIN),
# so --array=0-9, --array=1-10 and --array=0-18:2 all make 10 parts; sweep point i is
# part i mod 10. Run the merge in the folder the tasks ran in (sbatch's default: the
# folder you submit from), which is where the script path is resolved.
#
# Arguments: SCRIPT RESULTS_ROOT [more `runner run` options, e.g. --max-operations N].
# Environment: RUNNER, the runner command (default: `runner` on the PATH).
#
# --resume: a task that is requeued (node failure, preemption) or submitted again
# keeps the sweep points it had finished and computes the rest. Records of another
# version of the script or its modules are never reused.
#SBATCH --job-name=runner-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --output=runner-sweep-%A_%a.out
set -euo pipefail

usage="usage: sbatch --array=0-<N-1> sweep.sbatch SCRIPT RESULTS_ROOT [runner run options]"
script=${1:?$usage}
root=${2:?$usage}
shift 2
: "${SLURM_ARRAY_TASK_ID:?not a job array task: submit with sbatch --array=0-<N-1>}"

exec "${RUNNER:-runner}" run "$script" \
  --results "$root/shard-$SLURM_ARRAY_TASK_ID" \
  --resume \
  --threads "${SLURM_CPUS_PER_TASK:-1}" \
  "$@"
