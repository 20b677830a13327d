#!/usr/bin/env bash
# Runs each cmocka test binary and ends with one machine-readable line,
# "tests: N passed, M failed, K skipped", totalled from cmocka's own summaries.
# Exit status is non-zero when any test failed or any binary crashed.
#
# With GP_SANITIZER_LOGS=DIR (make sanitize), the sanitizer runtimes of every
# process a binary starts log into DIR/BINARY.PID (log_path, added to
# ASAN_OPTIONS and UBSAN_OPTIONS), and each binary that left a log counts as a
# failure, its logs printed: a report from a program whose exit status a test
# does not check fails the run too.  (GCC's UBSan, linked with ASan, ignores
# log_path and writes to stderr; its reports abort the program, and one in the
# binary's own output counts too.)  With GP_TEST_TIMES set, each binary's
# wall time is printed after it.
set -u
passed=0 failed=0 skipped=0 crashed=0
logs=${GP_SANITIZER_LOGS:-}
if [ -n "$logs" ]; then
    rm -rf "$logs"
    mkdir -p "$logs"
    asan=${ASAN_OPTIONS:-} ubsan=${UBSAN_OPTIONS:-}
fi
for bin in "$@"; do
    log=$(mktemp)
    if [ -n "$logs" ]; then
        name=$(basename "$bin")
        export ASAN_OPTIONS="${asan:+$asan:}log_path=$logs/$name"
        export UBSAN_OPTIONS="${ubsan:+$ubsan:}log_path=$logs/$name"
    fi
    start=$SECONDS
    # Line-buffered stdout keeps cmocka's stdout and stderr lines whole and in order.
    stdbuf -oL -eL "$bin" 2>&1 | tee "$log"
    rc=${PIPESTATUS[0]}
    [ -n "${GP_TEST_TIMES:-}" ] && echo "run-tests: $bin took $((SECONDS - start)) s"
    p=$(grep -o '\[  PASSED  \] [0-9]* test' "$log" | grep -o '[0-9][0-9]*' | awk '{s+=$1} END {print s+0}')
    f=$(grep -o '\[  FAILED  \] [0-9]* test' "$log" | grep -o '[0-9][0-9]*' | awk '{s+=$1} END {print s+0}')
    s=$(grep -o '\[  SKIPPED \] [0-9]* test' "$log" | grep -o '[0-9][0-9]*' | awk '{s+=$1} END {print s+0}')
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then
        echo "run-tests: $bin exited with status $rc without a cmocka failure count" >&2
        crashed=$((crashed + 1))
    fi
    if [ -n "$logs" ]; then
        reported=0
        if compgen -G "$logs/$name.*" >/dev/null; then
            for r in "$logs/$name".*; do
                echo "run-tests: sanitizer report while $bin ran ($r):" >&2
                cat "$r" >&2
            done
            reported=1
        fi
        if grep -aqE '(^|: )runtime error: |==[0-9]+==ERROR: (Address|Leak)Sanitizer' "$log"; then
            echo "run-tests: sanitizer report in the output of $bin (above)" >&2
            reported=1
        fi
        crashed=$((crashed + reported))
    fi
    passed=$((passed + p)) failed=$((failed + f)) skipped=$((skipped + s))
    rm -f "$log"
done
failed=$((failed + crashed))
echo "tests: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ]
