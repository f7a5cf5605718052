#!/usr/bin/env bash
# One shard of a gearsfd map per task of a Slurm job array.
#
#   jid=$(sbatch --parsable --array=0-7 --cpus-per-task=4 tools/slurm/map.sbatch DIR MAP-ARGS…)
#
# Task I of an array of N tasks runs `gearsfd map MAP-ARGS… --shard I/N --threads $SLURM_CPUS_PER_TASK`
# into DIR/shard-I-of-N.mcap (resuming it when a killed or interrupted attempt left it there). N is
# $SLURM_ARRAY_TASK_COUNT, or $GEARSFD_SHARDS when only some shards are rerun (the line gearsfd merge
# prints sets it). The array indices must be 0 … N−1. gearsfd is found on PATH, or at $GEARSFD_BIN.
#SBATCH --job-name=gearsfd-map
#SBATCH --output=gearsfd-map-%A_%a.out
#SBATCH --cpus-per-task=1
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-(N-1) tools/slurm/map.sbatch DIR MAP-ARGS… (e.g. --vary sfd.clearance_m=80e-6:250e-6:9)" >&2
  exit 2
fi
dir=$1
shift
index=${SLURM_ARRAY_TASK_ID:?map.sbatch runs as a job array: sbatch --array=0-(N-1) …}
count=${GEARSFD_SHARDS:-${SLURM_ARRAY_TASK_COUNT:?no SLURM_ARRAY_TASK_COUNT: set GEARSFD_SHARDS=N}}
threads=${SLURM_CPUS_PER_TASK:-1}
bin=${GEARSFD_BIN:-gearsfd}

mkdir -p "$dir"
out="$dir/shard-$index-of-$count.mcap"
if [ -e "$out" ] || [ -e "$out.partial" ]; then
  set -- "$@" --resume "$out"
else
  set -- "$@" --out "$out"
fi
echo "gearsfd map shard $index/$count on $(hostname) with $threads threads → $out" >&2
# exit 3 (finished, some points failed) is a result, not a failure of the task
status=0
"$bin" map "$@" --shard "$index/$count" --threads "$threads" --quiet --json > "$out.json" || status=$?
if [ "$status" -eq 3 ]; then
  echo "gearsfd map: shard $index finished with failed points (recorded as /failure)" >&2
  exit 0
fi
exit "$status"
