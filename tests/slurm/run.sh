#!/usr/bin/env bash
# The Slurm scale-out test (docs/cluster.md): starts a private single-node Slurm cluster from
# Debian's slurm-wlm and munge (munged, slurmctld and slurmd on localhost, non-default ports,
# config and state in a temp dir, no systemd), submits examples/cluster/mc40.dipc (40 runs) as a
# job array of 4 tasks plus the dependent merge + report job (examples/cluster/submit.sh), waits,
# and asserts that the merged <plan>.metrics.json equals a local unsharded run byte for byte.
# Every daemon it started is stopped by its pid on exit, also on failure.
#
#   tests/slurm/run.sh            # needs root, slurm-wlm and munge; target/release/dipc, target/fmu
# Exit codes: 0 passed, 1 failed, 77 skipped (no Slurm installed, or not root).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
dipc="${DIPC:-$root/target/release/dipc}"
exp="$root/examples/cluster/mc40.dipc"
shards=4

for tool in munged mungekey slurmctld slurmd sbatch squeue sinfo scontrol; do
    if ! command -v "$tool" >/dev/null; then
        echo "skip: \`$tool\` not found (apt-get install slurm-wlm munge)"
        exit 77
    fi
done
if [ "$(id -u)" != 0 ]; then
    if sudo -n true 2>/dev/null; then
        exec sudo -n --preserve-env=DIPC,DIPC_FMU_DIR,CI bash "${BASH_SOURCE[0]}" "$@"
    fi
    echo "skip: slurmd must run as root to start jobs (and sudo -n is not available)"
    exit 77
fi
[ -x "$dipc" ] || { echo "error: $dipc missing (cargo build --release -p dipc-cli)"; exit 1; }
# The FMUs, when they are not at target/fmu (cargo xtask test passes where it built them).
if [ -n "${DIPC_FMU_DIR:-}" ]; then export DIPC_RUN_ARGS="--fmu-path $DIPC_FMU_DIR"; fi

tmp="$(mktemp -d /tmp/dipc-slurm.XXXXXX)"
pids=()
cleanup() {
    local rc=$?
    # Stop what this script started, by pid: the daemons, newest first.
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill "${pids[i]}" 2>/dev/null || true
    done
    for p in "${pids[@]}"; do
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$p" 2>/dev/null || true
    done
    if [ "$rc" != 0 ]; then
        echo "---- logs ($tmp) ----"
        tail -n 20 "$tmp"/*.log "$tmp"/out/logs/* 2>/dev/null || true
    fi
    rm -rf "$tmp"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# Free TCP ports above the defaults (6817/6818), so another Slurm on the machine is untouched.
port() {
    python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
ctld_port=$(port)
slurmd_port=$(port)
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(port); done

mkdir -p "$tmp/state" "$tmp/spool" "$tmp/munge" "$tmp/out"
chmod 700 "$tmp/munge"
mungekey --create --keyfile="$tmp/munge/munge.key" >/dev/null
munged --socket="$tmp/munge/munge.socket" --key-file="$tmp/munge/munge.key" \
    --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munged.log" \
    --seed-file="$tmp/munge/munge.seed" --force
for _ in $(seq 50); do [ -s "$tmp/munge/munged.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$tmp/munge/munged.pid")")

cpus=$(nproc)
cat >"$tmp/slurm.conf" <<CONF
ClusterName=dipctest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool/slurmd-%n
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$tmp/slurm.conf"

slurmctld -D -i -f "$SLURM_CONF" >>"$tmp/slurmctld.log" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$SLURM_CONF" >>"$tmp/slurmd.log" 2>&1 &
pids+=($!)
up=""
for _ in $(seq 300); do
    state=$(sinfo -h -n localhost -o %T 2>/dev/null || true)
    case "$state" in idle*|mix*|alloc*) up=1; break ;; esac
    sleep 0.2
done
[ -n "$up" ] || { echo "error: the Slurm node did not come up (state '$state')"; exit 1; }
echo "== slurm up: slurmctld :$ctld_port, slurmd :$slurmd_port, $cpus CPUs ($tmp)"

start=$(date +%s)
# The local, unsharded reference run (the same relative --out name as the merge).
mkdir -p "$tmp/local"
# shellcheck disable=SC2086  # DIPC_RUN_ARGS: words, as in shard.sbatch
(cd "$tmp/local" && "$dipc" run "$exp" --out merged --quiet --jobs "$cpus" ${DIPC_RUN_ARGS:-}) || [ $? = 1 ]
local_s=$(($(date +%s) - start))

read -r array merge < <(DIPC="$dipc" "$root/examples/cluster/submit.sh" "$exp" "$shards" "$tmp/out")
echo "== submitted array job $array ($shards tasks) and merge job $merge"
for _ in $(seq 1200); do
    if [ -z "$(squeue -h -j "$array,$merge" -o %i 2>/dev/null)" ]; then break; fi
    sleep 0.25
done
[ -z "$(squeue -h -j "$array,$merge" -o %i 2>/dev/null)" ] || { echo "error: jobs still queued after 300 s"; squeue; exit 1; }
echo "== jobs done in $(($(date +%s) - start - local_s)) s (local unsharded run: $local_s s)"

for k in $(seq 0 $((shards - 1))); do
    f="$tmp/out/shard-$k/mc40.metrics.json"
    [ -s "$f" ] || { echo "error: shard $k wrote no results ($f)"; exit 1; }
    grep -q "\"index\": $k" "$f" || { echo "error: $f is not shard $k"; exit 1; }
done
merged="$tmp/out/merged/mc40.metrics.json"
[ -s "$merged" ] || { echo "error: the merge job wrote no $merged"; cat "$tmp/out/logs/merge.out" || true; exit 1; }
[ -s "$tmp/out/merged/report.md" ] || { echo "error: the merge job wrote no report.md"; exit 1; }
if ! cmp "$merged" "$tmp/local/merged/mc40.metrics.json"; then
    diff "$merged" "$tmp/local/merged/mc40.metrics.json" | head -n 20
    echo "error: the merged results differ from the local unsharded run"
    exit 1
fi
runs=$(grep -c '"name": "seed' "$merged")
[ "$runs" = 40 ] || { echo "error: $runs runs merged, expected 40"; exit 1; }
echo "ok: $shards Slurm array tasks merged into $runs runs equal to the unsharded run, report written"
