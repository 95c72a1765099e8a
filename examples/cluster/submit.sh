#!/usr/bin/env bash
# Submit an experiment as a Slurm job array of N shards plus a dependent merge + report job.
#   examples/cluster/submit.sh EXP N OUT_ROOT [extra sbatch options...]
# EXP and OUT_ROOT must be on storage every node sees (docs/cluster.md). DIPC (default: `dipc`
# on PATH) names the binary. Prints the two job ids: "<array job> <merge job>".
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: $0 EXP N OUT_ROOT [sbatch options...]" >&2
    exit 2
fi
exp="$(realpath "$1")"
n="$2"
out="$(realpath -m "$3")"
shift 3
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$out/logs"
export DIPC="${DIPC:-dipc}" EXP="$exp" OUT_ROOT="$out"
array=$(sbatch --parsable --export=ALL --array="0-$((n - 1))" \
    --output="$out/logs/shard-%a.out" "$@" "$here/shard.sbatch")
array="${array%%;*}"
merge=$(sbatch --parsable --export=ALL --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --output="$out/logs/merge.out" "$@" "$here/merge.sbatch")
merge="${merge%%;*}"
echo "$array $merge"
