/* test_sched_outcome.c: the attempt policy (scheduler/run/outcome.h), one
 * table row per way a solver task can end: its outcome and the exact error
 * the attempt records.  Also the time limit each task gets, and that the
 * solver's exit codes are the ones its job mode defines. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <stdio.h>
#include <string.h>

#include "exit_codes.h"
#include "run/outcome.h"

#define MIN 60.0

typedef struct {
    const char *name;
    gp_task_end end;
    gp_run_budget budget;
    long long steps; /* checkpoint steps the task left */
    gp_run_result result;
    gp_outcome want;
    const char *want_error;
} row;

/* A budget of 100 s for the job, 60 s per task, none used yet. */
#define FRESH {.task_limit = MIN, .job_limit = 100, .wall_before = 0, .attempts_before = 0, \
               .last_task = 0, .steps_before = 100}
#define OK_RESULT {GP_RUN_RESULT_OK, ""}
#define NO_RESULT {GP_RUN_RESULT_NONE, NULL}

static const row rows[] = {
    {"done", {.exit_code = 0, .wall_seconds = 5}, FRESH, 0, OK_RESULT, GP_OUTCOME_DONE, ""},
    {"done though Slurm called it not submitted (the result wins)",
     {.exit_code = 0, .not_submitted = 1, .stderr_tail = "refused\n"}, FRESH, 0, OK_RESULT,
     GP_OUTCOME_DONE, ""},
    {"not submitted", {.exit_code = -1, .not_submitted = 1, .stderr_tail = "sbatch: error: no partition\n"},
     FRESH, 0, NO_RESULT, GP_OUTCOME_INTERRUPTED, "not submitted: sbatch: error: no partition"},
    {"timed out with a newer checkpoint: continued",
     {.exit_code = -1, .signal = 9, .timed_out = 1, .wall_seconds = 61.25}, FRESH, 200, NO_RESULT,
     GP_OUTCOME_CONTINUED,
     "task time limit of 60 s reached after 61.2 s with a checkpoint at step 200 (from 100); continued"},
    {"timed out without a newer checkpoint: failed",
     {.exit_code = -1, .signal = 9, .timed_out = 1, .wall_seconds = 61.25}, FRESH, 100, NO_RESULT,
     GP_OUTCOME_FAILED, "time limit of 60 s exceeded (stopped after 61.2 s) without a newer checkpoint"},
    {"exit 75 at its own deadline with a newer checkpoint: continued",
     {.exit_code = GP_SOLVE_EXIT_STOPPED, .wall_seconds = 58}, FRESH, 101, NO_RESULT, GP_OUTCOME_CONTINUED,
     "task time limit of 60 s reached after 58.0 s with a checkpoint at step 101 (from 100); continued"},
    {"exit 75 at its own deadline without a checkpoint: failed",
     {.exit_code = GP_SOLVE_EXIT_STOPPED, .wall_seconds = 58}, FRESH, 0, NO_RESULT, GP_OUTCOME_FAILED,
     "time limit of 60 s exceeded (stopped after 58.0 s at its deadline) without a newer checkpoint"},
    {"last task stopped at its limit, even with progress: out of time",
     {.exit_code = -1, .signal = 15, .timed_out = 1, .wall_seconds = 40},
     {.task_limit = 40, .job_limit = 100, .wall_before = 50, .attempts_before = 2, .last_task = 1,
      .steps_before = 10},
     20, NO_RESULT, GP_OUTCOME_OUT_OF_TIME,
     "job time limit of 100 s reached: 90.0 s of wall time in 3 attempts (raise time_limit, submit "
     "again and retry to go on); last: task time limit of 40 s reached after 40.0 s with a checkpoint "
     "at step 20 (from 10); continued"},
    {"a failure that uses up the job's time: out of time",
     {.exit_code = 1, .wall_seconds = 15, .stderr_tail = "boom\n"},
     {.task_limit = 60, .job_limit = 100, .wall_before = 90, .attempts_before = 1}, 0, NO_RESULT,
     GP_OUTCOME_OUT_OF_TIME,
     "job time limit of 100 s reached: 105.0 s of wall time in 2 attempts (raise time_limit, submit "
     "again and retry to go on); last: exit 1: boom"},
    {"a failure of the last task before its limit: failed, not out of time",
     {.exit_code = 1, .wall_seconds = 3, .stderr_tail = "boom\n"},
     {.task_limit = 40, .job_limit = 100, .wall_before = 60, .attempts_before = 1, .last_task = 1},
     0, NO_RESULT, GP_OUTCOME_FAILED, "exit 1: boom"},
    {"rejected is never out of time",
     {.exit_code = GP_SOLVE_EXIT_BAD_JOB, .wall_seconds = 15, .stderr_tail = "job.json: $.n: too large\n"},
     {.task_limit = 60, .job_limit = 100, .wall_before = 90, .attempts_before = 1}, 0, NO_RESULT,
     GP_OUTCOME_REJECTED, "solver rejected the job (exit 2): job.json: $.n: too large"},
    {"a failure every run repeats (exit 3, did not jam): failed for good, not retried",
     {.exit_code = GP_SOLVE_EXIT_DETERMINISTIC, .wall_seconds = 15, .stderr_tail = "granpack-solve: x\n"},
     FRESH, 0, {GP_RUN_RESULT_ERROR, "stage 'final' (P = 0.01) did not jam within max_time 1 tau (50 steps)"},
     GP_OUTCOME_FAILED_FOR_GOOD,
     "stage 'final' (P = 0.01) did not jam within max_time 1 tau (50 steps) (exit 3: every run of the job "
     "fails so; not retried)"},
    {"exit 3 without the result that says why: an ordinary failure, retried",
     {.exit_code = GP_SOLVE_EXIT_DETERMINISTIC, .wall_seconds = 15, .stderr_tail = "boom\n"}, FRESH, 0,
     NO_RESULT, GP_OUTCOME_FAILED, "exit 3: boom"},
    {"exit 1 (out of memory, a full disk): retried",
     {.exit_code = GP_SOLVE_EXIT_FAILED, .wall_seconds = 15, .stderr_tail = "x\n"}, FRESH, 0,
     {GP_RUN_RESULT_ERROR, "cannot write output.final_data (No space left on device): f.data"},
     GP_OUTCOME_FAILED, "exit 1: cannot write output.final_data (No space left on device): f.data"},
    {"killed by SIGKILL (not asked by the runner): retried",
     {.exit_code = -1, .signal = 9, .wall_seconds = 3}, FRESH, 0, NO_RESULT, GP_OUTCOME_FAILED,
     "crashed: killed by signal 9 (Killed)"},
    {"interrupted by the runner: requeued",
     {.exit_code = GP_SOLVE_EXIT_STOPPED, .stopped = 1, .wall_seconds = 3}, FRESH, 0, NO_RESULT,
     GP_OUTCOME_INTERRUPTED, "interrupted (exit 75, signal 0); requeued"},
    {"killed after the runner asked: requeued",
     {.exit_code = -1, .signal = 9, .stopped = 1, .wall_seconds = 3}, FRESH, 0, NO_RESULT,
     GP_OUTCOME_INTERRUPTED, "interrupted (exit -1, signal 9); requeued"},
    {"requeued is never out of time",
     {.exit_code = GP_SOLVE_EXIT_STOPPED, .stopped = 1, .wall_seconds = 30},
     {.task_limit = 60, .job_limit = 100, .wall_before = 90}, 0, NO_RESULT, GP_OUTCOME_INTERRUPTED,
     "interrupted (exit 75, signal 0); requeued"},
    {"exit 0 without a result file", {.exit_code = 0}, FRESH, 0, NO_RESULT, GP_OUTCOME_FAILED,
     "exit 0 but no result file"},
    {"exit 0 with a refused result", {.exit_code = 0}, FRESH, 0,
     {GP_RUN_RESULT_REFUSED, "the result file cannot be read: too large"}, GP_OUTCOME_FAILED,
     "exit 0 but the result file cannot be read: too large"},
    {"exit 0 with status error", {.exit_code = 0}, FRESH, 0, {GP_RUN_RESULT_ERROR, "did not jam"},
     GP_OUTCOME_FAILED, "exit 0 but result status is \"error\""},
    {"lost", {.exit_code = -1, .lost = 1, .stderr_tail = "task 3 left squeue without an end record\n"},
     FRESH, 0, NO_RESULT, GP_OUTCOME_FAILED, "lost: task 3 left squeue without an end record"},
    {"lost after exit 0: the missing result says more", {.exit_code = 0, .lost = 1}, FRESH, 0,
     NO_RESULT, GP_OUTCOME_FAILED, "exit 0 but no result file"},
    {"solver error: the result's message", {.exit_code = 1, .stderr_tail = "last words\n"}, FRESH, 0,
     {GP_RUN_RESULT_ERROR, "stage 2 did not jam"}, GP_OUTCOME_FAILED, "exit 1: stage 2 did not jam"},
    {"solver error without a result: its last stderr line",
     {.exit_code = 1, .stderr_tail = "first\nsecond line \r\n\n"}, FRESH, 0, NO_RESULT,
     GP_OUTCOME_FAILED, "exit 1: second line"},
    {"solver error with a refused result: not its reason, the stderr line",
     {.exit_code = 1, .stderr_tail = "out of memory\n"}, FRESH, 0, {GP_RUN_RESULT_REFUSED, "bad JSON"},
     GP_OUTCOME_FAILED, "exit 1: out of memory"},
    {"solver error, nothing said", {.exit_code = 3}, FRESH, 0, NO_RESULT, GP_OUTCOME_FAILED,
     "exit 3: no message"},
    {"crashed", {.exit_code = -1, .signal = 11}, FRESH, 0, NO_RESULT, GP_OUTCOME_FAILED,
     "crashed: killed by signal 11 (Segmentation fault)"},
    {"crashed with a last word", {.exit_code = -1, .signal = 6, .stderr_tail = "assertion failed\n"},
     FRESH, 0, NO_RESULT, GP_OUTCOME_FAILED, "crashed: killed by signal 6 (Aborted): assertion failed"},
};

