#!/usr/bin/env bash
# Merge the shards of a gearsfd map once its array job has finished:
#
#   sbatch --dependency=afterok:$jid --kill-on-invalid-dep=yes tools/slurm/merge.sbatch DIR OUT.mcap [MERGE-ARGS…]
#
# runs `gearsfd merge DIR/shard-*-of-*.mcap -o OUT.mcap MERGE-ARGS…`. A missing or incomplete shard fails
# the job with the `sbatch --array=… tools/slurm/map.sbatch …` line that reruns it (in the job's output).
# gearsfd is found on PATH, or at $GEARSFD_BIN.
#SBATCH --job-name=gearsfd-merge
#SBATCH --output=gearsfd-merge-%j.out
#SBATCH --cpus-per-task=1
set -euo pipefail

if [ $# -lt 2 ]; then
  echo "usage: sbatch --dependency=afterok:JOBID tools/slurm/merge.sbatch DIR OUT.mcap [MERGE-ARGS…]" >&2
  exit 2
fi
dir=$1
out=$2
shift 2
bin=${GEARSFD_BIN:-gearsfd}
shopt -s nullglob
shards=("$dir"/shard-*-of-*.mcap)
if [ ${#shards[@]} -eq 0 ]; then
  echo "merge.sbatch: no shards in $dir (expected $dir/shard-I-of-N.mcap)" >&2
  exit 1
fi
status=0
"$bin" merge "${shards[@]}" -o "$out" "$@" || status=$?
# exit 3: merged, some points failed (recorded as /failure)
[ "$status" -eq 3 ] && exit 0
exit "$status"
