#!/usr/bin/env bash
# bench-status.sh: how fast granpack answers on a database of 100,000 jobs.
# Submits a 100-point x 1000-seed campaign (timing the submit), marks a third
# of the jobs done and a few failed, then times `granpack status` and
# `granpack status --json` (five runs each, best and worst).  Acceptance
# item 5 wants status "well under a second".  Measures; never fails on speed.
set -eu
cd "$(dirname "$0")/.."
dir=$(mktemp -d /tmp/gp-bench-status-XXXXXX)
trap 'rm -rf "$dir"' EXIT
db=$dir/bench.db
cat > "$dir/big.json" <<'JSON'
{"name": "bench-100k", "n_particles": 10000, "seeds": 1000,
 "friction": [0, 0.001, 0.01, 0.05, 0.1, 0.2, 0.3, 0.5, 1, 2],
 "initial_kinetic_energy": [0],
 "barostat": {"pdamp": [2.25], "drag": [0], "stress": ["tri"]},
 "protocols": [{"method": "I", "pressure": [1e-1, 5e-2, 2e-2, 1e-2, 1e-3, 5e-4, 1e-4, 1e-5, 1e-6, 1e-7]}]}
JSON
ms() { echo $(( ($(date +%s%N) - $1) / 1000000 )); }
t0=$(date +%s%N)
build/granpack --db "$db" submit "$dir/big.json" > /dev/null
echo "submit of 100000 jobs: $(ms "$t0") ms"
sqlite3 "$db" "UPDATE jobs SET state = 'done' WHERE id % 3 = 0;
               UPDATE jobs SET state = 'failed', failures = 3, error = 'bench' WHERE id % 997 = 1;"
echo "jobs: $(sqlite3 "$db" 'SELECT count(*) FROM jobs'), database $(du -h "$db" | cut -f1)"
for args in "status" "status --json"; do
    best=999999 worst=0
    for i in 1 2 3 4 5; do
        t0=$(date +%s%N)
        # shellcheck disable=SC2086
        build/granpack --db "$db" $args > /dev/null
        t=$(ms "$t0")
        [ "$t" -lt "$best" ] && best=$t
        [ "$t" -gt "$worst" ] && worst=$t
    done
    echo "granpack $args on 100000 jobs: best $best ms, worst $worst ms (of 5)"
done
