/* report/stats.c: aggregation over seeds (see report/stats.h).  The store delivers states
 * ordered by point, state index, label and seed, so a group is a run of
 * consecutive rows and the sums are formed in seed order: the numbers do not
 * depend on the order in which jobs happened to finish. */
#include "stats.h"

#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <stdio.h>

const char *const gp_stats_quantity[GP_Q_COUNT] = {"phi", "z", "z_all", "rattler_fraction",
                                                   "f_slide", "pressure_measured"};

void gp_stats_mean_sd(const double *v, size_t n, double *mean, double *sd)
{
    *mean = n ? gsl_stats_mean(v, 1, n) : NAN;
    *sd = n >= 2 ? gsl_stats_sd(v, 1, n) : NAN;
}

double gp_stats_se(const gp_stats_group *g, int q)
{
    return g->n >= 2 ? g->sd[q] / sqrt((double)g->n) : NAN;
}

/* Whether axis a has two different values among the points (absent and a
 * value differ: a protocol's own parameter next to another protocol). */
static int axis_varies(const gp_stats *st, int a)
{
    for (size_t i = 1; i < st->n_points; i++) {
        const gp_axis_values *u = &st->points[0].row.v, *v = &st->points[i].row.v;
        if (gp_axes[a].kind == GP_AXIS_TEXT ? strcmp(u->text[a] ? u->text[a] : "", v->text[a] ? v->text[a] : "") != 0
                                            : !(u->num[a] == v->num[a] || (isnan(u->num[a]) && isnan(v->num[a]))))
            return 1;
    }
    return 0;
}

void gp_stats_shown_axes(const gp_stats *st, int shown[GP_N_AXES])
{
    for (int a = 0; a < GP_N_AXES; a++) {
        shown[a] = gp_axes[a].table_group == 0 || axis_varies(st, a);
        for (int b = 0; !shown[a] && b < GP_N_AXES; b++)
            shown[a] = gp_axes[b].table_group == gp_axes[a].table_group && st->axis_set[b];
    }
    shown[GP_AXIS_N_PARTICLES] = axis_varies(st, GP_AXIS_N_PARTICLES);
}

/* qsort has no context argument: the points being ordered. */
static const gp_stats *ordering;

static int by_values(const void *pa, const void *pb)
{
    const gp_point_row *x = &ordering->points[*(const size_t *)pa].row;
    const gp_point_row *y = &ordering->points[*(const size_t *)pb].row;
    if (x->campaign != y->campaign)
        return x->campaign < y->campaign ? -1 : 1;
    int order[GP_N_AXES];
    gp_axes_by_column(order);
    for (int k = 0; k < GP_N_AXES; k++) {
        int a = order[k], c;
        if (gp_axes[a].kind == GP_AXIS_TEXT) {
            c = strcmp(x->v.text[a] ? x->v.text[a] : "", y->v.text[a] ? y->v.text[a] : "");
        } else {
            double u = x->v.num[a], v = y->v.num[a];
            c = isnan(u) || isnan(v) ? !isnan(u) - !isnan(v) : (u > v) - (u < v);
        }
        if (c)
            return c;
    }
    return (x->id > y->id) - (x->id < y->id);
}

/* st->order and st->group_start of the loaded points and groups. */
static int index_points(gp_stats *st)
{
    st->order = malloc((st->n_points + 1) * sizeof *st->order);
    st->group_start = calloc(st->n_points + 2, sizeof *st->group_start);
    if (!st->order || !st->group_start)
        return -1;
    for (size_t i = 0; i < st->n_points; i++)
        st->order[i] = i;
    ordering = st;
    qsort(st->order, st->n_points, sizeof *st->order, by_values);
    ordering = NULL;
    for (size_t g = 0; g < st->n_groups; g++) /* groups are ordered by point */
        st->group_start[st->groups[g].point + 1] = g + 1;
    for (size_t i = 0; i < st->n_points; i++)
        if (st->group_start[i + 1] < st->group_start[i])
            st->group_start[i + 1] = st->group_start[i];
    return 0;
}

typedef struct {
    gp_stats *st;
    size_t cap_points, cap_groups;
    /* the group being collected */
    long long cur_point;
    char *cur_label;
    int cur_idx;
    double *vals[GP_Q_COUNT];
    size_t nvals, cap_vals;
    int failed;
} loader;

static int add_point(const gp_point_row *r, void *arg)
{
    loader *L = arg;
    gp_stats *st = L->st;
    if (st->n_points == L->cap_points) {
        L->cap_points = L->cap_points ? 2 * L->cap_points : 64;
        gp_stats_point *bigger = realloc(st->points, L->cap_points * sizeof *bigger);
        if (!bigger)
            return L->failed = 1;
        st->points = bigger;
    }
    gp_stats_point *p = &st->points[st->n_points++];
    p->row = *r;
    snprintf(p->campaign_name, sizeof p->campaign_name, "%s", r->campaign_name);
    for (int a = 0; a < GP_N_AXES; a++)
        snprintf(p->text[a], sizeof p->text[a], "%s", r->v.text[a] ? r->v.text[a] : "");
    return 0;
}

const gp_stats_point *gp_stats_find_point(const gp_stats *st, long long id)
{
    size_t lo = 0, hi = st->n_points;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (st->points[mid].row.id < id)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < st->n_points && st->points[lo].row.id == id ? &st->points[lo] : NULL;
}

