# shellcheck shell=bash disable=SC2034  # LOOP and WALL are results for the callers
# bench/lib.sh: what the solver benchmarks share (sourced by bench-solver.sh,
# bench-threads.sh and bench-job.sh; not a benchmark itself).
#
#   bench_packing N      the cached dense jammed packing of N spheres (4000 or
#                        32000): prints its path, making it first if missing
#   gp_time DATA STEPS CPUS THREADS
#   lmp_time DATA STEPS  one timed run of each code; set LOOP and WALL (seconds,
#                        or "" when the run failed or its output did not parse)
#   best A B             the smaller of two times ("" counts as missing)
#   vm_probe             one line: how this machine runs two threads of one
#                        process right now (bench/vm_probe.c), beside the
#                        two-thread rows (nothing on one core)
#
# Every timed process is pinned with taskset (one core unless asked for more)
# and timed twice: its own loop figure, and the whole process (start, reading
# the data file, setup, exit) from the shell's clock around it.
#
# Environment: BENCH_SKIN (Verlet skin of the timed runs, default 0.3);
# BENCH_STEPS (steps at N = 4000, default 2000), BENCH_STEPS_32000 (default a
# quarter of BENCH_STEPS) and BENCH_REPEATS (default 3), as STEPS_4000,
# STEPS_32000 and REPEATS.

export LC_ALL=C  # a '.' decimal point in $EPOCHREALTIME and in awk
BENCH_DIR=build/bench
BENCH_SKIN=${BENCH_SKIN:-0.3}
STEPS_4000=${BENCH_STEPS:-2000}
STEPS_32000=${BENCH_STEPS_32000:-$(((STEPS_4000 + 3) / 4))}
REPEATS=${BENCH_REPEATS:-3}
# The physics of every packing and timed run: mu 0.2, tri stress at P = 1e-2.
BENCH_MU=0.2
BENCH_P=1e-2
mkdir -p "$BENCH_DIR"

have() { command -v "$1" >/dev/null 2>&1; }

vm_probe() {
    [ "$(nproc 2>/dev/null || echo 1)" -gt 1 ] && [ -x "$BENCH_DIR/vm_probe" ] || return 0
    pinned 0,1 "$BENCH_DIR/vm_probe" | sed 's/^/  /'
}

# pinned CPUS CMD...: run CMD on the cores CPUS ("0", "0,1"), if taskset exists.
pinned() {
    local cpus=$1
    shift
    if have taskset; then taskset -c "$cpus" "$@"; else "$@"; fi
}

# Does this granpack-solve know --threads?  (The scripts must run against
# whatever engine is built.)  grep reads the whole help: with -q it would stop
# at the first match, and the solver, still writing, would die of SIGPIPE,
# which pipefail reports as "no".
gp_has_threads() { build/granpack-solve --help 2>&1 | grep -- '--threads' >/dev/null; }

# LAMMPS data file: drop the three image-flag columns of the Atoms section,
# which write_data writes and granpack-solve's reader (before its fix) could
# not take.  Coordinates are wrapped into the box either way, so nothing is lost.
strip_image_flags() {
    awk '/^Atoms/ { atoms = 1; print; next }
         /^[A-Za-z]/ { atoms = 0 }
         atoms && NF == 10 { print $1, $2, $3, $4, $5, $6, $7; next }
         { print }' "$1"
}

# The packings.  4000: random overlapping spheres at phi 0.6 (bench/make_packing),
# relaxed by granpack-solve for 20000 steps at P = 1e-2 with drag 1, which jams
# them.  32000: that packing replicated 2 x 2 x 2 by lmp (a replicated jammed
# packing is jammed).  Each is rebuilt when missing (and the 32000 one when
# older than the 4000 one); files are written under a temporary name first so
# that an interrupted build leaves nothing half-made.
bench_packing() {
    local n=$1
    local out="$BENCH_DIR/pack-n$n-mu$BENCH_MU-p$BENCH_P.data"
    case $n in
    4000)
        [ -s "$out" ] && { echo "$out"; return 0; }
        if [ ! -x "$BENCH_DIR/make_packing" ]; then
            echo "bench: $BENCH_DIR/make_packing is missing (run make bench)" >&2
            return 1
        fi
        echo "  making the 4000-sphere packing: random overlapping start at phi 0.6, relaxed 20000 steps at P = $BENCH_P (about 15 s)..." >&2
        "$BENCH_DIR/make_packing" 4000 0.6 1 "$BENCH_DIR/random4000.data" || return 1
        build/granpack-solve --data "$BENCH_DIR/random4000.data" --steps 20000 --stress tri \
            --pressure "$BENCH_P" --friction "$BENCH_MU" --drag 1 --skin 0.3 \
            --write-data "$out.tmp" >/dev/null || return 1
        mv "$out.tmp" "$out"
        ;;
    32000)
        local src
        src=$(bench_packing 4000) || return 1
        [ -s "$out" ] && [ ! "$src" -nt "$out" ] && { echo "$out"; return 0; }
        if ! have lmp; then
            echo "bench: the 32000-sphere packing is made by lmp (replicate 2 2 2), which is not installed" >&2
            return 1
        fi
        echo "  making the 32000-sphere packing: lmp replicate 2 2 2 of $src..." >&2
        printf '%s\n' "units lj" "atom_style sphere" "boundary p p p" "read_data $src" \
            "replicate 2 2 2" "write_data $out.lmp nocoeff" > "$BENCH_DIR/replicate.lmp"
        if ! OMP_NUM_THREADS=1 lmp -in "$BENCH_DIR/replicate.lmp" -log none -screen none -nocite >&2 ||
            ! strip_image_flags "$out.lmp" > "$out.tmp"; then
            rm -f "$out.lmp" "$out.tmp"
            return 1
        fi
        rm -f "$out.lmp"
        mv "$out.tmp" "$out"
        ;;
    *)
        echo "bench: no packing recipe for N = $n (4000 or 32000)" >&2
        return 1
        ;;
    esac
    echo "$out"
}

