/* queue/lease.c: who runs what: the owners of running jobs, claims,
 * leases and their renewal, lost jobs, and each finished attempt with its
 * outcome and result states (see queue/store.h). */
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

/* The first line of a small file into buf ("?" when it cannot be read). */
static void first_line(const char *path, char *buf, size_t len)
{
    FILE *f = fopen(path, "re");
    if (!f || !fgets(buf, (int)len, f))
        snprintf(buf, len, "?");
    if (f)
        fclose(f);
    buf[strcspn(buf, "\n")] = '\0';
}

/* The start time of process `pid` in clock ticks since boot (field 22 of
 * /proc/PID/stat, counted after the command name's last ')', which may hold
 * spaces), or 0 when there is no such process. */
static long long start_time(long pid)
{
    char path[64], buf[1024];
    snprintf(path, sizeof path, "/proc/%ld/stat", pid);
    FILE *f = fopen(path, "re");
    size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f)
        fclose(f);
    buf[n] = '\0';
    const char *p = strrchr(buf, ')');
    for (int field = 2; p && field < 22; field++)
        p = strchr(p + 1, ' ');
    return p ? strtoll(p + 1, NULL, 10) : 0;
}

void gp_store_owner_of(gp_owner *o, const char *host, long pid)
{
    snprintf(o->host, sizeof o->host, "%s", host);
    o->pid = pid;
    char boot[64], ns[64];
    first_line("/proc/sys/kernel/random/boot_id", boot, sizeof boot);
    ssize_t k = readlink("/proc/self/ns/pid", ns, sizeof ns - 1);
    if (k > 0)
        ns[k] = '\0';
    else
        snprintf(ns, sizeof ns, "?");
    snprintf(o->instance, sizeof o->instance, "%s %s %lld", boot, ns, start_time(pid));
}

void gp_store_owner_self(gp_owner *o)
{
    char host[sizeof o->host];
    if (gethostname(host, sizeof host) != 0)
        snprintf(host, sizeof host, "localhost");
    host[sizeof host - 1] = '\0';
    gp_store_owner_of(o, host, (long)getpid());
}

/* Moves one running job back to the queue, logging the lost attempt. */
static int requeue_lost(gp_store *s, long long id, const char *why)
{
    /* Its wall time is the time it held the job, lost with it: counted in
     * the job's wall time like any attempt's (gp_store_finish). */
    sqlite3_stmt *log = prep(s, "INSERT INTO attempts (job, host, pid, started, finished, wall_seconds,"
                                " outcome, error) SELECT id, owner_host, owner_pid, started, ?2,"
                                " max(0, ?2 - ifnull(started, ?2)), ?4, ?3 FROM jobs"
                                " WHERE id = ?1 AND state = 'running'");
    sqlite3_stmt *up = prep(s, "UPDATE jobs SET state = 'queued', owner_host = NULL,"
                               " owner_pid = NULL, owner_instance = NULL, lease_expires = NULL"
                               " WHERE id = ?1 AND state = 'running'");
    int rc = log && up ? 0 : -1;
    if (rc == 0) {
        sqlite3_bind_int64(log, 1, id);
        sqlite3_bind_double(log, 2, gp_util_now());
        sqlite3_bind_text(log, 3, why, -1, SQLITE_STATIC);
        sqlite3_bind_text(log, 4, gp_store_outcome_name(GP_OUTCOME_ABANDONED), -1, SQLITE_STATIC);
        sqlite3_bind_int64(up, 1, id);
        if (sqlite3_step(log) != SQLITE_DONE || sqlite3_step(up) != SQLITE_DONE)
            rc = dberr(s, "reclaim job");
    }
    sqlite3_finalize(log);
    sqlite3_finalize(up);
    return rc;
}

/* Why the owner of a running job has lost it, or NULL while it holds it: its
 * lease expired, or it is a process of this boot and PID namespace that is
 * gone: the PID has ended, or is another process now (another start time).
 * Of another boot or namespace (a container of the same host name), or
 * recorded before schema version 10 (no instance), only the lease tells. */
