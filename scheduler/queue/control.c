/* queue/control.c: what users do to jobs: cancel, retry, and requeue the
 * results of another solver revision (see queue/store.h). */
#include "store_db.h"
#include "gp_limits.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <sqlite3.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>


/* Steps st (?1 = campaign or 0, ?2 = job id or 0) once for the campaign, or
 * once per listed id, adding the rows it changed to *changed (when not
 * NULL).  0, or -1 (the error said, st finalized). */
static int step_per_id(gp_store *s, sqlite3_stmt *st, long long campaign, const long long *ids, size_t n_ids,
                       const char *what, long long *changed)
{
    for (size_t i = 0; i < (n_ids ? n_ids : 1); i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, campaign);
        sqlite3_bind_int64(st, 2, n_ids ? ids[i] : 0);
        if (sqlite3_step(st) != SQLITE_DONE) {
            dberr(s, what);
            sqlite3_finalize(st);
            return -1;
        }
        if (changed)
            *changed += sqlite3_changes(s->db);
    }
    return 0;
}

/* Runs `sql` (?1 = campaign or 0, ?2 = job id or 0) once for the campaign,
 * or once per listed id, then `then` (?1 = now; NULL: nothing), all in
 * one transaction, so that a crash or an error leaves both undone; sums the
 * rows `sql` changed. */
static int update_jobs(gp_store *s, const char *sql, const char *then, long long campaign,
                       const long long *ids, size_t n_ids, long long *changed)
{
    *changed = 0;
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *st = prep(s, sql);
    if (!st)
        goto fail;
    if (step_per_id(s, st, campaign, ids, n_ids, "update jobs", changed) != 0)
        goto fail;
    sqlite3_finalize(st);
    if (then) {
        st = prep(s, then);
        if (!st)
            goto fail;
        sqlite3_bind_double(st, 1, gp_util_now());
        if (step_done(s, st, "update jobs") != 0)
            goto fail;
    }
    if (commit(s) != 0)
        goto fail;
    return 0;
fail:
    rollback(s);
    *changed = 0;
    return -1;
}

int gp_store_cancel(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                    long long *changed)
{
    /* With their jobs, their Slurm tasks end (the canceller scancels them,
     * cli/cancel.c): a task left open would hold the job's slot in the
     * slurm_tasks_active index and block submitting it again. */
    return update_jobs(s,
                       "UPDATE jobs SET state = 'cancelled', owner_host = NULL,"
                       " owner_pid = NULL, owner_instance = NULL, lease_expires = NULL"
                       " WHERE state IN ('queued', 'running') AND (?1 = 0 OR campaign = ?1)"
                       " AND (?2 = 0 OR id = ?2)",
                       "UPDATE slurm_tasks SET ended = ?1 WHERE ended IS NULL"
                       " AND job IN (SELECT id FROM jobs WHERE state = 'cancelled')",
                       campaign, ids, n_ids, changed);
}

int gp_store_retry(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                   long long *changed)
{
    return update_jobs(s, "UPDATE jobs SET state = 'queued', failures = 0"
                          " WHERE state IN ('failed', 'cancelled') AND (?1 = 0 OR campaign = ?1)"
                          " AND (?2 = 0 OR id = ?2)",
                       NULL, campaign, ids, n_ids, changed);
}

int gp_store_count_stale(gp_store *s, long long campaign, const char *revision, long long *n)
{
    sqlite3_stmt *st = prep_id(s, "SELECT count(*) FROM jobs j WHERE j.state = 'done'"
                                  " AND (?1 = 0 OR j.campaign = ?1) AND " DONE_REVISION " IS NOT ?2", campaign);
    if (!st)
        return -1;
    bind_opt_text(st, 2, revision);
    int rc = sqlite3_step(st);
    *n = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : dberr(s, "count stale jobs");
}

/* Requeues the done jobs of temp.requeue_jobs as new: the done attempt
 * stays in the history as `outcome`, with the result it made (until now in
 * the job's row), and its states leave the tables, so no job counts twice.
 * Runs inside the caller's transaction; *changed gets the jobs requeued. */
