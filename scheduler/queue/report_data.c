/* queue/report_data.c: what reports read beyond points and states: stored
 * results, the campaign's text, solver revisions and hosts (see
 * queue/store.h), so that no report opens the database itself. */
#include "store_db.h"

/* Prepares `sql` with ?1 bound to the campaign: NULL on error (s->err set). */
static sqlite3_stmt *campaign_query(gp_store *s, const char *sql, long long campaign)
{
    sqlite3_stmt *st = prep(s, sql);
    if (st)
        sqlite3_bind_int64(st, 1, campaign);
    return st;
}

/* The job's point is still in its campaign's results. */
#define POINT_IN "point IN (SELECT p.id FROM points p WHERE " GP_STORE_POINT_IN ")"

int gp_store_each_done_result(gp_store *s, long long campaign,
                              int (*fn)(long long point, long long job, const char *result, void *),
                              void *arg)
{
    sqlite3_stmt *st = campaign_query(s, "SELECT point, id, result FROM jobs WHERE state = 'done'"
                                         " AND (?1 = 0 OR campaign = ?1) AND " POINT_IN " AND gp_intact(id)"
                                         " ORDER BY point, seed, id",
                                      campaign);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW)
        stop = fn(sqlite3_column_int64(st, 0), sqlite3_column_int64(st, 1),
                  (const char *)sqlite3_column_text(st, 2), arg);
    return walk_end(s, st, rc, stop, "read results");
}

int gp_store_each_time_series(gp_store *s, long long campaign,
                              int (*fn)(long long point, const char *path, void *), void *arg)
{
    sqlite3_stmt *st = campaign_query(s, "SELECT point, json_extract(result, '$.job.output.time_series')"
                                         " FROM jobs WHERE campaign = ?1 AND state = 'done' AND json_valid(result)"
                                         " AND json_extract(result, '$.job.output.time_series') IS NOT NULL"
                                         " AND " POINT_IN " AND gp_intact(id) ORDER BY point, seed",
                                      campaign);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW)
        stop = fn(sqlite3_column_int64(st, 0), col_text(st, 1), arg);
    return walk_end(s, st, rc, stop, "read time series paths");
}

int gp_store_each_coarse_series(gp_store *s, long long campaign,
                                int (*fn)(const gp_coarse_row *, void *), void *arg)
{
    sqlite3_stmt *st = campaign_query(s, "SELECT point, seed, json_extract(result, '$.states[#-1].label'),"
                                         " json_extract(result, '$.states[#-1].t_jam'),"
                                         " json_extract(result, '$.states[#-1].coarse_series')"
                                         " FROM jobs WHERE campaign = ?1 AND state = 'done' AND json_valid(result)"
                                         " AND json_type(result, '$.states[#-1].coarse_series') = 'object'"
                                         " AND " POINT_IN " AND gp_intact(id) ORDER BY point, seed",
                                      campaign);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_coarse_row c = {sqlite3_column_int64(st, 0), sqlite3_column_int(st, 1), col_text(st, 2),
                           sqlite3_column_type(st, 3) == SQLITE_NULL ? NAN : sqlite3_column_double(st, 3),
                           col_text(st, 4)};
        stop = fn(&c, arg);
    }
    return walk_end(s, st, rc, stop, "read coarse series");
}

int gp_store_campaign_text(gp_store *s, long long id, int (*fn)(const gp_campaign_text *, void *),
                           void *arg)
{
    sqlite3_stmt *st = campaign_query(s, "SELECT source, spec, submitted FROM campaigns WHERE id = ?1", id);
    if (!st)
        return -1;
    int rc = sqlite3_step(st), stop = 1;
    if (rc == SQLITE_ROW) {
        gp_campaign_text t = {col_text(st, 0), col_text(st, 1), sqlite3_column_double(st, 2)};
        stop = fn(&t, arg);
        rc = SQLITE_DONE;
    }
    return walk_end(s, st, rc, stop, "read campaign");
}

int gp_store_each_revision(gp_store *s, long long campaign, int (*fn)(const gp_revision_row *, void *),
                           void *arg)
{
    sqlite3_stmt *st = campaign_query(
        s, "SELECT ifnull(a.solver_revision, '(unknown)'), json_extract(j.result, '$.solver_version'),"
           " count(*), sum(json_extract(j.result, '$.wall_seconds'))"
           " FROM jobs j LEFT JOIN attempts a ON a.job = j.id AND a.outcome = 'done'"
           " WHERE j.campaign = ?1 AND j.state = 'done' AND json_valid(j.result) AND " GP_STORE_INTACT
           " GROUP BY 1, 2 ORDER BY 1, 2",
        campaign);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_revision_row r = {col_text(st, 0), col_text(st, 1), sqlite3_column_int(st, 2),
                             sqlite3_column_double(st, 3)};
        stop = fn(&r, arg);
    }
    return walk_end(s, st, rc, stop, "read solver revisions");
}

int gp_store_each_host(gp_store *s, long long campaign, int (*fn)(const gp_host_row *, void *), void *arg)
{
    sqlite3_stmt *st = campaign_query(
        s, "SELECT a.host, count(*), sum(a.outcome = 'done'), sum(a.wall_seconds), min(a.started),"
           " max(a.finished) FROM attempts a JOIN jobs j ON j.id = a.job WHERE j.campaign = ?1"
           " GROUP BY a.host ORDER BY a.host",
        campaign);
    if (!st)
        return -1;
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_host_row r = {col_text(st, 0),         sqlite3_column_int(st, 1),    sqlite3_column_int(st, 2),
                         sqlite3_column_double(st, 3), sqlite3_column_double(st, 4),
                         sqlite3_column_double(st, 5)};
        stop = fn(&r, arg);
    }
    return walk_end(s, st, rc, stop, "read attempts by host");
}
