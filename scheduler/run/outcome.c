/* run/outcome.c: the attempt policy (outcome.h), apart from the runner so
 * that each case can be tested without a process. */
#include "outcome.h"
#include "exit_codes.h"

#include <stdio.h>
#include <string.h>

void gp_run_task_limit(gp_run_budget *b, double task_time_limit, double max_time)
{
    double left = b->job_limit - b->wall_before, limit = task_time_limit;
    if (max_time > 0 && max_time < limit)
        limit = max_time;
    b->last_task = left <= limit;
    b->task_limit = b->last_task ? left : limit;
}

int gp_run_out_of_time(const gp_run_budget *b, char *error, size_t len)
{
    if (b->task_limit > 0)
        return 0;
    snprintf(error, len, "job time limit of %g s reached: %.1f s of wall time in %d attempts "
             "(raise time_limit, submit again and retry to go on)", b->job_limit, b->wall_before,
             b->attempts_before);
    return 1;
}

void gp_run_last_line(const char *tail, char *out, size_t len)
{
    size_t n = strlen(tail);
    while (n > 0 && (tail[n - 1] == '\n' || tail[n - 1] == '\r' || tail[n - 1] == ' '))
        n--;
    size_t b = n;
    while (b > 0 && tail[b - 1] != '\n')
        b--;
    snprintf(out, len, "%.*s", (int)(n - b), tail + b);
}

/* Whether the task stopped at its time limit: by the backend, or by the
 * solver itself at its deadline (an exit 75 that nobody asked for). */
static int at_limit(const gp_task_end *e)
{
    return e->timed_out || (e->exit_code == GP_SOLVE_EXIT_STOPPED && !e->stopped);
}

/* A task stopped at its time limit goes on as the next task of the job's
 * chain when it left a checkpoint of more steps than the one it started
 * from; without, it is a failed attempt. */
static gp_outcome decide_at_limit(const gp_task_end *e, const gp_run_budget *b, long long steps,
                                  char *error, size_t len)
{
    if (steps > b->steps_before) {
        snprintf(error, len, "task time limit of %g s reached after %.1f s with a checkpoint at step %lld "
                 "(from %lld); continued", b->task_limit, e->wall_seconds, steps, b->steps_before);
        return GP_OUTCOME_CONTINUED;
    }
    snprintf(error, len, "time limit of %g s exceeded (stopped after %.1f s%s) without a newer "
             "checkpoint", b->task_limit, e->wall_seconds, e->timed_out ? "" : " at its deadline");
    return GP_OUTCOME_FAILED;
}

/* A job whose attempts have used its time_limit, or whose last task (given
 * all the time it had left) stopped at its limit, is out of time for good:
 * a continued or failed attempt then ends it. */
static gp_outcome check_job_time(gp_outcome o, const gp_task_end *e, const gp_run_budget *b,
                                 char *error, size_t len)
{
    double total = b->wall_before + e->wall_seconds;
    if ((o != GP_OUTCOME_CONTINUED && o != GP_OUTCOME_FAILED) ||
        !((at_limit(e) && b->last_task) || total >= b->job_limit))
        return o;
    char last[512]; /* the earlier message, cut to fit beside the new one */
    snprintf(last, sizeof last, "%.*s", (int)sizeof last - 1, error);
    snprintf(error, len, "job time limit of %g s reached: %.1f s of wall time in %d attempts "
             "(raise time_limit, submit again and retry to go on); last: %s", b->job_limit, total,
             b->attempts_before + 1, last);
    return GP_OUTCOME_OUT_OF_TIME;
}

gp_outcome gp_run_outcome(const gp_task_end *e, const gp_run_budget *b, long long steps,
                          const gp_run_result *r, char *error, size_t len)
{
    char line[512];
    gp_run_last_line(e->stderr_tail, line, sizeof line);
    int parsed = r->kind == GP_RUN_RESULT_OK || r->kind == GP_RUN_RESULT_ERROR;
    const char *message = r->message ? r->message : "";
    gp_outcome o;
    error[0] = '\0';
    if (e->exit_code == GP_SOLVE_EXIT_JAMMED && r->kind == GP_RUN_RESULT_OK) {
        o = GP_OUTCOME_DONE;
    } else if (e->not_submitted) {
        /* Not an attempt of the job: the batch system refused it. */
        o = GP_OUTCOME_INTERRUPTED;
        snprintf(error, len, "not submitted: %s", line);
    } else if (at_limit(e)) {
        o = decide_at_limit(e, b, steps, error, len);
    } else if (e->exit_code == GP_SOLVE_EXIT_STOPPED || (e->stopped && e->exit_code < 0)) {
        o = GP_OUTCOME_INTERRUPTED;
        snprintf(error, len, "interrupted (exit %d, signal %d); requeued", e->exit_code, e->signal);
    } else if (e->exit_code == GP_SOLVE_EXIT_JAMMED) {
        o = GP_OUTCOME_FAILED;
        snprintf(error, len, "exit 0 but %s", r->kind == GP_RUN_RESULT_NONE ? "no result file"
                 : !parsed ? message : "result status is \"error\"");
    } else if (e->lost) {
        o = GP_OUTCOME_FAILED;
        snprintf(error, len, "lost: %s", line);
    } else if (e->exit_code == GP_SOLVE_EXIT_BAD_JOB) {
        o = GP_OUTCOME_REJECTED;
        snprintf(error, len, "solver rejected the job (exit %d): %s", GP_SOLVE_EXIT_BAD_JOB, line);
    } else if (e->exit_code == GP_SOLVE_EXIT_DETERMINISTIC && r->kind == GP_RUN_RESULT_ERROR) {
        /* A run is deterministic: another attempt would fail the same way. */
        o = GP_OUTCOME_FAILED_FOR_GOOD;
        snprintf(error, len, "%s (exit %d: every run of the job fails so; not retried)",
                 message[0] ? message : "failed", GP_SOLVE_EXIT_DETERMINISTIC);
    } else if (e->exit_code > 0) {
        o = GP_OUTCOME_FAILED;
        snprintf(error, len, "exit %d: %s", e->exit_code,
                 parsed && message[0] ? message : line[0] ? line : "no message");
    } else {
        o = GP_OUTCOME_FAILED;
        snprintf(error, len, "crashed: killed by signal %d (%s)%s%s", e->signal, strsignal(e->signal),
                 line[0] ? ": " : "", line);
    }
    return check_job_time(o, e, b, error, len);
}
