/* queue/drop.c: dropping points from a campaign's results and taking them
 * back (granpack drop; see gp_store_drop in queue/store.h).  A drop is a
 * campaign version of its own, so that the campaign's history says when
 * which points left its results; nothing of the points' jobs is deleted. */
#include "store_db.h"
#include "util.h"

#include <sqlite3.h>

/* Steps `sql` with ?1 = campaign, ?2 = job id (0: every point), ?3 = the
 * version; adds the rows changed to *n. */
static int per_job(gp_store *s, const char *sql, long long campaign, const long long *ids, size_t n_ids,
                   int version, long long *n)
{
    sqlite3_stmt *st = prep(s, sql);
    if (!st)
        return -1;
    for (size_t i = 0; i < (n_ids ? n_ids : 1); i++) {
        sqlite3_reset(st);
        sqlite3_bind_int64(st, 1, campaign);
        sqlite3_bind_int64(st, 2, n_ids ? ids[i] : 0);
        sqlite3_bind_int(st, 3, version);
        if (sqlite3_step(st) != SQLITE_DONE) {
            sqlite3_finalize(st);
            return dberr(s, "drop points");
        }
        *n += sqlite3_changes(s->db);
    }
    sqlite3_finalize(st);
    return 0;
}

static int next_version(gp_store *s, long long campaign, int *version)
{
    sqlite3_stmt *st =
        prep_id(s, "SELECT coalesce(max(version), 0) + 1 FROM campaign_versions WHERE campaign = ?1", campaign);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    *version = rc == SQLITE_ROW ? sqlite3_column_int(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : dberr(s, "read campaign versions");
}

/* The points the listed jobs (?2; 0: all) belong to, of campaign ?1. */
#define POINTS_OF                                                                                          \
    " FROM points WHERE campaign = ?1 AND (?2 = 0 OR id = (SELECT point FROM jobs WHERE id = ?2 AND campaign = ?1))"

int gp_store_drop(gp_store *s, long long campaign, const long long *ids, size_t n_ids, int undo,
                  const char *source, long long *points, long long *cancelled)
{
    *points = *cancelled = 0;
    int version;
    if (begin(s) != 0)
        return -1;
    if (next_version(s, campaign, &version) != 0)
        goto fail;
    if (per_job(s, undo ? "DELETE FROM dropped_points WHERE point IN (SELECT id" POINTS_OF ") AND ?3 = ?3"
                        : "INSERT OR IGNORE INTO dropped_points (point, campaign, version) SELECT id, campaign, ?3"
                          POINTS_OF,
                campaign, ids, n_ids, version, points) != 0)
        goto fail;
    if (*points == 0) { /* nothing changed: no version */
        rollback(s);
        return 0;
    }
    if (!undo && per_job(s, "UPDATE jobs SET state = 'cancelled' WHERE state = 'queued'"
                            " AND point IN (SELECT point FROM dropped_points WHERE campaign = ?1 AND version = ?3)"
                            " AND ?2 = ?2",
                         campaign, NULL, 0, version, cancelled) != 0)
        goto fail;
    sqlite3_stmt *st = prep(s, "INSERT INTO campaign_versions (campaign, version, source, spec, submitted, n_jobs, n_new)"
                               " SELECT c.id, ?2, ?3, c.spec, ?4, (SELECT count(*) FROM jobs j JOIN points p"
                               " ON p.id = j.point WHERE j.campaign = c.id AND " GP_STORE_POINT_IN "), 0"
                               " FROM campaigns c WHERE c.id = ?1");
    if (!st)
        goto fail;
    sqlite3_bind_int64(st, 1, campaign);
    sqlite3_bind_int(st, 2, version);
    sqlite3_bind_text(st, 3, source, -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(st, 4, gp_util_now());
    if (step_done(s, st, "record the campaign version") != 0)
        goto fail;
    if (commit(s) != 0)
        goto fail;
    return 0;
fail:
    rollback(s);
    *points = *cancelled = 0;
    return -1;
}