# elapsed T0: seconds since T0 (an $EPOCHREALTIME reading).
elapsed() { awk -v a="$1" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.3f", b - a }'; }

# gp_time DATA STEPS CPUS THREADS: granpack-solve's validation mode, the
# benchmark's physics.  LOOP is its "(loop)" figure.
gp_time() {
    local data=$1 steps=$2 cpus=$3 threads=$4 out t0 rc
    local args=(--data "$data" --steps "$steps" --stress tri --pressure "$BENCH_P"
        --friction "$BENCH_MU" --skin "$BENCH_SKIN")
    if gp_has_threads; then
        args+=(--threads "$threads")
    elif [ "$threads" != 1 ]; then
        LOOP="" WALL=""
        return 1
    fi
    t0=$EPOCHREALTIME
    out=$(pinned "$cpus" build/granpack-solve "${args[@]}" 2>&1)
    rc=$?
    WALL=$(elapsed "$t0")
    LOOP=$(sed -n 's/.* in \([0-9.eE+-]*\) s (loop).*/\1/p' <<<"$out")
    if [ $rc -ne 0 ] || [ -z "$LOOP" ]; then
        echo "    granpack-solve failed (exit $rc): $(tail -n 1 <<<"$out")" >&2
        LOOP="" WALL=""
        return 1
    fi
}

# lmp_time DATA STEPS: the same run in LAMMPS on one core (-in file, no Python).
# LOOP is its "Loop time of X", checked to be for STEPS steps.
lmp_time() {
    local data=$1 steps=$2 in out t0 rc
    in="$BENCH_DIR/bench-$(basename "$data" .data).lmp"
    cat > "$in" <<LMP
units lj
atom_style sphere
boundary p p p
comm_modify vel yes
read_data $data
pair_style gran/hooke/history 1.0 1.0 0.5 0.5 $BENCH_MU 1
pair_coeff * *
neighbor $BENCH_SKIN bin
neigh_modify delay 0 every 1 check yes
timestep 0.02
fix 1 all nph/sphere tri $BENCH_P $BENCH_P 2.25 pchain 0 ptemp 1
thermo $steps
run $steps
LMP
    t0=$EPOCHREALTIME
    out=$(OMP_NUM_THREADS=1 pinned 0 lmp -in "$in" -log none -nocite 2>&1)
    rc=$?
    WALL=$(elapsed "$t0")
    LOOP=$(sed -n "s/^Loop time of \([0-9.eE+-]*\) on 1 procs for $steps steps.*/\1/p" <<<"$out")
    if [ $rc -ne 0 ] || [ -z "$LOOP" ]; then
        echo "    lmp failed (exit $rc): $(grep -m 1 ERROR <<<"$out" || tail -n 1 <<<"$out")" >&2
        LOOP="" WALL=""
        return 1
    fi
}

best() {
    if [ -z "$1" ]; then echo "$2"; elif [ -z "$2" ]; then echo "$1"; else
        awk -v a="$1" -v b="$2" 'BEGIN { print (a + 0 < b + 0) ? a : b }'
    fi
}

# secs T: a time to the millisecond, "-" when missing.
secs() { if [ -z "$1" ]; then echo -; else printf '%.3f' "$1"; fi; }

# ratio A B: A / B to two decimals, "-" when either is missing.
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (a == "" || a == "-" || b == "" || b == "-" || b + 0 == 0) print "-"; else printf "%.2f", a / b }'; }

# rate N STEPS T: particle-steps per second, "-" when T is missing.
rate() { awk -v n="$1" -v s="$2" -v t="$3" 'BEGIN { if (t == "" || t + 0 == 0) print "-"; else printf "%.3g", n * s / t }'; }
