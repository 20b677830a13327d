#!/usr/bin/env bash
# Solver speed against LAMMPS, side by side in one run, one core each
# (taskset -c 0), same dense jammed packing, same physics: frictional spheres
# (mu 0.2), gran/hooke/history, fix nph/sphere tri at P = 1e-2, skin 0.3.
# N = 4000 (BENCH_STEPS steps, default 2000) and N = 32000 (BENCH_STEPS_32000,
# default a quarter of BENCH_STEPS).  The runs are interleaved (granpack, lmp,
# granpack, lmp, ...) BENCH_REPEATS times (default 3) and the best of each is
# kept, both of the code's own loop time and of the whole process.  Prints a
# table with granpack/lammps particle-steps/s (= lammps time / granpack time,
# granpack's speed-up; the target is 3).  Measures; never fails on a target.
# Packings are cached in build/bench/ (bench/lib.sh).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
. bench/lib.sh
declare -A data steps gp_loop gp_wall lmp_loop lmp_wall
steps[4000]=$STEPS_4000 steps[32000]=$STEPS_32000
sizes=()

echo "packings (cached in $BENCH_DIR/):"
for n in 4000 32000; do
    if d=$(bench_packing $n); then
        data[$n]=$d
        sizes+=("$n")
        echo "  N = $n: $d"
    else
        echo "  N = $n: no packing, skipped"
    fi
done
with_lmp=1
have lmp || { with_lmp=0; echo "lmp not installed (apt-get install lammps): granpack only"; }

echo "timing, one core each, $REPEATS interleaved repeats:"
for ((r = 1; r <= REPEATS; r++)); do
    for n in "${sizes[@]}"; do
        s=${steps[$n]}
        if gp_time "${data[$n]}" "$s" 0 1; then
            gp_loop[$n]=$(best "${gp_loop[$n]:-}" "$LOOP") gp_wall[$n]=$(best "${gp_wall[$n]:-}" "$WALL")
            echo "  repeat $r/$REPEATS  N = $n  $s steps  granpack: loop $LOOP s, whole process $WALL s"
        fi
        [ $with_lmp = 1 ] || continue
        if lmp_time "${data[$n]}" "$s"; then
            lmp_loop[$n]=$(best "${lmp_loop[$n]:-}" "$LOOP") lmp_wall[$n]=$(best "${lmp_wall[$n]:-}" "$WALL")
            echo "  repeat $r/$REPEATS  N = $n  $s steps  lammps:   loop $LOOP s, whole process $WALL s"
        fi
    done
done

echo
echo "solver speed, one core each, best of $REPEATS; ratio = granpack/lammps particle-steps/s"
echo "(= lammps time / granpack time, granpack's speed-up; target 3, not enforced)"
printf '%6s %6s | %-36s | %-36s\n' "" "" "loop (the codes' own timers)" "whole process (start to exit)"
printf '%6s %6s | %10s %10s %14s | %10s %10s %14s\n' N steps "granpack s" "lammps s" "granpack/lmp" \
    "granpack s" "lammps s" "granpack/lmp"
for n in "${sizes[@]}"; do
    printf '%6s %6s | %10s %10s %14s | %10s %10s %14s\n' "$n" "${steps[$n]}" \
        "$(secs "${gp_loop[$n]:-}")" "$(secs "${lmp_loop[$n]:-}")" "$(ratio "${lmp_loop[$n]:-}" "${gp_loop[$n]:-}")" \
        "$(secs "${gp_wall[$n]:-}")" "$(secs "${lmp_wall[$n]:-}")" "$(ratio "${lmp_wall[$n]:-}" "${gp_wall[$n]:-}")"
done
echo "particle-steps/s (loop):"
for n in "${sizes[@]}"; do
    r=$(ratio "${lmp_loop[$n]:-}" "${gp_loop[$n]:-}")
    verdict=$(awk -v r="$r" 'BEGIN { print (r == "-") ? "-" : (r + 0 >= 3) ? "met" : "not met" }')
    echo "  N = $n: granpack $(rate "$n" "${steps[$n]}" "${gp_loop[$n]:-}"), lammps $(rate "$n" "${steps[$n]}" "${lmp_loop[$n]:-}"): granpack/lammps $r, target 3 $verdict"
done
echo "(the whole process includes reading the data file and the setup before the loop)"
t0=$EPOCHREALTIME
if [ $with_lmp = 1 ] && OMP_NUM_THREADS=1 pinned 0 lmp -in /dev/null -log none -screen none -nocite >/dev/null 2>&1; then
    echo "(lmp with an empty input takes $(elapsed "$t0") s here: its MPI start-up and exit)"
fi
