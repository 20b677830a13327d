/* report/report_paper.c: each campaign of campaigns/ drawn as its figure of the
 * paper (see report.h): the panels, insets, shared axes and panel letters of
 * the paper's figure, from the same seed means and SDs as the single plots.
 *
 * Which layout a campaign gets is its name's prefix (fig3-methods-small:
 * Fig. 3).  A panel the campaign has no data for is left out, and the
 * terminal line says which; so is an inset whose data is another campaign's
 * (Fig. 7's inset is fig7-drag-no-overlap, drawn as its own figure).
 * The figure's numbers are CAMPAIGN_paper.csv: one row per drawn point with
 * its panel and series. */
#include "report.h"
#include "csv.h"
#include "plot.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PANELS 4
#define SERIES 12
#define NAME_LEN 160
/* Time-series rows kept per file at most (several per pixel of a 600 px
 * panel): beyond it every other row is dropped (and every other one read
 * after), so a long run still draws its whole span. */
#define TS_MAX_ROWS 4000
#define TS_LINE 1024

#define LABEL_DEVIATION "(P_{ab} - δ_{ab} P_a) / P_a (dimensionless)"
#define LABEL_KE "initial kinetic energy U_i^{kin} (k_n d^2)"
#define LABEL_FRICTION "sliding friction coefficient μ (dimensionless)"
#define LABEL_MEASURED "measured pressure P (k_n/d)"

typedef struct {
    char title[NAME_LEN];
    double *x, *y, *ye, *xlo, *xhi;
    double *yp;              /* y as plotted: NaN where a log axis cannot take it (the CSV keeps y) */
    size_t n, cap;
    int style, dash;
    int y2, nokey;           /* against the right axis; no legend entry */
    const gp_fit_result *fit;
} pseries;

typedef struct {
    pseries s[SERIES];
    size_t n;
    gp_plot_series out[SERIES];
    gp_plot_histo_series hist[SERIES];
    double *dens[SERIES];
} sset;

typedef struct {
    gp_report *r;             /* the campaign; for a moment another's (companion) */
    gp_plot_panel p[PANELS];
    sset set[PANELS];
    size_t np;
    int width, height;
    char title[400], missing[300];
    int oom;
} paper;

/* ---- series ---------------------------------------------------------------- */

static pseries *series(paper *pp, size_t panel, const char *title, int style, int dash)
{
    sset *set = &pp->set[panel];
    for (size_t i = 0; i < set->n; i++)
        if (strcmp(set->s[i].title, title) == 0)
            return &set->s[i];
    if (set->n == SERIES)
        return NULL;
    pseries *s = &set->s[set->n++];
    snprintf(s->title, sizeof s->title, "%s", title);
    s->style = style;
    s->dash = dash;
    return s;
}

static int grow(double **v, size_t cap)
{
    double *b = realloc(*v, cap * sizeof *b);
    if (!b)
        return -1;
    *v = b;
    return 0;
}

static void add(paper *pp, pseries *s, double x, double y, double ye)
{
    if (!s || !isfinite(x) || !isfinite(y))
        return;
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 16;
        if (grow(&s->x, cap) || grow(&s->y, cap) || grow(&s->ye, cap) || grow(&s->xlo, cap) ||
            grow(&s->xhi, cap) || grow(&s->yp, cap)) {
            pp->oom = 1;
            return;
        }
        s->cap = cap;
    }
    s->x[s->n] = x;
    s->y[s->n] = s->yp[s->n] = y;
    s->ye[s->n] = ye;
    s->xlo[s->n] = s->xhi[s->n] = NAN;
    s->n++;
}

static void set_free(sset *set)
{
    for (size_t i = 0; i < set->n; i++) {
        free(set->s[i].x);
        free(set->s[i].y);
        free(set->s[i].ye);
        free(set->s[i].xlo);
        free(set->s[i].xhi);
        free(set->s[i].yp);
        free(set->dens[i]);
    }
}

/* A value's position among those seen so far (a style per friction...). */
static int rank(double *seen, size_t *n, size_t cap, double v)
{
    for (size_t i = 0; i < *n; i++)
        if (seen[i] == v)
            return (int)i;
    if (*n < cap)
        seen[(*n)++] = v;
    return (int)*n - 1;
}

/* ---- panels ---------------------------------------------------------------- */

/* A points panel from its series set; returns 0 when nothing is drawable. */
static int panel(paper *pp, size_t k, gp_plot_panel_kind kind, gp_plot_spec axes, const char *letter)
{
    sset *set = &pp->set[k];
    size_t m = 0;
    for (size_t i = 0; i < set->n; i++) {
        pseries *s = &set->s[i];
        int logok = 0;
        for (size_t j = 0; j < s->n; j++)
            logok |= (!axes.logx || s->x[j] > 0) && (!axes.logy || s->y[j] > 0);
        if (!s->n || !logok)
            continue;
        for (size_t j = 0; j < s->n; j++) /* off a log axis: not drawn (still in the CSV) */
            if ((axes.logx && !(s->x[j] > 0)) || (axes.logy && !(s->y[j] > 0)))
                s->yp[j] = NAN;
        int bars = 0, xbars = 0;
        for (size_t j = 0; j < s->n; j++) {
            bars |= isfinite(s->ye[j]);
            xbars |= isfinite(s->xlo[j]);
        }
        set->out[m++] = (gp_plot_series){.title = s->title, .x = s->x, .y = s->yp, .n = s->n,
                                         .yerr = bars ? s->ye : NULL, .xlo = xbars ? s->xlo : NULL,
                                         .xhi = xbars ? s->xhi : NULL, .style = s->style, .dash = s->dash,
                                         .curve = s->fit ? gp_fit_curve : NULL, .curve_ctx = s->fit,
                                         .y2 = s->y2, .nokey = s->nokey};
    }
    if (m == 0)
        return 0;
    pp->p[pp->np++] = (gp_plot_panel){.axes = axes, .kind = kind, .s = set->out, .n = m, .letter = letter};
    return 1;
}

