#!/usr/bin/env bash
# Solver speed against LAMMPS on one core, same dense packing, same physics:
# 4000 frictional spheres (mu 0.2) jammed at P = 1e-2, then 2000 steps of
# fix nph/sphere tri in both codes.  Prints particle-steps per second of each
# and their ratio.  The packing is made once with the engine and cached.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=build/bench
mkdir -p "$dir"
N=4000 STEPS=${BENCH_STEPS:-2000} SKIN=${BENCH_SKIN:-0.3}
one_core() { if command -v taskset >/dev/null; then taskset -c 0 "$@"; else "$@"; fi; }

if [ ! -s "$dir/pack4000.data" ]; then
    echo "making the dense packing (random overlapping start, relaxed 20000 steps at P = 1e-2)..."
    "$dir/make_packing" $N 0.6 1 "$dir/random4000.data"
    build/granpack-solve --data "$dir/random4000.data" --steps 20000 --stress tri --pressure 1e-2 \
        --friction 0.2 --drag 1 --write-data "$dir/pack4000.data" >/dev/null
fi

gp_line=$(one_core build/granpack-solve --data "$dir/pack4000.data" --steps "$STEPS" --stress tri \
    --pressure 1e-2 --friction 0.2 --skin "$SKIN")
gp_loop=$(sed -n 's/.* in \([0-9.]*\) s (loop).*/\1/p' <<<"$gp_line")
echo "granpack: $gp_line"

if ! command -v lmp >/dev/null; then
    echo "lmp not installed (apt-get install lammps): no LAMMPS comparison"
    exit 0
fi
cat > "$dir/bench.lmp" <<LMP
units lj
atom_style sphere
boundary p p p
comm_modify vel yes
read_data $dir/pack4000.data
pair_style gran/hooke/history 1.0 1.0 0.5 0.5 0.2 1
pair_coeff * *
neighbor $SKIN bin
neigh_modify delay 0 every 1 check yes
timestep 0.02
fix 1 all nph/sphere tri 1e-2 1e-2 2.25 pchain 0 ptemp 1
thermo $STEPS
run $STEPS
LMP
lmp_loop=$(OMP_NUM_THREADS=1 one_core lmp -in "$dir/bench.lmp" -log none | sed -n 's/^Loop time of \([0-9.e+-]*\) on.*/\1/p')
echo "lammps:   loop $lmp_loop s for $STEPS steps of $N particles"
awk -v g="$gp_loop" -v l="$lmp_loop" -v n=$N -v s="$STEPS" 'BEGIN {
    pg = n * s / g; pl = n * s / l;
    printf "particle-steps/s: granpack %.4g, lammps %.4g, ratio granpack/lammps %.2f (target 3)\n", pg, pl, pg / pl }'
