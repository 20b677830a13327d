/* queue/versions.c: a campaign's submitted versions (schema version 7), its
 * jobs by key, and the samples of the dry run's cost estimate (see
 * queue/store.h). */
#include "queue/store_db.h"

int gp_store_each_version(gp_store *s, long long id, int (*fn)(const gp_campaign_version_row *, void *),
                          void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT version, source, spec, submitted, n_jobs, n_new FROM campaign_versions"
                               " WHERE campaign = ?1 ORDER BY version");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_campaign_version_row r = {sqlite3_column_int(st, 0), col_text(st, 1), col_text(st, 2),
                                     sqlite3_column_double(st, 3), sqlite3_column_int64(st, 4),
                                     sqlite3_column_int64(st, 5)};
        stop = fn(&r, arg);
    }
    return walk_end(s, st, rc, stop, "read campaign versions");
}

int gp_store_each_job_key(gp_store *s, long long id, int (*fn)(const char *key, const char *state, void *),
                          void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT key, state FROM jobs WHERE campaign = ?1 ORDER BY key");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, id);
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW)
        stop = fn(col_text(st, 0), col_text(st, 1), arg);
    return walk_end(s, st, rc, stop, "read jobs");
}

/* The done jobs a cost sample is made of. */
#define COST_JOBS                                                                                          \
    " FROM jobs WHERE state = 'done' AND json_valid(result)"                                               \
    " AND json_extract(result, '$.steps') > 0 AND json_extract(result, '$.wall_seconds') > 0"             \
    " AND json_extract(job, '$.n_particles') > 0"

int gp_store_cost_sample(gp_store *s, gp_cost_sample *out)
{
    sqlite3_stmt *st = prep(s, "SELECT count(*), total(json_extract(job, '$.n_particles') *"
                               " json_extract(result, '$.steps')), total(json_extract(result, '$.wall_seconds'))"
                               COST_JOBS);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        out->n_done = sqlite3_column_int64(st, 0);
        out->particle_steps = sqlite3_column_double(st, 1);
        out->wall_seconds = sqlite3_column_double(st, 2);
        rc = SQLITE_DONE;
    }
    return walk_end(s, st, rc, 0, "read done jobs");
}

int gp_store_each_method_steps(gp_store *s, int (*fn)(const char *method, long long n, double mean_steps,
                                                       void *), void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT json_extract(job, '$.protocol.method') AS m, count(*),"
                               " avg(json_extract(result, '$.steps'))" COST_JOBS
                               " AND m IS NOT NULL GROUP BY m ORDER BY m");
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW)
        stop = fn(col_text(st, 0), sqlite3_column_int64(st, 1), sqlite3_column_double(st, 2), arg);
    return walk_end(s, st, rc, stop, "read done jobs");
}
