#!/usr/bin/env bash
# stop-cluster.sh DIR: stops the test cluster that start-cluster.sh DIR
# started: cancels its jobs and waits for them to end (stopping slurmd does
# not kill running jobs), then stops each daemon it recorded in DIR/pids, by
# PID only, newest first (TERM, then KILL after 10 s).  Leaves DIR in place
# (logs); safe to run twice, and on a half-started cluster.
set -uo pipefail

dir=${1:?usage: stop-cluster.sh DIR}
[ -f "$dir/pids" ] || exit 0
export SLURM_CONF=$dir/slurm.conf

# Alive and still the daemon we started (a PID can be reused).
alive() { [ "$(cat "/proc/$1/comm" 2>/dev/null)" = "$2" ]; }
pid_of() { awk -v n="$1" '$1 == n {print $2}' "$dir/pids"; }

ctld=$(pid_of slurmctld)
if [ -n "$ctld" ] && alive "$ctld" slurmctld && [ -f "$SLURM_CONF" ]; then
    ids=$(squeue -h -o %A -t pending,running,suspended,completing 2>/dev/null | sort -u)
    if [ -n "$ids" ]; then
        # shellcheck disable=SC2086
        scancel $ids 2>/dev/null
        for _ in $(seq 150); do
            [ -z "$(squeue -h -o %A -t pending,running,suspended,completing 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
fi

for name in slurmrestd slurmd slurmctld munged; do
    pid=$(pid_of "$name")
    [ -n "$pid" ] || continue
    alive "$pid" "$name" || continue
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 100); do alive "$pid" "$name" || break; sleep 0.1; done
    alive "$pid" "$name" && kill -KILL "$pid" 2>/dev/null
done
# Reap what we started, when stop runs in the shell that started it.
wait 2>/dev/null
: >"$dir/pids"
exit 0
