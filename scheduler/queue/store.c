/* queue/store.c: the SQLite queue of campaigns, points, jobs, attempts and result
 * states (see queue/store.h for the promises).
 *
 * Every write is one BEGIN IMMEDIATE transaction, so two runners never both
 * upgrade a read lock (which SQLite would refuse with SQLITE_BUSY without
 * waiting).  "Done exactly once" is also enforced by the database itself: a
 * partial unique index allows one 'done' attempt per job. */
#include "queue/store.h"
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

#define GP_STORE_SCHEMA_VERSION 5

struct gp_store {
    sqlite3 *db;
    char path[4096];
    char err[512];
};

/* The solver revision that made done job j (of its done attempt): NULL
 * when unknown, which IS NOT any revision. */
#define DONE_REVISION                                                                                      \
    "(SELECT a.solver_revision FROM attempts a WHERE a.job = j.id AND a.outcome = 'done')"

static const char *const state_names[GP_JOB_NSTATES] = {"queued", "running", "done", "failed",
                                                        "cancelled"};

const char *gp_store_state_name(gp_job_state s)
{
    return s < GP_JOB_NSTATES ? state_names[s] : "?";
}

static int seterr(gp_store *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->err, sizeof s->err, fmt, ap);
    va_end(ap);
    return -1;
}

static int dberr(gp_store *s, const char *what)
{
    return seterr(s, "%s: %s: %s", s->path, what, sqlite3_errmsg(s->db));
}

const char *gp_store_errmsg(const gp_store *s)
{
    return s->err;
}

static sqlite3_stmt *prep(gp_store *s, const char *sql)
{
    sqlite3_stmt *st = NULL;
    if (sqlite3_prepare_v2(s->db, sql, -1, &st, NULL) != SQLITE_OK) {
        dberr(s, "prepare");
        return NULL;
    }
    return st;
}

/* Runs a statement that returns no rows we need. */
static int run1(gp_store *s, const char *sql)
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
static int run_script(gp_store *s, const char *sql)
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

static int begin(gp_store *s)
{
    return run1(s, "BEGIN IMMEDIATE");
}

static int commit(gp_store *s)
{
    return run1(s, "COMMIT");
}

static void rollback(gp_store *s)
{
    if (!sqlite3_get_autocommit(s->db)) {
        char saved[sizeof s->err];
        memcpy(saved, s->err, sizeof saved);
        run1(s, "ROLLBACK");
        memcpy(s->err, saved, sizeof saved);
    }
}

static const char schema_sql[] =
    "CREATE TABLE IF NOT EXISTS campaigns ("
    " id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, source TEXT, spec TEXT NOT NULL,"
    " seeds INTEGER NOT NULL, max_attempts INTEGER NOT NULL, time_limit REAL NOT NULL,"
    " submitted REAL NOT NULL);"
    "CREATE TABLE IF NOT EXISTS points ("
    " id INTEGER PRIMARY KEY, campaign INTEGER NOT NULL REFERENCES campaigns(id),"
    " key TEXT NOT NULL, method TEXT NOT NULL, friction REAL, pressure REAL, p_initial REAL,"
    " cycles INTEGER, steps INTEGER, dphi REAL, pdamp REAL, drag REAL, stress TEXT,"
    " initial_kinetic_energy REAL, UNIQUE (campaign, key));"
    "CREATE TABLE IF NOT EXISTS jobs ("
    " id INTEGER PRIMARY KEY, campaign INTEGER NOT NULL REFERENCES campaigns(id),"
    " point INTEGER NOT NULL REFERENCES points(id), seed INTEGER NOT NULL, key TEXT NOT NULL,"
    " job TEXT NOT NULL,"
    " state TEXT NOT NULL DEFAULT 'queued'"
    "  CHECK (state IN ('queued','running','done','failed','cancelled')),"
    " failures INTEGER NOT NULL DEFAULT 0, runs INTEGER NOT NULL DEFAULT 0,"
    " owner_host TEXT, owner_pid INTEGER, lease_expires REAL,"
    " started REAL, finished REAL, wall_seconds REAL, exit_code INTEGER, signal INTEGER,"
    " error TEXT, stderr_tail TEXT, result TEXT, UNIQUE (campaign, key));"
    "CREATE INDEX IF NOT EXISTS jobs_by_campaign_state ON jobs (campaign, state);"
    "CREATE INDEX IF NOT EXISTS jobs_queue ON jobs (state, failures, id);"
    "CREATE INDEX IF NOT EXISTS jobs_by_point ON jobs (point, state);"
    "CREATE TABLE IF NOT EXISTS attempts ("
    " id INTEGER PRIMARY KEY, job INTEGER NOT NULL REFERENCES jobs(id), host TEXT, pid INTEGER,"
    " started REAL, finished REAL, wall_seconds REAL, exit_code INTEGER, signal INTEGER,"
    " outcome TEXT NOT NULL, error TEXT, stderr_tail TEXT, result TEXT);"
    "CREATE INDEX IF NOT EXISTS attempts_by_job ON attempts (job);"
    "CREATE UNIQUE INDEX IF NOT EXISTS attempts_one_done ON attempts (job) WHERE outcome = 'done';"
    "CREATE TABLE IF NOT EXISTS states ("
    " job INTEGER NOT NULL REFERENCES jobs(id), idx INTEGER NOT NULL, label TEXT NOT NULL,"
    " pressure_applied REAL, pressure_measured REAL, phi REAL, z REAL, z_all REAL,"
    " rattler_fraction REAL, f_slide REAL, contacts INTEGER, t_jam REAL,"
    " PRIMARY KEY (job, idx));";

/* Version 2, the Slurm backend: the Slurm ids of each attempt, and the array
 * tasks submitted whose attempt is not recorded yet (ended IS NULL), so that a
 * restarted scheduler finds them instead of submitting them again.  A job has
 * at most one such task; a local runner never reclaims a job that has one. */
