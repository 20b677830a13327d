#!/usr/bin/env bash
# bench-estimate.sh: the dry run's cost estimate against the wall time of the
# run it estimates (issue 29's acceptance: within 0.5-2x on a fresh database).
# A small campaign (method I, drag 0, N = 150 and 300, P_a = 1e-2 and 1e-3,
# 2 seeds: 8 jobs, some 30 s of one core) on a fresh database: the sum of
# `submit --dry-run --json -j 1`'s estimated_seconds, then `run -j 1`'s wall
# time, and their ratio; then the estimate of the same jobs again, fitted to
# the done jobs.  Measures; never fails on the ratio.
set -eu
cd "$(dirname "$0")/.."
export LC_ALL=C
dir=$(mktemp -d /tmp/gp-bench-estimate-XXXXXX)
trap 'rm -rf "$dir"' EXIT
db=$dir/bench.db
cat > "$dir/small.json" <<'JSON'
{"name": "bench-estimate", "n_particles": [150, 300], "seeds": 2, "friction": [0.2],
 "barostat": {"pdamp": [2.25], "drag": [0.0], "stress": ["tri"]},
 "protocols": [{"method": "I", "pressure": [1e-2, 1e-3]}]}
JSON
sum() { python3 -c 'import json,sys; print("%.2f" % sum(j["estimated_seconds"] for j in json.load(sys.stdin)))'; }
est=$(build/granpack --db "$db" submit --dry-run --json -j 1 "$dir/small.json" | sum)
build/granpack --db "$db" submit "$dir/small.json" > /dev/null
t0=$(date +%s%N)
build/granpack --db "$db" run -j 1 > /dev/null 2>&1 || echo "run failed"
wall=$(awk -v a="$t0" -v b="$(date +%s%N)" 'BEGIN { printf "%.2f", (b - a) / 1e9 }')
echo "fresh database: estimate $est s, run -j 1 $wall s, estimate / wall $(awk -v e="$est" -v w="$wall" 'BEGIN { printf "%.2f", e / w }')"
# the same jobs under another name, priced with the fit to the done jobs
sed 's/"bench-estimate"/"bench-estimate-again"/' "$dir/small.json" > "$dir/again.json"
build/granpack --db "$db" submit --dry-run -j 1 "$dir/again.json" | grep -E '^  (model|speed):' || true
fit=$(build/granpack --db "$db" submit --dry-run --json -j 1 "$dir/again.json" | sum)
echo "fitted to the done jobs: estimate $fit s (the run took $wall s)"