/* A note for the terminal line: a panel not drawn, or drawn from another campaign. */
static void note_missing(paper *pp, const char *what)
{
    size_t at = strlen(pp->missing);
    snprintf(pp->missing + at, sizeof pp->missing - at, "%s%s", at ? "; " : "", what);
}

/* Panels side by side (row) or one above the other sharing x (column). */
static void layout(paper *pp, int column, size_t first, size_t n)
{
    double top = pp->r->paper ? 1.0 : 1.0 - 60.0 / pp->height; /* a title of two lines */
    for (size_t i = 0; i < n; i++) {
        gp_plot_panel *p = &pp->p[first + i];
        if (column && n > 1) {
            double lower = 0.54 * top; /* the bottom panel keeps room for the x axis */
            p->x = 0, p->w = 1;
            p->y = i + 1 == n ? 0 : lower + (n - 2 - i) * (top - lower) / (n - 1.0);
            p->hgt = i + 1 == n ? lower : (top - lower) / (n - 1.0);
            p->hide_xtics = i + 1 < n;
        } else {
            p->x = (double)i / (double)n, p->w = 1.0 / (double)n, p->y = 0, p->hgt = top;
        }
    }
}

/* The last panel as an inset in the lower right of panel `over`. */
static void inset(paper *pp, size_t over)
{
    gp_plot_panel *in = &pp->p[pp->np - 1], *o = &pp->p[over];
    in->inset = 1;
    in->w = 0.42 * o->w;
    in->hgt = 0.40 * o->hgt;
    in->x = o->x + o->w - in->w - 0.02 * o->w;
    in->y = o->y + (o->hide_xtics ? 0.08 : 0.30) * o->hgt; /* above the x axis' label and the key */
    in->axes.key_inside = 1;
}

/* ---- selections --------------------------------------------------------------- */

static const gp_point_row *row(const gp_report *r, size_t p)
{
    return &r->st->points[p].row;
}

static int is(const gp_report *r, size_t p, const char *m)
{
    return strcmp(r->st->points[p].text[GP_AXIS_METHOD], m) == 0;
}

static const gp_stats_group *end_of(const gp_report *r, size_t p)
{
    long g = gp_report_end_state(r, p);
    return g >= 0 && !is(r, p, "V") ? &r->st->groups[g] : NULL;
}

typedef void (*name_fn)(const gp_report *r, size_t p, char *out, size_t len, int *style, int *dash);

static void by_method(const gp_report *r, size_t p, char *out, size_t len, int *style, int *dash)
{
    const gp_point_row *w = row(r, p);
    if (isnan(w->v.num[GP_AXIS_P_INITIAL]))
        snprintf(out, len, "method %s", w->v.text[GP_AXIS_METHOD]);
    else
        snprintf(out, len, "method %s, P_{a,0} = %g", w->v.text[GP_AXIS_METHOD], w->v.num[GP_AXIS_P_INITIAL]);
    *style = 0, *dash = 0;
}

static void by_ke(const gp_report *r, size_t p, char *out, size_t len, int *style, int *dash)
{
    snprintf(out, len, "U_i^{kin} = %g", row(r, p)->v.num[GP_AXIS_KE]);
    *style = 0, *dash = 0;
}

static void by_drag(const gp_report *r, size_t p, char *out, size_t len, int *style, int *dash)
{
    snprintf(out, len, "f_{drag} = %g", row(r, p)->v.num[GP_AXIS_DRAG]);
    *style = 0, *dash = 0;
}

static void by_pressure(const gp_report *r, size_t p, char *out, size_t len, int *style, int *dash)
{
    snprintf(out, len, "P_a = %g", row(r, p)->v.num[GP_AXIS_PRESSURE]);
    *style = 0, *dash = 0;
}

/* Fig. S4: colour by friction (in the order the frictions first appear),
 * line type by stress mode. */
static void by_friction_stress(const gp_report *r, size_t p, char *out, size_t len, int *style, int *dash)
{
    static const char *const modes[] = {"tri", "tri-couple", "ortho"};
    const gp_point_row *w = row(r, p);
    double mu[8];
    size_t nmu = 0;
    for (size_t q = 0; q < p; q++)
        rank(mu, &nmu, 8, row(r, q)->v.num[GP_AXIS_FRICTION]);
    *style = rank(mu, &nmu, 8, w->v.num[GP_AXIS_FRICTION]) + 1;
    char lit[32];
    snprintf(out, len, "μ = %g, %s", w->v.num[GP_AXIS_FRICTION], gp_plot_literal(w->v.text[GP_AXIS_STRESS], lit, sizeof lit));
    *dash = 0;
    for (int i = 0; i < 3; i++)
        if (strcmp(w->v.text[GP_AXIS_STRESS], modes[i]) == 0)
            *dash = i;
}