static const char schema_v2_sql[] =
    "ALTER TABLE attempts ADD COLUMN slurm_job_id INTEGER;"
    "ALTER TABLE attempts ADD COLUMN slurm_array_index INTEGER;"
    "ALTER TABLE attempts ADD COLUMN slurm_state TEXT;"
    "CREATE TABLE slurm_tasks ("
    " id INTEGER PRIMARY KEY, job INTEGER NOT NULL REFERENCES jobs(id),"
    " array_name TEXT NOT NULL, array_index INTEGER NOT NULL, array_job_id INTEGER,"
    " via TEXT NOT NULL, work_dir TEXT NOT NULL, submitted REAL NOT NULL, ended REAL,"
    " UNIQUE (array_name, array_index));"
    "CREATE UNIQUE INDEX slurm_tasks_active ON slurm_tasks (job) WHERE ended IS NULL;";

/* Version 3, solver threads: an execution setting of the campaign, like
 * max_attempts and time_limit (updated by each submission), never part of a
 * job's JSON or key.  Older campaigns ran one thread. */
static const char schema_v3_sql[] =
    "ALTER TABLE campaigns ADD COLUMN threads INTEGER NOT NULL DEFAULT 1;";

/* Version 4, provenance: the source revision of the solver each attempt ran
 * (from its result, else from the solver's --version), so that results of
 * two solver builds are never averaged unnoticed.  Attempts recorded before
 * have none: their revision is unknown, which counts as another one. */
static const char schema_v4_sql[] =
    "ALTER TABLE attempts ADD COLUMN solver_revision TEXT;";

/* Version 5, jobs longer than one task: the campaign's task_time_limit (an
 * execution setting like time_limit, which is now the whole job's; NULL:
 * time_limit, as campaigns of older granpacks ran), and per attempt the host
 * its solver ran on (a Slurm node; the attempt's `host` is the runner's) and
 * the steps of the job's checkpoint when it ended (CKPT.progress; NULL: none
 * or 0),
 * by which a task stopped at its time limit is told to have made progress. */
static const char schema_v5_sql[] =
    "ALTER TABLE campaigns ADD COLUMN task_time_limit REAL;"
    "ALTER TABLE attempts ADD COLUMN node TEXT;"
    "ALTER TABLE attempts ADD COLUMN checkpoint_steps INTEGER;";

/* migrations[v] takes a database from schema version v to v + 1. */
static const char *const migrations[GP_STORE_SCHEMA_VERSION] = {schema_sql, schema_v2_sql, schema_v3_sql,
                                                                schema_v4_sql, schema_v5_sql};

