#!/usr/bin/env bash
# Runs each cmocka test binary and ends with one machine-readable line,
# "tests: N passed, M failed, K skipped", totalled from cmocka's own summaries.
# Exit status is non-zero when any test failed or any binary crashed.
set -u
passed=0 failed=0 skipped=0 crashed=0
for bin in "$@"; do
    log=$(mktemp)
    # Line-buffered stdout keeps cmocka's stdout and stderr lines whole and in order.
    stdbuf -oL -eL "$bin" 2>&1 | tee "$log"
    rc=${PIPESTATUS[0]}
    p=$(grep -o '\[  PASSED  \] [0-9]* test' "$log" | grep -o '[0-9][0-9]*' | awk '{s+=$1} END {print s+0}')
    f=$(grep -o '\[  FAILED  \] [0-9]* test' "$log" | grep -o '[0-9][0-9]*' | awk '{s+=$1} END {print s+0}')
    s=$(grep -o '\[  SKIPPED \] [0-9]* test' "$log" | grep -o '[0-9][0-9]*' | awk '{s+=$1} END {print s+0}')
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
        echo "run-tests: $bin exited with status $rc without a cmocka failure count" >&2
        crashed=$((crashed + 1))
    fi
    passed=$((passed + p)) failed=$((failed + f)) skipped=$((skipped + s))
    rm -f "$log"
done
failed=$((failed + crashed))
echo "tests: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