/* y = quantity q of the end states against x (P_a; NAN: q_x's mean). */
static void end_states(paper *pp, size_t k, int q, const char *only, name_fn name, double (*x_of)(const gp_report *,
                                                                                                  size_t))
{
    const gp_report *r = pp->r;
    char t[NAME_LEN];
    for (size_t p = 0; p < r->st->n_points; p++) {
        const gp_stats_group *g = end_of(r, p);
        if (!g || (only && !is(r, p, only)))
            continue;
        int style, dash;
        name(r, p, t, sizeof t, &style, &dash);
        add(pp, series(pp, k, t, style, dash), x_of(r, p), g->mean[q], g->sd[q]);
    }
}

static double x_pressure(const gp_report *r, size_t p) { return row(r, p)->v.num[GP_AXIS_PRESSURE]; }
static double x_friction(const gp_report *r, size_t p) { return row(r, p)->v.num[GP_AXIS_FRICTION]; }
static double x_ke(const gp_report *r, size_t p) { return row(r, p)->v.num[GP_AXIS_KE]; }

static gp_plot_spec axes_of(const char *x, const char *y, int logx)
{
    return (gp_plot_spec){.xlabel = x, .ylabel = y, .logx = logx};
}

/* ---- the figures ------------------------------------------------------------------ */

/* The aggregates of the companion campaign whose name is the campaign's
 * with `from` replaced by `to` (fig7-drag-overlap-small ->
 * fig7-drag-no-overlap-small), into *st; 0 when there is none with results. */
static int companion(const gp_report *r, const char *from, const char *to, gp_stats *st)
{
    const char *at = strstr(r->campaign, from);
    char name[256], err[256];
    if (!at || (size_t)snprintf(name, sizeof name, "%.*s%s%s", (int)(at - r->campaign), r->campaign, to,
                                at + strlen(from)) >= sizeof name)
        return 0;
    gp_store *s = NULL;
    long long id = 0;
    int ok = gp_store_open(r->db, GP_STORE_READONLY, &s, err, sizeof err) == 0 &&
             gp_store_find_campaign(s, name, &id) == 0 && gp_stats_load(s, id, st) == 0;
    if (ok && st->n_groups == 0) {
        gp_stats_free(st);
        ok = 0;
    }
    if (s)
        gp_store_close(s);
    return ok;
}

/* Runs fill with pp->r's aggregates those of st (no details, no fits). */
static void with_stats(paper *pp, const gp_stats *st, void (*fill)(paper *))
{
    gp_report *own = pp->r, other = *own;
    other.st = st;
    other.det = NULL;
    other.fits = NULL;
    pp->r = &other;
    fill(pp);
    pp->r = own;
}

/* Fig. 3 (b): method III after 1, 10, 100 and 1000 cycles. */
static void fig3_cycles(paper *pp)
{
    const gp_report *r = pp->r;
    static const int shown[] = {1, 10, 100, 1000};
    char t[NAME_LEN];
    for (size_t g = 0; g < r->st->n_groups; g++) {
        const gp_stats_group *gr = &r->st->groups[g];
        int k = is(r, gr->point, "III") ? gp_report_cycle_of(gr->label) : 0;
        for (int i = 0; k && i < 4; i++)
            if (k == shown[i]) {
                snprintf(t, sizeof t, "method III, N_{cycle} = %d", k);
                add(pp, series(pp, 1, t, i + 3, 0), row(r, gr->point)->v.num[GP_AXIS_PRESSURE], gr->mean[GP_Q_PHI],
                    gr->sd[GP_Q_PHI]);
            }
    }
}

static void fig3(paper *pp)
{
    const gp_report *r = pp->r;
    end_states(pp, 0, GP_Q_PHI, "I", by_method, x_pressure);
    end_states(pp, 0, GP_Q_PHI, "II", by_method, x_pressure);
    if (!panel(pp, 0, GP_PANEL_POINTS, axes_of(GP_PLOT_LABEL_PRESSURE, GP_PLOT_LABEL_PHI, 1), "(a)"))
        note_missing(pp, "(a) not drawn: no method I or II");
    char t[NAME_LEN];
    fig3_cycles(pp);
    gp_stats cyc;
    /* the paper's (b) is the cycling campaign's: fig4-cycles(-small) */
    if (pp->set[1].n == 0 && companion(r, "fig3-methods", "fig4-cycles", &cyc)) {
        with_stats(pp, &cyc, fig3_cycles);
        gp_stats_free(&cyc);
        if (pp->set[1].n)
            note_missing(pp, "(b) from the campaign fig4-cycles beside this one");
    }
    if (!panel(pp, 1, GP_PANEL_POINTS, axes_of(GP_PLOT_LABEL_PRESSURE, GP_PLOT_LABEL_PHI, 1), "(b)"))
        note_missing(pp, "(b) not drawn: no method III here or in fig4-cycles");
    for (size_t g = 0; g < r->st->n_groups; g++) {
        const gp_stats_group *gr = &r->st->groups[g];
        size_t p = gr->point;
        if (!is(r, p, "IV") && !is(r, p, "V"))
            continue;
        if (is(r, p, "V"))
            snprintf(t, sizeof t, "method V, Δφ = %g", row(r, p)->v.num[GP_AXIS_DPHI]);
        else
            snprintf(t, sizeof t, "method IV, %d steps", (int)row(r, p)->v.num[GP_AXIS_STEPS]);
        add(pp, series(pp, 2, t, is(r, p, "V") ? 2 : 1, 0), gr->mean[GP_Q_PRESSURE], gr->mean[GP_Q_PHI],
            gr->sd[GP_Q_PHI]);
    }
    gp_plot_spec c = axes_of(LABEL_MEASURED, GP_PLOT_LABEL_PHI, 1);
    c.lines = 1;
    /* the paper's letters, also where a panel is missing: the caption's (c) is this */
    if (!panel(pp, 2, GP_PANEL_POINTS, c, "(c)"))
        note_missing(pp, "(c) not drawn: no method IV or V");
    pp->width = 600 * (int)(pp->np ? pp->np : 1), pp->height = 650;
    layout(pp, 0, 0, pp->np);
}

