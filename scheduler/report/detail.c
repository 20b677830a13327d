/* report/detail.c: per-state details from the stored result JSON (see report/detail.h).
 *
 * The states table keeps the scalars every table needs; the pressure tensor
 * and the histogram live only in jobs.result, the solver's result text as it
 * came.  This module reads that column on its own read-only connection (the
 * store's API has no call for it) and collects, per stats group, one row per
 * seed; the aggregates are formed once every job has been read. */
#include "detail.h"
#include "gp_limits.h"
#include "histo.h"
#include "store.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const gp_detail_component[GP_DETAIL_NCOMP] = {"xx", "yy", "zz", "xy", "xz", "yz"};

/* What is collected for one group before aggregation: one entry per seed. */
typedef struct {
    size_t n, cap;
    double *p_applied;                 /* n */
    double *tensor[GP_DETAIL_NCOMP];   /* n each, so a component is contiguous */
    size_t nh, nbins;
    double *hist;                      /* nh rows of nbins */
    double *edges;                     /* nbins + 1, from the first seed with contacts */
    int bins_differ;
} collector;

typedef struct {
    const gp_stats *st;
    collector *col;     /* st->n_groups */
    size_t *first;      /* per point: its first group; n_points + 1 entries */
    char *err;
    size_t errlen;
} loader;

static int fail(loader *L, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int fail(loader *L, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(L->err, L->errlen, fmt, ap);
    va_end(ap);
    return -1;
}

/* The group of (point index, label, idx), or -1.  A point's groups are
 * ordered by idx, then label. */
static long find_group(const loader *L, size_t point, const char *label, int idx)
{
    size_t lo = L->first[point], hi = L->first[point + 1];
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (L->st->groups[mid].idx < idx)
            lo = mid + 1;
        else
            hi = mid;
    }
    for (size_t g = lo; g < L->first[point + 1] && L->st->groups[g].idx == idx; g++)
        if (strcmp(L->st->groups[g].label, label) == 0)
            return (long)g;
    return -1;
}

static int grow(double **v, size_t cap)
{
    double *bigger = realloc(*v, cap * sizeof *bigger);
    if (!bigger)
        return -1;
    *v = bigger;
    return 0;
}

static int number_array(const cJSON *a, double *out, size_t n)
{
    if (!cJSON_IsArray(a) || (size_t)cJSON_GetArraySize(a) != n)
        return -1;
    size_t i = 0;
    for (const cJSON *x = a->child; x; x = x->next, i++) {
        if (!cJSON_IsNumber(x))
            return -1;
        out[i] = x->valuedouble;
    }
    return 0;
}

/* Adds this seed's histogram unless it is empty (all zeros). */
static int add_histogram(collector *c, const cJSON *h)
{
    const cJSON *edges = cJSON_GetObjectItemCaseSensitive(h, "bin_edges");
    const cJSON *prob = cJSON_GetObjectItemCaseSensitive(h, "probability");
    size_t nb = cJSON_IsArray(prob) ? (size_t)cJSON_GetArraySize(prob) : 0;
    if (nb == 0 || !cJSON_IsArray(edges) || (size_t)cJSON_GetArraySize(edges) != nb + 1)
        return -1;
    double *row = malloc((2 * nb + 1) * sizeof *row), *e = row + nb, sum = 0;
    if (!row || number_array(prob, row, nb) != 0 || number_array(edges, e, nb + 1) != 0) {
        free(row);
        return -1;
    }
    for (size_t b = 0; b < nb; b++)
        sum += row[b];
    int rc = 0;
    if (sum > 0 && c->nh == 0) {
        c->nbins = nb;
        c->edges = malloc((nb + 1) * sizeof *c->edges);
        rc = c->edges ? 0 : -1;
        if (c->edges)
            memcpy(c->edges, e, (nb + 1) * sizeof *e);
    } else if (sum > 0 && (nb != c->nbins || memcmp(e, c->edges, (nb + 1) * sizeof *e) != 0)) {
        c->bins_differ = 1;
        sum = 0;
    }
    if (rc == 0 && sum > 0 && (rc = grow(&c->hist, (c->nh + 1) * nb)) == 0)
        memcpy(c->hist + c->nh++ * nb, row, nb * sizeof *row);
    free(row);
    return rc;
}

static int add_state(loader *L, collector *c, const cJSON *s, long long job, size_t i)
{
    if (c->n == c->cap) {
        c->cap = c->cap ? 2 * c->cap : 8;
        int bad = grow(&c->p_applied, c->cap);
        for (int k = 0; k < GP_DETAIL_NCOMP; k++)
            bad |= grow(&c->tensor[k], c->cap);
        if (bad)
            return fail(L, "out of memory");
    }
    const cJSON *pa = cJSON_GetObjectItemCaseSensitive(s, "pressure_applied");
    double t[GP_DETAIL_NCOMP];
    if (number_array(cJSON_GetObjectItemCaseSensitive(s, "pressure_tensor"), t, GP_DETAIL_NCOMP) != 0)
        return fail(L, "job %lld: result: $.states[%zu].pressure_tensor: expected 6 numbers", job, i);
    if (add_histogram(c, cJSON_GetObjectItemCaseSensitive(s, "force_ratio_histogram")) != 0)
        return fail(L, "job %lld: result: $.states[%zu].force_ratio_histogram: expected bin_edges and "
                    "probability (one more edge than probabilities)", job, i);
    c->p_applied[c->n] = cJSON_IsNumber(pa) ? pa->valuedouble : NAN;
    for (int k = 0; k < GP_DETAIL_NCOMP; k++)
        c->tensor[k][c->n] = t[k];
    c->n++;
    return 0;
}

