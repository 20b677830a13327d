/* report/report_figs.c: the figures of the paper that a campaign's results allow
 * (see report.h): which entries each figure draws, at which x and y, and
 * the CSV columns that hold those numbers.  The fit tables of method III are
 * written here too.  Adding a figure is one kind, one selection and one
 * call in gp_report_write. */
#include "report.h"
#include "csv.h"
#include "plot.h"
#include "coarse_plot.h"
#include "store.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LABEL_FRICTION "sliding friction coefficient μ (dimensionless)"
#define LABEL_MEASURED_PRESSURE "measured pressure P (k_n/d)"
#define LABEL_ALPHA "KWW α (compression cycles)"
#define LABEL_BETA "KWW β (dimensionless)"
#define LABEL_COMPONENT "component ab of the pressure tensor"
/* the deviation from the applied tensor: 1e-5..1e-3 of P_a is what differs
 * between stress modes, invisible next to the diagonal's 1 */
#define LABEL_STRESS_DEVIATION "(P_{ab} - δ_{ab} P_a) / P_a (dimensionless)"

/* Method III states drawn on φ(P_a) besides the last cycle: the paper's
 * Figure 3(b) shows N_cycle = 1, 10, 100 and 1000. */
static const int shown_cycles[] = {1, 10, 100, 1000};

static int is_method(const gp_report *r, size_t p, const char *m)
{
    return strcmp(r->st->points[p].text[GP_AXIS_METHOD], m) == 0;
}

/* Methods I-IV end at an applied pressure; V at a volume. */
static int pressure_controlled(const gp_report *r, size_t p)
{
    return !is_method(r, p, "V");
}

static gp_report_entry entry(const gp_report *r, size_t p, long g)
{
    gp_report_entry e = {.point = p, .group = g, .comp = -1, .x = NAN, .xerr = NAN, .y = NAN, .yerr = NAN,
                         .xlo = NAN, .xhi = NAN};
    if (g >= 0 && is_method(r, p, "III"))
        e.n_cycle = gp_report_cycle_of(r->st->groups[g].label);
    return e;
}

static const gp_stats_group *group(const gp_report *r, const gp_report_entry *e)
{
    return &r->st->groups[e->group];
}

/* ---- CSV value columns ----------------------------------------------- */

/* "<q>_mean", "<q>_std", "<q>_sem" (header) or their values, as export
 * writes them: the mean, the SD over seeds, the standard error SD/sqrt(n). */
static void quantity(gp_csv *o, const gp_report *r, const gp_report_entry *e, int q)
{
    static const char *const tail[] = {"mean", "std", "sem"};
    char c[64];
    for (int k = 0; !e && k < 3; k++) {
        snprintf(c, sizeof c, "%s_%s", gp_stats_quantity[q], tail[k]);
        gp_csv_field(o, 0, c);
    }
    if (!e)
        return;
    gp_csv_num(o, group(r, e)->mean[q]);
    gp_csv_num(o, group(r, e)->sd[q]);
    gp_csv_num(o, gp_stats_se(group(r, e), q));
}

static void cols_phi(const gp_report *r, const gp_report_entry *e, void *o)
{
    quantity(o, r, e, GP_Q_PHI);
}

static void cols_z(const gp_report *r, const gp_report_entry *e, void *o)
{
    quantity(o, r, e, GP_Q_Z);
}

/* f_slide's bar: the standard error of the mean, cut at 0 (f_slide >= 0). */
static void cols_fslide(const gp_report *r, const gp_report_entry *e, void *o)
{
    quantity(o, r, e, GP_Q_FSLIDE);
    quantity(o, r, e, GP_Q_PHI);
    if (!e) { /* f_slide_sem is quantity()'s */
        gp_csv_field(o, 0, "f_slide_bar_lo");
        gp_csv_field(o, 0, "f_slide_bar_hi");
        return;
    }
    gp_csv_num(o, e->xlo);
    gp_csv_num(o, e->xhi);
}

static void cols_path(const gp_report *r, const gp_report_entry *e, void *o)
{
    quantity(o, r, e, GP_Q_PRESSURE);
    quantity(o, r, e, GP_Q_PHI);
}

static const char *fit_status(const gp_fit_result *f)
{
    return f->converged ? "fitted" : "not fitted";
}

/* N_cycle, phi, and the fitted law at N_cycle. */
static void cols_cycles(const gp_report *r, const gp_report_entry *e, gp_csv *o, gp_fit_model m)
{
    const char *tag = m == GP_FIT_KWW ? "kww" : "log";
    char c[64];
    if (!e) {
        gp_csv_field(o, 0, "n_cycle");
        quantity(o, r, e, GP_Q_PHI);
        snprintf(c, sizeof c, "%s_status", tag);
        gp_csv_field(o, 0, c);
        snprintf(c, sizeof c, "%s_phi", tag);
        gp_csv_field(o, 0, c);
        return;
    }
    const gp_fit_result *f = &r->fits[e->point][m];
    gp_csv_int(o, e->n_cycle, 1);
    quantity(o, r, e, GP_Q_PHI);
    gp_csv_field(o, 0, fit_status(f));
    gp_csv_num(o, gp_fit_eval(f, e->n_cycle));
}

static void cols_cycles_kww(const gp_report *r, const gp_report_entry *e, void *o)
{
    cols_cycles(r, e, o, GP_FIT_KWW);
}

static void cols_cycles_log(const gp_report *r, const gp_report_entry *e, void *o)
{
    cols_cycles(r, e, o, GP_FIT_LOG);
}

/* One KWW parameter: status, value, standard error (empty when not fitted). */
static void cols_kww_param(const gp_report *r, const gp_report_entry *e, gp_csv *o, int k)
{
    char c[64];
    if (!e) {
        gp_csv_field(o, 0, "kww_status");
        gp_csv_field(o, 0, gp_fit_param_name(GP_FIT_KWW, k));
        snprintf(c, sizeof c, "%s_err", gp_fit_param_name(GP_FIT_KWW, k));
        gp_csv_field(o, 0, c);
        return;
    }
    const gp_fit_result *f = &r->fits[e->point][GP_FIT_KWW];
    gp_csv_field(o, 0, fit_status(f));
    gp_csv_num(o, f->params[k]);
    gp_csv_num(o, f->errors[k]);
}

static void cols_alpha(const gp_report *r, const gp_report_entry *e, void *o)
{
    cols_kww_param(r, e, o, GP_KWW_ALPHA);
}

static void cols_beta(const gp_report *r, const gp_report_entry *e, void *o)
{
    cols_kww_param(r, e, o, GP_KWW_BETA);
}