static int user_version(gp_store *s, int *v)
{
    sqlite3_stmt *st = prep(s, "PRAGMA user_version");
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    *v = rc == SQLITE_ROW ? sqlite3_column_int(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : dberr(s, "read schema version");
}

static int create_schema(gp_store *s)
{
    int v;
    if (user_version(s, &v) != 0)
        return -1;
    if (v == GP_STORE_SCHEMA_VERSION)
        return 0;
    if (v > GP_STORE_SCHEMA_VERSION)
        return seterr(s, "%s: database schema version %d is newer than this granpack (%d)",
                      s->path, v, GP_STORE_SCHEMA_VERSION);
    /* WAL must be set outside a transaction; it is persistent in the file. */
    sqlite3_stmt *st = prep(s, "PRAGMA journal_mode=WAL");
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    const char *mode = rc == SQLITE_ROW ? (const char *)sqlite3_column_text(st, 0) : NULL;
    int wal = mode && strcmp(mode, "wal") == 0;
    sqlite3_finalize(st);
    if (!wal)
        return seterr(s, "%s: cannot switch the database to WAL mode", s->path);
    if (begin(s) != 0)
        return -1;
    if (user_version(s, &v) != 0) {
        rollback(s);
        return -1;
    }
    for (; v < GP_STORE_SCHEMA_VERSION; v++) {
        char set[64];
        snprintf(set, sizeof set, "PRAGMA user_version=%d", v + 1);
        if (run_script(s, migrations[v]) != 0 || run1(s, set) != 0) {
            rollback(s);
            return -1;
        }
    }
    return commit(s);
}

/* path as an SQLite URI with ?immutable=1 (percent-encoding what a URI
 * would read as its own); a new string, or NULL. */
static char *immutable_uri(const char *path)
{
    size_t n = strlen(path);
    char *uri = malloc(3 * n + 32);
    if (!uri)
        return NULL;
    char *o = uri + sprintf(uri, "file:");
    for (const char *p = path; *p; p++)
        o += strchr("?#%", *p) ? sprintf(o, "%%%02X", (unsigned char)*p) : (*o = *p, 1);
    strcpy(o, "?immutable=1");
    return uri;
}

int gp_store_sqlite_readonly(const char *path, sqlite3 **db)
{
    *db = NULL;
    int rc = sqlite3_open_v2(path, db, SQLITE_OPEN_READONLY, NULL);
    if (rc != SQLITE_OK)
        return rc;
    sqlite3_extended_result_codes(*db, 1);
    sqlite3_busy_timeout(*db, GP_STORE_BUSY_TIMEOUT_MS);
    /* A reader of a WAL database needs its -shm file, which it creates if it
     * is not there.  In a directory nobody may write (a read-only
     * filesystem), it cannot, and no writer can be at work there either
     * (it would need the same files): then the file is all there is, and it
     * is read as immutable, without those files. */
    rc = sqlite3_exec(*db, "SELECT count(*) FROM sqlite_master", NULL, NULL, NULL);
    if ((rc & 0xff) != SQLITE_CANTOPEN && (rc & 0xff) != SQLITE_READONLY)
        return rc;
    sqlite3_close(*db);
    *db = NULL;
    char *uri = immutable_uri(path);
    if (!uri)
        return SQLITE_NOMEM;
    rc = sqlite3_open_v2(uri, db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, NULL);
    free(uri);
    if (rc == SQLITE_OK) {
        sqlite3_extended_result_codes(*db, 1);
        sqlite3_busy_timeout(*db, GP_STORE_BUSY_TIMEOUT_MS);
    }
    return rc;
}

/* The read-only open: no PRAGMA that writes, no schema set-up; a database
 * that needs migrating is opened read-write once to migrate it. */
static int open_readonly(const char *path, int flags, gp_store **out, char *err, size_t errlen)
{
    gp_store *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    snprintf(s->path, sizeof s->path, "%s", path);
    int v = 0;
    if (gp_store_sqlite_readonly(path, &s->db) != SQLITE_OK || user_version(s, &v) != 0) {
        snprintf(err, errlen, "%s: cannot open database: %s", path,
                 s->db ? sqlite3_errmsg(s->db) : "out of memory");
        gp_store_close(s);
        return -1;
    }
    if (v == GP_STORE_SCHEMA_VERSION) {
        *out = s;
        return 0;
    }
    gp_store_close(s);
    if (v > GP_STORE_SCHEMA_VERSION) {
        snprintf(err, errlen, "%s: database schema version %d is newer than this granpack (%d)", path, v,
                 GP_STORE_SCHEMA_VERSION);
        return -1;
    }
    char why[512];
    if (gp_store_open(path, flags & ~GP_STORE_READONLY, out, why, sizeof why) != 0) {
        snprintf(err, errlen, "%s: the database (schema version %d) must be migrated to version %d "
                 "first, which needs write access: %s", path, v, GP_STORE_SCHEMA_VERSION, why);
        return -1;
    }
    return 0;
}

int gp_store_open(const char *path, int flags, gp_store **out, char *err, size_t errlen)
{
    *out = NULL;
    struct stat sb;
    if (!(flags & GP_STORE_CREATE) && stat(path, &sb) != 0) {
        snprintf(err, errlen, "%s: no such database (submit a campaign first, or give --db)", path);
        return -1;
    }
    if (flags & GP_STORE_READONLY)
        return open_readonly(path, flags, out, err, errlen);
    gp_store *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    snprintf(s->path, sizeof s->path, "%s", path);
    int oflags = SQLITE_OPEN_READWRITE | (flags & GP_STORE_CREATE ? SQLITE_OPEN_CREATE : 0);
    if (sqlite3_open_v2(path, &s->db, oflags, NULL) != SQLITE_OK) {
        snprintf(err, errlen, "%s: cannot open database: %s", path,
                 s->db ? sqlite3_errmsg(s->db) : "out of memory");
        sqlite3_close(s->db);
        free(s);
        return -1;
    }
    sqlite3_busy_timeout(s->db, GP_STORE_BUSY_TIMEOUT_MS);
    sqlite3_extended_result_codes(s->db, 1);
    if (run1(s, "PRAGMA foreign_keys=ON") != 0 || run1(s, "PRAGMA synchronous=FULL") != 0 ||
        create_schema(s) != 0) {
        snprintf(err, errlen, "%s", s->err);
        gp_store_close(s);
        return -1;
    }
    *out = s;
    return 0;
}

void gp_store_close(gp_store *s)
{
    if (!s)
        return;
    sqlite3_close(s->db);
    free(s);
}

static void bind_opt_double(sqlite3_stmt *st, int i, double v)
{
    if (isnan(v))
        sqlite3_bind_null(st, i);
    else
        sqlite3_bind_double(st, i, v);
}

static void bind_opt_int(sqlite3_stmt *st, int i, int v)
{
    if (v == 0)
        sqlite3_bind_null(st, i);
    else
        sqlite3_bind_int(st, i, v);
}

static void bind_opt_text(sqlite3_stmt *st, int i, const char *v)
{
    if (v)
        sqlite3_bind_text(st, i, v, -1, SQLITE_TRANSIENT);
    else
        sqlite3_bind_null(st, i);
}

static double col_opt_double(sqlite3_stmt *st, int i)
{
    return sqlite3_column_type(st, i) == SQLITE_NULL ? NAN : sqlite3_column_double(st, i);
}

static const char *col_text(sqlite3_stmt *st, int i)
{
    const char *t = (const char *)sqlite3_column_text(st, i);
    return t ? t : "";
}

static int store_task_time_limit(gp_store *s, const gp_campaign *c, long long id);
static int record_chain(gp_store *s, const gp_attempt *a);

static int upsert_campaign(gp_store *s, const gp_campaign *c, const char *source, long long *id)
{
    sqlite3_stmt *st = prep(s, "SELECT id FROM campaigns WHERE name = ?1");
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, c->name, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    *id = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return dberr(s, "find campaign");
    st = prep(s, *id ? "UPDATE campaigns SET source = ?2, spec = ?3, seeds = ?4,"
                       " max_attempts = ?5, time_limit = ?6, threads = ?9 WHERE id = ?7"
                     : "INSERT INTO campaigns (name, source, spec, seeds, max_attempts,"
                       " time_limit, submitted, threads) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?8, ?9)");
    if (!st)
        return -1;
    if (!*id)
        sqlite3_bind_text(st, 1, c->name, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, source, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 3, c->spec, -1, SQLITE_STATIC);
    sqlite3_bind_int(st, 4, c->seeds);
    sqlite3_bind_int(st, 5, c->max_attempts);
    sqlite3_bind_double(st, 6, c->time_limit);
    sqlite3_bind_int(st, 9, c->threads);
    if (*id)
        sqlite3_bind_int64(st, 7, *id);
    else
        sqlite3_bind_double(st, 8, gp_util_now());
    rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return dberr(s, "store campaign");
    if (!*id)
        *id = sqlite3_last_insert_rowid(s->db);
    return 0;
}

static int insert_points(gp_store *s, const gp_campaign *c, long long cid, long long *point_ids)
{
    sqlite3_stmt *ins = prep(s, "INSERT OR IGNORE INTO points (campaign, key, method, friction,"
                                " pressure, p_initial, cycles, steps, dphi, pdamp, drag, stress,"
                                " initial_kinetic_energy) VALUES"
                                " (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
    sqlite3_stmt *sel = prep(s, "SELECT id FROM points WHERE campaign = ?1 AND key = ?2");
    int rc = ins && sel ? 0 : -1;
    for (size_t i = 0; rc == 0 && i < c->n_points; i++) {
        const gp_campaign_point *p = &c->points[i];
        sqlite3_reset(ins);
        sqlite3_bind_int64(ins, 1, cid);
        sqlite3_bind_text(ins, 2, p->key, -1, SQLITE_STATIC);
        sqlite3_bind_text(ins, 3, p->method, -1, SQLITE_STATIC);
        bind_opt_double(ins, 4, p->friction);
        bind_opt_double(ins, 5, p->pressure);
        bind_opt_double(ins, 6, p->p_initial);
        bind_opt_int(ins, 7, p->cycles);
        bind_opt_int(ins, 8, p->steps);
        bind_opt_double(ins, 9, p->dphi);
        bind_opt_double(ins, 10, p->pdamp);
        bind_opt_double(ins, 11, p->drag);
        sqlite3_bind_text(ins, 12, p->stress, -1, SQLITE_STATIC);
        bind_opt_double(ins, 13, p->initial_kinetic_energy);
        if (sqlite3_step(ins) != SQLITE_DONE) {
            rc = dberr(s, "insert point");
            break;
        }
        if (sqlite3_changes(s->db) == 1) {
            point_ids[i] = sqlite3_last_insert_rowid(s->db);
            continue;
        }
        sqlite3_reset(sel);
        sqlite3_bind_int64(sel, 1, cid);
        sqlite3_bind_text(sel, 2, p->key, -1, SQLITE_STATIC);
        if (sqlite3_step(sel) != SQLITE_ROW)
            rc = dberr(s, "find point");
        else
            point_ids[i] = sqlite3_column_int64(sel, 0);
    }
    sqlite3_finalize(ins);
    sqlite3_finalize(sel);
    return rc;
}

static int insert_jobs(gp_store *s, const gp_campaign *c, long long cid, const long long *point_ids,
                       size_t *n_new)
{
    sqlite3_stmt *ins = prep(s, "INSERT OR IGNORE INTO jobs (campaign, point, seed, key, job)"
                                " VALUES (?1, ?2, ?3, ?4, ?5)");
    if (!ins)
        return -1;
    int rc = 0;
    for (size_t i = 0; i < c->n_jobs; i++) {
        const gp_campaign_job *j = &c->jobs[i];
        sqlite3_reset(ins);
        sqlite3_bind_int64(ins, 1, cid);
        sqlite3_bind_int64(ins, 2, point_ids[j->point]);
        sqlite3_bind_int(ins, 3, j->seed);
        sqlite3_bind_text(ins, 4, j->key, -1, SQLITE_STATIC);
        sqlite3_bind_text(ins, 5, j->job_json, -1, SQLITE_STATIC);
        if (sqlite3_step(ins) != SQLITE_DONE) {
            rc = dberr(s, "insert job");
            break;
        }
        *n_new += (size_t)sqlite3_changes(s->db);
    }
    sqlite3_finalize(ins);
    return rc;
}

static int count_jobs(gp_store *s, long long cid, size_t *n)
{
    sqlite3_stmt *st = prep(s, "SELECT count(*) FROM jobs WHERE campaign = ?1");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, cid);
    int rc = sqlite3_step(st);
    *n = rc == SQLITE_ROW ? (size_t)sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : dberr(s, "count jobs");
}

int gp_store_submit(gp_store *s, const gp_campaign *c, const char *source, long long *campaign_id,
                    size_t *n_new, size_t *n_total)
{
    *n_new = 0;
    long long *point_ids = calloc(c->n_points ? c->n_points : 1, sizeof *point_ids);
    if (!point_ids)
        return seterr(s, "%s: out of memory", s->path);
    int rc = begin(s);
    if (rc == 0)
        rc = upsert_campaign(s, c, source, campaign_id);
    if (rc == 0)
        rc = store_task_time_limit(s, c, *campaign_id);
    if (rc == 0)
        rc = insert_points(s, c, *campaign_id, point_ids);
    if (rc == 0)
        rc = insert_jobs(s, c, *campaign_id, point_ids, n_new);
    if (rc == 0)
        rc = count_jobs(s, *campaign_id, n_total);
    /* Submitted again with other points, a campaign grows: it may hold no
     * more than one submission may expand to (every reader of a campaign
     * is then bounded by that). */
    if (rc == 0 && *n_total > GP_LIMIT_CAMPAIGN_JOBS) {
        seterr(s, "campaign \"%s\" would hold %zu jobs with those it has, more than the limit of %ld",
               c->name, *n_total, (long)GP_LIMIT_CAMPAIGN_JOBS);
        rollback(s);
        free(point_ids);
        return GP_STORE_TOO_LARGE;
    }
    if (rc == 0)
        rc = commit(s);
    if (rc != 0)
        rollback(s);
    free(point_ids);
    return rc;
}

int gp_store_job_json(gp_store *s, long long job, char **json)
{
    *json = NULL;
    sqlite3_stmt *st = prep(s, "SELECT job FROM jobs WHERE id = ?1");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW && !(*json = strdup(col_text(st, 0))))
        seterr(s, "%s: out of memory", s->path);
    else if (rc == SQLITE_DONE)
        seterr(s, "%s: no job %lld", s->path, job);
    else if (rc != SQLITE_ROW)
        dberr(s, "read job");
    sqlite3_finalize(st);
    return *json ? 0 : -1;
}

