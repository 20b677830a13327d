/* queue/schema.c: the database's schema and its migrations, opening and
 * closing the store (see queue/store.h; queue/store_db.h for the layout). */
#include "queue/store_db.h"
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

/* Version 6, one description of a point: its axis values as a JSON object
 * keyed by axis name (axes.h; absent axes left out), which the readers
 * query with json_extract, so that an axis added to the table needs no new
 * column.  Filled here from the columns of versions 1-5, which stay and are
 * still written for the axes that have one (readers that query them
 * directly).  A REAL goes in with printf %!.17g, which reads back as the
 * same double (json_object's own text keeps 15 digits). */
#define REAL_JSON(c) " CASE WHEN " c " IS NULL THEN NULL ELSE json(printf('%!.17g', " c ")) END"
static const char schema_v6_sql[] =
    "ALTER TABLE points ADD COLUMN axes TEXT;"
    "UPDATE points SET axes = json_patch('{}', json_object("
    " 'method', method, 'friction'," REAL_JSON("friction") ", 'pressure'," REAL_JSON("pressure") ","
    " 'p_initial'," REAL_JSON("p_initial") ", 'cycles', nullif(cycles, 0),"
    " 'steps', nullif(steps, 0), 'dphi'," REAL_JSON("dphi") ", 'pdamp'," REAL_JSON("pdamp") ","
    " 'drag'," REAL_JSON("drag") ", 'stress', nullif(stress, ''),"
    " 'initial_kinetic_energy'," REAL_JSON("initial_kinetic_energy") "));";

/* Version 7, no silent change: every submitted version of a campaign's file
 * (a submission whose canonical text differs from the campaign's last one;
 * an identical resubmission adds none): its number from 1, the file it was
 * submitted from, its canonical text, when, the jobs it expands to and how
 * many of them were new.  A campaign of an older granpack gets its stored
 * text as version 1, with the jobs it holds (IF NOT EXISTS: a database whose
 * user_version was set back by hand keeps the versions it has). */
static const char schema_v7_sql[] =
    "CREATE TABLE IF NOT EXISTS campaign_versions ("
    " id INTEGER PRIMARY KEY, campaign INTEGER NOT NULL REFERENCES campaigns(id),"
    " version INTEGER NOT NULL, source TEXT, spec TEXT NOT NULL, submitted REAL NOT NULL,"
    " n_jobs INTEGER NOT NULL, n_new INTEGER NOT NULL, UNIQUE (campaign, version));"
    "INSERT INTO campaign_versions (campaign, version, source, spec, submitted, n_jobs, n_new)"
    " SELECT c.id, 1, c.source, c.spec, c.submitted, count(j.id), count(j.id)"
    " FROM campaigns c LEFT JOIN jobs j ON j.campaign = c.id"
    " WHERE NOT EXISTS (SELECT 1 FROM campaign_versions v WHERE v.campaign = c.id) GROUP BY c.id;";

/* Version 8, dropped points (granpack drop): each point dropped from its
 * campaign's results, with the campaign version (campaign_versions) that
 * dropped it.  Its jobs and attempts stay; the readers of results leave it
 * out (GP_STORE_POINT_IN).  IF NOT EXISTS: a database whose user_version
 * was set back by hand keeps the drops it has. */
static const char schema_v8_sql[] =
    "CREATE TABLE IF NOT EXISTS dropped_points ("
    " point INTEGER PRIMARY KEY REFERENCES points(id),"
    " campaign INTEGER NOT NULL REFERENCES campaigns(id), version INTEGER NOT NULL);";

/* migrations[v] takes a database from schema version v to v + 1. */
static const char *const migrations[GP_STORE_SCHEMA_VERSION] = {schema_sql, schema_v2_sql, schema_v3_sql,
                                                                schema_v4_sql, schema_v5_sql, schema_v6_sql,
                                                                schema_v7_sql, schema_v8_sql};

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

/* A read-only connection; in a directory nobody may write, the file read as
 * immutable (below).  Returns an SQLite code (*db may need closing). */
static int sqlite_readonly(const char *path, sqlite3 **db)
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
    if (sqlite_readonly(path, &s->db) != SQLITE_OK || user_version(s, &v) != 0) {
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
    /* The view is for people's own queries: a database that cannot take it
     * now (full disk, a long writer) is still opened; the next open tries. */
    gp_store_results_view(s);
    s->err[0] = '\0';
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

const char *gp_store_errmsg(const gp_store *s)
{
    return s->err;
}