static void cols_stress(const gp_report *r, const gp_report_entry *e, void *o)
{
    if (!e) {
        static const char *const h[] = {"component", "p_ab_mean", "p_ab_std", "p_applied", "deviation_mean",
                                        "deviation_std", NULL};
        for (size_t i = 0; h[i]; i++)
            gp_csv_field(o, 0, h[i]);
        return;
    }
    const gp_detail *d = &r->det[e->group];
    gp_csv_field(o, 0, gp_detail_component[e->comp]);
    gp_csv_num(o, d->tensor_mean[e->comp]);
    gp_csv_num(o, d->tensor_sd[e->comp]);
    gp_csv_num(o, d->p_applied);
    gp_csv_num(o, e->y);
    gp_csv_num(o, e->yerr);
}

/* ---- the kinds --------------------------------------------------------- */

#define ALL_BUT(d) (GP_DIM_ALL & ~(unsigned long long)(d))

static const char *const components[] = {"xx", "yy", "zz", "xy", "xz", "yz"};

#define PRESSURE_AXIS .xlabel = GP_PLOT_LABEL_PRESSURE, .logx = 1
#define BUT_PRESSURE ALL_BUT(GP_DIM(GP_DIM_PRESSURE))

static const gp_report_kind K_PHI_P = {.stem = "phi_pressure", .what = "φ(P_a); bars: one SD over seeds", PRESSURE_AXIS, .dodge = 1,
                                       .ylabel = GP_PLOT_LABEL_PHI, .series_dims = BUT_PRESSURE,
                                       .fit_model = -1, .columns = cols_phi};
static const gp_report_kind K_Z_P = {.stem = "z_pressure", .what = "Z(P_a); bars: one SD over seeds", PRESSURE_AXIS, .dodge = 1,
                                     .ylabel = GP_PLOT_LABEL_Z, .series_dims = BUT_PRESSURE, .fit_model = -1,
                                     .columns = cols_z};
static const gp_report_kind K_PHI_MU = {.stem = "phi_friction", .what = "φ(μ); bars: one SD over seeds", .dodge = 1, .xlabel = LABEL_FRICTION,
                                        .ylabel = GP_PLOT_LABEL_PHI,
                                        .series_dims = ALL_BUT(GP_DIM(GP_DIM_FRICTION)), .fit_model = -1,
                                        .columns = cols_phi};
static const gp_report_kind K_PHI_FS = {.stem = "phi_fslide", .what = "φ(f_{slide}); bars: one SD of φ, the standard error of f_{slide}", .xlabel = GP_PLOT_LABEL_FSLIDE,
                                        .ylabel = GP_PLOT_LABEL_PHI, .series_dims = BUT_PRESSURE,
                                        .fit_model = -1, .columns = cols_fslide};
static const gp_report_kind K_PATH = {.stem = "path_pressure", .what = "φ along the pressure path (methods IV, V)",
                                      .bars = "error bars: one SD over seeds of φ and of the measured pressure",
                                      .xlabel = LABEL_MEASURED_PRESSURE, .logx = 1, .ylabel = GP_PLOT_LABEL_PHI,
                                      .series_dims = ALL_BUT(GP_DIM(GP_DIM_NCYCLE)), .fit_model = -1,
                                      .lines = 1, .columns = cols_path};
static const gp_report_kind K_CYC_KWW = {.stem = "phi_cycles_kww", .what = "φ(N_{cycle}), method III, KWW fits", .bars = "error bars: one SD over seeds",
                                         .xlabel = GP_PLOT_LABEL_NCYCLE, .logx = GP_REPORT_LOG_WIDE,
                                         .ylabel = GP_PLOT_LABEL_PHI,
                                         .series_dims = ALL_BUT(GP_DIM(GP_DIM_NCYCLE)),
                                         .fit_model = GP_FIT_KWW, .legend_dims = GP_DIM(GP_DIM_PRESSURE),
                                         .columns = cols_cycles_kww};
static const gp_report_kind K_CYC_LOG = {.stem = "phi_cycles_log",
                                         .what = "φ(N_{cycle}), method III, logarithmic fits (Knight 1995)",
                                         .bars = "error bars: one SD over seeds",
                                         /* the law is logarithmic in N: on a log axis it differs
                                          * at sight from the KWW figure of the same points */
                                         .xlabel = GP_PLOT_LABEL_NCYCLE, .logx = 1,
                                         .ylabel = GP_PLOT_LABEL_PHI,
                                         .series_dims = ALL_BUT(GP_DIM(GP_DIM_NCYCLE)),
                                         .fit_model = GP_FIT_LOG, .legend_dims = GP_DIM(GP_DIM_PRESSURE),
                                         .columns = cols_cycles_log};
static const gp_report_kind K_ALPHA = {.stem = "kww_alpha_pressure", .what = "KWW α(P_a), method III",
                                       .bars = "error bars: the fit's standard error of α",
                                       PRESSURE_AXIS, .ylabel = LABEL_ALPHA,
                                       .series_dims = BUT_PRESSURE, .fit_model = -1, .columns = cols_alpha};
static const gp_report_kind K_BETA = {.stem = "kww_beta_pressure", .what = "KWW β(P_a), method III",
                                      .bars = "error bars: the fit's standard error of β",
                                      PRESSURE_AXIS, .ylabel = LABEL_BETA, .series_dims = BUT_PRESSURE,
                                      .fit_model = -1, .columns = cols_beta};
static const gp_report_kind K_FORCE = {.stem = "force_ratio", .what = "density of F_s/(μ F_n) at the end states",
                                       .bars = "error bars: one SD over the seeds' histograms",
                                       .xlabel = GP_PLOT_LABEL_FORCE_RATIO, .ylabel = GP_PLOT_LABEL_FORCE_PROB,
                                       .figure_dims = ALL_BUT(GP_DIM(GP_DIM_PRESSURE) | GP_DIM(GP_DIM_NCYCLE)),
                                       .series_dims = GP_DIM_ALL, .fit_model = -1,
                                       .legend_dims = GP_DIM(GP_DIM_PRESSURE)};
static const gp_report_kind K_STRESS = {.stem = "stress", .what = "pressure tensor of the end states",
                                        .bars = "error bars: one SD over seeds",
                                        .xlabel = LABEL_COMPONENT, .ylabel = LABEL_STRESS_DEVIATION,
                                        .figure_dims = ALL_BUT(GP_DIM(GP_DIM_STRESS) | GP_DIM(GP_DIM_PRESSURE) |
                                                               GP_DIM(GP_DIM_NCYCLE)),
                                        .series_dims = GP_DIM(GP_DIM_STRESS) | GP_DIM(GP_DIM_PRESSURE),
                                        .legend_dims = GP_DIM(GP_DIM_STRESS) | GP_DIM(GP_DIM_PRESSURE),
                                        .fit_model = -1, .xtics = components, .n_xtics = GP_DETAIL_NCOMP,
                                        .columns = cols_stress};

