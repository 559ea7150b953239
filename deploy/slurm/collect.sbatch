#!/bin/bash
# After the case array: merge the finished cases into the study's tables (the same bytes as the
# one-command study), or fail naming the missing cases (rerun them with
# `sbatch --array=<list> deploy/slurm/case.sbatch ...`).
#
#   sbatch --dependency=afterany:<array job id> deploy/slurm/collect.sbatch <out dir> <study> [study arguments...]
#SBATCH --job-name=vdyn-collect
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:20:00
#SBATCH --output=vdyn-collect-%j.out
set -euo pipefail
out="${1:?usage: sbatch collect.sbatch <out dir> <study> [study arguments...]}"
shift
exec "${SUPERVISOR:-supervisor}" sweep "$@" --collect "$out"
