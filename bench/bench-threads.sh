#!/usr/bin/env bash
# granpack-solve's speed by thread count: N = 4000 and 32000 (the packings and
# step counts of bench-solver.sh: BENCH_STEPS, BENCH_STEPS_32000) at
# BENCH_THREADS threads (default "1 2"), T threads pinned to cores 0..T-1,
# interleaved BENCH_REPEATS times (default 3), best loop time kept.  One
# thread runs on the first and on the last core alike, and speed(1) is the
# faster core's: a virtual machine's cores can differ in speed for minutes,
# and the first core's alone would flatter (or wrong) the threads.  Prints
# particle-steps/s and the parallel efficiency speed(T) / (T speed(1)), and
# on two cores also speed(2) over the two cores' one-thread speeds summed
# (what two threads could at best do on cores that differ).  Before and
# after the runs, bench/vm_probe says how this machine runs two threads of
# one process then: on a VM whose two CPUs trade cache lines slowly for
# minutes at a time, two threads gain less for as long.
# Measures; never fails on speed.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
. bench/lib.sh
read -ra threads <<<"${BENCH_THREADS:-1 2}"
declare -A data steps loop wall core_loop
steps[4000]=$STEPS_4000 steps[32000]=$STEPS_32000
cores=$(nproc 2>/dev/null || echo 1)

if ! gp_has_threads; then
    echo "this granpack-solve has no --threads option: no threads table"
    exit 0
fi
use=()
for t in "${threads[@]}"; do
    if [ "$t" -gt "$cores" ]; then
        echo "  $t threads: more than the $cores cores here, skipped"
    else
        use+=("$t")
    fi
done
sizes=()
for n in 4000 32000; do
    if d=$(bench_packing $n); then data[$n]=$d sizes+=("$n"); else echo "  N = $n: no packing, skipped"; fi
done

echo "timing granpack-solve --threads T on cores 0..T-1, $REPEATS interleaved repeats:"
vm_probe
for ((r = 1; r <= REPEATS; r++)); do
    for n in "${sizes[@]}"; do
        for t in "${use[@]}"; do
            cpu_sets=("0-$((t - 1))")
            [ "$t" = 1 ] && cpu_sets=(0)
            [ "$t" = 1 ] && [ "$cores" -gt 1 ] && cpu_sets+=("$((cores - 1))")
            for cpus in "${cpu_sets[@]}"; do
                if gp_time "${data[$n]}" "${steps[$n]}" "$cpus" "$t"; then
                    loop[$n,$t]=$(best "${loop[$n,$t]:-}" "$LOOP") wall[$n,$t]=$(best "${wall[$n,$t]:-}" "$WALL")
                    [ "$t" = 1 ] && core_loop[$n,$cpus]=$(best "${core_loop[$n,$cpus]:-}" "$LOOP")
                    echo "  repeat $r/$REPEATS  N = $n  ${steps[$n]} steps  $t thread(s) on core(s) $cpus: loop $LOOP s, whole process $WALL s"
                fi
            done
        done
    done
done

vm_probe
echo
echo "granpack-solve by threads, best of $REPEATS (efficiency = speed(T) / (T speed(1)), from the loop time;"
echo "speed(1) is the faster core's)"
printf '%6s %6s %7s | %8s %16s %10s | %15s\n' N steps threads "loop s" "particle-steps/s" efficiency "whole process s"
for n in "${sizes[@]}"; do
    for t in "${use[@]}"; do
        l=${loop[$n,$t]:-}
        eff=$(awk -v l1="${loop[$n,1]:-}" -v l="$l" -v t="$t" \
            'BEGIN { if (l1 == "" || l == "" || l + 0 == 0) print "-"; else printf "%.2f", l1 / (t * l) }')
        printf '%6s %6s %7s | %8s %16s %10s | %15s\n' "$n" "${steps[$n]}" "$t" "$(secs "$l")" \
            "$(rate "$n" "${steps[$n]}" "$l")" "$eff" "$(secs "${wall[$n,$t]:-}")"
    done
    if [ "$cores" -gt 1 ]; then
        c0=${core_loop[$n,0]:-} c1=${core_loop[$n,$((cores - 1))]:-} l2=${loop[$n,2]:-}
        echo "        one thread, best loop: core 0 $(secs "$c0") s, core $((cores - 1)) $(secs "$c1") s"
        if [ "$cores" = 2 ] && [ -n "$l2" ]; then
            echo "        2 threads against the two cores' speeds summed: $(awk -v a="$c0" -v b="$c1" -v l="$l2" \
                'BEGIN { if (a == "" || b == "" || l + 0 == 0) print "-"; else printf "%.2f", (1 / l) / (1 / a + 1 / b) }')"
        fi
    fi
done