static int close_group(loader *L)
{
    if (L->nvals == 0)
        return 0;
    gp_stats *st = L->st;
    if (st->n_groups == L->cap_groups) {
        L->cap_groups = L->cap_groups ? 2 * L->cap_groups : 64;
        gp_stats_group *bigger = realloc(st->groups, L->cap_groups * sizeof *bigger);
        if (!bigger)
            return L->failed = 1;
        st->groups = bigger;
    }
    const gp_stats_point *p = gp_stats_find_point(st, L->cur_point);
    if (!p)
        return L->failed = 1;
    gp_stats_group *g = &st->groups[st->n_groups++];
    g->point = (size_t)(p - st->points);
    g->label = L->cur_label;
    L->cur_label = NULL;
    g->idx = L->cur_idx;
    g->n = (int)L->nvals;
    for (int q = 0; q < GP_Q_COUNT; q++)
        gp_stats_mean_sd(L->vals[q], L->nvals, &g->mean[q], &g->sd[q]);
    L->nvals = 0;
    return 0;
}

static int add_state(const gp_result_row *r, void *arg)
{
    loader *L = arg;
    if (L->nvals && (r->point != L->cur_point || strcmp(r->st.label, L->cur_label) != 0 ||
                     r->st.idx != L->cur_idx))
        if (close_group(L))
            return 1;
    if (L->nvals == 0) {
        L->cur_point = r->point;
        L->cur_idx = r->st.idx;
        free(L->cur_label);
        L->cur_label = strdup(r->st.label);
        if (!L->cur_label)
            return L->failed = 1;
    }
    if (L->nvals == L->cap_vals) {
        L->cap_vals = L->cap_vals ? 2 * L->cap_vals : 16;
        for (int q = 0; q < GP_Q_COUNT; q++) {
            double *bigger = realloc(L->vals[q], L->cap_vals * sizeof *bigger);
            if (!bigger)
                return L->failed = 1;
            L->vals[q] = bigger;
        }
    }
    const double v[GP_Q_COUNT] = {r->st.phi, r->st.z, r->st.z_all, r->st.rattler_fraction,
                                  r->st.f_slide, r->st.pressure_measured};
    for (int q = 0; q < GP_Q_COUNT; q++)
        L->vals[q][L->nvals] = v[q];
    L->nvals++;
    return 0;
}

int gp_stats_load(gp_store *s, long long campaign, gp_stats *out)
{
    memset(out, 0, sizeof *out);
    loader L = {.st = out};
    int rc = gp_store_each_point(s, campaign, add_point, &L);
    /* The rows' strings belonged to SQLite; point them at our copies, now that
     * the array no longer moves. */
    for (size_t i = 0; i < out->n_points; i++) {
        gp_stats_point *p = &out->points[i];
        p->row.campaign_name = p->campaign_name;
        for (int a = 0; a < GP_N_AXES; a++) {
            if (p->row.v.text[a])
                p->row.v.text[a] = p->text[a];
            out->axis_set[a] |= gp_axis_values_has(&p->row.v, a);
        }
    }
    if (rc == 0)
        rc = gp_store_each_state(s, campaign, add_state, &L);
    if (rc == 0)
        rc = close_group(&L);
    if (rc == 0 && !L.failed)
        rc = index_points(out);
    free(L.cur_label);
    for (int q = 0; q < GP_Q_COUNT; q++)
        free(L.vals[q]);
    if (rc != 0 || L.failed) {
        gp_stats_free(out);
        return -1;
    }
    return 0;
}

void gp_stats_free(gp_stats *st)
{
    for (size_t i = 0; i < st->n_groups; i++)
        free(st->groups[i].label);
    free(st->groups);
    free(st->points);
    free(st->order);
    free(st->group_start);
    memset(st, 0, sizeof *st);
}

int gp_stats_check_revisions(const gp_stats *st, int allow_mixed, char *err, size_t errlen)
{
    size_t mixed = 0, shown = 0, used = 0;
    char list[512] = "";
    for (size_t i = 0; i < st->n_points; i++) {
        const gp_point_row *r = &st->points[i].row;
        if (r->n_revisions <= 1)
            continue;
        if (mixed++ < 3 && used < sizeof list) {
            char f[32] = "-", p[32] = "-";
            if (!isnan(r->v.num[GP_AXIS_FRICTION]))
                snprintf(f, sizeof f, "%g", r->v.num[GP_AXIS_FRICTION]);
            if (!isnan(r->v.num[GP_AXIS_PRESSURE]))
                snprintf(p, sizeof p, "%g", r->v.num[GP_AXIS_PRESSURE]);
            int k = snprintf(list + used, sizeof list - used,
                             "%spoint %lld (campaign %s, method %s, friction %s, pressure %s: %d revisions)",
                             shown++ ? "; " : "", r->id, r->campaign_name,
                             r->v.text[GP_AXIS_METHOD] ? r->v.text[GP_AXIS_METHOD] : "", f, p, r->n_revisions);
            used += k > 0 ? (size_t)k : 0;
        }
    }
    if (mixed == 0 || allow_mixed)
        return 0;
    snprintf(err, errlen, "%zu point%s average%s seeds made by different solver revisions: %s%s"
             " (granpack retry --stale reruns the old ones; --allow-mixed aggregates them anyway)",
             mixed, mixed == 1 ? "" : "s", mixed == 1 ? "s" : "", list, mixed > shown ? "; ..." : "");
    return -1;
}
