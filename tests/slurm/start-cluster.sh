#!/usr/bin/env bash
# start-cluster.sh DIR: starts a one-node Slurm cluster on 127.0.0.1 for the
# tests, as root, with every file (configuration, keys, state, spool, logs,
# sockets) in DIR, which must not exist yet or be empty.  Starts munged,
# slurmctld -D, slurmd -D and slurmrestd (JWT, openapi/v0.0.38) directly
# (PID 1 need not be systemd) on free ports, and records their PIDs in
# DIR/pids, so that stop-cluster.sh DIR stops exactly these daemons.
#
# On success it writes DIR/env (export lines: SLURM_CONF, SLURM_JWT,
# GP_SLURM_REST, GP_SLURM_DIR) and prints it; clients need SLURM_CONF.
# The cluster: one partition "debug" of one node with all cores, MaxArraySize
# 5 (so that a dozen jobs need several arrays), finished jobs kept visible to
# squeue for MinJobAge 600 s (there is no slurmdbd, so sacct does not work).
set -euo pipefail

dir=${1:?usage: start-cluster.sh DIR}
for cmd in munged slurmctld slurmd slurmrestd scontrol; do
    command -v "$cmd" >/dev/null || { echo "start-cluster: $cmd is not installed" >&2; exit 2; }
done
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
[ -z "$(ls -A "$dir")" ] || { echo "start-cluster: $dir is not empty" >&2; exit 2; }
# slurmrestd runs as nobody and must read slurm.conf.
chmod 755 "$dir"
mkdir -p "$dir/munge" "$dir/run" "$dir/log" "$dir/state" "$dir/spool"
chmod 700 "$dir/munge"
chmod 755 "$dir/run" # munged refuses a socket directory others cannot reach
: >"$dir/pids"

fail() {
    echo "start-cluster: $*" >&2
    for f in "$dir"/log/*.log; do
        [ -s "$f" ] && { echo "--- $f" >&2; tail -n 15 "$f" >&2; }
    done
    "$(dirname "$0")/stop-cluster.sh" "$dir" >&2 || true
    exit 1
}

# A free TCP port on 127.0.0.1 above $1 (nothing answers a connect there).
free_port() {
    local p=$1
    while (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; do p=$((p + 1)); done
    echo "$p"
}
base=$((20000 + RANDOM % 20000))
ctld_port=$(free_port "$base")
slurmd_port=$(free_port $((ctld_port + 1)))
rest_port=$(free_port $((slurmd_port + 1)))

# munge: a fresh key (0400), its own socket, in the foreground under our PID.
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$dir/munge/munge.key"
socket=$dir/run/munge.socket.2
munged -F --force --socket="$socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munged.seed" </dev/null >/dev/null 2>&1 &
echo "munged $!" >>"$dir/pids"

# JWT key for slurmrestd's clients (scontrol token signs with it).
dd if=/dev/urandom of="$dir/state/jwt_hs256.key" bs=32 count=1 status=none
chmod 600 "$dir/state/jwt_hs256.key"

host=$(hostname -s)
cpus=$(nproc)
cat >"$dir/slurm.conf" <<EOF
ClusterName=granpack-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket,cred_expire=10
AuthAltTypes=auth/jwt
AuthAltParameters=jwt_key=$dir/state/jwt_hs256.key
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.txt
SchedulerType=sched/builtin
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,sched_interval=1
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
MaxArraySize=5
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=60
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
chmod 644 "$dir/slurm.conf"
export SLURM_CONF=$dir/slurm.conf

for _ in $(seq 100); do [ -S "$socket" ] && break; sleep 0.1; done
[ -S "$socket" ] || fail "munged did not start"

slurmctld -D -i </dev/null >"$dir/log/slurmctld.out" 2>&1 &
echo "slurmctld $!" >>"$dir/pids"
slurmd -D </dev/null >"$dir/log/slurmd.out" 2>&1 &
echo "slurmd $!" >>"$dir/pids"
# slurmrestd refuses to run as root; SLURM_JWT=daemon makes it talk to
# slurmctld with each client's token.
SLURM_JWT=daemon slurmrestd -u nobody -g nogroup -s openapi/v0.0.38 -a rest_auth/jwt \
    "127.0.0.1:$rest_port" </dev/null >"$dir/log/slurmrestd.log" 2>&1 &
echo "slurmrestd $!" >>"$dir/pids"

up=0
for _ in $(seq 300); do
    if scontrol show node "$host" 2>/dev/null | grep -qE 'State=IDLE'; then up=1; break; fi
    sleep 0.1
done
[ "$up" = 1 ] || fail "the node did not become idle"

token=$(scontrol token lifespan=86400 | sed -n 's/^SLURM_JWT=//p')
[ -n "$token" ] || fail "scontrol token gave no token"
rest=http://127.0.0.1:$rest_port
up=0
for _ in $(seq 100); do
    if curl -sf -o /dev/null -H "X-SLURM-USER-NAME: $(id -un)" -H "X-SLURM-USER-TOKEN: $token" \
        "$rest/slurm/v0.0.38/ping"; then up=1; break; fi
    sleep 0.1
done
[ "$up" = 1 ] || fail "slurmrestd does not answer on $rest"

cat >"$dir/env" <<EOF
export SLURM_CONF=$dir/slurm.conf
export SLURM_JWT=$token
export GP_SLURM_REST=$rest
export GP_SLURM_DIR=$dir
EOF
cat "$dir/env"