static void test_every_way_a_task_ends_has_its_outcome_and_error(void **state)
{
    (void)state;
    int bad = 0;
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        const row *w = &rows[i];
        char error[2048];
        memset(error, 'x', sizeof error - 1); /* a stale message must not survive */
        error[sizeof error - 1] = '\0';
        gp_outcome got = gp_run_outcome(&w->end, &w->budget, w->steps, &w->result, error, sizeof error);
        if (got != w->want || strcmp(error, w->want_error) != 0) {
            print_error("row \"%s\": outcome %d, want %d\n  error \"%s\"\n  want  \"%s\"\n", w->name,
                        (int)got, (int)w->want, error, w->want_error);
            bad++;
        }
    }
    assert_int_equal(bad, 0);
}

typedef struct {
    const char *name;
    double job_limit, wall_before, task_time_limit, max_time;
    double want_limit;
    int want_last;
} limit_row;

static const limit_row limit_rows[] = {
    {"the campaign's task_time_limit", 1000, 0, 300, 0, 300, 0},
    {"cut to the partition's MaxTime", 1000, 0, 300, 120, 120, 0},
    {"MaxTime above it changes nothing", 1000, 0, 300, 600, 300, 0},
    {"what the job has left, then the last task", 1000, 900, 300, 0, 100, 1},
    {"exactly what is left is the last task", 1000, 700, 300, 0, 300, 1},
    {"nothing left", 1000, 1000, 300, 0, 0, 1},
};

