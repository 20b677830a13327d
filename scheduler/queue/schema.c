/* queue/schema.c: the database's schema and its migrations, opening and
 * closing the store (see queue/store.h; queue/store_db.h for the layout). */
#include "store_db.h"
#include "gp_limits.h"
#include "job.h"
#include "job_json.h"
#include "util.h"

#include <cjson/cJSON.h>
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

/* Version 8, a job is what the solver runs (issue 27): every job's text
 * becomes the solver's echo of it (gp_job_to_json of gp_job_parse of the
 * stored text: every default filled in, numbers exact, keys in the field
 * table's order), and its key and its point's key are made from that text
 * (campaign.c).  A job's results, attempts and states stay its own.  The
 * solver ran the stored text, so its echo is what it ran (and what its
 * checkpoint and result name).  Two jobs of a campaign that are now one
 * (the same physics spelt two ways, "kn": 1 and no kn) are one where the
 * later never ran (it is dropped); else both stay, the later keyed
 * KEY-ID, so that no result is lost.  Two points that are now one become
 * the earlier, unless the later holds such a job: then it stays a row of
 * its own (keyed KEY-ID), as before, so that no seed counts twice.  A stored job the solver no longer reads keeps its text and
 * key. */

/* The job's new text and key (version 8): 0, 1 when the solver does not
 * read it (it stays as it is), -1 when out of memory. */
static int echo_key(const char *old, char **text, char key[65])
{
    gp_job job;
    char why[512];
    int rc = gp_job_parse(old, "job", &job, why, sizeof why);
    if (rc != 0)
        return rc == GP_JOB_NOMEM ? -1 : 1;
    cJSON *echo = gp_job_to_json(&job);
    gp_job_free(&job);
    *text = echo ? cJSON_PrintUnformatted(echo) : NULL;
    cJSON_Delete(echo);
    if (!*text)
        return -1;
    gp_util_sha256_hex(*text, strlen(*text), key);
    return 0;
}

/* The id of another row of `table` (jobs or points) of campaign c with
 * `key`: 0 when there is none, -1 on error. */
static long long other_with_key(gp_store *s, const char *table, long long c, const char *key, long long id)
{
    sqlite3_stmt *st = prep(s, strcmp(table, "jobs") == 0
                                   ? "SELECT id FROM jobs WHERE campaign = ?1 AND key = ?2 AND id <> ?3"
                                   : "SELECT id FROM points WHERE campaign = ?1 AND key = ?2 AND id <> ?3");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, c);
    sqlite3_bind_text(st, 2, key, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, id);
    int rc = sqlite3_step(st);
    long long other = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? other : dberr(s, "migrate to version 8");
}

/* A statement on row ?1 = id with an optional text ?2, stepped once;
 * *changed (when given) gets the number of rows it changed. */
static int on_row(gp_store *s, const char *sql, long long id, const char *text, int *changed)
{
    sqlite3_stmt *st = prep(s, sql);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    if (text)
        sqlite3_bind_text(st, 2, text, -1, SQLITE_STATIC);
    int rc = step_once(s, st, "migrate to version 8");
    if (changed)
        *changed = sqlite3_changes(s->db);
    return rc;
}

/* Job id of campaign c: its text and key become the echo's. */
static int rekey_job(gp_store *s, long long id, long long c, const char *old)
{
    char *text = NULL, key[96];
    int rc = echo_key(old, &text, key);
    if (rc != 0)
        return rc < 0 ? seterr(s, "%s: out of memory", s->path) : 0;
    long long twin = other_with_key(s, "jobs", c, key, id);
    int gone = 0;
    if (twin > 0) /* the same job twice: the later goes if it never ran, else is keyed apart */
        rc = on_row(s, "DELETE FROM jobs WHERE id = ?1 AND runs = 0 AND failures = 0"
                       " AND state IN ('queued', 'cancelled')"
                       " AND NOT EXISTS (SELECT 1 FROM attempts WHERE job = ?1)"
                       " AND NOT EXISTS (SELECT 1 FROM slurm_tasks WHERE job = ?1)",
                    id, NULL, &gone);
    if (twin > 0 && !gone)
        snprintf(key + 64, sizeof key - 64, "-%lld", id);
    if (twin >= 0 && rc == 0 && !gone)
        rc = on_row(s, "UPDATE jobs SET job = ?2 WHERE id = ?1", id, text, NULL);
    if (twin >= 0 && rc == 0 && !gone)
        rc = on_row(s, "UPDATE jobs SET key = ?2 WHERE id = ?1", id, key, NULL);
    free(text);
    return twin < 0 ? -1 : rc;
}

/* Point id of campaign c: its key becomes that of its jobs' text less the
 * seed.  A point that is now an earlier one gives it its jobs and goes, as
 * does one left without jobs. */
