#!/usr/bin/env bash
# make bench: runs every bench/bench-*.sh in name order; each prints its own
# measurements.  Benchmarks measure, they never fail on a speed target.
set -u
cd "$(dirname "$0")/.."
status=0
for script in bench/bench-*.sh; do
    [ -e "$script" ] || continue
    echo "== $script"
    bash "$script" || status=1
done
exit $status