static int add_result(loader *L, long long point_id, long long job, const char *text)
{
    const gp_stats_point *p = gp_stats_find_point(L->st, point_id);
    /* What granpack run stores is within the result limits; a database of an
     * older granpack may hold more (a 300 MB result was stored): refused
     * before cJSON allocates for it. */
    if (text && (strlen(text) > GP_LIMIT_RESULT_BYTES || gp_util_json_values(text) > GP_LIMIT_RESULT_VALUES))
        return fail(L, "job %lld: stored result larger than the limits (%ld bytes, %ld values)", job,
                    (long)GP_LIMIT_RESULT_BYTES, (long)GP_LIMIT_RESULT_VALUES);
    cJSON *root = text ? cJSON_Parse(text) : NULL;
    const cJSON *states = cJSON_GetObjectItemCaseSensitive(root, "states");
    int rc = 0;
    if (!p || !cJSON_IsArray(states))
        rc = fail(L, "job %lld: stored result has no states array", job);
    size_t i = 0;
    for (const cJSON *s = rc ? NULL : states->child; s && rc == 0; s = s->next, i++) {
        const cJSON *label = cJSON_GetObjectItemCaseSensitive(s, "label");
        const cJSON *index = cJSON_GetObjectItemCaseSensitive(s, "index");
        long g = cJSON_IsString(label) && cJSON_IsNumber(index)
                     ? find_group(L, (size_t)(p - L->st->points), label->valuestring, index->valueint)
                     : -1;
        if (g < 0)
            rc = fail(L, "job %lld: result: $.states[%zu]: not among the stored states", job, i);
        else
            rc = add_state(L, &L->col[g], s, job, i);
    }
    cJSON_Delete(root);
    return rc;
}

static int visit_result(long long point, long long job, const char *result, void *arg)
{
    return add_result(arg, point, job, result) != 0;
}

static int read_results(loader *L, const char *db_path, long long campaign)
{
    gp_store *s;
    char why[512];
    if (gp_store_open(db_path, GP_STORE_READONLY, &s, why, sizeof why) != 0)
        return fail(L, "%s", why);
    int rc = gp_store_each_done_result(s, campaign, visit_result, L);
    if (rc < 0)
        fail(L, "%s", gp_store_errmsg(s));
    gp_store_close(s);
    return rc ? -1 : 0;
}

/* The aggregate of one group from its collector. */
static int aggregate(const collector *c, gp_detail *d)
{
    double sd;
    d->n = (int)c->n;
    gp_stats_mean_sd(c->p_applied, c->n, &d->p_applied, &sd);
    for (int k = 0; k < GP_DETAIL_NCOMP; k++)
        gp_stats_mean_sd(c->tensor[k], c->n, &d->tensor_mean[k], &d->tensor_sd[k]);
    if (c->nh == 0 || c->bins_differ)
        return 0;
    size_t nb = c->nbins;
    double *v = malloc(5 * nb * sizeof *v);
    if (!v)
        return -1;
    d->lo = v, d->hi = v + nb, d->centre = v + 2 * nb, d->mean = v + 3 * nb, d->sd = v + 4 * nb;
    for (size_t b = 0; b < nb; b++) {
        d->lo[b] = c->edges[b];
        d->hi[b] = c->edges[b + 1];
        d->centre[b] = 0.5 * (c->edges[b] + c->edges[b + 1]);
    }
    if (gp_histo_aggregate(c->hist, c->nh, nb, d->mean, d->sd, NULL) != GP_HISTO_OK) {
        free(v);
        d->lo = d->hi = d->centre = d->mean = d->sd = NULL;
        return 0; /* a seed's histogram is not normalised: no aggregate */
    }
    d->nbins = nb;
    d->hist_seeds = (int)c->nh;
    return 0;
}

static void collector_free(collector *c)
{
    free(c->p_applied);
    for (int k = 0; k < GP_DETAIL_NCOMP; k++)
        free(c->tensor[k]);
    free(c->hist);
    free(c->edges);
}

int gp_detail_load(const char *db_path, long long campaign, const gp_stats *st, gp_detail **out,
                   char *err, size_t errlen)
{
    loader L = {st, calloc(st->n_groups + 1, sizeof *L.col),
                calloc(st->n_points + 1, sizeof *L.first), err, errlen};
    gp_detail *d = calloc(st->n_groups + 1, sizeof *d);
    int rc = L.col && L.first && d ? 0 : fail(&L, "out of memory");
    for (size_t i = 0, g = 0; rc == 0 && i <= st->n_points; i++) {
        L.first[i] = g;
        while (g < st->n_groups && st->groups[g].point == i)
            g++;
    }
    if (rc == 0)
        rc = read_results(&L, db_path, campaign);
    for (size_t g = 0; rc == 0 && g < st->n_groups; g++)
        if (aggregate(&L.col[g], &d[g]) != 0)
            rc = fail(&L, "out of memory");
    for (size_t g = 0; L.col && g < st->n_groups; g++)
        collector_free(&L.col[g]);
    free(L.col);
    free(L.first);
    if (rc != 0) {
        gp_detail_free(d, d ? st->n_groups : 0);
        d = NULL;
    }
    *out = d;
    return rc;
}

void gp_detail_free(gp_detail *d, size_t n)
{
    for (size_t i = 0; d && i < n; i++)
        free(d[i].lo);
    free(d);
}