int gp_store_find_campaign(gp_store *s, const char *id_or_name, long long *id)
{
    sqlite3_stmt *st = prep(s, "SELECT id FROM campaigns WHERE name = ?1 OR"
                               " (?1 GLOB '[0-9]*' AND id = CAST(?1 AS INTEGER))"
                               " ORDER BY name = ?1 DESC LIMIT 1");
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, id_or_name, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW)
        *id = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    if (rc == SQLITE_ROW)
        return 0;
    if (rc == SQLITE_DONE)
        return seterr(s, "%s: no campaign with id or name \"%s\" (see granpack status)", s->path,
                      id_or_name);
    return dberr(s, "find campaign");
}

void gp_store_owner_self(gp_owner *o)
{
    if (gethostname(o->host, sizeof o->host) != 0)
        snprintf(o->host, sizeof o->host, "localhost");
    o->host[sizeof o->host - 1] = '\0';
    o->pid = (long)getpid();
}

/* Moves one running job back to the queue, logging the lost attempt. */
static int requeue_lost(gp_store *s, long long id, const char *why)
{
    sqlite3_stmt *log = prep(s, "INSERT INTO attempts (job, host, pid, started, finished, outcome,"
                                " error) SELECT id, owner_host, owner_pid, started, ?2, 'abandoned',"
                                " ?3 FROM jobs WHERE id = ?1 AND state = 'running'");
    sqlite3_stmt *up = prep(s, "UPDATE jobs SET state = 'queued', owner_host = NULL,"
                               " owner_pid = NULL, lease_expires = NULL"
                               " WHERE id = ?1 AND state = 'running'");
    int rc = log && up ? 0 : -1;
    if (rc == 0) {
        sqlite3_bind_int64(log, 1, id);
        sqlite3_bind_double(log, 2, gp_util_now());
        sqlite3_bind_text(log, 3, why, -1, SQLITE_STATIC);
        sqlite3_bind_int64(up, 1, id);
        if (sqlite3_step(log) != SQLITE_DONE || sqlite3_step(up) != SQLITE_DONE)
            rc = dberr(s, "reclaim job");
    }
    sqlite3_finalize(log);
    sqlite3_finalize(up);
    return rc;
}

