/* queue/query.c: what the commands read: state counts, points, result
 * states, failures and one job's record (see queue/store.h). */
#include "store_db.h"
#include "gp_limits.h"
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

static const char *const state_names[GP_JOB_NSTATES] = {"queued", "running", "done", "failed",
                                                        "cancelled"};

const char *gp_store_state_name(gp_job_state s)
{
    return s < GP_JOB_NSTATES ? state_names[s] : "?";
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

/* The n_particles of point p: its jobs', which all have the same (a point's
 * key is its jobs' text less the seed).  Never the campaign's text, which is
 * its newest version's: a --extend that changes n_particles adds points and
 * leaves the old ones their own. */
#define POINT_N "(SELECT json_extract(pj.job, '$.n_particles') FROM jobs pj WHERE pj.point = p.id LIMIT 1)"

/* One job of point p (all of them have the same fields but the seed). */
#define POINT_JOB "(SELECT min(j1.id) FROM jobs j1 WHERE j1.point = p.id)"

/* Into sql[len] at *at: the SQL of a point's axis values as JSON keyed by
 * axis name, its JSON's (`axes`) where it has the axis, else its job's
 * (`job`, the job text): a point made by an earlier version of its campaign
 * lacks an axis that a later one added (a fixed field made a list by
 * --extend), which its job holds.  json_patch onto '{}' leaves out the
 * fields the job lacks (nulls).  Returns 0, -1 when sql is too short. */
static int merged_axes_sql(char *sql, size_t len, int *at, const char *job, const char *axes)
{
    int n = *at;
    n += snprintf(sql + n, len - (size_t)n, "json_patch(json_patch('{}', json_object(");
    for (int a = 0; a < GP_N_AXES && n > 0 && (size_t)n < len; a++)
        n += snprintf(sql + n, len - (size_t)n, "%s'%s', json_extract(%s, '$.%s')", a ? ", " : "", gp_axes[a].name,
                      job, gp_axes[a].job_path);
    if (n > 0 && (size_t)n < len)
        n += snprintf(sql + n, len - (size_t)n, ")), %s)", axes);
    if (n < 0 || (size_t)n >= len)
        return -1;
    *at = n;
    return 0;
}

/* Per campaign, the axes its points are told apart by beyond their own
 * JSON (issue 29): an axis some point's JSON sets, or a job field whose
 * value differs between the points' jobs.  A point made by an earlier
 * version of the campaign, when the field was fixed, has no such key in its
 * JSON (jamming.max_time 300, then --extend with [300, 5000]); a database
 * from before --extend refused changed fixed fields may hold points that
 * differ only in their jobs.  Such a point takes the value from its job
 * text, so that every field that differs between points is a column. */
typedef struct {
    long long campaign;
    unsigned long long axes; /* bit a: axis a */
} campaign_axes;

typedef struct {
    campaign_axes *v;
    size_t n, cap;
} campaign_axes_list;

static unsigned long long *axes_of(campaign_axes_list *l, long long campaign)
{
    for (size_t i = 0; i < l->n; i++)
        if (l->v[i].campaign == campaign)
            return &l->v[i].axes;
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 8;
        campaign_axes *bigger = realloc(l->v, cap * sizeof *bigger);
        if (!bigger)
            return NULL;
        l->v = bigger;
        l->cap = cap;
    }
    l->v[l->n] = (campaign_axes){campaign, 0};
    return &l->v[l->n++].axes;
}