static int rekey_point(gp_store *s, long long id, long long c)
{
    sqlite3_stmt *st = prep(s, "SELECT job FROM jobs WHERE point = ?1 ORDER BY id LIMIT 1");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int rc = sqlite3_step(st);
    char key[96];
    int have = rc == SQLITE_ROW && gp_util_json_key_without(col_text(st, 0), "seed", key) == 0;
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return dberr(s, "migrate to version 8");
    if (rc == SQLITE_DONE)
        return on_row(s, "DELETE FROM points WHERE id = ?1", id, NULL, NULL);
    if (!have)
        return seterr(s, "%s: out of memory", s->path);
    long long twin = other_with_key(s, "points", c, key, id);
    if (twin < 0)
        return -1;
    int apart = 0;
    if (twin > 0 && on_row(s, "UPDATE points SET key = key WHERE id = ?1 AND EXISTS (SELECT 1 FROM jobs"
                              " WHERE point = ?1 AND length(key) > 64)", id, NULL, &apart) != 0)
        return -1;
    if (apart) /* it holds a job that ran twice: its rows stay apart, as they were */
        snprintf(key + 64, sizeof key - 64, "-%lld", id);
    if (twin == 0 || apart)
        return on_row(s, "UPDATE points SET key = ?2 WHERE id = ?1", id, key, NULL);
    char sql[96];
    snprintf(sql, sizeof sql, "UPDATE jobs SET point = %lld WHERE point = ?1", twin);
    if (on_row(s, sql, id, NULL, NULL) != 0)
        return -1;
    return on_row(s, "DELETE FROM points WHERE id = ?1", id, NULL, NULL);
}

/* Version 8's rows: every job (in id order, so that of two jobs now one the
 * earlier keeps the key), then every point. */
static int migrate_v8(gp_store *s)
{
    static const char *const walks[] = {"SELECT id, campaign, job FROM jobs ORDER BY id",
                                        "SELECT id, campaign, NULL FROM points ORDER BY id"};
    for (size_t w = 0; w < 2; w++) {
        sqlite3_stmt *st = prep(s, walks[w]);
        if (!st)
            return -1;
        int rc, bad = 0;
        while (!bad && (rc = sqlite3_step(st)) == SQLITE_ROW) {
            long long id = sqlite3_column_int64(st, 0), c = sqlite3_column_int64(st, 1);
            bad = w == 0 ? rekey_job(s, id, c, col_text(st, 2)) : rekey_point(s, id, c);
        }
        sqlite3_finalize(st);
        if (bad)
            return -1;
        if (rc != SQLITE_DONE)
            return dberr(s, "migrate to version 8");
    }
    return 0;
}

/* Version 9, dropped points (granpack drop): each point dropped from its
 * campaign's results, with the campaign version (campaign_versions) that
 * dropped it.  Its jobs and attempts stay; the readers of results leave it
 * out (GP_STORE_POINT_IN).  IF NOT EXISTS: a database whose user_version
 * was set back by hand keeps the drops it has. */
static const char schema_v9_sql[] =
    "CREATE TABLE IF NOT EXISTS dropped_points ("
    " point INTEGER PRIMARY KEY REFERENCES points(id),"
    " campaign INTEGER NOT NULL REFERENCES campaigns(id), version INTEGER NOT NULL);";

/* Whether table has column: 1, 0, or -1 with the error set. */
static int has_column(gp_store *s, const char *table, const char *column, const char *what)
{
    sqlite3_stmt *st = prep(s, "SELECT count(*) FROM pragma_table_info(?1) WHERE name = ?2");
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, table, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 2, column, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st), has = rc == SQLITE_ROW && sqlite3_column_int(st, 0) > 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? has : dberr(s, what);
}

/* Version 10, liveness in containers: the instance of a running job's
 * owner (gp_owner: boot id, PID namespace, PID start time), so that runners
 * of one host name in different containers never reclaim each other's jobs.
 * A job running when the database is migrated has none: its lease decides.
 * The column is added only where it is missing (ALTER TABLE has no IF NOT
 * EXISTS): a database whose user_version was set back by hand has it. */
static int migrate_v10(gp_store *s)
{
    int has = has_column(s, "jobs", "owner_instance", "migrate to version 10");
    return has < 0 ? -1 : has ? 0 : run1(s, "ALTER TABLE jobs ADD COLUMN owner_instance TEXT");
}

/* Version 11, checksums of stored results (queue/sums.c): each done job's
 * result_sum (SHA-256 of its result text) and states_sum (of its states
 * rows), verified by every reader of results.  The results stored before
 * are sealed as they are at migration (nothing older could tell a damaged
 * one), every done job's, so that sums an older granpack left stale (a
 * database whose user_version was set back by hand) are made anew. */
static int migrate_v11(gp_store *s)
{
    static const char *const columns[] = {"result_sum", "states_sum"};
    for (int k = 0; k < 2; k++) {
        int has = has_column(s, "jobs", columns[k], "migrate to version 11");
        char sql[96];
        snprintf(sql, sizeof sql, "ALTER TABLE jobs ADD COLUMN %s TEXT", columns[k]);
        if (has < 0 || (!has && run1(s, sql) != 0))
            return -1;
    }
    return gp_store_seal_locked(s, 0);
}

/* migrations[v] takes a database from schema version v to v + 1. */
static const char *const migrations[GP_STORE_SCHEMA_VERSION] = {schema_sql, schema_v2_sql, schema_v3_sql,
                                                                schema_v4_sql, schema_v5_sql, schema_v6_sql,
                                                                schema_v7_sql, "", schema_v9_sql, "", ""};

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

