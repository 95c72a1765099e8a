#!/usr/bin/env bash
# Runs after every array task succeeded (submit.sh: --dependency=afterok:<array job>): merges
# the shards' results into $OUT_ROOT/merged (MCAPs hard-linked) and writes the report there.
#SBATCH --job-name=dipc-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${DIPC:=dipc}" "${OUT_ROOT:?OUT_ROOT: the directory of the shards}"
cd "$OUT_ROOT"
rc=0
"$DIPC" merge shard-* --out merged || rc=$?
# 1 = merged, but not every run succeeded or an expectation failed (see merged/*.metrics.json).
if [ "$rc" -gt 1 ]; then exit "$rc"; fi
"$DIPC" report merged