static void fig4(paper *pp)
{
    const gp_report *r = pp->r;
    char t[NAME_LEN];
    size_t fitted = 0;
    for (size_t g = 0; g < r->st->n_groups; g++) {
        const gp_stats_group *gr = &r->st->groups[g];
        int k = gp_report_cycle_of(gr->label);
        if (!k || !is(r, gr->point, "III"))
            continue;
        snprintf(t, sizeof t, "P_a = %g", row(r, gr->point)->v.num[GP_AXIS_PRESSURE]);
        pseries *s = series(pp, 0, t, 0, 0);
        if (s && r->fits && r->fits[gr->point][GP_FIT_KWW].converged)
            s->fit = &r->fits[gr->point][GP_FIT_KWW];
        add(pp, s, k, gr->mean[GP_Q_PHI], gr->sd[GP_Q_PHI]);
    }
    double lo = INFINITY, hi = 0;
    for (size_t i = 0; i < pp->set[0].n; i++)
        for (size_t j = 0; j < pp->set[0].s[i].n; j++)
            lo = fmin(lo, pp->set[0].s[i].x[j]), hi = fmax(hi, pp->set[0].s[i].x[j]);
    gp_plot_spec main = axes_of(GP_PLOT_LABEL_NCYCLE, GP_PLOT_LABEL_PHI, hi >= 100 * lo);
    main.curve_legend = "lines: KWW fits";
    if (!panel(pp, 0, GP_PANEL_FITS, main, NULL))
        return;
    for (size_t p = 0; r->fits && p < r->st->n_points; p++) {
        const gp_fit_result *f = &r->fits[p][GP_FIT_KWW];
        if (!is(r, p, "III") || !f->converged)
            continue;
        fitted++;
        add(pp, series(pp, 1, "α (left axis)", 2, 0), row(r, p)->v.num[GP_AXIS_PRESSURE], f->params[GP_KWW_ALPHA],
            f->errors[GP_KWW_ALPHA]);
        pseries *b = series(pp, 1, "β (right axis)", 1, 0);
        if (b)
            b->y2 = 1;
        add(pp, b, row(r, p)->v.num[GP_AXIS_PRESSURE], f->params[GP_KWW_BETA], f->errors[GP_KWW_BETA]);
    }
    gp_plot_spec in = axes_of("P_a (k_n/d)", "KWW α", 1);
    in.y2label = "KWW β";
    if (fitted >= 2 && panel(pp, 1, GP_PANEL_POINTS, in, NULL)) {
        pp->p[1].axes.y2label = "KWW β";
        layout(pp, 0, 0, 1);
        inset(pp, 0);
        pp->p[1].x -= 0.05; /* room for the right axis' label */
    } else {
        layout(pp, 0, 0, 1);
        note_missing(pp, "no inset α(P_a), β(P_a): fewer than two P_a with a KWW fit");
    }
}

/* phi (a) above Z (b) against P_a, one series per name. */
static void phi_z(paper *pp, name_fn name)
{
    end_states(pp, 0, GP_Q_PHI, NULL, name, x_pressure);
    end_states(pp, 1, GP_Q_Z, NULL, name, x_pressure);
    gp_plot_spec a = axes_of(GP_PLOT_LABEL_PRESSURE, GP_PLOT_LABEL_PHI, 1), b = a;
    b.ylabel = "Z, rattlers removed";
    a.lines = b.lines = name == by_friction_stress;
    panel(pp, 0, GP_PANEL_POINTS, a, "(a)");
    panel(pp, 1, GP_PANEL_POINTS, b, "(b)");
    pp->width = 1100, pp->height = 1100;
    layout(pp, 1, 0, pp->np);
}

static void fig5(paper *pp)
{
    phi_z(pp, by_ke);
    /* inset of (a): phi against U_i at the lowest and the highest P_a */
    const gp_report *r = pp->r;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t p = 0; p < r->st->n_points; p++)
        if (end_of(r, p))
            lo = fmin(lo, row(r, p)->v.num[GP_AXIS_PRESSURE]), hi = fmax(hi, row(r, p)->v.num[GP_AXIS_PRESSURE]);
    char t[NAME_LEN];
    for (size_t p = 0; pp->np == 2 && p < r->st->n_points; p++) {
        const gp_stats_group *g = end_of(r, p);
        if (!g || (row(r, p)->v.num[GP_AXIS_PRESSURE] != lo && row(r, p)->v.num[GP_AXIS_PRESSURE] != hi))
            continue;
        snprintf(t, sizeof t, "P_a = %g", row(r, p)->v.num[GP_AXIS_PRESSURE]);
        add(pp, series(pp, 2, t, row(r, p)->v.num[GP_AXIS_PRESSURE] == lo ? 4 : 5, 0), x_ke(r, p), g->mean[GP_Q_PHI],
            g->sd[GP_Q_PHI]);
    }
    gp_plot_spec in = axes_of("U_i^{kin} (k_n d^2)", "φ", 0);
    in.lines = 1;
    if (pp->np == 2 && panel(pp, 2, GP_PANEL_POINTS, in, NULL))
        inset(pp, 0);
}

