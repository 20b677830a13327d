/* queue/submit.c: storing a campaign, its points and its jobs (see
 * queue/store.h), and finding them again. */
#include "store_db.h"
#include "gp_limits.h"
#include "util.h"
#include "spec_diff.h"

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

/* The campaign's task_time_limit, beside what upsert_campaign stores. */
static int store_task_time_limit(gp_store *s, const gp_campaign *c, long long id)
{
    sqlite3_stmt *st = prep_id(s, "UPDATE campaigns SET task_time_limit = ?2 WHERE id = ?1", id);
    if (!st)
        return -1;
    sqlite3_bind_double(st, 2, c->task_time_limit > 0 ? c->task_time_limit : c->time_limit);
    return step_once(s, st, "store campaign");
}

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

/* The point's axis values as canonical JSON keyed by axis name (absent ones
 * left out): what gp_store_each_point reads.  NULL when out of memory. */
static char *point_json(const gp_campaign_point *p)
{
    cJSON *o = cJSON_CreateObject();
    for (int a = 0; o && a < GP_N_AXES; a++)
        if (gp_axis_values_has(&p->v, a))
            cJSON_AddItemToObject(o, gp_axes[a].name, gp_axes[a].kind == GP_AXIS_TEXT
                                                          ? cJSON_CreateString(p->v.text[a])
                                                          : cJSON_CreateNumber(p->v.num[a]));
    char *text = o ? gp_util_json_canonical(o) : NULL;
    cJSON_Delete(o);
    return text;
}

/* INSERT of a point: campaign, key, its JSON, then the columns of schema
 * versions 1-5 of the axes that have one, in table order. */
static sqlite3_stmt *prep_insert_point(gp_store *s)
{
    char sql[2048], values[512];
    int n = snprintf(sql, sizeof sql, "INSERT OR IGNORE INTO points (campaign, key, axes");
    int m = snprintf(values, sizeof values, ") VALUES (?1, ?2, ?3");
    for (int a = 0, i = 4; a < GP_N_AXES; a++)
        if (gp_axes[a].legacy_column) {
            n += snprintf(sql + n, sizeof sql - (size_t)n, ", %s", gp_axes[a].name);
            m += snprintf(values + m, sizeof values - (size_t)m, ", ?%d", i++);
        }
    snprintf(sql + n, sizeof sql - (size_t)n, "%s)", values);
    return prep(s, sql);
}

static int insert_points(gp_store *s, const gp_campaign *c, long long cid, long long *point_ids)
{
    sqlite3_stmt *ins = prep_insert_point(s);
    sqlite3_stmt *sel = prep(s, "SELECT id FROM points WHERE campaign = ?1 AND key = ?2");
    int rc = ins && sel ? 0 : -1;
    for (size_t i = 0; rc == 0 && i < c->n_points; i++) {
        const gp_campaign_point *p = &c->points[i];
        sqlite3_reset(ins);
        sqlite3_bind_int64(ins, 1, cid);
        sqlite3_bind_text(ins, 2, p->key, -1, SQLITE_STATIC);
        char *json = point_json(p);
        if (!json) {
            rc = seterr(s, "out of memory");
            break;
        }
        sqlite3_bind_text(ins, 3, json, -1, free);
        for (int a = 0, k = 4; a < GP_N_AXES; a++) {
            if (!gp_axes[a].legacy_column)
                continue;
            if (gp_axes[a].kind == GP_AXIS_TEXT)
                sqlite3_bind_text(ins, k++, p->v.text[a], -1, SQLITE_STATIC); /* NULL binds NULL */
            else if (gp_axes[a].kind == GP_AXIS_INTEGER)
                bind_opt_int(ins, k++, isnan(p->v.num[a]) ? 0 : (int)p->v.num[a]);
            else
                bind_opt_double(ins, k++, p->v.num[a]);
        }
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
    sqlite3_stmt *st = prep_id(s, "SELECT count(*) FROM jobs WHERE campaign = ?1", cid);
    if (!st)
        return -1;
    int rc = sqlite3_step(st);
    *n = rc == SQLITE_ROW ? (size_t)sqlite3_column_int64(st, 0) : 0;
    sqlite3_finalize(st);
    return rc == SQLITE_ROW ? 0 : dberr(s, "count jobs");
}

/* The campaign named c->name: its id and stored spec (*spec: a new string),
 * or *id 0 when there is none. */
static int stored_campaign(gp_store *s, const char *name, long long *id, char **spec)
{
    *id = 0;
    *spec = NULL;
    sqlite3_stmt *st = prep(s, "SELECT id, spec FROM campaigns WHERE name = ?1");
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, name, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        *id = sqlite3_column_int64(st, 0);
        if (!(*spec = strdup(col_text(st, 1)))) {
            sqlite3_finalize(st);
            return seterr(s, "%s: out of memory", s->path);
        }
    }
    sqlite3_finalize(st);
    return rc == SQLITE_ROW || rc == SQLITE_DONE ? 0 : dberr(s, "find campaign");
}

/* A new row of campaign_versions (schema version 7) when c's text is not the
 * campaign's last version's. */