static void test_each_task_gets_the_time_the_job_has_left(void **state)
{
    (void)state;
    int bad = 0;
    for (size_t i = 0; i < sizeof limit_rows / sizeof limit_rows[0]; i++) {
        const limit_row *w = &limit_rows[i];
        gp_run_budget b = {.task_limit = -1, .job_limit = w->job_limit, .wall_before = w->wall_before,
                           .last_task = -1};
        gp_run_task_limit(&b, w->task_time_limit, w->max_time);
        if (b.task_limit != w->want_limit || b.last_task != w->want_last) {
            print_error("row \"%s\": limit %g last %d, want %g %d\n", w->name, b.task_limit, b.last_task,
                        w->want_limit, w->want_last);
            bad++;
        }
    }
    assert_int_equal(bad, 0);
}

static void test_a_job_without_time_left_is_out_of_time_before_it_starts(void **state)
{
    (void)state;
    char error[512] = "";
    gp_run_budget b = {.task_limit = 0, .job_limit = 100, .wall_before = 100.04, .attempts_before = 4};
    assert_int_equal(gp_run_out_of_time(&b, error, sizeof error), 1);
    assert_string_equal(error, "job time limit of 100 s reached: 100.0 s of wall time in 4 attempts "
                               "(raise time_limit, submit again and retry to go on)");
    b.task_limit = 0.5;
    error[0] = '\0';
    assert_int_equal(gp_run_out_of_time(&b, error, sizeof error), 0);
    assert_string_equal(error, "");
}

GP_TEST_MAIN("sched_outcome", NULL, NULL,
             cmocka_unit_test(test_every_way_a_task_ends_has_its_outcome_and_error),
             cmocka_unit_test(test_each_task_gets_the_time_the_job_has_left),
             cmocka_unit_test(test_a_job_without_time_left_is_out_of_time_before_it_starts))
