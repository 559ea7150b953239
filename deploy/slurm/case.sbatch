#!/bin/bash
# One case of a study per task of a Slurm job array (`supervisor sweep`): task i runs case i into
# its own folder under the sweep's output directory, on one node (a case's three processes, with
# --processes, talk over iceoryx2's shared memory, which is host-local).
#
#   sbatch --array=0-<cases - 1> deploy/slurm/case.sbatch <out dir> <study> [study arguments...]
#
# deploy/slurm/submit.sh counts the cases, submits this array and the collect job after it.
# The output directory must be on a file system every node sees (NFS, Lustre, BeeGFS...).
#SBATCH --job-name=vdyn-case
#SBATCH --ntasks=1
# One core a case in one process; give 2 with --processes (the plant and the controller take
# turns on one, the supervisor records on the other).
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:20:00
#SBATCH --output=vdyn-case-%A_%a.out
set -euo pipefail
out="${1:?usage: sbatch --array=0-<n-1> case.sbatch <out dir> <study> [study arguments...]}"
shift
: "${SLURM_ARRAY_TASK_ID:?not a task of a job array: submit with sbatch --array}"
# The supervisor binary: on the PATH, or named by SUPERVISOR (sbatch passes the environment on).
exec "${SUPERVISOR:-supervisor}" sweep "$@" --case "$SLURM_ARRAY_TASK_ID" --out "$out"
