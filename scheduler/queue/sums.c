/* queue/sums.c: the checksums of stored results (schema version 11).
 * SQLite keeps no checksum of its pages: a flipped bit in a `states` row
 * would change a Z in every table unnoticed.  So each done job carries two
 * SHA-256 sums, written in the transaction that stores its result:
 * `jobs.result_sum` over its result text, `jobs.states_sum` over its states
 * rows in idx order (the canonical text of states_text below: every number
 * exact, NULL apart).  A job whose stored sums and those of its rows differ
 * is damaged: the readers of results leave it out (GP_STORE_INTACT, the SQL
 * function gp_intact), and gp_store_each_damaged names it.
 *
 * Invariants: the writer and the reader compute a job's sums with the same
 * function (job_sums) from the stored rows, so an intact row always matches;
 * each job is verified at most once per connection (a cache, forgotten at
 * every write this connection begins), so a reader hashes each result once. */
#include "store_db.h"
#include "util.h"

#include <stdint.h>
#include <stdlib.h>

/* Column i as the canonical text: a number exactly (%a), NULL as "-". */
static void put_number(gp_util_text *b, sqlite3_stmt *st, int i)
{
    if (sqlite3_column_type(st, i) == SQLITE_NULL)
        gp_util_text_printf(b, " -");
    else
        gp_util_text_printf(b, " %a", sqlite3_column_double(st, i));
}

/* The canonical text of job's states rows into b: per row, in idx order,
 * "idx label-length:label" and its numbers. */
static int states_text(gp_store *s, long long job, gp_util_text *b)
{
    sqlite3_stmt *st = prep(s, "SELECT idx, label, pressure_applied, pressure_measured, phi, z, z_all,"
                               " rattler_fraction, f_slide, contacts, t_jam FROM states WHERE job = ?1"
                               " ORDER BY idx");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    int rc;
    gp_util_text_printf(b, "states\n");
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        gp_util_text_printf(b, "%lld %d:%s", (long long)sqlite3_column_int64(st, 0), sqlite3_column_bytes(st, 1),
            col_text(st, 1));
        for (int i = 2; i <= 8; i++)
            put_number(b, st, i);
        gp_util_text_printf(b, " %lld", (long long)sqlite3_column_int64(st, 9));
        put_number(b, st, 10);
        gp_util_text_printf(b, "\n");
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE)
        return dberr(s, "read result states");
    return b->failed ? seterr(s, "%s: out of memory", s->path) : 0;
}

/* Job's sums as its rows are now, and (when stored is given) the sums it
 * has stored: 0, 1 when there is no such job or it is not done (it has no
 * result to verify), -1 on error. */
static int job_sums(gp_store *s, long long job, char result_sum[65], char states_sum[65], char stored[2][65])
{
    sqlite3_stmt *st = prep(s, "SELECT result, result_sum, states_sum FROM jobs WHERE id = ?1 AND state = 'done'");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
        const void *text = sqlite3_column_blob(st, 0);
        gp_util_sha256_hex(text ? text : "", (size_t)sqlite3_column_bytes(st, 0), result_sum);
        if (stored)
            for (int k = 0; k < 2; k++)
                snprintf(stored[k], 65, "%s", col_text(st, 1 + k));
    }
    sqlite3_finalize(st);
    if (rc == SQLITE_DONE)
        return 1;
    if (rc != SQLITE_ROW)
        return dberr(s, "read result");
    gp_util_text b = {0};
    rc = states_text(s, job, &b);
    if (rc == 0)
        gp_util_sha256_hex(b.p, b.n, states_sum);
    free(b.p);
    return rc;
}

/* The sums of one job, sealed in the caller's transaction. */
static int seal_one(gp_store *s, long long job)
{
    char r[65], t[65];
    int rc = job_sums(s, job, r, t, NULL);
    if (rc != 0)
        return rc < 0 ? -1 : 0;
    sqlite3_stmt *st = prep(s, "UPDATE jobs SET result_sum = ?2, states_sum = ?3 WHERE id = ?1");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, job);
    sqlite3_bind_text(st, 2, r, -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, t, -1, SQLITE_TRANSIENT);
    return step_once(s, st, "store result checksum");
}

int gp_store_seal_locked(gp_store *s, long long job)
{
    gp_store_forget_sums(s);
    if (job > 0)
        return seal_one(s, job);
    sqlite3_stmt *st = prep(s, "SELECT id FROM jobs WHERE state = 'done' ORDER BY id");
    if (!st)
        return -1;
    int rc, bad = 0;
    while (!bad && (rc = sqlite3_step(st)) == SQLITE_ROW)
        bad = seal_one(s, sqlite3_column_int64(st, 0));
    sqlite3_finalize(st);
    if (bad)
        return -1;
    return rc == SQLITE_DONE ? 0 : dberr(s, "store result checksums");
}

int gp_store_seal(gp_store *s, long long job)
{
    if (begin(s) != 0)
        return -1;
    if (gp_store_seal_locked(s, job) != 0) {
        rollback(s);
        return -1;
    }
    return commit(s);
}

/* ---- Verification, cached per connection ------------------------------- */

