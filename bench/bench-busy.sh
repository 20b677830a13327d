#!/usr/bin/env bash
# Threads on a quiet and on a busy machine (issue: threads that never hurt).
#
#   quiet  nothing else runs;
#   busy   a CPU hog pinned to each core (a `while :` shell loop), as when
#          other jobs or users hold the cores.
#
# On each, the dense N = 4000 packing of bench-solver.sh (BENCH_STEPS steps,
# default 2000) on 1 and on 2 threads, in three configurations of the wait:
#
#   default   granpack-solve as it runs: the governor (solver/governor.h) and
#             libgomp's spin bounded to GOMP_SPINCOUNT=10000;
#   no-gov    the bounded spin alone (GRANPACK_GOVERNOR=off);
#   before    what granpack-solve did before both: libgomp's default spin
#             (GOMP_SPINCOUNT=300000) and no governor.  On a busy machine it
#             can be 5-90x slower than one thread, so it runs under a time
#             limit (BENCH_BUSY_LIMIT s, default 60) and shows ">limit".
#
# Then the whole process at N = 32000 (3000 steps, thermo every 100, the
# dump at step 0 and a final one, on a quiet machine): 1 and 2 threads,
# setup and output included, with bench/vm_probe's line before and after (how
# this machine ran two threads of one process then).  Best of BENCH_REPEATS
# (default 3) each.  On a machine with one core there is nothing to show.
# Never fails on speed.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
. bench/lib.sh
STEPS=${BENCH_STEPS:-2000}
LIMIT=${BENCH_BUSY_LIMIT:-60}
cores=$(nproc 2>/dev/null || echo 1)
if [ "$cores" -lt 2 ]; then
    echo "one core: no busy-machine table"
    exit 0
fi
if ! build/granpack-solve --help 2>&1 | grep GRANPACK_GOVERNOR >/dev/null; then
    echo "this granpack-solve has no governor: no busy-machine table"
    exit 0
fi
d4=$(bench_packing 4000) || exit 0

hogs=()
start_hogs() {
    for ((c = 0; c < cores; c++)); do
        # (taskset execs the hog, so that $! is the hog itself)
        if have taskset; then taskset -c "$c" bash -c 'while :; do :; done' & else bash -c 'while :; do :; done' & fi
        hogs+=($!)
    done
    sleep 1
}
stop_hogs() {
    [ ${#hogs[@]} -gt 0 ] && kill "${hogs[@]}" 2>/dev/null
    wait "${hogs[@]}" 2>/dev/null
    hogs=()
}
trap stop_hogs EXIT
trap 'exit 130' INT TERM

# timed CONFIG THREADS DATA STEPS [ARGS...]: sets WALL (whole process, s) and
# LOOP ("" when the run failed or ran past the limit).
timed() {
    local config=$1 threads=$2 data=$3 steps=$4 t0 out rc
    shift 4
    local env=()
    case $config in
    default) env=() ;;
    no-gov) env=(GRANPACK_GOVERNOR=off) ;;
    before) env=(GRANPACK_GOVERNOR=off GOMP_SPINCOUNT=300000) ;;
    esac
    t0=$EPOCHREALTIME
    out=$(env "${env[@]}" timeout "$LIMIT" build/granpack-solve --data "$data" --steps "$steps" --stress tri \
        --pressure "$BENCH_P" --friction "$BENCH_MU" --skin "$BENCH_SKIN" --threads "$threads" "$@" 2>&1)
    rc=$?
    WALL=$(elapsed "$t0")
    LOOP=$(sed -n 's/.* in \([0-9.eE+-]*\) s (loop).*/\1/p' <<<"$out")
    GOVERNED=$(sed -n 's/.*(governed: \([0-9]*\) % of steps on one thread.*/\1/p' <<<"$out")
    if [ $rc -ne 0 ] || [ -z "$LOOP" ]; then
        LOOP="" WALL=""
        [ $rc = 124 ] && LOOP=">$LIMIT" WALL=">$LIMIT"
    fi
}

declare -A best on_one
keep() { # KEY: the best of the repeats; ">limit" only when no repeat finished
    local k=$1
    if [ -z "${best[$k]:-}" ] || [[ ${best[$k]} == ">"* ]]; then
        best[$k]=$LOOP
    elif [ -n "$LOOP" ] && [[ $LOOP != ">"* ]]; then
        best[$k]=$(best "${best[$k]}" "$LOOP")
    fi
    [ -n "${GOVERNED:-}" ] && on_one[$k]=$GOVERNED
}

for machine in quiet busy; do
    [ $machine = busy ] && start_hogs
    for ((r = 1; r <= REPEATS; r++)); do
        timed default 1 "$d4" "$STEPS"; keep "$machine,1,default"
        for config in default no-gov before; do
            GOVERNED=""
            timed $config 2 "$d4" "$STEPS"; keep "$machine,2,$config"
            echo "  $machine, repeat $r/$REPEATS, 2 threads, $config: loop ${LOOP:-failed} s"
        done
    done
    [ $machine = busy ] && stop_hogs
done

echo
echo "N = 4000, $STEPS steps: loop time, best of $REPEATS (s), and its ratio to one thread on the same machine"
printf '%6s %8s %8s | %8s %8s | %s\n' machine threads wait "loop s" "x 1 thr" "steps on one thread"
for machine in quiet busy; do
    one=${best[$machine,1,default]:-}
    printf '%6s %8s %8s | %8s %8s | %s\n' $machine 1 - "$(secs "$one")" 1.00 -
    for config in default no-gov before; do
        l=${best[$machine,2,$config]:-}
        ratio=$(awk -v a="$l" -v b="$one" 'BEGIN { if (a == "" || b == "" || b + 0 == 0) print "-";
            else if (substr(a, 1, 1) == ">") printf ">%.1f", substr(a, 2) / b; else printf "%.2f", a / b }')
        g=${on_one[$machine,2,$config]:-}
        printf '%6s %8s %8s | %8s %8s | %s\n' $machine 2 $config "$l" "$ratio" "${g:+$g %}"
    done
done

if d32=$(bench_packing 32000); then
    declare -A whole
    vm_probe
    for ((r = 1; r <= REPEATS; r++)); do
        for t in 1 2; do
            timed default $t "$d32" 3000 --thermo "$BENCH_DIR/busy.thermo" --thermo-every 100 \
                --dump "$BENCH_DIR/busy.dump" --dump-every 3000
            [ -n "$LOOP" ] && whole[$t]=$(best "${whole[$t]:-}" "$WALL")
            echo "  N = 32000, repeat $r/$REPEATS, $t thread(s): whole process ${WALL:-failed} s"
        done
    done
    vm_probe
    rm -f "$BENCH_DIR/busy.thermo" "$BENCH_DIR/busy.dump"
    echo
    echo "N = 32000, 3000 steps, thermo every 100, dump at steps 0 and 3000, quiet: whole process, best of $REPEATS"
    echo "  1 thread $(secs "${whole[1]:-}") s, 2 threads $(secs "${whole[2]:-}") s: speed-up $(awk -v a="${whole[1]:-}" \
        -v b="${whole[2]:-}" 'BEGIN { if (a == "" || b == "" || b + 0 == 0) print "-"; else printf "%.2f", a / b }')"
fi