/* Why the owner of a running job has lost it, or NULL while it holds it: its
 * lease expired, or it is a process of this host that is gone. */
static const char *owner_gone(const gp_owner *self, const char *host, long pid, double expires,
                              double now)
{
    if (expires < now)
        return "lease expired";
    if (strcmp(host, self->host) == 0 && pid != self->pid && pid > 0 &&
        kill((pid_t)pid, 0) != 0 && errno == ESRCH)
        return "runner process is gone";
    return NULL;
}

/* The body of gp_store_reclaim, inside a caller's transaction.  Jobs with a
 * Slurm task in flight are left alone: they go on running in Slurm, and only
 * a Slurm scheduler takes them over (gp_store_slurm_adopt). */
static int reclaim_locked(gp_store *s, const gp_owner *self, double now)
{
    sqlite3_stmt *st = prep(s, "SELECT id, owner_host, owner_pid, lease_expires FROM jobs"
                               " WHERE state = 'running' AND id NOT IN"
                               " (SELECT job FROM slurm_tasks WHERE ended IS NULL)");
    if (!st)
        return -1;
    size_t n = 0, cap = 16;
    long long *ids = malloc(cap * sizeof *ids);
    const char **why = malloc(cap * sizeof *why);
    int rc;
    while (ids && why && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *host = col_text(st, 1);
        long pid = (long)sqlite3_column_int64(st, 2);
        double expires = sqlite3_column_double(st, 3);
        const char *reason = owner_gone(self, host, pid, expires, now);
        if (!reason)
            continue;
        if (n == cap) {
            cap *= 2;
            long long *ni = realloc(ids, cap * sizeof *ids);
            const char **nw = ni ? realloc(why, cap * sizeof *why) : NULL;
            if (ni)
                ids = ni;
            if (nw)
                why = nw;
            if (!ni || !nw)
                break;
        }
        ids[n] = sqlite3_column_int64(st, 0);
        why[n++] = reason;
    }
    sqlite3_finalize(st);
    if (!ids || !why) {
        free(ids);
        free(why);
        return seterr(s, "%s: out of memory", s->path);
    }
    rc = 0;
    for (size_t i = 0; rc == 0 && i < n; i++)
        rc = requeue_lost(s, ids[i], why[i]);
    free(ids);
    free(why);
    return rc == 0 ? (int)n : -1;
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
                 " lease_expires = ?4, started = ?5, runs = runs + 1"
                 " WHERE id = ?1 AND state = 'queued'");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, c->id);
    sqlite3_bind_text(st, 2, self->host, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, self->pid);
    sqlite3_bind_double(st, 4, now + lease_seconds);
    sqlite3_bind_double(st, 5, now);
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
    sqlite3_stmt *st = prep(s, "SELECT c.threads, c.name FROM campaigns c WHERE (?1 = 0 OR c.id = ?1)"
                               " AND EXISTS (SELECT 1 FROM jobs j WHERE j.campaign = c.id"
                               " AND j.state = 'queued')"
                               " ORDER BY c.threads DESC, c.id LIMIT 1");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, campaign);
    int rc = sqlite3_step(st);
    *threads = rc == SQLITE_ROW ? sqlite3_column_int(st, 0) : 0;
    if (len)
        snprintf(name, len, "%s", rc == SQLITE_ROW ? col_text(st, 1) : "");
    sqlite3_finalize(st);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? 0 : dberr(s, "read threads");
}

int gp_store_renew(gp_store *s, long long job, const gp_owner *self, double expires)
{
    sqlite3_stmt *st = prep(s, "UPDATE jobs SET lease_expires = ?2 WHERE id = ?1"
                               " AND state = 'running' AND owner_host = ?3 AND owner_pid = ?4");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    sqlite3_bind_double(st, 2, expires);
    sqlite3_bind_text(st, 3, self->host, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 4, self->pid);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return dberr(s, "renew lease");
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
                               " AND owner_host = ?2 AND owner_pid = ?3");
    sqlite3_stmt *st = prep(s, "SELECT id FROM jobs WHERE state = 'running' AND owner_host = ?1"
                               " AND owner_pid = ?2 ORDER BY id");
    int rc = up && st ? 0 : -1;
    if (rc == 0) {
        sqlite3_bind_double(up, 1, expires);
        sqlite3_bind_text(up, 2, self->host, -1, SQLITE_STATIC);
        sqlite3_bind_int64(up, 3, self->pid);
        sqlite3_bind_text(st, 1, self->host, -1, SQLITE_STATIC);
        sqlite3_bind_int64(st, 2, self->pid);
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

static const char *outcome_name(gp_outcome o)
{
    switch (o) {
    case GP_OUTCOME_DONE: return "done";
    case GP_OUTCOME_REQUEUE: return "interrupted";
    case GP_OUTCOME_FAILED: return "failed";
    case GP_OUTCOME_REJECTED: return "rejected";
    case GP_OUTCOME_CONTINUED: return "continued";
    case GP_OUTCOME_OUT_OF_TIME: return "out_of_time";
    }
    return "?";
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

/* Marks the Slurm tasks in flight that `where` selects (?1 = arg) ended at `when`. */
static int end_slurm_tasks(gp_store *s, const char *where, long long arg, double when)
{
    char sql[256];
    snprintf(sql, sizeof sql, "UPDATE slurm_tasks SET ended = ?2 WHERE ended IS NULL AND %s", where);
    sqlite3_stmt *st = prep(s, sql);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, arg);
    sqlite3_bind_double(st, 2, when);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : dberr(s, "end Slurm tasks");
}

int gp_store_finish(gp_store *s, long long job, const gp_owner *self, const gp_attempt *a,
                    gp_job_state *new_state)
{
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *st = prep(s, "SELECT j.failures, c.max_attempts FROM jobs j"
                               " JOIN campaigns c ON c.id = j.campaign WHERE j.id = ?1"
                               " AND j.state = 'running' AND j.owner_host = ?2 AND j.owner_pid = ?3");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, job);
    sqlite3_bind_text(st, 2, self->host, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, self->pid);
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
    case GP_OUTCOME_REQUEUE:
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
                 " lease_expires = NULL, finished = ?4, wall_seconds = ?5, exit_code = ?6,"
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
    rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        dberr(s, "finish job");
        goto fail;
    }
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
    sqlite3_bind_text(st, 9, outcome_name(a->outcome), -1, SQLITE_STATIC);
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
    rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        dberr(s, "record attempt");
        goto fail;
    }
    if (record_chain(s, a) != 0)
        goto fail;
    if (end_slurm_tasks(s, "job = ?1", job, a->finished) != 0)
        goto fail;
    if (a->outcome == GP_OUTCOME_DONE && insert_states(s, job, a) != 0)
        goto fail;
    if (commit(s) != 0)
        goto fail;
    *new_state = next;
    return 1;