/* ---- selections -------------------------------------------------------- */

typedef struct {
    gp_report_entry *e;
    size_t n, cap;
} entries;

static int push(entries *v, gp_report_entry e)
{
    if (v->n == v->cap) {
        size_t cap = v->cap ? 2 * v->cap : 64;
        gp_report_entry *bigger = realloc(v->e, cap * sizeof *bigger);
        if (!bigger)
            return -1;
        v->e = bigger;
        v->cap = cap;
    }
    v->e[v->n++] = e;
    return 0;
}

/* y (and x when q_x >= 0) from the state's aggregates. */
static gp_report_entry at(const gp_report *r, gp_report_entry e, double x, int q_x, int q_y)
{
    const gp_stats_group *g = group(r, &e);
    e.x = q_x >= 0 ? g->mean[q_x] : x;
    e.xerr = q_x >= 0 ? g->sd[q_x] : NAN;
    if (q_x == GP_Q_FSLIDE) { /* f_slide >= 0: the standard error, its bar cut at 0 */
        e.xerr = g->n > 1 ? g->sd[q_x] / sqrt(g->n) : NAN;
        e.xlo = isfinite(e.xerr) ? fmax(0.0, e.x - e.xerr) : NAN;
        e.xhi = isfinite(e.xerr) ? e.x + e.xerr : NAN;
    }
    e.y = g->mean[q_y];
    e.yerr = g->sd[q_y];
    return e;
}

static int shown_cycle(int k)
{
    for (size_t i = 0; i < sizeof shown_cycles / sizeof shown_cycles[0]; i++)
        if (k == shown_cycles[i])
            return 1;
    return 0;
}

/* The end states of the pressure-controlled points, with y = quantity q at
 * x = P_a; with_cycles adds the method III states of shown_cycles. */
static int versus_pressure(const gp_report *r, entries *v, int q, int with_cycles)
{
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        long end = gp_report_end_state(r, p);
        if (end < 0 || !pressure_controlled(r, p))
            continue;
        double x = r->st->points[p].row.v.num[GP_AXIS_PRESSURE];
        for (size_t g = r->st->group_start[p]; with_cycles && g < r->st->group_start[p + 1]; g++) {
            if ((long)g == end)
                continue;
            gp_report_entry e = entry(r, p, (long)g);
            if (shown_cycle(e.n_cycle) && push(v, at(r, e, x, -1, q)) != 0)
                return -1;
        }
        if (push(v, at(r, entry(r, p, end), x, -1, q)) != 0)
            return -1;
    }
    return 0;
}

/* Like versus_pressure without the extra cycles, x = friction or another
 * quantity. */
static int end_states(const gp_report *r, entries *v, int q_x, int q_y)
{
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        long end = gp_report_end_state(r, p);
        if (end >= 0 && pressure_controlled(r, p) &&
            push(v, at(r, entry(r, p, end), r->st->points[p].row.v.num[GP_AXIS_FRICTION], q_x, q_y)) != 0)
            return -1;
    }
    return 0;
}

/* Every state of the points of methods IV and V. */
static int path_states(const gp_report *r, entries *v)
{
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        for (size_t g = r->st->group_start[p]; g < r->st->group_start[p + 1]; g++)
            if ((is_method(r, p, "IV") || is_method(r, p, "V")) &&
                push(v, at(r, entry(r, p, (long)g), NAN, GP_Q_PRESSURE, GP_Q_PHI)) != 0)
                return -1;
    }
    return 0;
}

static int cycle_states(const gp_report *r, entries *v)
{
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        for (size_t g = r->st->group_start[p]; g < r->st->group_start[p + 1]; g++) {
            gp_report_entry e = entry(r, p, (long)g);
            if (e.n_cycle > 0 && push(v, at(r, e, e.n_cycle, -1, GP_Q_PHI)) != 0)
                return -1;
        }
    }
    return 0;
}

/* One entry per method III point: KWW parameter k against P_a. */
static int kww_params(const gp_report *r, entries *v, int k)
{
    for (size_t i = 0; i < r->st->n_points; i++) {
        size_t p = r->st->order[i];
        if (!is_method(r, p, "III") || gp_report_end_state(r, p) < 0)
            continue;
        gp_report_entry e = entry(r, p, -1);
        const gp_fit_result *f = &r->fits[p][GP_FIT_KWW];
        e.x = r->st->points[p].row.v.num[GP_AXIS_PRESSURE];
        e.y = f->params[k];  /* NaN when not fitted */
        e.yerr = f->errors[k];
        if (push(v, e) != 0)
            return -1;
    }
    return 0;
}

static int histograms(const gp_report *r, entries *v)
{
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        long end = gp_report_end_state(r, p);
        if (end >= 0 && pressure_controlled(r, p) && r->det[end].nbins > 0 &&
            r->st->points[p].row.v.num[GP_AXIS_FRICTION] > 0 && push(v, entry(r, p, end)) != 0)
            return -1;
    }
    return 0;
}

/* Six entries per end state: each component over the applied pressure. */
static int stress_components(const gp_report *r, entries *v)
{
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        long end = gp_report_end_state(r, p);
        double pa = end >= 0 ? r->det[end].p_applied : NAN;
        for (int c = 0; pa > 0 && pressure_controlled(r, p) && c < GP_DETAIL_NCOMP; c++) {
            gp_report_entry e = entry(r, p, end);
            e.comp = c;
            e.x = c + 1;
            e.y = r->det[end].tensor_mean[c] / pa - (c < 3);
            e.yerr = r->det[end].tensor_sd[c] / pa;
            if (push(v, e) != 0)
                return -1;
        }
    }
    return 0;
}

/* ---- fit tables -------------------------------------------------------- */

