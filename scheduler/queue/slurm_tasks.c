/* queue/slurm_tasks.c: the Slurm array tasks submitted and not yet
 * recorded as attempts, so that a restarted scheduler adopts them instead
 * of submitting them again (run/backend_slurm.c; see queue/store.h). */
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

int gp_store_slurm_submitting(gp_store *s, const char *array_name, const char *via,
                              const char *work_dir, const long long *jobs, int n, double now)
{
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *st = prep(s, "INSERT INTO slurm_tasks (job, array_name, array_index, via,"
                               " work_dir, submitted) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
    int rc = st ? 0 : -1;
    for (int i = 0; rc == 0 && i < n; i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, jobs[i]);
        sqlite3_bind_text(st, 2, array_name, -1, SQLITE_STATIC);
        sqlite3_bind_int(st, 3, i);
        sqlite3_bind_text(st, 4, via, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 5, work_dir, -1, SQLITE_STATIC);
        sqlite3_bind_double(st, 6, now);
        if (sqlite3_step(st) != SQLITE_DONE)
            rc = dberr(s, "record Slurm submission");
    }
    sqlite3_finalize(st);
    if (rc != 0 || commit(s) != 0) {
        rollback(s);
        return -1;
    }
    return 0;
}

/* Runs one UPDATE or DELETE on the tasks of an array (?1 = name, ?2 = arg
 * where the statement has it). */
static int array_update(gp_store *s, const char *sql, const char *array_name, long long arg)
{
    sqlite3_stmt *st = prep(s, sql);
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, array_name, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, arg);
    return step_once(s, st, "update Slurm array");
}

int gp_store_slurm_submitted(gp_store *s, const char *array_name, long long array_job_id)
{
    return array_update(s, "UPDATE slurm_tasks SET array_job_id = ?2 WHERE array_name = ?1",
                        array_name, array_job_id);
}

int gp_store_slurm_unsubmitted(gp_store *s, const char *array_name)
{
    return array_update(s, "DELETE FROM slurm_tasks WHERE array_name = ?1", array_name, 0);
}

/* Reads the current row of a task query (columns as in task_select). */
static void read_task_row(sqlite3_stmt *st, gp_slurm_task_row *r)
{
    memset(r, 0, sizeof *r);
    r->job = sqlite3_column_int64(st, 0);
    r->campaign = sqlite3_column_int64(st, 1);
    snprintf(r->key, sizeof r->key, "%s", col_text(st, 2));
    r->seed = sqlite3_column_int(st, 3);
    snprintf(r->campaign_name, sizeof r->campaign_name, "%s", col_text(st, 4));
    r->time_limit = sqlite3_column_double(st, 5);
    snprintf(r->array_name, sizeof r->array_name, "%s", col_text(st, 6));
    r->array_index = sqlite3_column_int(st, 7);
    r->array_job_id = sqlite3_column_int64(st, 8);
    snprintf(r->via, sizeof r->via, "%s", col_text(st, 9));
    snprintf(r->work_dir, sizeof r->work_dir, "%s", col_text(st, 10));
    r->started = sqlite3_column_double(st, 11);
}

#define TASK_SELECT                                                                              \
    "SELECT j.id, j.campaign, j.key, j.seed, c.name, c.time_limit, t.array_name,"              \
    " t.array_index, t.array_job_id, t.via, t.work_dir, t.submitted, j.owner_host,"            \
    " j.owner_pid, j.lease_expires, j.owner_instance FROM slurm_tasks t JOIN jobs j ON j.id = t.job"             \
    " JOIN campaigns c ON c.id = j.campaign WHERE t.ended IS NULL"

/* Appends the row to *v (growing it); returns 0, or -1 when out of memory. */
static int push_task_row(gp_store *s, sqlite3_stmt *st, gp_slurm_task_row **v, size_t *n,
                         size_t *cap)
{
    if (*n == *cap) {
        *cap = *cap ? 2 * *cap : 16;
        gp_slurm_task_row *bigger = realloc(*v, *cap * sizeof **v);
        if (!bigger)
            return seterr(s, "%s: out of memory", s->path);
        *v = bigger;
    }
    read_task_row(st, &(*v)[(*n)++]);
    return 0;
}

