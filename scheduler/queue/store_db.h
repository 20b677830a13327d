/* queue/store_db.h: what the files of the store share, and nothing outside
 * queue/ may include: the connection, its error buffer, and the few helpers
 * every statement uses.  The store is split by concern (schema.c: schema,
 * migrations, opening; submit.c: campaigns, points and jobs; lease.c: claims,
 * leases and finished attempts; control.c: cancel and retry; query.c: what
 * the commands read; slurm_tasks.c: Slurm array tasks; report_data.c: what
 * reports read of stored results; sums.c: the checksums of stored results).
 *
 * Every write is one BEGIN IMMEDIATE transaction, so two runners never both
 * upgrade a read lock (which SQLite would refuse with SQLITE_BUSY without
 * waiting).  "Done exactly once" is also enforced by the database itself: a
 * partial unique index allows one 'done' attempt per job. */
#ifndef GP_STORE_DB_H
#define GP_STORE_DB_H

#include <math.h>
#include <sqlite3.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "store.h"

#define GP_STORE_SCHEMA_VERSION 11

struct gp_store {
    sqlite3 *db;
    char path[4096];
    char err[512];
    struct gp_store_sums *sums; /* the jobs verified so far (sums.c) */
};

/* SQL that is true for a job (alias j) whose stored result matches its
 * checksums (sums.c): every reader of results adds it, so a damaged row is
 * never aggregated. */
#define GP_STORE_INTACT "gp_intact(j.id)"

/* Registers gp_intact on the connection (sums.c). */
int gp_store_sums_register(gp_store *s);

/* Forgets the verdicts cached (sums.c): at every write, which may change a
 * result. */
void gp_store_forget_sums(gp_store *s);

/* gp_store_seal in the caller's transaction. */
int gp_store_seal_locked(gp_store *s, long long job);

/* The solver revision that made done job j (of its done attempt): NULL
 * when unknown, which IS NOT any revision. */
#define DONE_REVISION                                                                                      \
    "(SELECT a.solver_revision FROM attempts a WHERE a.job = j.id AND a.outcome = 'done')"


static inline int seterr(gp_store *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->err, sizeof s->err, fmt, ap);
    va_end(ap);
    return -1;
}

static inline int dberr(gp_store *s, const char *what)
{
    return seterr(s, "%s: %s: %s", s->path, what, sqlite3_errmsg(s->db));
}

static inline sqlite3_stmt *prep(gp_store *s, const char *sql)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(s->db, sql, -1, &st, NULL) != SQLITE_OK) {
        dberr(s, "prepare");
        return NULL;
    }
    return st;
}

/* prep, with ?1 bound to id (a campaign's, a job's: 0 for all where the
 * statement says so). */
static inline sqlite3_stmt *prep_id(gp_store *s, const char *sql, long long id)
{
    sqlite3_stmt *st = prep(s, sql);
    if (st)
        sqlite3_bind_int64(st, 1, id);
    return st;
}

/* Steps st, which must run to the end (SQLITE_DONE), and finalizes it;
 * 0, or -1 with the error said as `what`. */
static inline int step_done(gp_store *s, sqlite3_stmt *st, const char *what)
{
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : dberr(s, what);
}

/* Runs a statement that returns no rows we need. */
static inline int run1(gp_store *s, const char *sql)
{
    sqlite3_stmt *st = prep(s, sql);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE && rc != SQLITE_ROW)
        return dberr(s, sql);
    return 0;
}

/* Runs every statement of a script, one prepared statement at a time. */
static inline int run_script(gp_store *s, const char *sql)
{
    const char *tail = sql;
    while (tail && *tail) {
        sqlite3_stmt *st = NULL;
        if (sqlite3_prepare_v2(s->db, tail, -1, &st, &tail) != SQLITE_OK)
            return dberr(s, "prepare schema");
        if (!st)
            break; /* only whitespace left */
        int rc = sqlite3_step(st);
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE && rc != SQLITE_ROW)
            return dberr(s, "create schema");
    }
    return 0;
}

static inline int begin(gp_store *s)
{
    gp_store_forget_sums(s);
    return run1(s, "BEGIN IMMEDIATE");
}

static inline int commit(gp_store *s)
{
    return run1(s, "COMMIT");
}

static inline void rollback(gp_store *s)
{
    if (!sqlite3_get_autocommit(s->db)) {
        char saved[sizeof s->err];
        memcpy(saved, s->err, sizeof saved);
        run1(s, "ROLLBACK");
        memcpy(s->err, saved, sizeof saved);
    }
}

static inline void bind_opt_double(sqlite3_stmt *st, int i, double v)
{
    if (isnan(v))
        sqlite3_bind_null(st, i);
    else
        sqlite3_bind_double(st, i, v);
}

static inline void bind_opt_int(sqlite3_stmt *st, int i, int v)
{
    if (v == 0)
        sqlite3_bind_null(st, i);
    else
        sqlite3_bind_int(st, i, v);
}

static inline void bind_opt_text(sqlite3_stmt *st, int i, const char *v)
{
    if (v)
        sqlite3_bind_text(st, i, v, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

static inline double col_opt_double(sqlite3_stmt *st, int i)
{
    return sqlite3_column_type(st, i) == SQLITE_NULL ? NAN : sqlite3_column_double(st, i);
}

static inline const char *col_text(sqlite3_stmt *st, int i)
{
    const char *t = (const char *)sqlite3_column_text(st, i);
    return t ? t : "";
}

/* Steps a statement that returns no rows and finalizes it: 0, or -1 with
 * "PATH: what: SQLite's message". */
static inline int step_once(gp_store *s, sqlite3_stmt *st, const char *what)
{
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : dberr(s, what);
}

/* The end of a walk over rows that a callback may stop: finalizes st and
 * returns the callback's stop, else -1 when the last step (rc) was an error. */
static inline int walk_end(gp_store *s, sqlite3_stmt *st, int rc, int stop, const char *what)
{
    sqlite3_finalize(st);
    if (!stop && rc != SQLITE_DONE)
        return dberr(s, what);
    return stop;
}

/* Makes or replaces the view `results` when its stored definition is not
 * this build's (results_view.c): 0, or -1 (s->err). */
int gp_store_results_view(gp_store *s);

/* Why the owner of a running job (host, pid, instance: gp_owner) has lost
 * it, or NULL while it holds it (lease.c): its lease expired, or it is a
 * process of this boot and PID namespace that is gone. */
const char *gp_store_owner_gone(const gp_owner *self, const char *host, long pid, const char *instance,
                                double expires, double now);

/* Marks the Slurm tasks in flight that `where` selects (?1 = arg) ended at
 * `when` (slurm_tasks.c); in the caller's transaction. */
int gp_store_end_slurm_tasks(gp_store *s, const char *where, long long arg, double when);

#endif
