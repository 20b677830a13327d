#!/usr/bin/env bash
# run.sh fuzz SECONDS F TARGET...   each target's fuzzer for SECONDS seconds
# run.sh replay F TARGET...         each target's corpus once, then every past crash
#
# F is the fuzz build directory (the Makefile's F, build-fuzz): F/fuzz_TARGET,
# F/seeds/TARGET (make-corpus.py) and F/corpus/TARGET, where a fuzzing run
# adds the inputs it finds; tests/fuzz/seeds/TARGET are committed seeds.  A
# crash, leak, timeout (FUZZ_TIMEOUT seconds for one input, 10) or memory
# blow-up (FUZZ_RSS_MB, 2048) is saved under F/artifacts/TARGET/; copy it to
# tests/fuzz/crashes/TARGET/, where replay runs it from then on (and CI with
# it).  FUZZ_FLAGS adds libFuzzer options (e.g. -jobs=2, -fork=2
# -ignore_crashes=1 to go on after a finding).  Ends with one line per target
# and exits non-zero when any target failed.
set -u
mode=${1:?usage: run.sh fuzz SECONDS F TARGET... | run.sh replay F TARGET...}
shift
if [ "$mode" = fuzz ]; then
    seconds=${1:?seconds}
    shift
fi
F=${1:?fuzz build directory}
shift
timeout=${FUZZ_TIMEOUT:-10}
rss=${FUZZ_RSS_MB:-2048}
here=$(cd "$(dirname "$0")" && pwd)
# Leaks are findings; a report is also a crash (exit status) for libFuzzer.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:disable_coredump=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1}
summary=() failed=0
for t in "$@"; do
    bin=$F/fuzz_$t
    [ -x "$bin" ] || { echo "run.sh: $bin is not built (make fuzz-build)" >&2; exit 2; }
    dirs=()
    for d in "$F/corpus/$t" "$F/seeds/$t" "$here/seeds/$t"; do
        [ -d "$d" ] && dirs+=("$d")
    done
    mkdir -p "$F/artifacts/$t" "$F/logs"
    log=$F/logs/$t.$mode.log
    common=(-timeout="$timeout" -rss_limit_mb="$rss" -artifact_prefix="$F/artifacts/$t/")
    start=$(date +%s.%N)
    if [ "$mode" = fuzz ]; then
        mkdir -p "$F/corpus/$t"
        [ "${dirs[0]}" = "$F/corpus/$t" ] || dirs=("$F/corpus/$t" "${dirs[@]}")
        echo "== fuzz $t: ${seconds}s, corpus ${dirs[*]}"
        before=$(find "$F/artifacts/$t" -type f | sort)
        # shellcheck disable=SC2086
        "$bin" "${common[@]}" -max_total_time="$seconds" -print_final_stats=1 ${FUZZ_FLAGS:-} "${dirs[@]}" \
            >"$log" 2>&1
        rc=$?
        # Executions: the final stats, or (-fork=N) the last status line's count.
        execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | awk '{s+=$1} END {print s+0}')
        [ "$execs" -gt 0 ] || execs=$(grep -ao '^#[0-9]*' "$log" | tail -1 | tr -d '#')
        cov=$(grep -ao 'cov: [0-9]*' "$log" | tail -1)
        units=$(find "$F/corpus/$t" -type f | wc -l)
        elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.0f", b - a}')
        # New findings, also those that -fork=N -ignore_crashes=1 went on after.
        new=$(comm -13 <(printf '%s\n' "$before") <(find "$F/artifacts/$t" -type f | sort) | grep -c . || true)
        if [ "$rc" -eq 0 ] && [ "$new" -eq 0 ]; then
            summary+=("fuzz $t: ok, ${execs:-?} runs in ${elapsed}s, ${cov:-cov: ?}, $units corpus files")
        else
            [ "$rc" -eq 0 ] || tail -n 60 "$log"
            summary+=("fuzz $t: FAILED (exit $rc), $new new findings in $F/artifacts/$t/ after ${execs:-?} runs in ${elapsed}s (log $log)")
            failed=1
        fi
        continue
    fi
    # Replay: the corpus once (-runs=0 runs every input of the directories,
    # then stops), then each past crash on its own.
    if [ "${#dirs[@]}" -gt 0 ]; then
        "$bin" "${common[@]}" -runs=0 "${dirs[@]}" >"$log" 2>&1
        rc=$?
    else
        rc=0
        : >"$log"
    fi
    n=0
    [ "${#dirs[@]}" -gt 0 ] && n=$(find "${dirs[@]}" -type f | wc -l)
    if [ "$rc" -ne 0 ]; then
        tail -n 60 "$log"
        summary+=("replay $t: FAILED on its corpus (exit $rc; $log)")
        failed=1
        continue
    fi
    bad=() ncrash=0
    for c in "$here/crashes/$t"/*; do
        [ -f "$c" ] || continue
        ncrash=$((ncrash + 1))
        if ! "$bin" "${common[@]}" "$c" >>"$log" 2>&1; then
            bad+=("${c#"$here"/}")
            echo "--- replay $t: $c still fails:"
            tail -n 40 "$log"
        fi
    done
    elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
    if [ "${#bad[@]}" -eq 0 ]; then
        summary+=("replay $t: ok, $n corpus files and $ncrash past crashes in ${elapsed}s")
    else
        summary+=("replay $t: FAILED: ${#bad[@]} of $ncrash past crashes still fail: ${bad[*]}")
        failed=1
    fi
done
printf '%s\n' "${summary[@]}"
exit "$failed"