fail:
    rollback(s);
    return -1;
}

static int state_index(const char *name)
{
    for (int i = 0; i < GP_JOB_NSTATES; i++)
        if (strcmp(name, state_names[i]) == 0)
            return i;
    return -1;
}

int gp_store_counts(gp_store *s, long long campaign, gp_campaign_counts **out, size_t *n)
{
    *out = NULL;
    *n = 0;
    sqlite3_stmt *cs = prep(s, "SELECT id, name FROM campaigns WHERE ?1 = 0 OR id = ?1 ORDER BY id");
    if (!cs)
        return -1;
    sqlite3_bind_int64(cs, 1, campaign);
    size_t cap = 0;
    int rc;
    gp_campaign_counts *v = NULL;
    while ((rc = sqlite3_step(cs)) == SQLITE_ROW) {
        if (*n == cap) {
            cap = cap ? 2 * cap : 8;
            gp_campaign_counts *bigger = realloc(v, cap * sizeof *v);
            if (!bigger) {
                sqlite3_finalize(cs);
                free(v);
                return seterr(s, "%s: out of memory", s->path);
            }
            v = bigger;
        }
        memset(&v[*n], 0, sizeof v[*n]);
        v[*n].id = sqlite3_column_int64(cs, 0);
        snprintf(v[*n].name, sizeof v[*n].name, "%s", col_text(cs, 1));
        (*n)++;
    }
    sqlite3_finalize(cs);
    if (rc != SQLITE_DONE) {
        free(v);
        *n = 0;
        return dberr(s, "list campaigns");
    }
    /* One pass over the (campaign, state) index: no table rows are read. */
    sqlite3_stmt *st = prep(s, "SELECT campaign, state, count(*) FROM jobs"
                               " WHERE ?1 = 0 OR campaign = ?1 GROUP BY campaign, state");
    if (!st) {
        free(v);
        *n = 0;
        return -1;
    }
    sqlite3_bind_int64(st, 1, campaign);
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        long long cid = sqlite3_column_int64(st, 0);
        int k = state_index(col_text(st, 1));
        for (size_t i = 0; i < *n && k >= 0; i++)
            if (v[i].id == cid) {
                v[i].n[k] = sqlite3_column_int64(st, 2);
                v[i].total += v[i].n[k];
            }
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) {
        free(v);
        *n = 0;
        return dberr(s, "count jobs");
    }
    *out = v;
    return 0;
}

/* Runs `sql` (?1 = campaign or 0, ?2 = job id or 0) once for the campaign,
 * or once per listed id, in one transaction; sums the changed rows. */
static int update_jobs(gp_store *s, const char *sql, long long campaign, const long long *ids,
                       size_t n_ids, long long *changed)
{
    *changed = 0;
    if (begin(s) != 0)
        return -1;
    sqlite3_stmt *st = prep(s, sql);
    if (!st) {
        rollback(s);
        return -1;
    }
    size_t rounds = n_ids ? n_ids : 1;
    for (size_t i = 0; i < rounds; i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, campaign);
        sqlite3_bind_int64(st, 2, n_ids ? ids[i] : 0);
        if (sqlite3_step(st) != SQLITE_DONE) {
            dberr(s, "update jobs");
            sqlite3_finalize(st);
            rollback(s);
            return -1;
        }
        *changed += sqlite3_changes(s->db);
    }
    sqlite3_finalize(st);
    if (commit(s) != 0) {
        rollback(s);
        return -1;
    }
    return 0;
}

int gp_store_cancel(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                    long long *changed)
{
    if (update_jobs(s, "UPDATE jobs SET state = 'cancelled', owner_host = NULL,"
                       " owner_pid = NULL, lease_expires = NULL"
                       " WHERE state IN ('queued', 'running') AND (?1 = 0 OR campaign = ?1)"
                       " AND (?2 = 0 OR id = ?2)",
                    campaign, ids, n_ids, changed) != 0)
        return -1;
    /* Their Slurm tasks are the canceller's to scancel (cli/cancel.c). */
    return end_slurm_tasks(s, "?1 = ?1 AND job IN (SELECT id FROM jobs WHERE state = 'cancelled')",
                           0, gp_util_now());
}

int gp_store_retry(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                   long long *changed)
{
    return update_jobs(s, "UPDATE jobs SET state = 'queued', failures = 0"
                          " WHERE state IN ('failed', 'cancelled') AND (?1 = 0 OR campaign = ?1)"
                          " AND (?2 = 0 OR id = ?2)",
                       campaign, ids, n_ids, changed);
}

