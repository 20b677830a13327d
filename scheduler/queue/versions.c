/* queue/versions.c: a campaign's submitted versions (schema version 7), its
 * jobs by key, and the done jobs of the dry run's cost estimate (see
 * queue/store.h). */
#include "store_db.h"

int gp_store_each_version(gp_store *s, long long id, int (*fn)(const gp_campaign_version_row *, void *),
                          void *arg)
{
    sqlite3_stmt *st = prep_id(s, "SELECT version, source, spec, submitted, n_jobs, n_new FROM campaign_versions"
                                  " WHERE campaign = ?1 ORDER BY version", id);
    if (!st)
        return -1;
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
    sqlite3_stmt *st = prep_id(s, "SELECT key, state FROM jobs WHERE campaign = ?1 ORDER BY key", id);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW)
        stop = fn(col_text(st, 0), col_text(st, 1), arg);
    return walk_end(s, st, rc, stop, "read jobs");
}

int gp_store_each_cost_job(gp_store *s, int (*fn)(const gp_cost_row *, void *), void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT job, json_extract(result, '$.steps'), json_extract(result, '$.wall_seconds'),"
                               " coalesce(json_extract(result, '$.threads'), 1),"
                               " coalesce(json_extract(result, '$.provenance.revision'), ''),"
                               " coalesce(json_extract(result, '$.provenance.host'), '')"
                               " FROM jobs WHERE state = 'done' AND json_valid(result)"
                               " AND json_extract(result, '$.steps') > 0"
                               " AND json_extract(result, '$.wall_seconds') > 0 AND gp_intact(id) ORDER BY id");
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_cost_row r = {col_text(st, 0), col_text(st, 4), col_text(st, 5), sqlite3_column_double(st, 1),
                         sqlite3_column_double(st, 2), sqlite3_column_int(st, 3)};
        stop = fn(&r, arg);
    }
    return walk_end(s, st, rc, stop, "read done jobs");
}

int gp_store_each_pending_job(gp_store *s, long long campaign, int (*fn)(const gp_pending_row *, void *),
                              void *arg)
{
    sqlite3_stmt *st = prep_id(s, "SELECT j.id, j.campaign, j.key, j.job, c.threads, j.state = 'running',"
                                  " coalesce(j.started, 0), coalesce(c.task_time_limit, c.time_limit, 0)"
                                  " FROM jobs j JOIN campaigns c ON c.id = j.campaign"
                                  " WHERE j.state IN ('queued', 'running') AND (?1 = 0 OR j.campaign = ?1)"
                                  " ORDER BY j.id", campaign);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_pending_row r = {sqlite3_column_int64(st, 0), sqlite3_column_int64(st, 1), col_text(st, 2),
                            col_text(st, 3),           sqlite3_column_int(st, 4),   sqlite3_column_int(st, 5),
                            sqlite3_column_double(st, 6), sqlite3_column_double(st, 7)};
        stop = fn(&r, arg);
    }
    return walk_end(s, st, rc, stop, "read queued jobs");
}