static int write_fit_table(gp_report *r, gp_fit_model m)
{
    gp_csv o = {0};
    char c[64], path[PATH_MAX];
    gp_csv_point_header(&o, 1, r->st->axis_set);
    gp_csv_field(&o, 0, "cycles_fitted");
    gp_csv_field(&o, 0, "status");
    for (size_t k = 0; gp_fit_param_name(m, k); k++) {
        gp_csv_field(&o, 0, gp_fit_param_name(m, k));
        snprintf(c, sizeof c, "%s_err", gp_fit_param_name(m, k));
        gp_csv_field(&o, 0, c);
    }
    gp_csv_field(&o, 0, "residual_std");
    gp_csv_field(&o, 0, "detail");
    gp_csv_eol(&o);
    size_t rows = 0;
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        if (!is_method(r, p, "III") || gp_report_end_state(r, p) < 0)
            continue;
        const gp_fit_result *f = &r->fits[p][m];
        gp_csv_point_fields(&o, 1, &r->st->points[p].row, r->st->axis_set);
        gp_csv_int(&o, (long long)f->n_points, 1);
        gp_csv_field(&o, 0, fit_status(f));
        for (size_t k = 0; k < f->n_params; k++) {
            gp_csv_num(&o, f->params[k]);  /* NaN, an empty field, when not fitted */
            gp_csv_num(&o, f->errors[k]);
        }
        gp_csv_num(&o, f->residual_std);
        gp_csv_field(&o, 0, f->status);
        gp_csv_eol(&o);
        rows++;
    }
    const char *stem = m == GP_FIT_KWW ? "fit_kww" : "fit_log";
    snprintf(path, sizeof path, "%s/%s.csv", r->dir, stem);
    int rc = rows ? gp_csv_write(&o, path) : 0;
    if (rc != 0) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        r->n_failed++;
    } else if (rows) {
        r->n_tables++;
        printf("  %s.csv  %s fits of φ(N_cycle), one row per method III point\n", stem, gp_fit_model_name(m));
    }
    gp_csv_free(&o);
    return rc;
}

/* ---- the report ---------------------------------------------------------- */

typedef int (*select_fn)(const gp_report *r, entries *v, int a, int b);

static int sel_pressure(const gp_report *r, entries *v, int q, int cyc) { return versus_pressure(r, v, q, cyc); }
static int sel_end(const gp_report *r, entries *v, int qx, int qy) { return end_states(r, v, qx, qy); }
static int sel_path(const gp_report *r, entries *v, int a, int b) { (void)a, (void)b; return path_states(r, v); }
static int sel_cycles(const gp_report *r, entries *v, int a, int b) { (void)a, (void)b; return cycle_states(r, v); }
static int sel_kww(const gp_report *r, entries *v, int k, int b) { (void)b; return kww_params(r, v, k); }
static int sel_histo(const gp_report *r, entries *v, int a, int b) { (void)a, (void)b; return histograms(r, v); }
static int sel_stress(const gp_report *r, entries *v, int a, int b) { (void)a, (void)b; return stress_components(r, v); }

/* The number of distinct x values of the entries. */
static size_t distinct_x(const entries *v)
{
    size_t d = 0;
    for (size_t i = 0; i < v->n; i++) {
        size_t j = 0;
        while (j < i && v->e[j].x != v->e[i].x)
            j++;
        d += j == i;
    }
    return d;
}

/* Whether any entry has a y (a KWW parameter: some fit converged). */
static int any_y(const entries *v)
{
    for (size_t i = 0; i < v->n; i++)
        if (isfinite(v->e[i].y))
            return 1;
    return 0;
}

/* ---- --x: a quantity against any axis ------------------------------------ */

static const char *const y_what[GP_Q_COUNT] = {[GP_Q_PHI] = "φ", [GP_Q_Z] = "Z", [GP_Q_FSLIDE] = "f_{slide}"};
static const char *const y_label[GP_Q_COUNT] = {[GP_Q_PHI] = GP_PLOT_LABEL_PHI, [GP_Q_Z] = GP_PLOT_LABEL_Z,
                                                [GP_Q_FSLIDE] = GP_PLOT_LABEL_FSLIDE};

static void cols_chosen(const gp_report *r, const gp_report_entry *e, void *o)
{
    quantity(o, r, e, r->y_quantity);
}

/* The end state of every point that has a value of the x axis, at that
 * value, with the chosen quantity and bar. */
static int versus_axis(const gp_report *r, entries *v)
{
    for (size_t k = 0; k < r->st->n_points; k++) {
        size_t p = r->st->order[k];
        long end = gp_report_end_state(r, p);
        double x = r->st->points[p].row.v.num[r->x_axis];
        if (end < 0 || isnan(x))
            continue;
        gp_report_entry e = entry(r, p, end);
        const gp_stats_group *g = group(r, &e);
        e.x = x;
        e.y = g->mean[r->y_quantity];
        e.yerr = r->bars_sd ? g->sd[r->y_quantity] : gp_stats_se(g, r->y_quantity);
        if (push(v, e) != 0)
            return -1;
    }
    return 0;
}

/* The x axis's label: the paper's where it has one, else "N (n_particles)". */
static void axis_label(int a, char *out, size_t len)
{
    if (a == GP_AXIS_PRESSURE)
        snprintf(out, len, "%s", GP_PLOT_LABEL_PRESSURE);
    else if (a == GP_AXIS_FRICTION)
        snprintf(out, len, "%s", LABEL_FRICTION);
    else if (a == GP_AXIS_N_PARTICLES)
        snprintf(out, len, "number of particles N");
    else if (strcmp(gp_axes[a].table_head, gp_axes[a].name) != 0)
        snprintf(out, len, "%s (%s)", gp_axes[a].table_head, gp_axes[a].name);
    else
        snprintf(out, len, "%s", gp_axes[a].name);
}

/* ---- finite size: extrapolation to N -> infinity ------------------------- */

/* The value of axis a of point p as text ("" when absent). */
static void axis_text(const gp_report *r, size_t p, int a, char *out, size_t len)
{
    const gp_point_row *row = &r->st->points[p].row;
    if (gp_axes[a].kind == GP_AXIS_TEXT)
        snprintf(out, len, "%s", row->v.text[a] ? row->v.text[a] : "");
    else if (isnan(row->v.num[a]))
        snprintf(out, len, "%s", "");
    else
        snprintf(out, len, "%.17g", row->v.num[a]);
}

/* Whether points p and q have the same values of every axis but N. */
static int same_but_n(const gp_report *r, size_t p, size_t q)
{
    char a[64], b[64];
    for (int k = 0; k < GP_N_AXES; k++) {
        if (k == GP_AXIS_N_PARTICLES)
            continue;
        axis_text(r, p, k, a, sizeof a);
        axis_text(r, q, k, b, sizeof b);
        if (strcmp(a, b) != 0)
            return 0;
    }
    return 1;
}

static double size_line(double x, const void *ctx)
{
    const gp_fit_size *f = ctx;
    return f->y_inf + f->slope * x;
}

/* Legend entry of a series: the axes but N that differ between the series'
 * first points first[0..n), with this one's values ("P_a = 0.001"). */
