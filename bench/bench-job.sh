#!/usr/bin/env bash
# A whole method I job, both codes, one core each: N = 500 spheres from a
# dilute overlapping random start (phi0 0.05) compressed to jamming at
# P = 1e-2, mu 0.2, tri, Pdamp 2.25, drag 0 -- the point "I-mu0.2-P1e-2" of
# make validate, one seed (BENCH_JOB_SEED, default 1).  granpack-solve runs the
# job (its result JSON gives steps and wall_seconds); LAMMPS runs it through
# tests/validation/lmp_pack.py (the same protocol and jamming detector, driven
# from Python), whose log gives the Loop time of each of its runs.  The two may
# take different numbers of steps to jam, so the cost is compared per
# particle-step.  About 20 s here; BENCH_JOB=0 skips it.  Never fails on speed.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1
. bench/lib.sh
if [ "${BENCH_JOB:-1}" = 0 ]; then
    echo "BENCH_JOB=0: method I job benchmark skipped"
    exit 0
fi
N=500 SEED=${BENCH_JOB_SEED:-1}
dir=$BENCH_DIR/job
mkdir -p "$dir"
rm -f "$dir"/*
# json FILE EXPR: one value of a JSON file (EXPR in Python, the object is r).
json() { /usr/bin/python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"; }
us() { awk -v t="$1" -v s="$2" -v n=$N 'BEGIN { if (t == "" || s + 0 == 0) print "-"; else printf "%.4f", 1e6 * t / (s * n) }'; }

echo "method I job: N = $N, mu $BENCH_MU, P $BENCH_P, seed $SEED, overlapping random start at phi0 0.05, tri, Pdamp 2.25, drag 0"
cat > "$dir/job.json" <<JSON
{"n_particles": $N, "seed": $SEED, "friction": $BENCH_MU,
 "barostat": {"pdamp": 2.25, "drag": 0.0, "stress": "tri"},
 "protocol": {"method": "I", "pressure": $BENCH_P},
 "initial": {"placement": "overlapping"},
 "output": {"final_data": "$dir/granpack.data"}}
JSON
echo "  granpack-solve $dir/job.json (one core)..."
t0=$EPOCHREALTIME
pinned 0 build/granpack-solve "$dir/job.json" -o "$dir/result.json" 2>"$dir/granpack.err"
rc=$?
gp_whole=$(elapsed "$t0")
gp_steps="" gp_wall="" gp_phi=-
if [ $rc -eq 0 ] && [ -s "$dir/result.json" ]; then
    gp_steps=$(json "$dir/result.json" 'r["steps"]')
    gp_wall=$(json "$dir/result.json" 'r["wall_seconds"]')
    gp_phi=$(json "$dir/result.json" '"%.4f" % r["states"][-1]["phi"]')
    echo "    jammed at phi $gp_phi after $gp_steps steps: wall_seconds $(secs "$gp_wall"), whole process $gp_whole s"
else
    echo "    granpack-solve failed (exit $rc): $(tail -n 1 "$dir/granpack.err")"
fi

lmp_steps="" lmp_loop="" lmp_whole="" lmp_phi=-
if ! /usr/bin/python3 -c 'import lammps; lammps.lammps(cmdargs=["-log", "none", "-screen", "none"]).close()' 2>/dev/null; then
    echo "  LAMMPS's Python module is missing (apt-get install python3-lammps liblammps-dev): granpack only"
else
    echo "  tests/validation/lmp_pack.py --n $N --seed $SEED --mu $BENCH_MU --pressure $BENCH_P (one core)..."
    t0=$EPOCHREALTIME
    OMP_NUM_THREADS=1 pinned 0 /usr/bin/python3 tests/validation/lmp_pack.py --n $N --seed "$SEED" \
        --mu "$BENCH_MU" --pressure "$BENCH_P" --data "$dir/lammps.data" --log "$dir/lammps.log" \
        >"$dir/lammps.json" 2>"$dir/lammps.err"
    rc=$?
    lmp_whole=$(elapsed "$t0")
    if [ $rc -eq 0 ] && [ -s "$dir/lammps.json" ]; then
        lmp_phi=$(json "$dir/lammps.json" '"%.4f" % r["phi"]')
        lmp_steps=$(json "$dir/lammps.json" 'r["steps"]')
        # "Loop time of X on 1 procs for S steps with N atoms", one per run.
        read -r lmp_loop runs loop_steps < <(awk '/^Loop time of/ { t += $4; n++; s += $9 }
            END { printf "%.6f %d %d\n", t, n, s }' "$dir/lammps.log")
        echo "    jammed at phi $lmp_phi after $lmp_steps steps in $runs runs: Loop time total $(secs "$lmp_loop") s, whole process $lmp_whole s"
        [ "$loop_steps" = "$lmp_steps" ] || echo "    (its log's runs add up to $loop_steps steps, not $lmp_steps)"
    else
        echo "    lmp_pack.py failed (exit $rc): $(tail -n 1 "$dir/lammps.err")"
        lmp_whole=""
    fi
fi

echo
echo "method I job, us/particle-step = 1e6 seconds / (steps N); ratio = granpack/lammps particle-steps/s"
printf '%-28s %8s %8s %10s %10s | %15s %10s\n' "" steps phi seconds us/p-step "whole process s" us/p-step
printf '%-28s %8s %8s %10s %10s | %15s %10s\n' "granpack (result wall)" "${gp_steps:--}" "$gp_phi" \
    "$(secs "$gp_wall")" "$(us "$gp_wall" "$gp_steps")" "$(secs "$gp_whole")" "$(us "$gp_whole" "$gp_steps")"
printf '%-28s %8s %8s %10s %10s | %15s %10s\n' "lammps (sum of Loop times)" "${lmp_steps:--}" "$lmp_phi" \
    "$(secs "$lmp_loop")" "$(us "$lmp_loop" "$lmp_steps")" "$(secs "$lmp_whole")" "$(us "$lmp_whole" "$lmp_steps")"
printf '%-28s %8s %8s %10s %10s | %15s %10s\n' "granpack/lammps" "" "" "" \
    "$(ratio "$(us "$lmp_loop" "$lmp_steps")" "$(us "$gp_wall" "$gp_steps")")" "" \
    "$(ratio "$(us "$lmp_whole" "$lmp_steps")" "$(us "$gp_whole" "$gp_steps")")"
echo "(granpack's wall_seconds covers all of the job but the process start-up; lammps' Loop times"
echo " leave out the setup of each of its runs, one per check interval, and the Python detector"
echo " between them, which its whole process counts)"