static void fig6(paper *pp)
{
    end_states(pp, 0, GP_Q_PHI, NULL, by_pressure, x_friction);
    gp_plot_spec a = axes_of(LABEL_FRICTION, GP_PLOT_LABEL_PHI, 0);
    a.lines = 1;
    if (!panel(pp, 0, GP_PANEL_POINTS, a, NULL))
        return;
    layout(pp, 0, 0, 1);
    /* the inset: μ > 0 on a log axis, where the transition lies */
    const gp_report *r = pp->r;
    char t[NAME_LEN];
    for (size_t p = 0; p < r->st->n_points; p++) {
        const gp_stats_group *g = end_of(r, p);
        int style, dash;
        by_pressure(r, p, t, sizeof t, &style, &dash);
        if (g && row(r, p)->v.num[GP_AXIS_FRICTION] > 0)
            add(pp, series(pp, 1, t, 0, 0), row(r, p)->v.num[GP_AXIS_FRICTION], g->mean[GP_Q_PHI], g->sd[GP_Q_PHI]);
    }
    gp_plot_spec in = axes_of("μ", "φ", 1);
    in.lines = 1;
    if (panel(pp, 1, GP_PANEL_POINTS, in, NULL)) {
        inset(pp, 0);
        /* lower left (φ falls with μ), clear of the main axes' tick labels */
        pp->p[1].x = 0.155, pp->p[1].y = 0.23;
    }
}

static void fig7_inset(paper *pp)
{
    end_states(pp, 1, GP_Q_PHI, NULL, by_drag, x_pressure);
}

static void fig7(paper *pp)
{
    end_states(pp, 0, GP_Q_PHI, NULL, by_drag, x_pressure);
    if (!panel(pp, 0, GP_PANEL_POINTS, axes_of(GP_PLOT_LABEL_PRESSURE, GP_PLOT_LABEL_PHI, 1), NULL))
        return;
    layout(pp, 0, 0, 1);
    gp_stats other;
    if (strstr(pp->r->campaign, "no-overlap")) {
        note_missing(pp, "this is the inset of fig7-drag-overlap's figure (no initial overlap)");
    } else if (companion(pp->r, "drag-overlap", "drag-no-overlap", &other)) {
        /* the inset: the same without initial overlap, the campaign beside this one */
        with_stats(pp, &other, fig7_inset);
        gp_stats_free(&other);
        note_missing(pp, "the inset from the campaign fig7-drag-no-overlap beside this one");
        if (panel(pp, 1, GP_PANEL_POINTS, axes_of("P_a (k_n/d)", "φ, no initial overlap", 1), NULL)) {
            inset(pp, 0);
            /* lower left (phi falls with P_a at no overlap), clear of the main y axis' tick labels */
            pp->p[1].x = pp->p[0].x + 0.155 * pp->p[0].w;
        }
    } else {
        note_missing(pp, "no inset: no results of fig7-drag-no-overlap in this database");
    }
}

/* Fig. 8 (a), (b): the force-ratio densities of one method, a dash per P_a. */
static int densities(paper *pp, size_t k, const char *method, int style, const char *letter)
{
    const gp_report *r = pp->r;
    sset *set = &pp->set[k];
    double xmin = INFINITY, xmax = -INFINITY, seen[8];
    size_t nseen = 0, m = 0;
    for (size_t p = 0; p < r->st->n_points && m < SERIES; p++) {
        long g = gp_report_end_state(r, p);
        if (g < 0 || !is(r, p, method) || r->det[g].nbins == 0)
            continue;
        const gp_detail *d = &r->det[g];
        pseries *s = series(pp, k, "", 0, 0); /* holds the title; its points stay empty */
        if (!s || !(set->dens[m] = gp_report_density(d))) {
            pp->oom = 1;
            return 0;
        }
        snprintf(s->title, sizeof s->title, "P_a = %g", row(r, p)->v.num[GP_AXIS_PRESSURE]);
        set->hist[m] = (gp_plot_histo_series){.title = s->title, .centre = d->centre, .mean = set->dens[m],
                                              .std = d->hist_seeds > 1 ? set->dens[m] + d->nbins : NULL,
                                              .nbins = d->nbins, .style = style,
                                              .dash = rank(seen, &nseen, 8, row(r, p)->v.num[GP_AXIS_PRESSURE]) % 4};
        xmin = fmin(xmin, d->lo[0]);
        xmax = fmax(xmax, d->hi[d->nbins - 1]);
        m++;
    }
    if (!m)
        return 0;
    gp_plot_spec a = axes_of(GP_PLOT_LABEL_FORCE_RATIO, "probability density (dimensionless)", 0);
    a.xmin = xmin, a.xmax = xmax;
    pp->p[pp->np++] = (gp_plot_panel){.axes = a, .kind = GP_PANEL_HISTO, .h = set->hist, .n = m, .letter = letter};
    return 1;
}