int gp_store_slurm_adopt(gp_store *s, long long campaign, const gp_owner *self, double now,
                         double lease_seconds, gp_slurm_task_row **out, size_t *n)
{
    *out = NULL;
    *n = 0;
    size_t cap = 0;
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *st = prep(s, TASK_SELECT " AND j.state = 'running'"
                               " AND (?1 = 0 OR j.campaign = ?1) ORDER BY t.id");
    sqlite3_stmt *up = prep(s, "UPDATE jobs SET owner_host = ?2, owner_pid = ?3,"
                               " lease_expires = ?4, owner_instance = ?5 WHERE id = ?1");
    int rc = st && up ? 0 : -1, step = SQLITE_DONE;
    if (st)
        sqlite3_bind_int64(st, 1, campaign);
    while (rc == 0 && (step = sqlite3_step(st)) == SQLITE_ROW) {
        const char *host = col_text(st, 12);
        long pid = (long)sqlite3_column_int64(st, 13);
        const char *instance = (const char *)sqlite3_column_text(st, 15);
        int mine = strcmp(host, self->host) == 0 && pid == self->pid && instance &&
                   strcmp(instance, self->instance) == 0;
        if (!mine && !gp_store_owner_gone(self, host, pid, instance, sqlite3_column_double(st, 14), now))
            continue; /* a live scheduler watches it */
        if ((rc = push_task_row(s, st, out, n, &cap)) != 0)
            break;
        sqlite3_reset(up);
        sqlite3_bind_int64(up, 1, (*out)[*n - 1].job);
        sqlite3_bind_text(up, 2, self->host, -1, SQLITE_STATIC);
        sqlite3_bind_int64(up, 3, self->pid);
        sqlite3_bind_double(up, 4, now + lease_seconds);
        sqlite3_bind_text(up, 5, self->instance, -1, SQLITE_STATIC);
        if (sqlite3_step(up) != SQLITE_DONE)
            rc = dberr(s, "adopt Slurm task");
    }
    if (rc == 0 && step != SQLITE_DONE)
        rc = dberr(s, "list Slurm tasks");
    sqlite3_finalize(st);
    sqlite3_finalize(up);
    if (rc != 0 || commit(s) != 0) {
        rollback(s);
        free(*out);
        *out = NULL;
        *n = 0;
        return -1;
    }
    return 0;
}

int gp_store_slurm_active(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                          gp_slurm_task_row **out, size_t *n)
{
    *out = NULL;
    *n = 0;
    size_t cap = 0;
    sqlite3_stmt *st = prep(s, TASK_SELECT " AND j.state IN ('queued', 'running')"
                               " AND (?1 = 0 OR j.campaign = ?1) AND (?2 = 0 OR j.id = ?2)"
                               " ORDER BY t.id");
    if (!st)
        return -1;
    size_t rounds = n_ids ? n_ids : 1;
    int rc = SQLITE_DONE;
    for (size_t i = 0; rc == SQLITE_DONE && i < rounds; i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, campaign);
        sqlite3_bind_int64(st, 2, n_ids ? ids[i] : 0);
        while ((rc = sqlite3_step(st)) == SQLITE_ROW)
            if (push_task_row(s, st, out, n, &cap) != 0)
                break;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        if (rc != SQLITE_ROW)
            dberr(s, "list Slurm tasks");
        free(*out);
        *out = NULL;
        *n = 0;
        return -1;
    }
    return 0;
}

int gp_store_end_slurm_tasks(gp_store *s, const char *where, long long arg, double when)
{
    char sql[256];
    snprintf(sql, sizeof sql, "UPDATE slurm_tasks SET ended = ?2 WHERE ended IS NULL AND %s", where);
    sqlite3_stmt *st = prep_id(s, sql, arg);
    if (!st)
        return -1;
    sqlite3_bind_double(st, 2, when);
    return step_once(s, st, "end Slurm tasks");
}