static int told_apart_by(gp_store *s, long long campaign, campaign_axes_list *l)
{
    sqlite3_stmt *st = prep_id(s, "SELECT p.campaign, k.key FROM points p, json_each(p.axes) k"
                                  " WHERE (?1 = 0 OR p.campaign = ?1) AND " GP_STORE_POINT_IN " GROUP BY 1, 2",
                               campaign);
    if (!st)
        return -1;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        unsigned long long *m = axes_of(l, sqlite3_column_int64(st, 0));
        int a = gp_axis_by_name(col_text(st, 1));
        if (!m) {
            sqlite3_finalize(st);
            return seterr(s, "%s: out of memory", s->path);
        }
        if (a >= 0)
            *m |= 1ull << a;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return dberr(s, "list points");
    /* Column 1 + a: how many values axis a's job field takes over the
     * points, absent counted as one. */
    char sql[8192];
    int n = snprintf(sql, sizeof sql, "SELECT p.campaign");
    for (int a = 0; a < GP_N_AXES; a++)
        n += snprintf(sql + n, sizeof sql - (size_t)n,
                      ", count(DISTINCT json_extract(pj.job, '$.%s')) + max(json_extract(pj.job, '$.%s') IS NULL)",
                      gp_axes[a].job_path, gp_axes[a].job_path);
    snprintf(sql + n, sizeof sql - (size_t)n,
             " FROM points p JOIN jobs pj ON pj.id = " POINT_JOB
             " WHERE (?1 = 0 OR p.campaign = ?1) AND " GP_STORE_POINT_IN " GROUP BY p.campaign");
    st = prep(s, sql);
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, campaign);
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        unsigned long long *m = axes_of(l, sqlite3_column_int64(st, 0));
        if (!m) {
            sqlite3_finalize(st);
            return seterr(s, "%s: out of memory", s->path);
        }
        for (int a = 0; a < GP_N_AXES; a++)
            if (sqlite3_column_int(st, 1 + a) > 1)
                *m |= 1ull << a;
    }
    sqlite3_finalize(st);
    return rc == SQLITE_DONE ? 0 : dberr(s, "list points");
}

/* Column POINT_AXIS_COL + a of the SELECT below is axis a's value in the
 * point's JSON, column POINT_AXIS_COL + GP_N_AXES + a its value in the
 * point's job. */
#define POINT_AXIS_COL 3

int gp_store_each_point(gp_store *s, long long campaign, int (*fn)(const gp_point_row *, void *),
                        void *arg)
{
    campaign_axes_list apart = {0};
    if (told_apart_by(s, campaign, &apart) != 0) {
        free(apart.v);
        return -1;
    }
    char sql[8192];
    int n = snprintf(sql, sizeof sql, "SELECT p.id, p.campaign, c.name");
    /* n_particles is a column always: the point's jobs' where it is no axis. */
    for (int a = 0; a < GP_N_AXES; a++)
        n += snprintf(sql + n, sizeof sql - (size_t)n,
                      a == GP_AXIS_N_PARTICLES ? ", coalesce(json_extract(p.axes, '$.\"%s\"'), " POINT_N ")"
                                               : ", json_extract(p.axes, '$.\"%s\"')",
                      gp_axes[a].name);
    for (int a = 0; a < GP_N_AXES; a++)
        n += snprintf(sql + n, sizeof sql - (size_t)n, ", json_extract(pj.job, '$.%s')", gp_axes[a].job_path);
    snprintf(sql + n, sizeof sql - (size_t)n,
             ", (SELECT count(*) FROM jobs j WHERE j.point = p.id),"
             " (SELECT count(*) FROM jobs j WHERE j.point = p.id"
             "  AND j.state = 'done' AND " GP_STORE_INTACT "),"
             " (SELECT count(DISTINCT coalesce(" DONE_REVISION ", ''))"
             "  FROM jobs j WHERE j.point = p.id AND j.state = 'done' AND " GP_STORE_INTACT ")"
             " FROM points p JOIN campaigns c ON c.id = p.campaign"
             " LEFT JOIN jobs pj ON pj.id = " POINT_JOB
             " WHERE (?1 = 0 OR p.campaign = ?1) AND " GP_STORE_POINT_IN " ORDER BY p.id");
    sqlite3_stmt *st = prep(s, sql);
    if (!st) {
        free(apart.v);
        return -1;
    }
    sqlite3_bind_int64(st, 1, campaign);
    int rc, stop = 0;
    const int counts = POINT_AXIS_COL + 2 * GP_N_AXES;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_point_row r = {
            .id = sqlite3_column_int64(st, 0),
            .campaign = sqlite3_column_int64(st, 1),
            .campaign_name = col_text(st, 2),
            .n_jobs = sqlite3_column_int(st, counts),
            .n_done = sqlite3_column_int(st, counts + 1),
            .n_revisions = sqlite3_column_int(st, counts + 2),
        };
        unsigned long long *told = axes_of(&apart, r.campaign);
        gp_axis_values_clear(&r.v);
        for (int a = 0; a < GP_N_AXES; a++) {
            int col = POINT_AXIS_COL + a;
            if (sqlite3_column_type(st, col) == SQLITE_NULL && told && (*told >> a & 1))
                col += GP_N_AXES;
            if (sqlite3_column_type(st, col) == SQLITE_NULL)
                continue;
            if (gp_axes[a].kind == GP_AXIS_TEXT)
                r.v.text[a] = (const char *)sqlite3_column_text(st, col);
            else
                r.v.num[a] = sqlite3_column_double(st, col);
        }
        stop = fn(&r, arg);
    }
    free(apart.v);
    return walk_end(s, st, rc, stop, "list points");
}