static void point_title(const gp_report *r, const size_t *first, size_t n, size_t p, int skip, char *out,
                        size_t len)
{
    size_t at = 0;
    char v[64], w[64], lit[80];
    out[0] = '\0';
    for (int a = 0; a < GP_N_AXES && at < len; a++) {
        int varies = 0;
        axis_text(r, first[0], a, v, sizeof v);
        for (size_t i = 1; a != skip && i < n && !varies; i++) {
            axis_text(r, first[i], a, w, sizeof w);
            varies = strcmp(v, w) != 0;
        }
        if (!varies)
            continue;
        const gp_point_row *row = &r->st->points[p].row;
        if (gp_axes[a].kind == GP_AXIS_TEXT)
            gp_plot_literal(row->v.text[a] ? row->v.text[a] : "", lit, sizeof lit);
        else
            snprintf(lit, sizeof lit, "%g", row->v.num[a]);
        at += (size_t)snprintf(out + at, len - at, "%s", at ? ", " : "");
        if (at < len)
            at += (size_t)snprintf(out + at, len - at, gp_axes[a].dim_title, lit);
    }
    if (!*out)
        snprintf(out, len, gp_axes[GP_AXIS_METHOD].dim_title, r->st->points[p].row.v.text[GP_AXIS_METHOD]);
}

static void size_title(const gp_report *r, const size_t *first, size_t n, size_t p, char *out, size_t len)
{
    point_title(r, first, n, p, GP_AXIS_N_PARTICLES, out, len);
}

/* finite_size.csv: one row per series, its point's columns (N empty), the
 * extrapolated value with its uncertainty, the slope, chi2 and dof. */
static void write_size_table(gp_report *r)
{
    gp_csv o = {0};
    char c[64], plain[256], path[PATH_MAX];
    const char *q = gp_stats_quantity[r->y_quantity];
    gp_csv_field(&o, 1, "series");
    gp_csv_point_header(&o, 0, r->st->axis_set);
    gp_csv_field(&o, 0, "sizes");
    gp_csv_field(&o, 0, "n_min");
    gp_csv_field(&o, 0, "n_max");
    snprintf(c, sizeof c, "%s_inf", q);
    gp_csv_field(&o, 0, c);
    snprintf(c, sizeof c, "%s_inf_err", q);
    gp_csv_field(&o, 0, c);
    gp_csv_field(&o, 0, "slope");
    gp_csv_field(&o, 0, "slope_err");
    gp_csv_field(&o, 0, "chi2");
    gp_csv_field(&o, 0, "dof");
    gp_csv_field(&o, 0, "status");
    gp_csv_field(&o, 0, "detail");
    gp_csv_eol(&o);
    for (size_t i = 0; i < r->n_size_fits; i++) {
        const gp_report_size_fit *s = &r->size_fits[i];
        gp_point_row row = r->st->points[s->point].row;
        row.v.num[GP_AXIS_N_PARTICLES] = NAN; /* the series has every N */
        gp_report_plain(s->series, plain, sizeof plain);
        gp_csv_field(&o, 1, plain);
        gp_csv_point_fields(&o, 0, &row, r->st->axis_set);
        gp_csv_int(&o, (long long)s->fit.n_points, 1);
        gp_csv_num(&o, s->n_min);
        gp_csv_num(&o, s->n_max);
        gp_csv_num(&o, s->fit.y_inf);
        gp_csv_num(&o, s->fit.y_inf_err);
        gp_csv_num(&o, s->fit.slope);
        gp_csv_num(&o, s->fit.slope_err);
        gp_csv_num(&o, s->fit.chi2);
        gp_csv_int(&o, s->fit.dof, s->fit.fitted);
        gp_csv_field(&o, 0, s->fit.fitted ? "fitted" : "not fitted"); /* as fit_kww.csv's */
        gp_csv_field(&o, 0, s->fit.status);
        gp_csv_eol(&o);
    }
    snprintf(path, sizeof path, "%s/finite_size.csv", r->dir);
    if (gp_csv_write(&o, path) != 0) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        r->n_failed++;
    } else {
        r->n_tables++;
        printf("  finite_size.csv  %s at N -> infinity, one row per series\n", q);
    }
    gp_csv_free(&o);
}

/* QUANTITY_vs_n_inv_sqrt: each series against N^-1/2 with its weighted
 * line and, at 0, the extrapolated value and its uncertainty. */