int gp_store_count_stale(gp_store *s, long long campaign, const char *revision, long long *n)
{
    sqlite3_stmt *st = prep(s, "SELECT count(*) FROM jobs j WHERE j.state = 'done'"
                               " AND (?1 = 0 OR j.campaign = ?1) AND " DONE_REVISION " IS NOT ?2");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, campaign);
    bind_opt_text(st, 2, revision);
    int rc = sqlite3_step(st);
    *n = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : dberr(s, "count stale jobs");
}

int gp_store_retry_stale(gp_store *s, long long campaign, const char *revision, long long *changed)
{
    *changed = 0;
    if (begin(s) != 0)
        return -1;
    /* The old done attempt stays in the history as 'stale', with the result
     * it made (until now in the job's row). */
    static const char *const steps[] = {
        "CREATE TEMP TABLE stale_jobs AS SELECT j.id FROM jobs j WHERE j.state = 'done'"
        " AND (?1 = 0 OR j.campaign = ?1) AND " DONE_REVISION " IS NOT ?2",
        "UPDATE attempts SET outcome = 'stale', result = (SELECT result FROM jobs WHERE id = attempts.job)"
        " WHERE outcome = 'done' AND job IN (SELECT id FROM stale_jobs)",
        "DELETE FROM states WHERE job IN (SELECT id FROM stale_jobs)",
        "UPDATE jobs SET state = 'queued', failures = 0, result = NULL, finished = NULL,"
        " wall_seconds = NULL, exit_code = NULL, signal = NULL, error = NULL, stderr_tail = NULL"
        " WHERE id IN (SELECT id FROM stale_jobs)",
    };
    for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++) {
        sqlite3_stmt *st = prep(s, steps[k]);
        if (!st)
            goto fail;
        if (sqlite3_bind_parameter_count(st) >= 2) {
            sqlite3_bind_int64(st, 1, campaign);
            bind_opt_text(st, 2, revision);
        }
        int rc = sqlite3_step(st);
        sqlite3_finalize(st);
        if (rc != SQLITE_DONE) {
            dberr(s, "requeue stale jobs");
            goto fail;
        }
        if (k == sizeof steps / sizeof steps[0] - 1)
            *changed = sqlite3_changes(s->db);
    }
    if (run1(s, "DROP TABLE stale_jobs") != 0 || commit(s) != 0)
        goto fail;
    return 0;
fail:
    rollback(s);
    run1(s, "DROP TABLE IF EXISTS temp.stale_jobs");
    *changed = 0;
    return -1;
}

int gp_store_each_point(gp_store *s, long long campaign, int (*fn)(const gp_point_row *, void *),
                        void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT p.id, p.campaign, c.name, p.method, p.stress, p.friction,"
                               " p.pressure, p.p_initial, p.dphi, p.pdamp, p.drag,"
                               " p.initial_kinetic_energy, p.cycles, p.steps,"
                               " (SELECT count(*) FROM jobs j WHERE j.point = p.id),"
                               " (SELECT count(*) FROM jobs j WHERE j.point = p.id"
                               "  AND j.state = 'done'),"
                               " (SELECT count(DISTINCT coalesce(" DONE_REVISION ", ''))"
                               "  FROM jobs j WHERE j.point = p.id AND j.state = 'done')"
                               " FROM points p JOIN campaigns c ON c.id = p.campaign"
                               " WHERE ?1 = 0 OR p.campaign = ?1 ORDER BY p.id");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, campaign);
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_point_row r = {
            .id = sqlite3_column_int64(st, 0),
            .campaign = sqlite3_column_int64(st, 1),
            .campaign_name = col_text(st, 2),
            .method = col_text(st, 3),
            .stress = col_text(st, 4),
            .friction = col_opt_double(st, 5),
            .pressure = col_opt_double(st, 6),
            .p_initial = col_opt_double(st, 7),
            .dphi = col_opt_double(st, 8),
            .pdamp = col_opt_double(st, 9),
            .drag = col_opt_double(st, 10),
            .initial_kinetic_energy = col_opt_double(st, 11),
            .cycles = sqlite3_column_int(st, 12),
            .steps = sqlite3_column_int(st, 13),
            .n_jobs = sqlite3_column_int(st, 14),
            .n_done = sqlite3_column_int(st, 15),
            .n_revisions = sqlite3_column_int(st, 16),
        };
        stop = fn(&r, arg);
    }
    sqlite3_finalize(st);
    if (!stop && rc != SQLITE_DONE)
        return dberr(s, "list points");
    return stop;
}

int gp_store_each_state(gp_store *s, long long campaign, int (*fn)(const gp_result_row *, void *),
                        void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT j.point, j.id, j.seed, s.idx, s.label, s.pressure_applied,"
                               " s.pressure_measured, s.phi, s.z, s.z_all, s.rattler_fraction,"
                               " s.f_slide, s.contacts, s.t_jam"
                               " FROM states s JOIN jobs j ON j.id = s.job"
                               " WHERE j.state = 'done' AND (?1 = 0 OR j.campaign = ?1)"
                               " ORDER BY j.point, s.idx, s.label, j.seed, j.id");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, campaign);
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_result_row r = {
            .point = sqlite3_column_int64(st, 0),
            .job = sqlite3_column_int64(st, 1),
            .seed = sqlite3_column_int(st, 2),
            .st = {
                .idx = sqlite3_column_int(st, 3),
                .label = col_text(st, 4),
                .pressure_applied = col_opt_double(st, 5),
                .pressure_measured = col_opt_double(st, 6),
                .phi = col_opt_double(st, 7),
                .z = col_opt_double(st, 8),
                .z_all = col_opt_double(st, 9),
                .rattler_fraction = col_opt_double(st, 10),
                .f_slide = col_opt_double(st, 11),
                .contacts = sqlite3_column_int64(st, 12),
                .t_jam = col_opt_double(st, 13),
            },
        };
        stop = fn(&r, arg);
    }
    sqlite3_finalize(st);
    if (!stop && rc != SQLITE_DONE)
        return dberr(s, "list results");
    return stop;
}