int gp_store_each_state(gp_store *s, long long campaign, int (*fn)(const gp_result_row *, void *),
                        void *arg)
{
    sqlite3_stmt *st = prep_id(s, "SELECT j.point, j.id, j.seed, s.idx, s.label, s.pressure_applied,"
                                  " s.pressure_measured, s.phi, s.z, s.z_all, s.rattler_fraction,"
                                  " s.f_slide, s.contacts, s.t_jam"
                                  " FROM states s JOIN jobs j ON j.id = s.job JOIN points p ON p.id = j.point"
                                  " WHERE j.state = 'done' AND (?1 = 0 OR j.campaign = ?1) AND " GP_STORE_POINT_IN
                                  " AND " GP_STORE_INTACT " ORDER BY j.point, s.idx, s.label, j.seed, j.id", campaign);
    if (!st)
        return -1;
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
    return walk_end(s, st, rc, stop, "list results");
}

int gp_store_each_failed(gp_store *s, long long campaign, int limit,
                         int (*fn)(const gp_failed_row *, void *), void *arg)
{
    sqlite3_stmt *st = prep_id(s, "SELECT j.id, c.name, j.seed, j.failures, j.error, j.stderr_tail, p.method"
                                  " FROM jobs j JOIN campaigns c ON c.id = j.campaign JOIN points p ON p.id = j.point"
                                  " WHERE j.state = 'failed' AND (?1 = 0 OR j.campaign = ?1) AND " GP_STORE_POINT_IN
                                  " ORDER BY j.id LIMIT ?2", campaign);
    if (!st)
        return -1;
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
            .method = col_text(st, 6),
        };
        stop = fn(&r, arg);
    }
    return walk_end(s, st, rc, stop, "list failed jobs");
}