static void fig8(paper *pp)
{
    const gp_report *r = pp->r;
    if (!densities(pp, 0, "I", 2, "(a)"))
        note_missing(pp, "(a) not drawn: no force ratios of method I");
    if (!densities(pp, 1, "II", 1, "(b)"))
        note_missing(pp, "(b) not drawn: no force ratios of method II");
    char t[NAME_LEN];
    for (size_t p = 0; p < r->st->n_points; p++) {
        const gp_stats_group *g = end_of(r, p);
        int style, dash;
        if (!g)
            continue;
        by_method(r, p, t, sizeof t, &style, &dash);
        pseries *s = series(pp, 2, t, is(r, p, "I") ? 2 : 1, 0);
        add(pp, s, g->mean[GP_Q_FSLIDE], g->mean[GP_Q_PHI], g->sd[GP_Q_PHI]);
        if (s && s->n && g->n > 1) { /* f_slide >= 0: the standard error, cut at 0 */
            double se = g->sd[GP_Q_FSLIDE] / sqrt(g->n);
            s->xlo[s->n - 1] = fmax(0.0, g->mean[GP_Q_FSLIDE] - se);
            s->xhi[s->n - 1] = g->mean[GP_Q_FSLIDE] + se;
        }
    }
    panel(pp, 2, GP_PANEL_POINTS, axes_of("sliding contacts f_{slide} (dimensionless)", GP_PLOT_LABEL_PHI, 0), "(c)");
    pp->width = 600 * (int)(pp->np ? pp->np : 1), pp->height = 650;
    layout(pp, 0, 0, pp->np);
}

static void figS2(paper *pp)
{
    end_states(pp, 0, GP_Q_PHI, NULL, by_method, x_pressure);
    if (panel(pp, 0, GP_PANEL_POINTS, axes_of(GP_PLOT_LABEL_PRESSURE, GP_PLOT_LABEL_PHI, 1), NULL))
        layout(pp, 0, 0, 1);
}

static void figS4(paper *pp)
{
    phi_z(pp, by_friction_stress);
}

/* ---- Fig. 2: time series -------------------------------------------------------- */

/* The time-series file a result names, resolved: absolute as written,
 * relative to the database's directory otherwise. */
static void ts_path(const char *db, const char *ts, char *out, size_t len)
{
    const char *slash = strrchr(db, '/');
    if (ts[0] == '/' || !slash)
        snprintf(out, len, "%s", ts);
    else
        snprintf(out, len, "%.*s/%s", (int)(slash - db), db, ts);
}

enum { TS_T, TS_KE = 3, TS_PXX, TS_PYY, TS_PZZ, TS_P, TS_PHI, TS_V, TS_PXY, TS_PXZ, TS_PYZ, TS_COLS };

/* Reads the solver's time series (job.schema.json: output.time_series):
 * columns time, "stage", stage time, KE, pxx, pyy, pzz, P, phi, volume, pxy,
 * pxz, pyz.  Returns the rows (a new array of TS_COLS each), or NULL. */
static double *ts_read(const char *path, size_t *n)
{
    FILE *f = fopen(path, "r");
    double *v = NULL;
    size_t cap = 0, rows = 0, stride = 1;
    char line[TS_LINE];
    *n = 0;
    while (f && fgets(line, sizeof line, f)) {
        double c[TS_COLS];
        const char *q1 = strchr(line, '"'), *q2 = q1 ? strchr(q1 + 1, '"') : NULL;
        if (line[0] == '#' || !q2 || sscanf(line, "%lf", &c[0]) != 1 ||
            sscanf(q2 + 1, "%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", &c[2], &c[3], &c[4], &c[5], &c[6], &c[7],
                   &c[8], &c[9], &c[10], &c[11], &c[12]) != 11)
            continue;
        if (rows++ % stride)
            continue;
        if (*n == TS_MAX_ROWS) { /* thinned: every other row kept */
            for (size_t i = 0; i < *n / 2; i++)
                memmove(v + i * TS_COLS, v + 2 * i * TS_COLS, TS_COLS * sizeof *v);
            *n /= 2;
            stride *= 2;
            if ((rows - 1) % stride)
                continue;
        }
        if (*n == cap) {
            double *b = realloc(v, (cap = cap ? 2 * cap : 256) * TS_COLS * sizeof *b);
            if (!b)
                break;
            v = b;
        }
        c[1] = 0;
        memcpy(v + *n * TS_COLS, c, sizeof c);
        (*n)++;
    }
    if (f)
        fclose(f);
    if (!*n) {
        free(v);
        v = NULL;
    }
    return v;
}

/* The time-series path each point's first done result (lowest seed) names,
 * per point index (new strings, NULL where none); NULL when none has one. */
typedef struct {
    const gp_report *r;
    char **v;
} ts_walk;

static int keep_ts_path(long long point, const char *path, void *arg)
{
    ts_walk *w = arg;
    const gp_stats_point *p = gp_stats_find_point(w->r->st, point);
    if (!w->v && p)
        w->v = calloc(w->r->st->n_points + 1, sizeof *w->v);
    if (w->v && p && !w->v[p - w->r->st->points])
        w->v[p - w->r->st->points] = strdup(path);
    return 0;
}

static char **ts_paths(const gp_report *r)
{
    ts_walk w = {r, NULL};
    gp_store *s;
    char why[512];
    if (gp_store_open(r->db, GP_STORE_READONLY, &s, why, sizeof why) == 0) {
        gp_store_each_time_series(s, r->campaign_id, keep_ts_path, &w);
        gp_store_close(s);
    }
    return w.v;
}

/* The first time series (lowest seed) of each stress mode's points, if the
 * results name one that can be read. */