static void plot_sizes(gp_report *r, const entries *v, const size_t *cls)
{
    static const char *const what = "against N^{-1/2}; lines: weighted fits (1/SE^2) %s_∞ + a N^{-1/2};"
                                    " at 0: %s_∞ ± its uncertainty; bars: ±1 SE";
    size_t ns = r->n_size_fits, m = 0;
    char stem[128], name[PATH_MAX], title[1024], head[300], fixed[320], ylabel[200], csv_path[PATH_MAX + 8];
    const char *qn = gp_stats_quantity[r->y_quantity], *qw = y_what[r->y_quantity];
    snprintf(stem, sizeof stem, "%s_vs_n_inv_sqrt", qn);
    snprintf(name, sizeof name, "%s/%s", r->dir, stem);
    double *d = malloc((3 * (v->n + ns) + 1) * sizeof *d);
    gp_plot_series *s = calloc(ns + 1, sizeof *s);
    char (*t)[300] = calloc(ns + 1, sizeof *t);
    gp_csv o = {0};
    if (!d || !s || !t) {
        fprintf(stderr, "granpack report: %s: out of memory\n", stem);
        r->n_failed++;
        ns = 0;
    }
    static const char *const cols[] = {"series", "n_particles", "n_inv_sqrt", "mean", "sem", "fit", NULL};
    for (size_t k = 0; cols[k]; k++) {
        char c[64];
        snprintf(c, sizeof c, k >= 3 ? "%s_%s" : "%.0s%s", qn, cols[k]);
        gp_csv_field(&o, k == 0, c);
    }
    gp_csv_eol(&o);
    for (size_t k = 0; k < ns; k++) {
        const gp_fit_size *f = &r->size_fits[k].fit;
        double *x = d + m, *y = d + (v->n + ns) + m, *e = d + 2 * (v->n + ns) + m;
        size_t c = 0;
        char plain[300];
        gp_report_plain(r->size_fits[k].series, plain, sizeof plain);
        for (size_t i = 0; i < v->n; i++) {
            if (cls[i] != k)
                continue;
            const gp_report_entry *en = &v->e[i];
            x[c] = 1 / sqrt(en->x);
            y[c] = en->y;
            e[c] = gp_stats_se(&r->st->groups[en->group], r->y_quantity);
            gp_csv_field(&o, 1, plain);
            gp_csv_num(&o, en->x);
            gp_csv_num(&o, x[c]);
            gp_csv_num(&o, y[c]);
            gp_csv_num(&o, e[c]);
            gp_csv_num(&o, f->fitted ? size_line(x[c], f) : NAN);
            gp_csv_eol(&o);
            c++;
        }
        if (f->fitted) { /* N -> infinity */
            x[c] = 0;
            y[c] = f->y_inf;
            e[c++] = f->y_inf_err;
        }
        snprintf(t[k], sizeof t[k], "%s%s", r->size_fits[k].series, f->fitted ? "" : " (not fitted)");
        s[k] = (gp_plot_series){.title = t[k], .x = x, .y = y, .yerr = e, .n = c,
                                .curve = f->fitted ? size_line : NULL, .curve_ctx = f};
        m += c;
    }
    snprintf(csv_path, sizeof csv_path, "%s.csv", name);
    if (ns && gp_csv_write(&o, csv_path) != 0) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", csv_path);
        r->n_failed++;
    } else if (ns) {
        r->n_tables++;
    }
    snprintf(head, sizeof head, what, qw, qw);
    gp_report_fixed(r, GP_DIM(GP_AXIS_N_PARTICLES), fixed, sizeof fixed);
    snprintf(title, sizeof title, "%s %s%s%s", qw, head, *fixed ? "\n" : "", fixed);
    snprintf(ylabel, sizeof ylabel, "%s; bars: ±1 SE", y_label[r->y_quantity]);
    if (ns > 8) {
        printf("  (%zu series: more than the 8 styles, no %s figure; finite_size.csv has them)\n", ns, stem);
    } else if (ns && r->plots) {
        gp_plot_spec spec = {.out_base = name, .title = r->paper ? NULL : title,
                             .xlabel = "N^{-1/2} (N: number of particles)", .ylabel = ylabel};
        char err[512] = "out of memory";
        if (gp_plot_fits(&spec, s, ns, err, sizeof err) == GP_PLOT_OK) {
            r->n_figures++;
            char what[1024];
            snprintf(what, sizeof what, "%s against N^-1/2 with each series' weighted straight line to N -> "
                     "infinity (finite_size.csv)%s%s", qn, *fixed ? "; " : "", fixed);
            gp_report_caption(r, stem, what, 0, 0, "error bars: one standard error of the mean, SD/sqrt(n)");
            printf("  %s.{png,svg,%scsv}  %s against N^-1/2, extrapolated to N -> infinity\n", stem,
                   r->pdf ? "pdf," : "", qn);
        } else {
            r->n_failed++;
            fprintf(stderr, "granpack report: %s\n", err);
        }
    }
    gp_csv_free(&o);
    free(d);
    free(s);
    free(t);
}

/* The end states v (x = N) split into series by the other axes, each
 * fitted; r->size_fits, finite_size.csv and the N^-1/2 figure. */
static int finite_size(gp_report *r, const entries *v)
{
    size_t *cls = malloc((v->n + 1) * sizeof *cls), *first = malloc((v->n + 1) * sizeof *first), nc = 0;
    double *n = malloc((v->n + 1) * sizeof *n), *y = malloc((v->n + 1) * sizeof *y);
    double *e = malloc((v->n + 1) * sizeof *e);
    free(r->size_fits);
    r->size_fits = calloc(v->n + 1, sizeof *r->size_fits);
    r->n_size_fits = 0;
    int rc = cls && first && n && y && e && r->size_fits ? 0 : -1;
    for (size_t i = 0; rc == 0 && i < v->n; i++) { /* classes in the entries' (numeric) order */
        size_t c = 0;
        while (c < nc && !same_but_n(r, first[c], v->e[i].point))
            c++;
        if (c == nc)
            first[nc++] = v->e[i].point;
        cls[i] = c;
    }
    for (size_t c = 0; rc == 0 && c < nc; c++) {
        gp_report_size_fit *s = &r->size_fits[c];
        size_t m = 0;
        s->point = first[c];
        s->n_min = INFINITY;
        s->n_max = -INFINITY;
        for (size_t i = 0; i < v->n; i++)
            if (cls[i] == c) {
                n[m] = v->e[i].x;
                y[m] = v->e[i].y;
                e[m++] = gp_stats_se(&r->st->groups[v->e[i].group], r->y_quantity);
                s->n_min = fmin(s->n_min, v->e[i].x);
                s->n_max = fmax(s->n_max, v->e[i].x);
            }
        gp_fit_finite_size(n, y, e, m, &s->fit);
        size_title(r, first, nc, first[c], s->series, sizeof s->series);
    }
    if (rc == 0) {
        r->n_size_fits = nc;
        write_size_table(r);
        plot_sizes(r, v, cls);
    }
    free(cls);
    free(first);
    free(n);
    free(y);
    free(e);
    return rc;
}

static int chosen_figure(gp_report *r);

/* Without --x, every numeric axis with three or more values gets a phi and
 * a Z figure against it (pressure and friction have theirs already:
 * phi_pressure, z_pressure, phi_friction), one series per combination of
 * the other axes, SE bars. */
static int default_axis_figures(gp_report *r)
{
    int rc = 0;
    for (int a = 0; rc == 0 && a < GP_N_AXES; a++) {
        if (gp_axes[a].kind == GP_AXIS_TEXT || a == GP_AXIS_PRESSURE || a == GP_AXIS_FRICTION)
            continue;
        r->x_axis = a;
        r->series_axis = -1;
        r->y_quantity = GP_Q_PHI;
        entries v = {0};
        rc = versus_axis(r, &v);
        size_t nx = rc == 0 ? distinct_x(&v) : 0;
        free(v.e);
        if (rc == 0 && nx >= 3)
            rc = chosen_figure(r);
        r->y_quantity = GP_Q_Z;
        if (rc == 0 && nx >= 3)
            rc = chosen_figure(r);
    }
    r->x_axis = r->series_axis = -1;
    r->y_quantity = GP_Q_PHI;
    return rc;
}

/* QUANTITY_vs_AXIS: the quantity's seed means against the axis, one series
 * per value of the series axis, joined, spread sideways where they share an
 * x; the bar's meaning in the title and the y label. */