int gp_store_point_label(gp_store *s, long long job, long long *campaign, unsigned long long *vary, char *buf,
                         size_t len)
{
    buf[0] = '\0';
    char sql[8192];
    int n = snprintf(sql, sizeof sql, "SELECT p.campaign, ");
    if (merged_axes_sql(sql, sizeof sql, &n, "j.job", "p.axes") != 0)
        return seterr(s, "%s: read point: query too long", s->path);
    snprintf(sql + n, sizeof sql - (size_t)n, " FROM jobs j JOIN points p ON p.id = j.point WHERE j.id = ?1");
    sqlite3_stmt *st = prep_id(s, sql, job);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    if (rc != SQLITE_ROW) {
        sqlite3_finalize(st);
        return rc == SQLITE_DONE ? 0 : dberr(s, "read point");
    }
    long long c = sqlite3_column_int64(st, 0);
    cJSON *axes = cJSON_Parse(col_text(st, 1));
    sqlite3_finalize(st);
    if (c != *campaign) { /* once per campaign: which axes have two values (absent is one) */
        *vary = 0;
        n = snprintf(sql, sizeof sql, "SELECT ");
        if (merged_axes_sql(sql, sizeof sql, &n, "pj.job", "p.axes") != 0) {
            cJSON_Delete(axes);
            return seterr(s, "%s: read points: query too long", s->path);
        }
        snprintf(sql + n, sizeof sql - (size_t)n,
                 " FROM points p JOIN jobs pj ON pj.id = " POINT_JOB " WHERE p.campaign = ?1 ORDER BY p.id");
        sqlite3_stmt *q = prep(s, sql);
        if (!q) {
            cJSON_Delete(axes);
            return -1;
        }
        sqlite3_bind_int64(q, 1, c);
        cJSON *first = NULL;
        while ((rc = sqlite3_step(q)) == SQLITE_ROW) {
            cJSON *v = cJSON_Parse(col_text(q, 0));
            if (!first) {
                first = v;
                continue;
            }
            for (int a = 0; a < GP_N_AXES; a++) {
                const cJSON *x = cJSON_GetObjectItemCaseSensitive(first, gp_axes[a].name);
                const cJSON *y = cJSON_GetObjectItemCaseSensitive(v, gp_axes[a].name);
                if (!x != !y || (x && !cJSON_Compare(x, y, 1)))
                    *vary |= 1ull << a;
            }
            cJSON_Delete(v);
        }
        cJSON_Delete(first);
        sqlite3_finalize(q);
        if (rc != SQLITE_DONE) {
            cJSON_Delete(axes);
            return dberr(s, "read points");
        }
        *campaign = c;
    }
    int order[GP_N_AXES];
    gp_axes_by_column(order);
    size_t at = 0;
    for (int k = 0; k < GP_N_AXES && axes && at < len; k++) {
        const cJSON *x = cJSON_GetObjectItemCaseSensitive(axes, gp_axes[order[k]].name);
        if (!(*vary & (1ull << order[k])) || !x)
            continue;
        const char *tag = gp_axes[order[k]].dim_tag;
        size_t tl = tag ? strlen(tag) : 0;
        int n = tl > 1 ? snprintf(buf + at, len - at, " %.*s", (int)(tl - 1), tag)
                       : snprintf(buf + at, len - at, " %s", gp_axes[order[k]].name);
        at += n > 0 ? (size_t)n : 0;
        if (at < len)
            n = cJSON_IsString(x) ? snprintf(buf + at, len - at, " %s", x->valuestring)
                                  : snprintf(buf + at, len - at, " %g", x->valuedouble);
        at += n > 0 ? (size_t)n : 0;
    }
    cJSON_Delete(axes);
    return 0;
}

int gp_store_find_jobs(gp_store *s, long long campaign, size_t n, const int *axis, const char *const *value,
                       long long *ids, size_t max, size_t *found)
{
    char sql[8192];
    int len = snprintf(sql, sizeof sql, "SELECT j.id FROM jobs j JOIN points p ON p.id = j.point"
                                        " JOIN campaigns c ON c.id = j.campaign WHERE j.campaign = ?1");
    for (size_t k = 0; k < n && len > 0 && (size_t)len < sizeof sql; k++) {
        if (axis[k] < 0)
            len += snprintf(sql + len, sizeof sql - (size_t)len, " AND j.seed = ?%zu", k + 2);
        else
            /* the point's value, else its job's (n_particles where it is no
             * axis; a field an earlier version of the campaign fixed) */
            len += snprintf(sql + len, sizeof sql - (size_t)len,
                            " AND coalesce(json_extract(p.axes, '$.\"%s\"'), json_extract(j.job, '$.%s')) = ?%zu",
                            gp_axes[axis[k]].name, gp_axes[axis[k]].job_path, k + 2);
    }
    if (len < 0 || (size_t)len >= sizeof sql - 16)
        return dberr(s, "find jobs: too many conditions");
    snprintf(sql + len, sizeof sql - (size_t)len, " ORDER BY j.id");
    sqlite3_stmt *st = prep_id(s, sql, campaign);
    if (!st)
        return -1;
    for (size_t k = 0; k < n; k++)
        if (axis[k] >= 0 && gp_axes[axis[k]].kind == GP_AXIS_TEXT)
            sqlite3_bind_text(st, (int)k + 2, value[k], -1, SQLITE_TRANSIENT);
        else
            sqlite3_bind_double(st, (int)k + 2, strtod(value[k], NULL));
    int rc;
    *found = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (*found < max)
            ids[*found] = sqlite3_column_int64(st, 0);
        (*found)++;
    }
    return walk_end(s, st, rc, 0, "find jobs");
}