static int fig2_series(paper *pp)
{
    const gp_report *r = pp->r;
    char **paths = ts_paths(r);
    static const char *const comp[] = {"xx", "yy", "zz", "xy", "xz", "yz"};
    static const int col[] = {TS_PXX, TS_PYY, TS_PZZ, TS_PXY, TS_PXZ, TS_PYZ};
    char modes[4][GP_AXIS_TEXT_MAX] = {{0}}, path[PATH_MAX], t[NAME_LEN];
    size_t nmodes = 0;
    for (size_t p = 0; paths && p < r->st->n_points && nmodes < 4; p++) {
        const char *ts = paths[p];
        size_t m = 0;
        while (m < nmodes && strcmp(modes[m], r->st->points[p].text[GP_AXIS_STRESS]) != 0)
            m++;
        if (!ts || m < nmodes)
            continue;
        ts_path(r->db, ts, path, sizeof path);
        size_t n;
        double *v = ts_read(path, &n);
        if (!v)
            continue;
        snprintf(modes[nmodes++], sizeof modes[0], "%s", r->st->points[p].text[GP_AXIS_STRESS]);
        for (int c = 0; c < 6; c++) {
            char lit[32];
            /* the key names the mode (colour); the axis label the components (line type) */
            snprintf(t, sizeof t, "%s, P_{%s}", gp_plot_literal(r->st->points[p].text[GP_AXIS_STRESS], lit, sizeof lit), comp[c]);
            pseries *s = series(pp, c < 3 ? 0 : 1, t, (int)m + 1, c % 3);
            if (s && c % 3)
                s->nokey = 1;
            else if (s)
                snprintf(s->title, sizeof s->title, "%s", lit);
            for (size_t i = 0; i < n; i++)
                add(pp, s, v[i * TS_COLS + TS_T], v[i * TS_COLS + col[c]], NAN);
        }
        if (m == 0) { /* (c): the first mode's kinetic energy, pressure and phi */
            pseries *ke = series(pp, 2, "KE per particle", 7, 0);
            pseries *pr = series(pp, 2, "P measured", 5, 0);
            pseries *phi = series(pp, 2, "φ (right axis)", 4, 0);
            if (phi)
                phi->y2 = 1;
            for (size_t i = 0; i < n; i++) {
                add(pp, ke, v[i * TS_COLS], v[i * TS_COLS + TS_KE], NAN);
                add(pp, pr, v[i * TS_COLS], v[i * TS_COLS + TS_P], NAN);
                add(pp, phi, v[i * TS_COLS], v[i * TS_COLS + TS_PHI], NAN);
            }
        }
        free(v);
    }
    for (size_t p = 0; paths && p < r->st->n_points; p++)
        free(paths[p]);
    free(paths);
    return (int)nmodes;
}

static void fig2(paper *pp)
{
    if (fig2_series(pp)) {
        gp_plot_spec a = axes_of(GP_PLOT_LABEL_TIME, "P_{xx} —, P_{yy} – –, P_{zz} ··· (k_n/d)", 0);
        gp_plot_spec b = axes_of(GP_PLOT_LABEL_TIME, "P_{xy} —, P_{xz} – –, P_{yz} ··· (k_n/d)", 0);
        gp_plot_spec c = axes_of(GP_PLOT_LABEL_TIME, "KE per particle (k_n d^2), P (k_n/d)", 1);
        a.lines = b.lines = c.lines = 1;
        c.logy = 1;
        c.y2label = "φ";
        size_t n0 = pp->np;
        panel(pp, 0, GP_PANEL_POINTS, a, "(a)");
        panel(pp, 1, GP_PANEL_POINTS, b, "(b)");
        panel(pp, 2, GP_PANEL_POINTS, c, "(c)");
        for (size_t i = n0; i < pp->np; i++) /* time series: lines, no symbols */
            for (size_t j = 0; j < pp->p[i].n; j++)
                ((gp_plot_series *)pp->p[i].s)[j].lines = 1;
        pp->width = 600 * (int)pp->np, pp->height = 650;
        layout(pp, 0, 0, pp->np);
        return;
    }
    /* no time series: the end states' deviation from the applied tensor */
    const gp_report *r = pp->r;
    char t[NAME_LEN], lit[32];
    for (size_t p = 0; p < r->st->n_points; p++) {
        long g = gp_report_end_state(r, p);
        double pa = g >= 0 ? r->det[g].p_applied : NAN;
        if (!(pa > 0))
            continue;
        snprintf(t, sizeof t, "%s, P_a = %g", gp_plot_literal(r->st->points[p].text[GP_AXIS_STRESS], lit, sizeof lit),
                 row(r, p)->v.num[GP_AXIS_PRESSURE]);
        for (int c = 0; c < 6; c++) {
            pseries *sr = series(pp, c < 3 ? 0 : 1, t, 0, 0);
            /* side by side within a component, so the bars do not hide each other */
            double dodge = sr ? 0.12 * (double)(sr - pp->set[c < 3 ? 0 : 1].s) - 0.12 : 0;
            add(pp, sr, c % 3 + 1 + dodge, r->det[g].tensor_mean[c] / pa - (c < 3), r->det[g].tensor_sd[c] / pa);
        }
    }
    static const char *const diag[] = {"xx", "yy", "zz"}, *const off[] = {"xy", "xz", "yz"};
    gp_plot_spec a = axes_of("diagonal component", LABEL_DEVIATION, 0), b = a;
    a.xtics = diag, a.n_xtics = 3, a.xmin = 0.5, a.xmax = 3.5;
    b.xlabel = "off-diagonal component", b.xtics = off, b.n_xtics = 3, b.xmin = 0.5, b.xmax = 3.5;
    panel(pp, 0, GP_PANEL_POINTS, a, "(a)");
    panel(pp, 1, GP_PANEL_POINTS, b, "(b)");
    pp->width = 1200, pp->height = 650;
    layout(pp, 0, 0, pp->np);
    note_missing(pp, "(c) and the time series not drawn: the results carry none (output.time_series)");
}