static int chosen_figure(gp_report *r)
{
    static char stem[128], what[256], xlabel[160], ylabel[200];
    int x = r->x_axis, q = r->y_quantity, sa = r->series_axis;
    const char *bar = r->bars_sd ? "one SD over seeds" : "one standard error of the mean, SD/√n";
    snprintf(stem, sizeof stem, "%s_vs_%s", gp_stats_quantity[q], gp_axes[x].name);
    snprintf(what, sizeof what, "%s against %s; bars: %s", y_what[q], gp_axes[x].table_head, bar);
    axis_label(x, xlabel, sizeof xlabel);
    snprintf(ylabel, sizeof ylabel, "%s; bars: ±1 %s", y_label[q], r->bars_sd ? "SD" : "SE");
    const gp_report_kind kind = {
        .stem = stem, .what = what, .xlabel = xlabel, .ylabel = ylabel, .logx = GP_REPORT_LOG_WIDE,
        .figure_dims = sa >= 0 ? ALL_BUT(GP_DIM(x) | GP_DIM(sa)) : 0,
        .series_dims = sa >= 0 ? GP_DIM(sa) : ALL_BUT(GP_DIM(x)), .fit_model = -1, .lines = 1, .dodge = 1,
        .columns = cols_chosen};
    entries v = {0};
    int rc = versus_axis(r, &v);
    if (rc == 0 && v.n == 0)
        printf("  (no end state has %s: no %s figure)\n", gp_axes[x].name, stem);
    else if (rc == 0)
        gp_report_points(r, &kind, v.e, v.n);
    int sizes = 0; /* distinct N: a line needs two */
    for (size_t i = 1; i < v.n && !sizes; i++)
        sizes = v.e[i].x != v.e[0].x;
    if (rc == 0 && v.n && x == GP_AXIS_N_PARTICLES && !sizes)
        printf("  (one N: no finite-size extrapolation)\n");
    else if (rc == 0 && v.n && x == GP_AXIS_N_PARTICLES)
        rc = finite_size(r, &v);
    free(v.e);
    return rc;
}

/* ---- phi(t): the coarse series of one seed per point ------------------- */

/* Curves at most: the plot's styles, less the t_jam marker's. */
#define COARSE_CURVES 7

typedef struct {
    const gp_report *r;
    size_t *point;          /* per curve: the point index */
    int *seed;
    char **label;
    double *t_jam;
    cJSON **series;
    size_t n, points;       /* curves kept; points with a series */
    long long last;         /* the point of the last row (rows come by point, then seed) */
} coarse_walk;

static int keep_coarse(const gp_coarse_row *c, void *arg)
{
    coarse_walk *w = arg;
    const gp_stats_point *p = gp_stats_find_point(w->r->st, c->point);
    if (!p || c->point == w->last)
        return 0; /* a point without aggregates, or not its lowest seed */
    w->last = c->point;
    size_t i = (size_t)(p - w->r->st->points);
    w->points++;
    if (w->n == COARSE_CURVES)
        return 0;
    cJSON *j = cJSON_Parse(c->series);
    if (!j)
        return 0;
    w->point[w->n] = i;
    w->seed[w->n] = c->seed;
    w->label[w->n] = strdup(c->label ? c->label : "");
    w->t_jam[w->n] = c->t_jam;
    w->series[w->n++] = j;
    return 0;
}

/* One row per sample of each curve: the columns every figure CSV starts
 * with (series, the point's, its end state and its seeds done), then the
 * seed drawn and the sample. */
static int write_coarse_csv(const gp_report *r, const coarse_walk *w, const char *path)
{
    gp_csv o = {0};
    static const char *const col[] = {"t", "phi", "pressure", "kinetic_energy"};
    gp_csv_field(&o, 1, "series");
    gp_csv_point_header(&o, 0, r->st->axis_set);
    gp_csv_field(&o, 0, "state");
    gp_csv_field(&o, 0, "state_index");
    gp_csv_field(&o, 0, "n");
    gp_csv_field(&o, 0, "seed");
    static const char *const head[] = {"t", "phi_at_t", "pressure_at_t", "kinetic_energy_at_t"};
    for (int q = 0; q < 4; q++)
        gp_csv_field(&o, 0, head[q]);
    gp_csv_eol(&o);
    char title[256], plain[256];
    for (size_t k = 0; k < w->n; k++) {
        point_title(r, w->point, w->n, w->point[k], -1, title, sizeof title);
        gp_report_plain(title, plain, sizeof plain);
        long g = gp_report_end_state(r, w->point[k]);
        const gp_stats_group *grp = g >= 0 ? &r->st->groups[g] : NULL;
        const cJSON *t = cJSON_GetObjectItemCaseSensitive(w->series[k], "t");
        for (int i = 0; i < cJSON_GetArraySize(t); i++) {
            gp_csv_field(&o, 1, plain);
            gp_csv_point_fields(&o, 0, &r->st->points[w->point[k]].row, r->st->axis_set);
            gp_csv_field(&o, 0, w->label[k]);
            gp_csv_int(&o, grp ? grp->idx : 0, grp != NULL);
            gp_csv_int(&o, grp ? grp->n : 0, grp != NULL);
            gp_csv_int(&o, w->seed[k], 1);
            for (int q = 0; q < 4; q++)
                gp_csv_num(&o, cJSON_GetNumberValue(
                                   cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(w->series[k], col[q]), i)));
            gp_csv_eol(&o);
        }
    }
    int rc = gp_csv_write(&o, path);
    gp_csv_free(&o);
    return rc;
}

/* coarse_series: phi(t), P(t) and KE(t) of the end state of one seed (the
 * lowest done) per point, at most COARSE_CURVES points, in point order. */