int gp_store_show_job(gp_store *s, long long job, int (*job_fn)(const gp_job_row *, void *),
                      int (*attempt_fn)(const gp_attempt_row *, void *), void *arg)
{
    sqlite3_stmt *st = prep_id(s, "SELECT j.id, c.name, j.campaign, j.seed, j.state, j.failures, j.key,"
                                  " j.job, j.error, c.max_attempts, c.time_limit,"
                                  " ifnull(c.task_time_limit, c.time_limit), c.threads, j.result"
                                  " FROM jobs j JOIN campaigns c ON c.id = j.campaign WHERE j.id = ?1", job);
    if (!st)
        return -1;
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
            .result = sqlite3_column_type(st, 13) == SQLITE_NULL ? NULL : col_text(st, 13),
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
                 " outcome, error, slurm_job_id, slurm_array_index, slurm_state, checkpoint_steps,"
                 " stderr_tail FROM attempts WHERE job = ?1 ORDER BY id");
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
            .stderr_tail = col_text(st, 15),
        };
        stop = attempt_fn(&r, arg);
    }
    sqlite3_finalize(st);
    if (!stop && rc != SQLITE_DONE)
        return dberr(s, "list attempts");
    return 0;
}

int gp_store_each_job(gp_store *s, long long campaign, const char *states, gp_job_sort sort, double now,
                      int (*fn)(const gp_job_list_row *, void *), void *arg)
{
    /* The current run's attempts: those after its last 'stale' or 'rerun'
     * (as gp_store_job_chain counts them against time_limit). */
#define CURRENT_RUN                                                                                         \
    " a.job = j.id AND a.id > (SELECT ifnull(max(id), 0) FROM attempts WHERE job = j.id"                   \
    "  AND outcome IN ('stale', 'rerun'))"
    /* A result an older granpack stored may not parse: NULL, not an error. */
#define RESULT(path) " CASE WHEN json_valid(j.result) THEN json_extract(j.result, '" path "') END"
    static const char *const order[] = {" ORDER BY j.id", " ORDER BY wall DESC, j.id",
                                        " ORDER BY steps DESC, j.id"};
    char sql[8192], axes[4096];
    int an = 0;
    if (merged_axes_sql(axes, sizeof axes, &an, "j.job", "p.axes") != 0)
        return seterr(s, "%s: list jobs: query too long", s->path);
    snprintf(sql, sizeof sql,
             "SELECT j.id, j.campaign, c.name, j.point, j.seed, j.state,"
             " (SELECT count(*) FROM attempts a WHERE" CURRENT_RUN "),"
             " (SELECT total(a.wall_seconds) FROM attempts a WHERE" CURRENT_RUN ")"
             "  + CASE WHEN j.state = 'running' AND j.started > 0 THEN max(0, ?3 - j.started) ELSE 0 END AS wall,"
             RESULT("$.steps") " AS steps,"
             " (SELECT t_jam FROM states WHERE job = j.id ORDER BY idx DESC LIMIT 1),"
             RESULT("$.us_per_particle_step") ", %s"
             " FROM jobs j JOIN campaigns c ON c.id = j.campaign JOIN points p ON p.id = j.point"
             " WHERE (?1 = 0 OR j.campaign = ?1) AND (?2 IS NULL OR instr(?2, ',' || j.state || ',') > 0)%s",
             axes, order[sort < 3 ? sort : 0]);
#undef CURRENT_RUN
#undef RESULT
    sqlite3_stmt *st = prep_id(s, sql, campaign);
    if (!st)
        return -1;
    bind_opt_text(st, 2, states);
    sqlite3_bind_double(st, 3, now);
    int rc, stop = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_job_list_row r = {
            .id = sqlite3_column_int64(st, 0),
            .campaign = sqlite3_column_int64(st, 1),
            .campaign_name = col_text(st, 2),
            .point = sqlite3_column_int64(st, 3),
            .seed = sqlite3_column_int(st, 4),
            .state = col_text(st, 5),
            .attempts = sqlite3_column_int(st, 6),
            .wall_seconds = sqlite3_column_double(st, 7),
            .steps = sqlite3_column_type(st, 8) == SQLITE_NULL ? -1 : sqlite3_column_int64(st, 8),
            .t_jam = col_opt_double(st, 9),
            .us_per_particle_step = col_opt_double(st, 10),
            .axes = col_text(st, 11),
        };
        stop = fn(&r, arg);
    }
    return walk_end(s, st, rc, stop, "list jobs");
}