const char *gp_store_owner_gone(const gp_owner *self, const char *host, long pid, const char *instance,
                                double expires, double now)
{
    if (expires < now)
        return "lease expired";
    if (strcmp(host, self->host) != 0 || pid <= 0 || !instance ||
        (pid == self->pid && strcmp(instance, self->instance) == 0))
        return NULL; /* elsewhere, from before version 10, or this process */
    const char *mine = strrchr(self->instance, ' '), *theirs = strrchr(instance, ' ');
    size_t view = mine ? (size_t)(mine - self->instance) : 0;
    if (!mine || !theirs || (size_t)(theirs - instance) != view || strncmp(instance, self->instance, view) != 0 ||
        memchr(self->instance, '?', view))
        return NULL; /* another boot or PID namespace, or one this process cannot name */
    long long started = strtoll(theirs + 1, NULL, 10);
    if (kill((pid_t)pid, 0) != 0 && errno == ESRCH)
        return "runner process is gone";
    long long now_started = start_time(pid);
    if (now_started != 0 && now_started != started)
        return "runner process is gone (its PID is another process's now)";
    return NULL;
}

/* The body of gp_store_reclaim, inside a caller's transaction.  Jobs with a
 * Slurm task in flight are left alone: they go on running in Slurm, and only
 * a Slurm scheduler takes them over (gp_store_slurm_adopt). */
static int reclaim_locked(gp_store *s, const gp_owner *self, double now)
{
    sqlite3_stmt *st = prep(s, "SELECT id, owner_host, owner_pid, lease_expires, owner_instance FROM jobs"
                               " WHERE state = 'running' AND id NOT IN"
                               " (SELECT job FROM slurm_tasks WHERE ended IS NULL)");
    if (!st)
        return -1;
    size_t n = 0, cap = 16;
    long long *ids = malloc(cap * sizeof *ids);
    const char **why = malloc(cap * sizeof *why);
    int rc = SQLITE_DONE, oom = !ids || !why;
    while (!oom && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *host = col_text(st, 1);
        long pid = (long)sqlite3_column_int64(st, 2);
        double expires = sqlite3_column_double(st, 3);
        const char *instance = (const char *)sqlite3_column_text(st, 4);
        const char *reason = gp_store_owner_gone(self, host, pid, instance, expires, now);
        if (!reason)
            continue;
        if (n == cap) {
            cap *= 2;
            long long *ni = realloc(ids, cap * sizeof *ids);
            if (ni)
                ids = ni;
            const char **nw = ni ? realloc(why, cap * sizeof *why) : NULL;
            if (nw)
                why = nw;
            oom = !ni || !nw;
            if (oom)
                break;
        }
        ids[n] = sqlite3_column_int64(st, 0);
        why[n++] = reason;
    }
    /* Every step is checked: a list cut short by memory or by a failed
     * step would leave lost jobs running for ever, and say nothing. */
    int failed = oom ? seterr(s, "%s: out of memory", s->path)
                     : rc != SQLITE_DONE ? dberr(s, "find lost jobs") : 0;
    sqlite3_finalize(st);
    for (size_t i = 0; failed == 0 && i < n; i++)
        failed = requeue_lost(s, ids[i], why[i]);
    free(ids);
    free(why);
    return failed == 0 ? (int)n : -1;
}

int gp_store_reclaim(gp_store *s, const gp_owner *self, double now)
{
    if (begin(s) != 0)
        return -1;
    int n = reclaim_locked(s, self, now);
    if (n < 0 || commit(s) != 0) {
        rollback(s);
        return -1;
    }
    return n;
}