static void coarse_overlay(gp_report *r)
{
    coarse_walk w = {r, NULL, NULL, NULL, NULL, NULL, 0, 0, -1};
    w.point = calloc(COARSE_CURVES, sizeof *w.point);
    w.seed = calloc(COARSE_CURVES, sizeof *w.seed);
    w.label = calloc(COARSE_CURVES, sizeof *w.label);
    w.t_jam = calloc(COARSE_CURVES, sizeof *w.t_jam);
    w.series = calloc(COARSE_CURVES, sizeof *w.series);
    gp_store *s;
    char why[512];
    if (w.point && w.seed && w.label && w.t_jam && w.series &&
        gp_store_open(r->db, GP_STORE_READONLY, &s, why, sizeof why) == 0) {
        gp_store_each_coarse_series(s, r->campaign_id, keep_coarse, &w);
        gp_store_close(s);
    }
    /* In the tables' order of the points (their axes' values, numerically). */
    for (size_t a = 0; r->st->order && a < w.n; a++)
        for (size_t b = a + 1; b < w.n; b++) {
            size_t ra = 0, rb = 0;
            for (size_t k = 0; k < r->st->n_points; k++) {
                ra = r->st->order[k] == w.point[a] ? k : ra;
                rb = r->st->order[k] == w.point[b] ? k : rb;
            }
            if (rb < ra) {
                size_t p = w.point[a];
                int seed = w.seed[a];
                char *label = w.label[a];
                double tj = w.t_jam[a];
                cJSON *c = w.series[a];
                w.point[a] = w.point[b], w.seed[a] = w.seed[b], w.label[a] = w.label[b];
                w.t_jam[a] = w.t_jam[b], w.series[a] = w.series[b];
                w.point[b] = p, w.seed[b] = seed, w.label[b] = label, w.t_jam[b] = tj, w.series[b] = c;
            }
        }
    if (w.n == 0) {
        printf("  (the results carry no coarse series: no φ(t) figure)\n");
    } else {
        char name[PATH_MAX], csv[PATH_MAX + 8], title[1024], caption[512], lit[300], fixed[512];
        char (*t)[320] = calloc(w.n, sizeof *t);
        gp_coarse_curve c[COARSE_CURVES];
        snprintf(name, sizeof name, "%s/coarse_series", r->dir);
        snprintf(csv, sizeof csv, "%s.csv", name);
        for (size_t k = 0; t && k < w.n; k++) {
            char pt[256];
            point_title(r, w.point, w.n, w.point[k], -1, pt, sizeof pt);
            snprintf(t[k], sizeof t[k], "%s, seed %d", pt, w.seed[k]);
            c[k] = (gp_coarse_curve){t[k], w.series[k], w.t_jam[k]};
        }
        if (write_coarse_csv(r, &w, csv) == 0)
            r->n_tables++;
        else
            fprintf(stderr, "granpack report: %s: cannot write\n", csv);
        gp_report_fixed(r, 0, fixed, sizeof fixed);
        snprintf(title, sizeof title, "φ(t), P(t), KE(t) of one seed per point%s%s", *fixed ? "\n" : "", fixed);
        snprintf(caption, sizeof caption, "campaign %s: the end state's stage of the lowest done seed of %s%zu "
                 "point%s; one run each, no error bars", gp_plot_literal(r->campaign, lit, sizeof lit),
                 w.points > w.n ? "the first " : "", w.n, w.n == 1 ? "" : "s");
        char err[512] = "out of memory";
        if (t && r->plots && gp_coarse_plot(name, r->paper ? NULL : title, r->paper ? NULL : caption, c, w.n, err,
                                            sizeof err) == GP_PLOT_OK) {
            r->n_figures++;
            char what[1024];
            snprintf(what, sizeof what, "φ(t), P(t) and KE(t) per particle of the end state's stage against the "
                     "time since it began, the lowest done seed of %s%zu point%s (coarse series), t_jam marked%s%s",
                     w.points > w.n ? "the first " : "", w.n, w.n == 1 ? "" : "s", *fixed ? "; " : "", fixed);
            gp_report_caption(r, "coarse_series", what, 1, 1, NULL);
            printf("  coarse_series.{png,svg,%scsv}  φ(t), P(t), KE(t), one seed per point%s\n",
                   r->pdf ? "pdf," : "", w.points > w.n ? " (the first 7 points)" : "");
        } else if (t && r->plots) {
            r->n_failed++;
            fprintf(stderr, "granpack report: %s\n", err);
        }
        free(t);
    }
    for (size_t k = 0; k < w.n; k++) {
        free(w.label[k]);
        cJSON_Delete(w.series[k]);
    }
    free(w.point);
    free(w.seed);
    free(w.label);
    free(w.t_jam);
    free(w.series);
}

int gp_report_write(gp_report *r)
{
    static const struct {
        const gp_report_kind *kind;
        select_fn select;
        int a, b;
        int min_x;         /* fewest distinct x values worth a figure */
        const char *none;  /* said when the campaign has nothing to draw */
    } figs[] = {
        {&K_PHI_P, sel_pressure, GP_Q_PHI, 1, 1, "no results of methods I-IV"},
        {&K_Z_P, sel_pressure, GP_Q_Z, 1, 1, NULL},
        {&K_PHI_FS, sel_end, GP_Q_FSLIDE, GP_Q_PHI, 1, NULL},
        {&K_PHI_MU, sel_end, -1, GP_Q_PHI, 2, "one friction value: no φ(μ) figure"},
        {&K_CYC_KWW, sel_cycles, 0, 0, 1, "no method III results: no φ(N_cycle) figures"},
        {&K_CYC_LOG, sel_cycles, 0, 0, 1, NULL},
        {&K_ALPHA, sel_kww, GP_KWW_ALPHA, 0, 2, "one P_a of method III: no α(P_a), β(P_a) figures"},
        {&K_BETA, sel_kww, GP_KWW_BETA, 0, 2, NULL},
        {&K_PATH, sel_path, 0, 0, 1, "no results of methods IV or V: no pressure-path figure"},
        {&K_FORCE, sel_histo, 0, 0, 1, "no force-ratio histograms (frictionless, or no contacts)"},
        {&K_STRESS, sel_stress, 0, 0, 1, NULL},
    };
    int rc = gp_report_fit_cycles(r);
    for (gp_fit_model m = GP_FIT_KWW; rc == 0 && m <= GP_FIT_LOG; m++)
        write_fit_table(r, m);
    for (size_t i = 0; rc == 0 && !r->paper_only && i < sizeof figs / sizeof figs[0]; i++) {
        entries v = {0};
        if (figs[i].select(r, &v, figs[i].a, figs[i].b) != 0) {
            rc = -1;
        } else if (figs[i].kind == &K_ALPHA && v.n && !any_y(&v)) {
            printf("  (no KWW fit converged: no α(P_a), β(P_a) figures)\n");
            i++; /* beta: the same fits */
        } else if (v.n == 0 || distinct_x(&v) < (size_t)figs[i].min_x) {
            /* "no X": when there is none; "one X": only when there is one
             * (a campaign without method III has no one P_a of it) */
            if (figs[i].none && (figs[i].min_x < 2 || v.n > 0))
                printf("  (%s)\n", figs[i].none);
        } else if (figs[i].kind == &K_FORCE) {
            gp_report_histograms(r, figs[i].kind, v.e, v.n);
        } else {
            gp_report_points(r, figs[i].kind, v.e, v.n);
        }
        free(v.e);
    }
    if (rc == 0 && !r->paper_only && r->x_axis >= 0)
        rc = chosen_figure(r);
    else if (rc == 0 && !r->paper_only)
        rc = default_axis_figures(r);
    if (rc == 0 && !r->paper_only)
        coarse_overlay(r);
    if (rc != 0) {
        fprintf(stderr, "granpack report: out of memory\n");
        r->n_failed++;
    }
    if (rc == 0 && r->plots)
        gp_report_paper(r);
    return r->n_failed ? -1 : 0;
}
