#!/usr/bin/env bash
# One task of the job array: shard $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT of the plan.
# Submitted by submit.sh (which sets DIPC, EXP, OUT_ROOT); docs/cluster.md explains the layout.
# --resume: a preempted or failed task is simply resubmitted (`scontrol requeue`, or sbatch
# --array=K again) and skips the runs it had completed.
#SBATCH --job-name=dipc-shard
#SBATCH --cpus-per-task=1
#SBATCH --requeue
set -euo pipefail
: "${DIPC:=dipc}" "${EXP:?EXP: the experiment script or plan .json}" "${OUT_ROOT:?OUT_ROOT: a directory on shared storage}"
k="$SLURM_ARRAY_TASK_ID"
n="$SLURM_ARRAY_TASK_COUNT"
rc=0
"$DIPC" run "$EXP" --shard "$k/$n" --resume --out "$OUT_ROOT/shard-$k" --quiet \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" ${DIPC_RUN_ARGS:-} || rc=$?
# 1 = some run failed or an expectation does not hold: that is a result (the merge reports it),
# not a failed task. 2 = an error before running (bad plan, FMU not found): the task failed.
if [ "$rc" -gt 1 ]; then exit "$rc"; fi