int gp_store_claim(gp_store *s, long long campaign, const gp_owner *self, double now,
                   double lease_seconds, int max_threads, gp_claim *c)
{
    memset(c, 0, sizeof *c);
    if (begin(s) != 0)
        return -1;
    if (reclaim_locked(s, self, now) < 0)
        goto fail;
    sqlite3_stmt *st = prep(s, "SELECT j.id, j.campaign, j.key, j.job, j.seed, j.failures,"
                               " c.max_attempts, c.time_limit, c.name, c.threads FROM jobs j"
                               " JOIN campaigns c ON c.id = j.campaign"
                               " WHERE j.state = 'queued' AND (?1 = 0 OR j.campaign = ?1)"
                               " AND (?2 = 0 OR c.threads <= ?2)"
                               " ORDER BY j.failures, j.id LIMIT 1");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, campaign);
    sqlite3_bind_int(st, 2, max_threads);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        c->id = sqlite3_column_int64(st, 0);
        c->campaign = sqlite3_column_int64(st, 1);
        snprintf(c->key, sizeof c->key, "%s", col_text(st, 2));
        c->job_json = strdup(col_text(st, 3));
        c->seed = sqlite3_column_int(st, 4);
        c->failures = sqlite3_column_int(st, 5);
        c->max_attempts = sqlite3_column_int(st, 6);
        c->time_limit = sqlite3_column_double(st, 7);
        snprintf(c->campaign_name, sizeof c->campaign_name, "%s", col_text(st, 8));
        c->threads = sqlite3_column_int(st, 9);
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE) {
        if (commit(s) != 0)
            goto fail;
        return 0;
    }
    if (rc != SQLITE_ROW) {
        dberr(s, "claim job");
        goto fail;
    }
    if (!c->job_json) {
        seterr(s, "%s: out of memory", s->path);
        goto fail;
    }
    st = prep(s, "UPDATE jobs SET state = 'running', owner_host = ?2, owner_pid = ?3,"
                 " owner_instance = ?6, lease_expires = ?4, started = ?5, runs = runs + 1"
                 " WHERE id = ?1 AND state = 'queued'");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, c->id);
    sqlite3_bind_text(st, 2, self->host, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, self->pid);
    sqlite3_bind_double(st, 4, now + lease_seconds);
    sqlite3_bind_double(st, 5, now);
    sqlite3_bind_text(st, 6, self->instance, -1, SQLITE_STATIC);
    rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE || sqlite3_changes(s->db) != 1) {
        dberr(s, "claim job");
        goto fail;
    }
    if (commit(s) != 0)
        goto fail;
    return 1;
fail:
    rollback(s);
    free(c->job_json);
    c->job_json = NULL;
    return -1;
}

int gp_store_max_threads(gp_store *s, long long campaign, int *threads, char *name, size_t len)
{
    sqlite3_stmt *st = prep_id(s, "SELECT c.threads, c.name FROM campaigns c WHERE (?1 = 0 OR c.id = ?1)"
                                  " AND EXISTS (SELECT 1 FROM jobs j WHERE j.campaign = c.id"
                                  " AND j.state = 'queued')"
                                  " ORDER BY c.threads DESC, c.id LIMIT 1", campaign);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    *threads = rc == SQLITE_ROW ? sqlite3_column_int(st, 0) : 0;
    if (len)
        snprintf(name, len, "%s", rc == SQLITE_ROW ? col_text(st, 1) : "");
    sqlite3_finalize(st);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? 0 : dberr(s, "read threads");
}

int gp_store_renew(gp_store *s, long long job, const gp_owner *self, double expires)
{
    sqlite3_stmt *st = prep_id(s, "UPDATE jobs SET lease_expires = ?2 WHERE id = ?1"
                                  " AND state = 'running' AND owner_host = ?3 AND owner_pid = ?4"
                                  " AND owner_instance = ?5", job);
    if (!st)
        return -1;
    sqlite3_bind_double(st, 2, expires);
    sqlite3_bind_text(st, 3, self->host, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 4, self->pid);
    sqlite3_bind_text(st, 5, self->instance, -1, SQLITE_STATIC);
    if (step_done(s, st, "renew lease") != 0)
        return -1;
    return sqlite3_changes(s->db) == 1;
}