int gp_store_each_failed(gp_store *s, long long campaign, int limit,
                         int (*fn)(const gp_failed_row *, void *), void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT j.id, c.name, j.seed, j.failures, j.error, j.stderr_tail"
                               " FROM jobs j JOIN campaigns c ON c.id = j.campaign"
                               " WHERE j.state = 'failed' AND (?1 = 0 OR j.campaign = ?1)"
                               " ORDER BY j.id LIMIT ?2");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, campaign);
    sqlite3_bind_int(st, 2, limit);
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_failed_row r = {
            .id = sqlite3_column_int64(st, 0),
            .campaign_name = col_text(st, 1),
            .seed = sqlite3_column_int(st, 2),
            .failures = sqlite3_column_int(st, 3),
            .error = col_text(st, 4),
            .stderr_tail = col_text(st, 5),
        };
        stop = fn(&r, arg);
    }
    sqlite3_finalize(st);
    if (!stop && rc != SQLITE_DONE)
        return dberr(s, "list failed jobs");
    return stop;
}

/* ---- Slurm array tasks (run/backend_slurm.c; see queue/store.h) ---- */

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
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : dberr(s, "update Slurm array");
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
    " j.owner_pid, j.lease_expires FROM slurm_tasks t JOIN jobs j ON j.id = t.job"             \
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
                               " lease_expires = ?4 WHERE id = ?1");
    int rc = st && up ? 0 : -1, step = SQLITE_DONE;
    if (st)
        sqlite3_bind_int64(st, 1, campaign);
    while (rc == 0 && (step = sqlite3_step(st)) == SQLITE_ROW) {
        const char *host = col_text(st, 12);
        long pid = (long)sqlite3_column_int64(st, 13);
        int mine = strcmp(host, self->host) == 0 && pid == self->pid;
        if (!mine && !owner_gone(self, host, pid, sqlite3_column_double(st, 14), now))
            continue; /* a live scheduler watches it */
        if ((rc = push_task_row(s, st, out, n, &cap)) != 0)
            break;
        sqlite3_reset(up);
        sqlite3_bind_int64(up, 1, (*out)[*n - 1].job);
        sqlite3_bind_text(up, 2, self->host, -1, SQLITE_STATIC);
        sqlite3_bind_int64(up, 3, self->pid);
        sqlite3_bind_double(up, 4, now + lease_seconds);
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

/* --- jobs longer than one task (schema version 5) ----------------------- */

/* The campaign's task_time_limit, beside what upsert_campaign stores. */
static int store_task_time_limit(gp_store *s, const gp_campaign *c, long long id)
{
    sqlite3_stmt *st = prep(s, "UPDATE campaigns SET task_time_limit = ?2 WHERE id = ?1");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_double(st, 2, c->task_time_limit > 0 ? c->task_time_limit : c->time_limit);
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : dberr(s, "store campaign");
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
    int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : dberr(s, "record attempt");
}

int gp_store_job_chain(gp_store *s, long long job, gp_job_chain *c)
{
    memset(c, 0, sizeof *c);
    /* The chain so far: the attempts since the job last started afresh
     * (retry --stale requeues a done job as new; its old attempts, 'stale'
     * and before, are another run). */
#define SINCE_AFRESH                                                                                        \
    " job = j.id AND id > (SELECT ifnull(max(id), 0) FROM attempts WHERE job = j.id AND outcome = 'stale')"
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

int gp_store_show_job(gp_store *s, long long job, int (*job_fn)(const gp_job_row *, void *),
                      int (*attempt_fn)(const gp_attempt_row *, void *), void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT j.id, c.name, j.campaign, j.seed, j.state, j.failures, j.key,"
                               " j.job, j.error, c.max_attempts, c.time_limit,"
                               " ifnull(c.task_time_limit, c.time_limit), c.threads"
                               " FROM jobs j JOIN campaigns c ON c.id = j.campaign WHERE j.id = ?1");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    int rc = sqlite3_step(st), stop = 0;
    if (rc == SQLITE_ROW) {
        gp_job_row r = {
            .id = sqlite3_column_int64(st, 0),
            .campaign_name = col_text(st, 1),
            .campaign = sqlite3_column_int64(st, 2),
            .seed = sqlite3_column_int(st, 3),
            .state = col_text(st, 4),
            .failures = sqlite3_column_int(st, 5),
            .key = col_text(st, 6),
            .job_json = col_text(st, 7),
            .error = sqlite3_column_type(st, 8) == SQLITE_NULL ? NULL : col_text(st, 8),
            .max_attempts = sqlite3_column_int(st, 9),
            .time_limit = sqlite3_column_double(st, 10),
            .task_time_limit = sqlite3_column_double(st, 11),
            .threads = sqlite3_column_int(st, 12),
        };
        stop = job_fn(&r, arg);
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE)
        return 1;
    if (rc != SQLITE_ROW)
        return dberr(s, "read job");
    if (stop)
        return 0;
    st = prep(s, "SELECT id, host, pid, node, started, finished, wall_seconds, exit_code, signal,"
                 " outcome, error, slurm_job_id, slurm_array_index, slurm_state, checkpoint_steps"
                 " FROM attempts WHERE job = ?1 ORDER BY id");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_attempt_row r = {
            .id = sqlite3_column_int64(st, 0),
            .host = col_text(st, 1),
            .pid = (long)sqlite3_column_int64(st, 2),
            .node = col_text(st, 3),
            .started = sqlite3_column_double(st, 4),
            .finished = sqlite3_column_double(st, 5),
            .wall_seconds = sqlite3_column_double(st, 6),
            .exit_code = sqlite3_column_int(st, 7),
            .signal = sqlite3_column_int(st, 8),
            .outcome = col_text(st, 9),
            .error = col_text(st, 10),
            .slurm_job_id = sqlite3_column_int64(st, 11),
            .slurm_array_index = sqlite3_column_int(st, 12),
            .slurm_state = col_text(st, 13),
            .checkpoint_steps = sqlite3_column_int64(st, 14),
        };
        stop = attempt_fn(&r, arg);
    }
    sqlite3_finalize(st);
    if (!stop && rc != SQLITE_DONE)
        return dberr(s, "list attempts");
    return 0;
}
