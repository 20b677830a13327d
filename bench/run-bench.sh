#!/usr/bin/env bash
# make bench: runs every bench/bench-*.sh in name order; each prints its own
# measurements, and this prints how long each took.  Benchmarks measure, they
# never fail on a speed target.  Environment knobs (see each script's header):
# BENCH_STEPS, BENCH_STEPS_32000, BENCH_REPEATS, BENCH_THREADS, BENCH_SKIN,
# BENCH_JOB, BENCH_JOB_SEED.
set -u
cd "$(dirname "$0")/.." || exit 1
status=0
t_all=$SECONDS
for script in bench/bench-*.sh; do
    [ -e "$script" ] || continue
    echo "== $script"
    t0=$SECONDS
    bash "$script" || status=1
    echo "== $script: $((SECONDS - t0)) s"
done
echo "== make bench: $((SECONDS - t_all)) s"
exit $status