int gp_store_renew_all(gp_store *s, const gp_owner *self, double expires, long long **ids,
                       size_t *n)
{
    *ids = NULL;
    *n = 0;
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *up = prep(s, "UPDATE jobs SET lease_expires = ?1 WHERE state = 'running'"
                               " AND owner_host = ?2 AND owner_pid = ?3 AND owner_instance = ?4");
    sqlite3_stmt *st = prep(s, "SELECT id FROM jobs WHERE state = 'running' AND owner_host = ?1"
                               " AND owner_pid = ?2 AND owner_instance = ?3 ORDER BY id");
    int rc = up && st ? 0 : -1;
    if (rc == 0) {
        sqlite3_bind_double(up, 1, expires);
        sqlite3_bind_text(up, 2, self->host, -1, SQLITE_STATIC);
        sqlite3_bind_int64(up, 3, self->pid);
        sqlite3_bind_text(up, 4, self->instance, -1, SQLITE_STATIC);
        sqlite3_bind_text(st, 1, self->host, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 2, self->pid);
        sqlite3_bind_text(st, 3, self->instance, -1, SQLITE_STATIC);
        if (sqlite3_step(up) != SQLITE_DONE)
            rc = dberr(s, "renew leases");
    }
    size_t cap = 0;
    int step = SQLITE_DONE;
    while (rc == 0 && (step = sqlite3_step(st)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 64;
            long long *bigger = realloc(*ids, cap * sizeof *bigger);
            if (!bigger) {
                rc = seterr(s, "%s: out of memory", s->path);
                break;
            }
            *ids = bigger;
        }
        (*ids)[(*n)++] = sqlite3_column_int64(st, 0);
    }
    if (rc == 0 && step != SQLITE_DONE)
        rc = dberr(s, "renew leases");
    sqlite3_finalize(up);
    sqlite3_finalize(st);
    if (rc != 0 || commit(s) != 0) {
        rollback(s);
        free(*ids);
        *ids = NULL;
        *n = 0;
        return -1;
    }
    return 0;
}

/* In the order of gp_outcome: its names less GP_OUTCOME_, in lower case. */
static const char *const outcome_names[] = {"done", "interrupted", "failed", "rejected", "failed_for_good",
                                            "continued", "out_of_time", "abandoned", "stale", "rerun"};
_Static_assert(sizeof outcome_names / sizeof outcome_names[0] == GP_N_OUTCOMES, "a name per outcome");

const char *gp_store_outcome_name(gp_outcome o)
{
    return (unsigned)o < GP_N_OUTCOMES ? outcome_names[o] : "?";
}

static int insert_states(gp_store *s, long long job, const gp_attempt *a)
{
    sqlite3_stmt *st = prep(s, "INSERT INTO states (job, idx, label, pressure_applied,"
                               " pressure_measured, phi, z, z_all, rattler_fraction, f_slide,"
                               " contacts, t_jam) VALUES"
                               " (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
    if (!st)
        return -1;
    int rc = 0;
    for (size_t i = 0; rc == 0 && i < a->n_states; i++) {
        const gp_state_row *r = &a->states[i];
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, job);
        sqlite3_bind_int(st, 2, r->idx);
        sqlite3_bind_text(st, 3, r->label, -1, SQLITE_STATIC);
        bind_opt_double(st, 4, r->pressure_applied);
        bind_opt_double(st, 5, r->pressure_measured);
        bind_opt_double(st, 6, r->phi);
        bind_opt_double(st, 7, r->z);
        bind_opt_double(st, 8, r->z_all);
        bind_opt_double(st, 9, r->rattler_fraction);
        bind_opt_double(st, 10, r->f_slide);
        sqlite3_bind_int64(st, 11, r->contacts);
        bind_opt_double(st, 12, r->t_jam);
        if (sqlite3_step(st) != SQLITE_DONE)
            rc = dberr(s, "store result state");
    }
    sqlite3_finalize(st);
    return rc;
}

/* The node and checkpoint steps of the attempt gp_store_finish has just
 * inserted, in its transaction. */
