#!/bin/bash
# Submits a study as a Slurm job array, a case a task, and the job that collects the tables
# once every task has ended:
#
#   deploy/slurm/submit.sh <out dir> <study> [study arguments...]
#   deploy/slurm/submit.sh /shared/vdyn/results results
#   deploy/slurm/submit.sh /shared/vdyn/sens sensitivity scenarios/3dof_20ms.toml --samples 20
#
# Extra sbatch options (a partition, an account) go in SBATCH_EXTRA, e.g.
# SBATCH_EXTRA="--partition=short". At most 100 tasks run at once (%100); change MAX_AT_ONCE.
set -euo pipefail
out="${1:?usage: submit.sh <out dir> <study> [study arguments...]}"
shift
here="$(cd "$(dirname "$0")" && pwd)"
supervisor="${SUPERVISOR:-supervisor}"
cases="$("$supervisor" sweep "$@" --list | wc -l)"
if [ "$cases" -eq 0 ]; then
  echo "the study has no cases" >&2
  exit 1
fi
mkdir -p "$out"
# shellcheck disable=SC2086 # SBATCH_EXTRA is a list of options
array="$(sbatch --parsable ${SBATCH_EXTRA:-} --array="0-$((cases - 1))%${MAX_AT_ONCE:-100}" \
  "$here/case.sbatch" "$out" "$@")"
array="${array%%;*}"
# shellcheck disable=SC2086
collect="$(sbatch --parsable ${SBATCH_EXTRA:-} --dependency="afterany:$array" \
  "$here/collect.sbatch" "$out" "$@")"
echo "$cases cases: array job $array, collect job ${collect%%;*}; tables in $out"