static int requeue_done(gp_store *s, const char *outcome, long long *changed)
{
    static const char *const steps[] = {
        "UPDATE attempts SET outcome = ?1, result = (SELECT result FROM jobs WHERE id = attempts.job)"
        " WHERE outcome = 'done' AND job IN (SELECT id FROM requeue_jobs)",
        "DELETE FROM states WHERE job IN (SELECT id FROM requeue_jobs)",
        "UPDATE jobs SET state = 'queued', failures = 0, result = NULL, finished = NULL,"
        " wall_seconds = NULL, exit_code = NULL, signal = NULL, error = NULL, stderr_tail = NULL"
        " WHERE id IN (SELECT id FROM requeue_jobs)",
    };
    for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++) {
        sqlite3_stmt *st = prep(s, steps[k]);
        if (!st)
            return -1;
        if (sqlite3_bind_parameter_count(st) >= 1)
            sqlite3_bind_text(st, 1, outcome, -1, SQLITE_STATIC);
        if (step_done(s, st, "requeue done jobs") != 0)
            return -1;
        if (k == sizeof steps / sizeof steps[0] - 1)
            *changed = sqlite3_changes(s->db);
    }
    return 0;
}

/* The end of a requeue of done jobs (in requeue_jobs): requeue_done with
 * outcome o, the temporary table dropped, commit.  On any failure (`failed`:
 * an earlier step's) the transaction is rolled back and *changed is 0.
 * Returns 0 or -1. */
static int end_requeue(gp_store *s, int failed, gp_outcome o, long long *changed)
{
    if (!failed && requeue_done(s, gp_store_outcome_name(o), changed) == 0 &&
        run1(s, "DROP TABLE requeue_jobs") == 0 && commit(s) == 0)
        return 0;
    rollback(s);
    run1(s, "DROP TABLE IF EXISTS temp.requeue_jobs");
    *changed = 0;
    return -1;
}

int gp_store_retry_stale(gp_store *s, long long campaign, const char *revision, long long *changed)
{
    *changed = 0;
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *st = prep(s, "CREATE TEMP TABLE requeue_jobs AS SELECT j.id FROM jobs j WHERE j.state = 'done'"
                               " AND (?1 = 0 OR j.campaign = ?1) AND " DONE_REVISION " IS NOT ?2");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, campaign);
    bind_opt_text(st, 2, revision);
    if (step_done(s, st, "requeue stale jobs") != 0)
        goto fail;
    return end_requeue(s, 0, GP_OUTCOME_STALE, changed);
fail:
    return end_requeue(s, 1, GP_OUTCOME_STALE, changed);
}

int gp_store_retry_done(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                        long long *changed)
{
    *changed = 0;
    if (begin(s) != 0)
        return -1;
    if (run1(s, "CREATE TEMP TABLE requeue_jobs (id INTEGER PRIMARY KEY)") != 0)
        goto fail;
    sqlite3_stmt *st = prep(s, "INSERT OR IGNORE INTO requeue_jobs SELECT id FROM jobs WHERE state = 'done'"
                               " AND (?1 = 0 OR campaign = ?1) AND (?2 = 0 OR id = ?2)");
    if (!st)
        goto fail;
    if (step_per_id(s, st, campaign, ids, n_ids, "requeue done jobs", NULL) != 0)
        goto fail;
    sqlite3_finalize(st);
    return end_requeue(s, 0, GP_OUTCOME_RERUN, changed);
fail:
    return end_requeue(s, 1, GP_OUTCOME_RERUN, changed);
}

int gp_store_job_state(gp_store *s, long long job, gp_job_state *state)
{
    sqlite3_stmt *st = prep_id(s, "SELECT state FROM jobs WHERE id = ?1", job);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        const char *name = col_text(st, 0);
        *state = GP_JOB_NSTATES;
        for (int k = 0; k < GP_JOB_NSTATES; k++)
            if (strcmp(name, gp_store_state_name((gp_job_state)k)) == 0)
                *state = (gp_job_state)k;
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE)
        return 1;
    return rc == SQLITE_ROW ? 0 : dberr(s, "read job");
}