static int record_chain(gp_store *s, const gp_attempt *a)
{
    sqlite3_stmt *st = prep(s, "UPDATE attempts SET node = ?1, checkpoint_steps = ?2"
                               " WHERE id = last_insert_rowid()");
    if (!st)
        return -1;
    bind_opt_text(st, 1, a->node && *a->node ? a->node : NULL);
    if (a->checkpoint_steps > 0)
        sqlite3_bind_int64(st, 2, a->checkpoint_steps);
    return step_once(s, st, "record attempt");
}

int gp_store_finish(gp_store *s, long long job, const gp_owner *self, const gp_attempt *a,
                    gp_job_state *new_state)
{
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *st = prep(s, "SELECT j.failures, c.max_attempts FROM jobs j"
                               " JOIN campaigns c ON c.id = j.campaign WHERE j.id = ?1"
                               " AND j.state = 'running' AND j.owner_host = ?2 AND j.owner_pid = ?3"
                               " AND j.owner_instance = ?4");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, job);
    sqlite3_bind_text(st, 2, self->host, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, self->pid);
    sqlite3_bind_text(st, 4, self->instance, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    int failures = sqlite3_column_int(st, 0), max_attempts = sqlite3_column_int(st, 1);
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE) {
        rollback(s);
        return 0;
    }
    if (rc != SQLITE_ROW) {
        dberr(s, "finish job");
        goto fail;
    }
    gp_job_state next;
    switch (a->outcome) {
    case GP_OUTCOME_DONE: next = GP_JOB_DONE; break;
    case GP_OUTCOME_INTERRUPTED:
    case GP_OUTCOME_CONTINUED: next = GP_JOB_QUEUED; break;
    case GP_OUTCOME_FAILED:
        failures++;
        next = failures >= max_attempts ? GP_JOB_FAILED : GP_JOB_QUEUED;
        break;
    default:
        failures++;
        next = GP_JOB_FAILED;
        break;
    }
    st = prep(s, "UPDATE jobs SET state = ?2, failures = ?3, owner_host = NULL, owner_pid = NULL,"
                 " owner_instance = NULL, lease_expires = NULL, finished = ?4, wall_seconds = ?5 + (SELECT"
                 " total(a.wall_seconds) FROM attempts a WHERE a.job = jobs.id AND a.id > (SELECT"
                 " ifnull(max(b.id), 0) FROM attempts b WHERE b.job = jobs.id AND b.outcome IN"
                 " ('stale', 'rerun'))), exit_code = ?6,"
                 " signal = ?7, error = ?8, stderr_tail = ?9, result = ?10 WHERE id = ?1");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, job);
    sqlite3_bind_text(st, 2, gp_store_state_name(next), -1, SQLITE_STATIC);
    sqlite3_bind_int(st, 3, failures);
    sqlite3_bind_double(st, 4, a->finished);
    sqlite3_bind_double(st, 5, a->wall_seconds);
    sqlite3_bind_int(st, 6, a->exit_code);
    sqlite3_bind_int(st, 7, a->signal);
    bind_opt_text(st, 8, a->error);
    bind_opt_text(st, 9, a->stderr_tail);
    bind_opt_text(st, 10, a->outcome == GP_OUTCOME_DONE ? a->result : NULL);
    if (step_done(s, st, "finish job") != 0)
        goto fail;
    st = prep(s, "INSERT INTO attempts (job, host, pid, started, finished, wall_seconds, exit_code,"
                 " signal, outcome, error, stderr_tail, result, slurm_job_id, slurm_array_index,"
                 " slurm_state, solver_revision) VALUES"
                 " (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, job);
    sqlite3_bind_text(st, 2, self->host, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, self->pid);
    sqlite3_bind_double(st, 4, a->started);
    sqlite3_bind_double(st, 5, a->finished);
    sqlite3_bind_double(st, 6, a->wall_seconds);
    sqlite3_bind_int(st, 7, a->exit_code);
    sqlite3_bind_int(st, 8, a->signal);
    sqlite3_bind_text(st, 9, gp_store_outcome_name(a->outcome), -1, SQLITE_STATIC);
    bind_opt_text(st, 10, a->error);
    bind_opt_text(st, 11, a->stderr_tail);
    /* The result that makes a job done is kept once, in the job's row; an
     * attempt keeps the result of a failed attempt (status "error"). */
    bind_opt_text(st, 12, a->outcome == GP_OUTCOME_DONE ? NULL : a->result);
    if (a->slurm_job_id > 0) {
        sqlite3_bind_int64(st, 13, a->slurm_job_id);
        sqlite3_bind_int(st, 14, a->slurm_array_index);
    }
    bind_opt_text(st, 15, a->slurm_state);
    bind_opt_text(st, 16, a->solver_revision);
    if (step_done(s, st, "record attempt") != 0)
        goto fail;
    if (record_chain(s, a) != 0)
        goto fail;
    if (gp_store_end_slurm_tasks(s, "job = ?1", job, a->finished) != 0)
        goto fail;
    /* the result's checksums, over its rows as stored (queue/sums.c) */
    if (a->outcome == GP_OUTCOME_DONE && (insert_states(s, job, a) != 0 || gp_store_seal_locked(s, job) != 0))
        goto fail;
    if (commit(s) != 0)
        goto fail;
    *new_state = next;
    return 1;
fail:
    rollback(s);
    return -1;
}