/* An open-addressing set of the jobs verified: id and verdict (what failed,
 * 0 intact). */
typedef struct {
    long long id; /* 0: free */
    int verdict;
} verified;

struct gp_store_sums {
    verified *v;
    size_t n, cap; /* cap a power of two */
};

enum { SUMS_INTACT, SUMS_RESULT, SUMS_STATES, SUMS_NONE, SUMS_BOTH };

static const char *const verdicts[] = {
    [SUMS_RESULT] = "its result text does not match its checksum",
    [SUMS_STATES] = "its states rows do not match their checksum",
    [SUMS_NONE] = "its result has no checksum",
    [SUMS_BOTH] = "its result text and its states rows do not match their checksums",
};

void gp_store_forget_sums(gp_store *s)
{
    if (s->sums) {
        free(s->sums->v);
        free(s->sums);
        s->sums = NULL;
    }
}

static verified *slot(struct gp_store_sums *c, long long id)
{
    size_t i = (size_t)((uint64_t)id * 0x9e3779b97f4a7c15u) & (c->cap - 1);
    while (c->v[i].id && c->v[i].id != id)
        i = (i + 1) & (c->cap - 1);
    return &c->v[i];
}

static int remember(gp_store *s, long long id, int verdict)
{
    struct gp_store_sums *c = s->sums;
    if (!c && !(c = s->sums = calloc(1, sizeof *c)))
        return -1;
    if (2 * (c->n + 1) > c->cap) {
        struct gp_store_sums bigger = {calloc(c->cap ? 2 * c->cap : 64, sizeof(verified)), 0,
                                       c->cap ? 2 * c->cap : 64};
        if (!bigger.v)
            return -1;
        for (size_t i = 0; i < c->cap; i++)
            if (c->v[i].id) {
                *slot(&bigger, c->v[i].id) = c->v[i];
                bigger.n++;
            }
        free(c->v);
        *c = bigger;
    }
    verified *v = slot(c, id);
    c->n += v->id == 0;
    *v = (verified){id, verdict};
    return 0;
}

/* Job's verdict (SUMS_*), from the cache or its rows; -1 on error. */
static int verdict_of(gp_store *s, long long job)
{
    if (s->sums && s->sums->cap) {
        verified *v = slot(s->sums, job);
        if (v->id == job)
            return v->verdict;
    }
    char r[65], t[65], stored[2][65];
    int rc = job_sums(s, job, r, t, stored);
    if (rc < 0)
        return -1;
    int verdict = SUMS_INTACT;
    if (rc == 0) {
        int rbad = strcmp(r, stored[0]) != 0, tbad = strcmp(t, stored[1]) != 0;
        verdict = !*stored[0] || !*stored[1] ? SUMS_NONE
                  : rbad && tbad             ? SUMS_BOTH
                  : rbad                     ? SUMS_RESULT
                  : tbad                     ? SUMS_STATES
                                             : SUMS_INTACT;
    }
    if (remember(s, job, verdict) != 0)
        return seterr(s, "%s: out of memory", s->path);
    return verdict;
}

/* SQL gp_intact(job): 1 when job's stored result matches its sums (or it
 * is no done job: the caller's query decides what it reads), else 0. */
static void sql_intact(sqlite3_context *ctx, int argc, sqlite3_value **argv)
{
    (void)argc;
    gp_store *s = sqlite3_user_data(ctx);
    int v = verdict_of(s, sqlite3_value_int64(argv[0]));
    if (v < 0)
        sqlite3_result_error(ctx, s->err, -1);
    else
        sqlite3_result_int(ctx, v == SUMS_INTACT);
}

int gp_store_sums_register(gp_store *s)
{
    return sqlite3_create_function(s->db, "gp_intact", 1, SQLITE_UTF8, s, sql_intact, NULL, NULL) == SQLITE_OK
               ? 0
               : dberr(s, "register gp_intact");
}

int gp_store_each_damaged(gp_store *s, long long campaign, long long job,
                          int (*fn)(long long job, const char *why, void *), void *arg)
{
    sqlite3_stmt *st = prep(s, "SELECT j.id FROM jobs j JOIN points p ON p.id = j.point"
                               " WHERE j.state = 'done' AND (?1 = 0 OR j.campaign = ?1) AND (?2 = 0 OR j.id = ?2)"
                               " AND (?2 <> 0 OR " GP_STORE_POINT_IN ") ORDER BY j.id");
    if (!st)
        return -1;
    sqlite3_bind_int64(st, 1, campaign);
    sqlite3_bind_int64(st, 2, job);
    int rc, stop = 0, n = 0;
    while (!stop && (rc = sqlite3_step(st)) == SQLITE_ROW) {
        long long id = sqlite3_column_int64(st, 0);
        int v = verdict_of(s, id);
        if (v < 0) {
            sqlite3_finalize(st);
            return -1;
        }
        if (v != SUMS_INTACT) {
            n++;
            stop = fn ? fn(id, verdicts[v], arg) : 0;
        }
    }
    rc = walk_end(s, st, rc, stop, "verify results");
    return rc < 0 ? -1 : n;
}