/* ---- the driver ---------------------------------------------------------------- */

static const struct {
    const char *prefix, *what;
    void (*build)(paper *);
} figures[] = {
    {"fig2", "Fig. 2: stress tensor by stress mode", fig2},
    {"fig3", "Fig. 3: φ(P_a) by packing method", fig3},
    {"fig4", "Fig. 4: φ(N_{cycle}) of method III with KWW fits", fig4},
    {"fig5", "Fig. 5: φ and Z against P_a by initial kinetic energy", fig5},
    {"fig6", "Fig. 6: φ(μ) by pressure", fig6},
    {"fig7", "Fig. 7: φ(P_a) by cell drag", fig7},
    {"fig8", "Fig. 8: sliding-force densities and φ(f_{slide})", fig8},
    {"figS2", "Fig. S2: φ(P_a), methods I and II", figS2},
    {"figS3", "Fig. S3: φ(P_a), methods I and II, initial kinetic pressure", figS2},
    {"figS4", "Fig. S4: φ and Z against P_a by friction and stress mode", figS4},
};

static void write_csv(paper *pp, const char *path)
{
    gp_csv o = {0};
    static const char *const h[] = {"panel", "series", "x", "y", "y_error", "x_bar_lo", "x_bar_hi", NULL};
    for (size_t i = 0; h[i]; i++)
        gp_csv_field(&o, i == 0, h[i]);
    gp_csv_eol(&o);
    char plain[NAME_LEN];
    for (size_t k = 0; k < PANELS; k++)
        for (size_t i = 0; i < pp->set[k].n; i++) {
            const pseries *s = &pp->set[k].s[i];
            gp_report_plain(s->title, plain, sizeof plain);
            for (size_t j = 0; j < s->n; j++) {
                char letter[8];
                snprintf(letter, sizeof letter, "%zu", k + 1);
                gp_csv_field(&o, 1, letter);
                gp_csv_field(&o, 0, plain);
                gp_csv_num(&o, s->x[j]);
                gp_csv_num(&o, s->y[j]);
                gp_csv_num(&o, s->ye[j]);
                gp_csv_num(&o, s->xlo[j]);
                gp_csv_num(&o, s->xhi[j]);
                gp_csv_eol(&o);
            }
        }
    if (gp_csv_write(&o, path) != 0) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        pp->r->n_failed++;
    } else {
        pp->r->n_tables++;
    }
    gp_csv_free(&o);
}

int gp_report_paper(gp_report *r)
{
    size_t f = 0, n = sizeof figures / sizeof figures[0];
    /* the longest matching prefix: figS2 is not fig2... */
    for (size_t i = 0, best = 0; i < n; i++)
        if (strncmp(r->campaign, figures[i].prefix, strlen(figures[i].prefix)) == 0 &&
            strlen(figures[i].prefix) > best)
            f = i, best = strlen(figures[i].prefix);
    if (strncmp(r->campaign, figures[f].prefix, strlen(figures[f].prefix)) != 0)
        return 0;
    paper *pp = calloc(1, sizeof *pp);
    if (!pp) {
        r->n_failed++;
        return -1;
    }
    pp->r = r;
    pp->width = 1200, pp->height = 800;
    figures[f].build(pp);
    char fixed[300], stem[PATH_MAX], base[PATH_MAX + 8], path[PATH_MAX + 16], err[512] = "out of memory";
    gp_report_fixed(r, 0, fixed, sizeof fixed);
    snprintf(pp->title, sizeof pp->title, "%s%s%s", figures[f].what, *fixed ? "\n" : "", fixed);
    snprintf(stem, sizeof stem, "%s_paper", r->campaign);
    for (char *c = stem; *c; c++) /* a campaign name is a file name here, as the directory is */
        if (*c == '/')
            *c = '_';
    snprintf(base, sizeof base, "%s/%s", r->dir, stem);
    int rc = 0;
    if (pp->oom) {
        fprintf(stderr, "granpack report: %s: out of memory\n", stem);
        r->n_failed++;
        rc = -1;
    } else if (pp->np == 0) {
        printf("  (%s: nothing to draw%s%s)\n", stem, *pp->missing ? ": " : "", pp->missing);
    } else {
        snprintf(path, sizeof path, "%s.csv", base);
        write_csv(pp, path);
        gp_plot_spec spec = {.out_base = base, .title = r->paper ? NULL : pp->title};
        rc = gp_plot_panels(&spec, pp->width, pp->height, pp->p, pp->np, err, sizeof err);
        char line[700];
        gp_report_plain(figures[f].what, line, sizeof line);
        if (rc == GP_PLOT_OK) {
            r->n_figures++;
            char what[1200];
            snprintf(what, sizeof what, "%s, laid out as the paper's figure%s%s%s%s", figures[f].what,
                     *fixed ? ", " : "", fixed, *pp->missing ? "; " : "", pp->missing);
            gp_report_caption(r, stem, what, 0, 0, "error bars, where drawn: one SD over seeds (the panels' "
                              "axis labels and the single figures' captions say more)");
            printf("  %s.{png,svg,%scsv}  %s, the paper's layout%s%s\n", stem, r->pdf ? "pdf," : "", line,
                   *pp->missing ? "; " : "", pp->missing);
        } else {
            r->n_failed++;
            fprintf(stderr, "granpack report: %s\n", err);
            rc = -1;
        }
    }
    for (size_t k = 0; k < PANELS; k++)
        set_free(&pp->set[k]);
    free(pp);
    return rc;
}