int gp_store_job_chain(gp_store *s, long long job, gp_job_chain *c)
{
    memset(c, 0, sizeof *c);
    /* The chain so far: the attempts since the job last started afresh
     * (retry --stale and retry --done requeue a done job as new; its old
     * attempts, 'stale' or 'rerun' and before, are another run). */
#define SINCE_AFRESH                                                                                        \
    " job = j.id AND id > (SELECT ifnull(max(id), 0) FROM attempts WHERE job = j.id"                       \
    "  AND outcome IN ('stale', 'rerun'))"
    sqlite3_stmt *st = prep(s, "SELECT c.time_limit, ifnull(c.task_time_limit, c.time_limit),"
                               " (SELECT total(wall_seconds) FROM attempts WHERE" SINCE_AFRESH "),"
                               " (SELECT count(*) FROM attempts WHERE" SINCE_AFRESH "),"
                               " (SELECT ifnull(checkpoint_steps, 0) FROM attempts WHERE" SINCE_AFRESH
                               "  ORDER BY id DESC LIMIT 1)"
                               " FROM jobs j JOIN campaigns c ON c.id = j.campaign WHERE j.id = ?1");
#undef SINCE_AFRESH
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        c->time_limit = sqlite3_column_double(st, 0);
        c->task_time_limit = sqlite3_column_double(st, 1);
        c->wall_seconds = sqlite3_column_double(st, 2);
        c->attempts = sqlite3_column_int(st, 3);
        c->checkpoint_steps = sqlite3_column_int64(st, 4);
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE)
        return seterr(s, "%s: no job %lld", s->path, job);
    return rc == SQLITE_ROW ? 0 : dberr(s, "read job");
}

int gp_store_each_lost(gp_store *s, long long campaign, const gp_owner *self, double now,
                       int (*fn)(long long job, long long campaign, const char *why, void *), void *arg)
{
    /* The jobs reclaim_locked would requeue now (a Slurm task in flight is
     * still running in Slurm: a Slurm scheduler adopts it, it is not lost). */
    sqlite3_stmt *st = prep_id(s, "SELECT id, campaign, owner_host, owner_pid, lease_expires, owner_instance"
                                  " FROM jobs"
                                  " WHERE state = 'running' AND (?1 = 0 OR campaign = ?1) AND id NOT IN"
                                  " (SELECT job FROM slurm_tasks WHERE ended IS NULL) ORDER BY id", campaign);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *why = gp_store_owner_gone(self, col_text(st, 2), (long)sqlite3_column_int64(st, 3),
                                              (const char *)sqlite3_column_text(st, 5),
                                              sqlite3_column_double(st, 4), now);
        if (why)
            stop = fn(sqlite3_column_int64(st, 0), sqlite3_column_int64(st, 1), why, arg);
    }
    return walk_end(s, st, rc, stop, "list lost jobs");
}