static int record_version(gp_store *s, const gp_campaign *c, const char *source, long long cid,
                          size_t n_new)
{
    sqlite3_stmt *st = prep_id(s, "SELECT version, spec FROM campaign_versions WHERE campaign = ?1"
                                  " ORDER BY version DESC LIMIT 1", cid);
    if (!st)
        return -1;
    int rc = sqlite3_step(st), last = 0, same = 0;
    if (rc == SQLITE_ROW) {
        last = sqlite3_column_int(st, 0);
        same = strcmp(col_text(st, 1), c->spec) == 0;
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE)
        return dberr(s, "read campaign versions");
    if (same)
        return 0;
    st = prep(s, "INSERT INTO campaign_versions (campaign, version, source, spec, submitted, n_jobs, n_new)"
                 " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, cid);
    sqlite3_bind_int(st, 2, last + 1);
    sqlite3_bind_text(st, 3, source, -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 4, c->spec, -1, SQLITE_STATIC);
    sqlite3_bind_double(st, 5, gp_util_now());
    sqlite3_bind_int64(st, 6, (long long)c->n_jobs);
    sqlite3_bind_int64(st, 7, (long long)n_new);
    return step_once(s, st, "store campaign version");
}

int gp_store_submit(gp_store *s, const gp_campaign *c, const char *source, long long *campaign_id,
                    size_t *n_new, size_t *n_total)
{
    return gp_store_submit_checked(s, c, source, 1, NULL, campaign_id, n_new, n_total);
}

static int cmp_key(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* How many jobs campaign cid holds that c does not expand to (*dropped).
 * Keys compare whole jobs: a point or seed left out, or a fixed field
 * changed, leaves a stored job out. */
static int count_dropped(gp_store *s, const gp_campaign *c, long long cid, size_t *dropped)
{
    *dropped = 0;
    const char **keys = malloc((c->n_jobs ? c->n_jobs : 1) * sizeof *keys);
    if (!keys)
        return seterr(s, "%s: out of memory", s->path);
    for (size_t i = 0; i < c->n_jobs; i++)
        keys[i] = c->jobs[i].key;
    qsort(keys, c->n_jobs, sizeof *keys, cmp_key);
    sqlite3_stmt *st = prep(s, "SELECT key FROM jobs WHERE campaign = ?1");
    if (!st) {
        free(keys);
        return -1;
    }
    sqlite3_bind_int64(st, 1, cid);
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        const char *key = col_text(st, 0);
        if (!bsearch(&key, keys, c->n_jobs, sizeof *keys, cmp_key))
            (*dropped)++;
    }
    sqlite3_finalize(st);
    free(keys);
    return rc == SQLITE_DONE ? 0 : dberr(s, "read job keys");
}

int gp_store_submit_checked(gp_store *s, const gp_campaign *c, const char *source, int extend,
                            char **stored_spec, long long *campaign_id, size_t *n_new, size_t *n_total)
{
    *n_new = 0;
    if (stored_spec)
        *stored_spec = NULL;
    long long *point_ids = calloc(c->n_points ? c->n_points : 1, sizeof *point_ids);
    if (!point_ids)
        return seterr(s, "%s: out of memory", s->path);
    int rc = begin(s);
    if (rc == 0) {
        long long known;
        char *spec;
        size_t dropped = 0;
        rc = stored_campaign(s, c->name, &known, &spec);
        int same = rc == 0 && known && !extend ? gp_spec_same_jobs(spec, c->spec) : 1;
        /* --extend only adds: a file that leaves out jobs the campaign has
         * would make its stored text (the newest file) lie about them. */
        if (rc == 0 && known && extend && same == 1)
            rc = count_dropped(s, c, known, &dropped);
        if (rc == 0 && dropped > 0) {
            rollback(s);
            free(point_ids);
            seterr(s, "--extend only adds jobs, and this file leaves out %zu of the %s campaign \"%s\" has",
                   dropped, dropped == 1 ? "job" : "jobs", c->name);
            if (stored_spec)
                *stored_spec = spec;
            else
                free(spec);
            return GP_STORE_DROPS;
        }
        if (rc == 0 && same != 1) {
            rollback(s);
            free(point_ids);
            if (same < 0) {
                free(spec);
                return seterr(s, "%s: the stored text of campaign \"%s\" does not parse", s->path, c->name);
            }
            seterr(s, "campaign \"%s\" exists with other content (give --extend to add its new jobs)",
                   c->name);
            if (stored_spec)
                *stored_spec = spec;
            else
                free(spec);
            return GP_STORE_CHANGED;
        }
        free(spec);
    }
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
        rc = record_version(s, c, source, *campaign_id, *n_new);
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
    sqlite3_stmt *st = prep_id(s, "SELECT job FROM jobs WHERE id = ?1", job);
    if (!st)
        return -1;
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
    /* A name exactly, else an id written as digits only: "1st-try" or
     * "1e0" is no id (SQLite's CAST read both as 1, and "1 OR 1=1" too). */
    long long want = 0; /* no campaign has id 0 */
    int is_id = gp_util_parse_id(id_or_name, &want) == 0;
    sqlite3_stmt *st = prep(s, "SELECT id FROM campaigns WHERE name = ?1 OR id = ?2"
                               " ORDER BY name = ?1 DESC LIMIT 1");
    if (!st)
        return -1;
    sqlite3_bind_text(st, 1, id_or_name, -1, SQLITE_STATIC);
    sqlite3_bind_int64(st, 2, want);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW)
        *id = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    if (rc == SQLITE_ROW)
        return 0;
    if (rc == SQLITE_DONE && is_id)
        return seterr(s, "%s: no campaign with id or name \"%s\" (see granpack status)", s->path,
                      id_or_name);
    if (rc == SQLITE_DONE)
        return seterr(s, "%s: no campaign named \"%s\" (an id is digits only; see granpack status)",
                      s->path, id_or_name);
    return dberr(s, "find campaign");
}