/* PRAGMA application_id of a granpack database ("GPAK"), set when its
 * schema is made or migrated. */
#define GP_STORE_APPLICATION_ID 0x4750414b

static int pragma_int(gp_store *s, const char *sql, long long *v)
{
    sqlite3_stmt *st = prep(s, sql);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    *v = rc == SQLITE_ROW ? sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : dberr(s, "read the database header");
}

/* Whether the open file is granpack's, at schema version v: its
 * application_id is granpack's, or 0 with a version of an older granpack,
 * or it is empty (no table: a new database, for a writer only).  A version
 * outside 0..GP_STORE_SCHEMA_VERSION is no version granpack knows (the
 * migrations are indexed by it).  Returns 0, or -1 with the error set. */
static int check_identity(gp_store *s, int v, int writing)
{
    long long app = 0, tables = 0;
    if (pragma_int(s, "PRAGMA application_id", &app) != 0 ||
        pragma_int(s, "SELECT count(*) FROM sqlite_master", &tables) != 0)
        return -1;
    if (app != 0 && app != GP_STORE_APPLICATION_ID)
        return seterr(s, "%s: not a granpack database (its application_id 0x%08llx is another "
                      "application's)", s->path, (unsigned long long)app & 0xffffffffu);
    if (v < 0)
        return seterr(s, "%s: database schema version %d is not one granpack knows (1 to %d)", s->path, v,
                      GP_STORE_SCHEMA_VERSION);
    if (v == 0 && tables > 0)
        return seterr(s, "%s: not a granpack database (it has tables, but no granpack schema version)",
                      s->path);
    if (v == 0 && !writing)
        return seterr(s, "%s: an empty database (granpack submit makes one)", s->path);
    return 0;
}

static int create_schema(gp_store *s)
{
    int v;
    if (user_version(s, &v) != 0 || check_identity(s, v, 1) != 0)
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
        /* Version 8 is rows made anew by the solver's parser, not SQL;
         * version 10 a column added where it is missing; version 11 two,
         * and the sums of the results stored. */
        if (run_script(s, migrations[v]) != 0 || (v == 7 && migrate_v8(s) != 0) ||
            (v == 9 && migrate_v10(s) != 0) || (v == 10 && migrate_v11(s) != 0) || run1(s, set) != 0) {
            rollback(s);
            return -1;
        }
    }
    char app[64];
    snprintf(app, sizeof app, "PRAGMA application_id=%d", GP_STORE_APPLICATION_ID);
    if (run1(s, app) != 0) {
        rollback(s);
        return -1;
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

/* sqlite_readonly's answer for a database it cannot read whole: a -wal
 * beside it, in a directory where no -shm can be made. */
#define GP_STORE_STALE_WAL (-2)

/* A read-only connection; in a directory nobody may write, the file read as
 * immutable (below).  Returns an SQLite code (*db may need closing), or
 * GP_STORE_STALE_WAL. */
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
    /* ... unless a -wal file with frames lies beside it (a copy of the
     * database with its -wal but not its -shm): immutable, SQLite would
     * read the file without them, and show what the WAL has changed as it
     * was before, stale. */
    char wal[4200];
    struct stat sb;
    snprintf(wal, sizeof wal, "%s-wal", path);
    if (stat(wal, &sb) == 0 && sb.st_size > 0)
        return GP_STORE_STALE_WAL;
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
    int v = 0, rc = sqlite_readonly(path, &s->db);
    if (rc == GP_STORE_STALE_WAL) {
        snprintf(err, errlen, "%s: its -wal holds changes that cannot be read here (no -shm beside it, and "
                 "none can be made in this read-only directory): copy the database with its -wal to a "
                 "writable directory, or open it with write access once", path);
        gp_store_close(s);
        return -1;
    }
    if (rc != SQLITE_OK || user_version(s, &v) != 0) {
        snprintf(err, errlen, "%s: cannot open database: %s", path,
                 s->db ? sqlite3_errmsg(s->db) : "out of memory");
        gp_store_close(s);
        return -1;
    }
    /* A reader never writes: another application's file, or an empty one,
     * is refused, not given granpack's schema. */
    if (check_identity(s, v, 0) != 0) {
        snprintf(err, errlen, "%s", s->err);
        gp_store_close(s);
        return -1;
    }
    if (v == GP_STORE_SCHEMA_VERSION) {
        if (gp_store_sums_register(s) != 0) {
            snprintf(err, errlen, "%s", s->err);
            gp_store_close(s);
            return -1;
        }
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
    /* A FIFO would block the open forever, a device or directory is no
     * database: a regular file, or a path where one will be made. */
    if (stat(path, &sb) == 0 && !S_ISREG(sb.st_mode)) {
        snprintf(err, errlen, "%s: not a regular file (a database is one; give --db FILE)", path);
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
        gp_store_sums_register(s) != 0 || create_schema(s) != 0) {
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
    gp_store_forget_sums(s);
    free(s);
}

const char *gp_store_errmsg(const gp_store *s)
{
    return s->err;
}
