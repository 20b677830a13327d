/* report.c: entries into figures (see report.h): dimensions, partitions,
 * titles, each figure's CSV and the calls into report/plot.c; end states, cycle
 * numbers and the method III fits.
 *
 * Invariant: a figure's CSV lists every entry of the figure, drawable or
 * not (a method V pressure <= 0 cannot go on a log axis, but its numbers are
 * still the campaign's); the plot leaves such points out. */
#include "report.h"
#include "csv.h"
#include "plot.h"
#include "util.h"

#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Categorical axes: the series of one category share this width (of 1). */
#define REPORT_DODGE_WIDTH 0.5

/* Series in one figure at most: the distinct colour-and-symbol styles of
 * report/plot.c; a campaign with more is split into more figures. */
#define REPORT_MAX_SERIES 8

#define KEY_LEN 256
#define TITLE_LEN 320

/* Title lines at most this many bytes: about 100 characters of 16 pt text
 * fit the 1200 px width of report/plot.c's figures. */
#define TITLE_WIDTH 96

/* The legend or title part (a printf format of gnuplot enhanced text,
 * report/plot.h) and file-name prefix of dimension d: the axis table's, and
 * the method III cycle number's. */
static const char *dim_title(int d)
{
    return d < GP_N_AXES ? gp_axes[d].dim_title : "N_{cycle} = %s";
}

static const char *dim_tag(int d)
{
    return d < GP_N_AXES ? gp_axes[d].dim_tag : "n-";
}

void gp_report_plain(const char *markup, char *out, size_t len)
{
    size_t n = 0;
    for (const char *c = markup; *c && n + 1 < len; c++) {
        if (*c == '\\' && c[1])
            out[n++] = *++c;
        else if (*c != '{' && *c != '}')
            out[n++] = *c;
    }
    if (len)
        out[n] = '\0';
}

/* The value of dimension d for e as text, "" when the point has none. */
static const char *dim_value(const gp_report *r, const gp_report_entry *e, int d, char *b, size_t len)
{
    const gp_point_row *p = &r->st->points[e->point].row;
    double v = NAN;
    if (d == GP_DIM_NCYCLE)
        v = e->n_cycle ? e->n_cycle : NAN;
    else if (gp_axes[d].kind == GP_AXIS_TEXT)
        return gp_plot_literal(p->v.text[d] ? p->v.text[d] : "", b, len);
    else
        v = p->v.num[d];
    if (isnan(v))
        b[0] = '\0';
    else
        snprintf(b, len, "%g", v);
    return b;
}

static void key_of(const gp_report *r, const gp_report_entry *e, unsigned long long mask, char *key)
{
    size_t at = 0;
    char v[64];
    key[0] = '\0';
    for (int d = 0; d < GP_DIM_COUNT; d++)
        if (mask & GP_DIM(d))
            at += (size_t)snprintf(key + at, at < KEY_LEN ? KEY_LEN - at : 0, "%s\x1f",
                                   dim_value(r, e, d, v, sizeof v));
}

typedef struct {
    const char *key;
    size_t i;
} keyed;

static int by_key(const void *a, const void *b)
{
    const keyed *x = a, *y = b;
    int c = strcmp(x->key, y->key);
    return c ? c : (x->i > y->i) - (x->i < y->i);
}

/* Classes of the entries idx[0..n) with equal values of the dimensions in
 * mask, numbered in order of first appearance: cls[i] for idx[i].  Returns
 * the number of classes, or 0 when out of memory.  By sorting the keys: a
 * campaign may have 10^5 points, each its own class (comparing each with
 * every class before it was 10^10 string comparisons). */
static size_t partition(const gp_report *r, const gp_report_entry *e, const size_t *idx, size_t n,
                        unsigned long long mask, size_t *cls)
{
    char (*keys)[KEY_LEN] = malloc((n + 1) * sizeof *keys);
    keyed *v = malloc((n + 1) * sizeof *v);
    size_t *number = malloc((n + 1) * sizeof *number), nc = 0, ng = 0;
    for (size_t i = 0; keys && v && number && i < n; i++) {
        key_of(r, &e[idx[i]], mask, keys[i]);
        v[i] = (keyed){keys[i], i};
    }
    if (keys && v && number && n > 0) {
        qsort(v, n, sizeof *v, by_key);
        for (size_t k = 0; k < n; k++) { /* cls[i]: i's group in key order, for now */
            if (k == 0 || strcmp(v[k].key, v[k - 1].key) != 0)
                number[ng++] = SIZE_MAX;
            cls[v[k].i] = ng - 1;
        }
        for (size_t i = 0; i < n; i++) { /* groups numbered as they first appear */
            if (number[cls[i]] == SIZE_MAX)
                number[cls[i]] = nc++;
            cls[i] = number[cls[i]];
        }
    }
    free(keys);
    free(v);
    free(number);
    return nc;
}

/* The dimensions of mask with two different values among the entries
 * idx[0..n); a point without the parameter (P_a,0 of method I) differs from
 * none, so a parameter of one method is not "varying" next to another. */
static unsigned long long varying(const gp_report *r, const gp_report_entry *e, const size_t *idx, size_t n,
                        unsigned long long mask)
{
    unsigned long long out = 0;
    char a[64], b[64];
    for (int d = 0; d < GP_DIM_COUNT; d++) {
        a[0] = '\0';
        for (size_t i = 0; (mask & GP_DIM(d)) && i < n && !(out & GP_DIM(d)); i++)
            if (*dim_value(r, &e[idx[i]], d, b, sizeof b) && *a && strcmp(a, b) != 0)
                out |= GP_DIM(d);
            else if (!*a)
                strcpy(a, b);
    }
    return out;
}

/* The dimensions of mask every entry idx[0..n) has a value of. */
static unsigned long long present(const gp_report *r, const gp_report_entry *e, const size_t *idx, size_t n, unsigned long long mask)
{
    char b[64];
    for (int d = 0; d < GP_DIM_COUNT; d++)
        for (size_t i = 0; (mask & GP_DIM(d)) && i < n; i++)
            if (!*dim_value(r, &e[idx[i]], d, b, sizeof b))
                mask &= ~GP_DIM(d);
    return mask;
}

/* "method II, P_a,0 = 0.1": the dimensions of mask, each with the value of
 * the first of the entries idx[0..n) that has it. */
static void describe(const gp_report *r, const gp_report_entry *e, const size_t *idx, size_t n, unsigned long long mask,
                     char *out, size_t len)
{
    size_t at = 0;
    char v[64];
    out[0] = '\0';
    for (int d = 0; d < GP_DIM_COUNT && at < len; d++) {
        v[0] = '\0';
        for (size_t i = 0; (mask & GP_DIM(d)) && i < n && !*v; i++)
            dim_value(r, &e[idx[i]], d, v, sizeof v);
        if (!*v)
            continue;
        if (at)
            at += (size_t)snprintf(out + at, len - at, ", ");
        if (at < len)
            at += (size_t)snprintf(out + at, len - at, dim_title(d), v);
    }
}

void gp_report_fixed(const gp_report *r, unsigned long long exclude, char *out, size_t len)
{
    size_t n = 0, *idx = malloc((r->st->n_points + 1) * sizeof *idx);
    gp_report_entry *e = malloc((r->st->n_points + 1) * sizeof *e);
    out[0] = '\0';
    for (size_t p = 0; idx && e && p < r->st->n_points; p++) {
        long g = gp_report_end_state(r, p);
        if (g < 0)
            continue;
        e[n] = (gp_report_entry){.point = p, .group = g, .comp = -1};
        idx[n] = n;
        n++;
    }
    if (n) {
        unsigned long long vary = varying(r, e, idx, n, GP_DIM_ALL) | (GP_DIM_ALL & ~present(r, e, idx, n, GP_DIM_ALL));
        describe(r, e, idx, n, GP_DIM_ALL & ~vary & ~exclude, out, len);
    }
    free(idx);
    free(e);
}

/* One figure being written: its entries, series, names and CSV. */
typedef struct {
    const gp_report_kind *kind;
    unsigned long long series_dims;      /* kind->series_dims less those moved to split figures */
    gp_report_entry *e;
    size_t *idx, n;            /* the figure's entries */
    size_t *series, n_series;  /* series[i]: series of idx[i] */
    char (*series_title)[TITLE_LEN];
    char name[PATH_MAX], stem[200], title[2 * TITLE_LEN + 128]; /* room for campaign, what, fixed */
    gp_csv csv;
    double ymin, ymax;         /* ymin < ymax: the y range its family shares; else the data's */
} figure;

static void file_tag(char *out, size_t len, const char *tag, const char *value)
{
    snprintf(out, len, "_%s%s", tag, value);
    for (char *c = out + 1; *c; c++)
        if (!(*c == '.' || *c == '-' || *c == '+' || (*c >= '0' && *c <= '9') ||
              (*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z')))
            *c = '_';
}

/* Breaks s into lines of at most `width` bytes at its ", " separators
 * (the comma stays at the end of the line). */
static void wrap(char *s, size_t width)
{
    char *line = s;
    for (char *sep; (sep = strstr(line, ", ")) && strlen(line) > width;) {
        char *cut = sep;  /* the last separator that keeps the line within width */
        for (char *next; (next = strstr(cut + 2, ", ")) && (size_t)(next - line) < width;)
            cut = next;
        cut[1] = '\n';
        line = cut + 2;
    }
}

/* Names, titles and series of the figure; `across` are the figure dimensions
 * that vary over the whole kind (they name the file). */
static int figure_begin(gp_report *r, figure *f, unsigned long long across)
{
    const gp_report_entry *first = &f->e[f->idx[0]];
    char v[64], tag[96];
    snprintf(f->stem, sizeof f->stem, "%s", f->kind->stem);
    for (int d = 0; d < GP_DIM_COUNT; d++)
        if ((across & GP_DIM(d)) && *dim_value(r, first, d, v, sizeof v)) {
            file_tag(tag, sizeof tag, dim_tag(d), v);
            strncat(f->stem, tag, sizeof f->stem - strlen(f->stem) - 1);
        }
    snprintf(f->name, sizeof f->name, "%s/%s", r->dir, f->stem);
    /* the title names what all entries share; a parameter some entries lack
     * (P_a,0 next to method I) is the legend's, as one that varies */
    unsigned long long vary = varying(r, f->e, f->idx, f->n, GP_DIM_ALL);
    vary |= GP_DIM_ALL & ~present(r, f->e, f->idx, f->n, GP_DIM_ALL);
    char fixed[TITLE_LEN];
    describe(r, f->e, f->idx, f->n, GP_DIM_ALL & ~vary, fixed, sizeof fixed);
    wrap(fixed, TITLE_WIDTH);
    snprintf(f->title, sizeof f->title, "%s%s%s", f->kind->what, *fixed ? "\n" : "", fixed);
    f->series = malloc(f->n * sizeof *f->series);
    f->n_series = f->series ? partition(r, f->e, f->idx, f->n, f->series_dims, f->series) : 0;
    f->series_title = calloc(f->n_series + 1, sizeof *f->series_title);
    if (!f->series || !f->n_series || !f->series_title)
        return -1;
    for (size_t i = 0; i < f->n; i++) {
        char *t = f->series_title[f->series[i]];
        if (*t)
            continue;
        describe(r, f->e, &f->idx[i], 1, f->series_dims & vary, t, TITLE_LEN);
        if (!*t) /* nothing varies */
            describe(r, f->e, &f->idx[i], 1, f->kind->legend_dims, t, TITLE_LEN);
        if (!*t)
            describe(r, f->e, &f->idx[i], 1, GP_DIM(GP_DIM_METHOD), t, TITLE_LEN);
    }
    return 0;
}

static void figure_end(figure *f)
{
    free(f->series);
    free(f->series_title);
    gp_csv_free(&f->csv);
}

/* The columns every figure CSV starts with: the series, the point, the state. */
static void row_head(gp_csv *o, const gp_report *r, const char *series, const gp_report_entry *e)
{
    char plain[TITLE_LEN];
    gp_report_plain(series, plain, sizeof plain);
    gp_csv_field(o, 1, plain);
    gp_csv_point_fields(o, 0, &r->st->points[e->point].row, r->st->axis_set);
    const gp_stats_group *g = e->group >= 0 ? &r->st->groups[e->group] : NULL;
    gp_csv_field(o, 0, g ? g->label : "");
    gp_csv_int(o, g ? g->idx : 0, g != NULL);
    gp_csv_int(o, g ? g->n : 0, g != NULL);
}

static void header_head(gp_csv *o, const gp_report *r)
{
    gp_csv_field(o, 1, "series");
    gp_csv_point_header(o, 0, r->st->axis_set);
    gp_csv_field(o, 0, "state");
    gp_csv_field(o, 0, "state_index");
    gp_csv_field(o, 0, "n");
}

static int write_csv(gp_report *r, figure *f)
{
    char path[PATH_MAX + 8];
    snprintf(path, sizeof path, "%s.csv", f->name);
    if (gp_csv_write(&f->csv, path) != 0) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        r->n_failed++;
        return -1;
    }
    r->n_tables++;
    return 0;
}

/* The title on one line for the terminal, without markup: its first line
 * break as "; ", the wrapping ones (after a comma) as spaces. */
static const char *one_line(const char *title)
{
    static char buf[sizeof ((figure *)0)->title + 2], plain[sizeof buf];
    const char *nl = strchr(title, '\n');
    if (nl)
        snprintf(buf, sizeof buf, "%.*s; %s", (int)(nl - title), title, nl + 1);
    else
        snprintf(buf, sizeof buf, "%s", title);
    for (char *c = buf; (c = strchr(c, '\n'));)
        *c = ' ';
    gp_report_plain(buf, plain, sizeof plain);
    return plain;
}

void gp_report_caption(gp_report *r, const char *stem, const char *what, int seeds_lo, int seeds_hi,
                       const char *bars)
{
    char text[2048], plain[2048], seeds[64] = "";
    if (seeds_hi > 0 && seeds_lo == seeds_hi)
        snprintf(seeds, sizeof seeds, "; %d seed%s per point", seeds_hi, seeds_hi == 1 ? "" : "s");
    else if (seeds_hi > 0)
        snprintf(seeds, sizeof seeds, "; %d to %d seeds per point", seeds_lo, seeds_hi);
    snprintf(text, sizeof text, "%s. Campaign %s%s; %s.", what, r->campaign, seeds,
             bars ? bars : "no error bars");
    for (char *c = text; (c = strchr(c, '\n'));)
        *c = ' ';
    gp_report_plain(text, plain, sizeof plain);
    char **a = realloc(r->caption_stem, (r->n_captions + 1) * sizeof *a);
    if (a)
        r->caption_stem = a;
    char **b = a ? realloc(r->caption, (r->n_captions + 1) * sizeof *b) : NULL;
    if (b)
        r->caption = b;
    if (!a || !b)
        return;
    r->caption_stem[r->n_captions] = strdup(stem);
    r->caption[r->n_captions] = strdup(plain);
    if (r->caption_stem[r->n_captions] && r->caption[r->n_captions])
        r->n_captions++;
    else {
        free(r->caption_stem[r->n_captions]);
        free(r->caption[r->n_captions]);
    }
}

const char *gp_report_caption_of(const gp_report *r, const char *stem)
{
    for (size_t i = r->n_captions; i-- > 0;) /* the last one made */
        if (strcmp(r->caption_stem[i], stem) == 0)
            return r->caption[i];
    return NULL;
}

void gp_report_captions_free(gp_report *r)
{
    for (size_t i = 0; i < r->n_captions; i++) {
        free(r->caption_stem[i]);
        free(r->caption[i]);
    }
    free(r->caption_stem);
    free(r->caption);
    r->caption_stem = r->caption = NULL;
    r->n_captions = 0;
}

/* The figure's caption: its kind's title head, the seeds of its entries'
 * states and its bars (the kind's, else what its title says after "bars: "). */
static void figure_caption(gp_report *r, const figure *f)
{
    int lo = 0, hi = 0;
    for (size_t i = 0; i < f->n; i++) {
        const gp_report_entry *e = &f->e[f->idx[i]];
        int n = e->group >= 0 ? r->st->groups[e->group].n : 0;
        if (n > 0 && (lo == 0 || n < lo))
            lo = n;
        hi = n > hi ? n : hi;
    }
    char what[512], bars[512];
    const char *b = strstr(f->kind->what, "; bars: ");
    snprintf(what, sizeof what, "%.*s", b ? (int)(b - f->kind->what) : (int)strlen(f->kind->what), f->kind->what);
    if (f->kind->bars)
        snprintf(bars, sizeof bars, "%s", f->kind->bars);
    else if (b)
        snprintf(bars, sizeof bars, "error bars: %s", b + strlen("; bars: "));
    const char *fixed = strchr(f->title, '\n');
    char full[1024];
    snprintf(full, sizeof full, "%s%s%s", what, fixed ? ", " : "", fixed ? fixed + 1 : "");
    gp_report_caption(r, f->stem, full, lo, hi, f->kind->bars || b ? bars : NULL);
}

static void report_plot(gp_report *r, figure *f, int rc, const char *err)
{
    if (rc == GP_PLOT_OK) {
        figure_caption(r, f);
        r->n_figures++;
        printf("  %s.{png,svg,%scsv}  %s\n", f->stem, r->pdf ? "pdf," : "", one_line(f->title));
    } else {
        r->n_failed++;
        gp_util_line(stderr, "granpack report: %s", err);
    }
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The smallest gap between two distinct x values of the figure, on the
 * axis's scale (log10 x on a log axis); 0 when there is one x. */
static double smallest_gap(const figure *f, int logx)
{
    double *t = malloc((f->n + 1) * sizeof *t), gap = INFINITY;
    size_t m = 0;
    for (size_t i = 0; t && i < f->n; i++) {
        double x = f->e[f->idx[i]].x;
        if (isfinite(x) && (!logx || x > 0))
            t[m++] = logx ? log10(x) : x;
    }
    if (t)
        qsort(t, m, sizeof *t, by_value);
    for (size_t i = 1; t && i < m; i++)
        if (t[i] > t[i - 1] && t[i] - t[i - 1] < gap)
            gap = t[i] - t[i - 1];
    free(t);
    return isfinite(gap) ? gap : 0;
}

/* x of entry i on the plot: NaN where a log axis cannot take it; spread
 * sideways on a categorical axis, and on a numeric one of a dodging kind
 * (the series over a fifth of the smallest gap: bars at one x do not hide
 * each other, and no point comes near its neighbour's x). */
static double plot_x(const figure *f, size_t i, int logx, double gap)
{
    double x = f->e[f->idx[i]].x;
    if (logx && !(x > 0))
        return NAN;
    double side = f->n_series > 1 ? (double)f->series[i] / (double)(f->n_series - 1) - 0.5 : 0;
    if (f->kind->xtics && f->n_series > 1)
        x += REPORT_DODGE_WIDTH * side;
    else if (f->kind->dodge && gap > 0)
        x = logx ? x * pow(10, 0.2 * gap * side) : x + 0.2 * gap * side;
    return x;
}

static int any_finite(const double *v, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i]))
            return 1;
    return 0;
}

/* Whether the figure's x axis is logarithmic: GP_REPORT_LOG_WIDE asks for
 * it only when the x values span two decades (N_cycle 1..1000, not 1..12,
 * where a log axis would label only 1 and 10). */
static int log_x(const figure *f)
{
    if (f->kind->logx != GP_REPORT_LOG_WIDE)
        return f->kind->logx;
    double lo = INFINITY, hi = 0;
    for (size_t i = 0; i < f->n; i++)
        if (f->e[f->idx[i]].x > 0) {
            lo = fmin(lo, f->e[f->idx[i]].x);
            hi = fmax(hi, f->e[f->idx[i]].x);
        }
    return hi >= 100 * lo;
}

/* Draws the points (and fitted curves) of a figure. */
static void plot_points(gp_report *r, figure *f)
{
    int logx = log_x(f);
    double gap = f->kind->dodge ? smallest_gap(f, logx) : 0;
    size_t n = f->n;
    double *v = malloc((6 * n + 1) * sizeof *v);
    gp_plot_series *s = calloc(f->n_series + 1, sizeof *s);
    char (*title)[TITLE_LEN + 16] = calloc(f->n_series + 1, sizeof *title);
    size_t ns = 0, at = 0;
    int curves = 0;
    for (size_t k = 0; v && s && title && k < f->n_series; k++) {
        double *x = v + at, *y = v + n + at, *ye = v + 2 * n + at, *xe = v + 3 * n + at;
        double *xlo = v + 4 * n + at, *xhi = v + 5 * n + at;
        size_t m = 0, point = 0;
        for (size_t i = 0; i < n; i++) {
            if (f->series[i] != k)
                continue;
            const gp_report_entry *e = &f->e[f->idx[i]];
            x[m] = plot_x(f, i, logx, gap);
            y[m] = f->kind->logy && !(e->y > 0) ? NAN : e->y;
            ye[m] = e->yerr;
            xe[m] = e->xerr;
            xlo[m] = e->xlo;
            xhi[m] = e->xhi;
            point = e->point;
            m++;
        }
        int drawable = 0;
        for (size_t i = 0; i < m; i++)
            drawable |= isfinite(x[i]) && isfinite(y[i]);
        if (!drawable)
            continue;
        const gp_fit_result *fit = f->kind->fit_model >= 0 && r->fits ? &r->fits[point][f->kind->fit_model] : NULL;
        int fitted = fit && fit->converged;
        curves |= fitted;
        snprintf(title[k], sizeof title[k], "%s%s", f->series_title[k], fit && !fitted ? " (not fitted)" : "");
        s[ns++] = (gp_plot_series){.title = title[k], .x = x, .y = y, .n = m,
                                   .yerr = any_finite(ye, m) ? ye : NULL,
                                   .xerr = any_finite(xe, m) ? xe : NULL,
                                   .xlo = any_finite(xlo, m) ? xlo : NULL, .xhi = any_finite(xhi, m) ? xhi : NULL,
                                   .curve = fitted ? gp_fit_curve : NULL, .curve_ctx = fit};
        at += m;
    }
    char err[512] = "out of memory";
    int rc = GP_PLOT_EINVAL;
    if (v && s && title && ns == 0) {
        printf("  %s.csv  %s (nothing to draw)\n", f->stem, one_line(f->title));
        rc = -1;
    } else if (v && s && title) {
        gp_plot_spec spec = {.out_base = f->name, .title = r->paper ? NULL : f->title, .xlabel = f->kind->xlabel,
                             .ylabel = f->kind->ylabel, .logx = logx, .logy = f->kind->logy,
                             .xtics = f->kind->xtics, .n_xtics = f->kind->n_xtics, .lines = f->kind->lines,
                             .ymin = f->ymin, .ymax = f->ymax};
        /* the curves are in their series' colours: the key says so in its
         * title, not with a line of a colour no curve has */
        if (curves)
            spec.curve_legend = f->kind->fit_model == GP_FIT_KWW ? "lines: KWW fits"
                                                                 : "lines: logarithmic fits (Knight 1995)";
        rc = f->kind->fit_model >= 0 ? gp_plot_fits(&spec, s, ns, err, sizeof err)
                                     : gp_plot_errorbars(&spec, s, ns, err, sizeof err);
    }
    if (rc >= 0)
        report_plot(r, f, rc, err);
    free(v);
    free(s);
    free(title);
}

/* The most series any figure would have when split by fdims, then sdims
 * (SIZE_MAX when out of memory).  A class of fdims | sdims lies in one
 * figure, so counting each once per figure counts that figure's series. */
static size_t most_series(const gp_report *r, const gp_report_entry *e, const size_t *all, size_t n,
                          unsigned long long fdims, unsigned long long sdims, size_t *cf, size_t *cs)
{
    size_t nf = partition(r, e, all, n, fdims, cf), ns = partition(r, e, all, n, fdims | sdims, cs);
    size_t *count = calloc(nf + 1, sizeof *count), most = 0;
    char *seen = calloc(ns + 1, 1);
    for (size_t i = 0; count && seen && i < n; i++)
        if (!seen[cs[i]]) {
            seen[cs[i]] = 1;
            most = ++count[cf[i]] > most ? count[cf[i]] : most;
        }
    if (!count || !seen)
        most = SIZE_MAX;
    free(count);
    free(seen);
    return most;
}

/* Moves series dimensions to the figure dimensions, in this order, until no
 * figure has more series than report/plot.c has styles: a legend of 24 entries
 * helps no one. */
static void split_dims(const gp_report *r, const gp_report_entry *e, const size_t *all, size_t n,
                       unsigned long long *fdims, unsigned long long *sdims, size_t *cf, size_t *cs)
{
    static const gp_report_dim order[] = {GP_DIM_STRESS, GP_DIM_FRICTION, GP_DIM_DRAG, GP_DIM_KE,
                                          GP_DIM_PDAMP, GP_DIM_P_INITIAL, GP_DIM_METHOD, GP_DIM_PRESSURE};
    for (size_t k = 0; k < sizeof order / sizeof order[0] &&
                       most_series(r, e, all, n, *fdims, *sdims, cf, cs) > REPORT_MAX_SERIES; k++)
        if ((*sdims & GP_DIM(order[k])) && (varying(r, e, all, n, GP_DIM(order[k])))) {
            *fdims |= GP_DIM(order[k]);
            *sdims &= ~GP_DIM(order[k]);
        }
}

static void emit_histograms(gp_report *r, figure *f);

/* The y values entry e draws, its bars' ends included (a histogram's
 * densities, mean + one SD): lo, hi widened to take them in.  On a log axis
 * only positive values count. */
static void widen_y(const gp_report *r, const gp_report_entry *e, int histo, int logy, double *lo, double *hi)
{
    if (histo) {
        const gp_detail *d = &r->det[e->group];
        for (size_t b = 0; b < d->nbins; b++) {
            double w = d->hi[b] - d->lo[b], m = d->mean[b] / w, sd = d->sd[b] / w;
            double top = d->hist_seeds > 1 && isfinite(sd) ? m + sd : m;
            if (isfinite(top) && !(top <= *hi))
                *hi = top;
        }
        *lo = 0; /* probabilities start at 0 (plot.c) */
        return;
    }
    const double v[3] = {e->y, e->y - e->yerr, e->y + e->yerr};
    for (size_t i = 0; i < 3; i++)
        if (isfinite(v[i]) && (!logy || v[i] > 0)) {
            if (!(v[i] >= *lo))
                *lo = v[i];
            if (!(v[i] <= *hi))
                *hi = v[i];
        }
}

/* The y range that the figures of one family (one kind, split into several
 * figures by a dimension: a stress figure per N) share, so that panels that
 * compare are read on one scale (issue 30): the data's overall range, bars
 * included, plus 4% each side as plot.c gives an autoscaled axis (on a log
 * axis, 4% of the decades).  *lo = *hi = 0 when there is nothing to span. */
static void shared_y(const gp_report *r, const gp_report_kind *kind, const gp_report_entry *e, size_t n,
                     int histo, double *lo, double *hi)
{
    double a = NAN, b = NAN;
    for (size_t i = 0; i < n; i++)
        widen_y(r, &e[i], histo, kind->logy, &a, &b);
    *lo = *hi = 0;
    if (!isfinite(a) || !isfinite(b))
        return;
    if (kind->logy) {
        a = log10(a);
        b = log10(b);
    }
    double pad = b > a ? 0.04 * (b - a) : (a != 0 ? 0.1 * fabs(a) : 1);
    a = histo ? 0 : a - pad;
    b += pad;
    *lo = kind->logy ? pow(10, a) : a;
    *hi = kind->logy ? pow(10, b) : b;
}

/* Calls emit for each figure of the kind.  Returns 0, or -1 if any failed. */
static int each_figure(gp_report *r, const gp_report_kind *kind, gp_report_entry *e, size_t n,
                       void (*emit)(gp_report *, figure *))
{
    if (n == 0)
        return 0;
    size_t *all = malloc(n * sizeof *all), *cls = malloc(n * sizeof *cls), *idx = malloc(n * sizeof *idx);
    int failed = r->n_failed;
    unsigned long long fdims = kind->figure_dims, sdims = kind->series_dims;
    for (size_t i = 0; all && i < n; i++)
        all[i] = i;
    if (all && cls && idx)
        split_dims(r, e, all, n, &fdims, &sdims, cls, idx);
    size_t nf = all && cls && idx ? partition(r, e, all, n, fdims, cls) : 0;
    unsigned long long across = nf > 1 ? varying(r, e, all, n, fdims) : 0;
    if (nf == 0) {
        fprintf(stderr, "granpack report: %s: out of memory\n", kind->stem);
        r->n_failed++;
    }
    /* The entries of each figure, in order, one after the other in idx
     * (a counting sort: a pass over all entries per figure was n^2). */
    size_t *start = nf ? calloc(nf + 1, sizeof *start) : NULL;
    if (nf && !start) {
        fprintf(stderr, "granpack report: %s: out of memory\n", kind->stem);
        r->n_failed++;
        nf = 0;
    }
    for (size_t i = 0; i < n && nf; i++)
        start[cls[i] + 1]++;
    for (size_t c = 0; c < nf; c++)
        start[c + 1] += start[c];
    for (size_t i = 0; i < n && nf; i++)
        idx[start[cls[i]]++] = i;
    for (size_t c = nf; c-- > 0;) /* each start moved to the next's: back to its own */
        start[c + 1] = start[c];
    if (nf)
        start[0] = 0;
    double ylo = 0, yhi = 0;
    if (nf > 1)
        shared_y(r, kind, e, n, emit == emit_histograms, &ylo, &yhi);
    for (size_t c = 0; c < nf; c++) {
        figure f = {.kind = kind, .series_dims = sdims, .e = e, .idx = idx + start[c],
                    .n = start[c + 1] - start[c], .ymin = ylo, .ymax = yhi};
        if (figure_begin(r, &f, across) != 0) {
            fprintf(stderr, "granpack report: %s: out of memory\n", kind->stem);
            r->n_failed++;
        } else {
            emit(r, &f);
        }
        figure_end(&f);
    }
    free(start);
    free(all);
    free(cls);
    free(idx);
    return r->n_failed > failed ? -1 : 0;
}

static void emit_points(gp_report *r, figure *f)
{
    header_head(&f->csv, r);
    f->kind->columns(r, NULL, &f->csv);
    gp_csv_eol(&f->csv);
    for (size_t k = 0; k < f->n_series; k++)
        for (size_t i = 0; i < f->n; i++)
            if (f->series[i] == k) {
                row_head(&f->csv, r, f->series_title[k], &f->e[f->idx[i]]);
                f->kind->columns(r, &f->e[f->idx[i]], &f->csv);
                gp_csv_eol(&f->csv);
            }
    if (write_csv(r, f) == 0 && r->plots)
        plot_points(r, f);
    else if (!r->plots)
        printf("  %s.csv  %s\n", f->stem, one_line(f->title));
}

int gp_report_points(gp_report *r, const gp_report_kind *kind, gp_report_entry *e, size_t n)
{
    return each_figure(r, kind, e, n, emit_points);
}

double *gp_report_density(const gp_detail *d)
{
    double *v = malloc((2 * d->nbins + 1) * sizeof *v);
    for (size_t b = 0; v && b < d->nbins; b++) {
        double w = d->hi[b] - d->lo[b];
        v[b] = d->mean[b] / w;
        v[d->nbins + b] = d->sd[b] / w;
    }
    return v;
}

static void emit_histograms(gp_report *r, figure *f)
{
    static const char *const cols[] = {"seeds_in_histogram", "bin_lo", "bin_hi", "probability_mean",
                                       "probability_std", "density_mean", "density_std", NULL};
    header_head(&f->csv, r);
    for (size_t c = 0; cols[c]; c++)
        gp_csv_field(&f->csv, 0, cols[c]);
    gp_csv_eol(&f->csv);
    gp_plot_histo_series *h = calloc(f->n + 1, sizeof *h);
    double **dens = calloc(f->n + 1, sizeof *dens);
    size_t nh = 0;
    int oom = !h || !dens;
    for (size_t k = 0; !oom && k < f->n_series; k++)
        for (size_t i = 0; !oom && i < f->n; i++) {
            const gp_report_entry *e = &f->e[f->idx[i]];
            const gp_detail *d = &r->det[e->group];
            if (f->series[i] != k)
                continue;
            double *v = dens[nh] = gp_report_density(d);
            if (!v) {
                oom = 1;
                break;
            }
            for (size_t b = 0; b < d->nbins; b++) {
                row_head(&f->csv, r, f->series_title[k], e);
                gp_csv_int(&f->csv, d->hist_seeds, 1);
                gp_csv_num(&f->csv, d->lo[b]);
                gp_csv_num(&f->csv, d->hi[b]);
                gp_csv_num(&f->csv, d->mean[b]);
                gp_csv_num(&f->csv, d->sd[b]);
                gp_csv_num(&f->csv, v[b]);
                gp_csv_num(&f->csv, v[d->nbins + b]);
                gp_csv_eol(&f->csv);
            }
            /* a density, whose value does not depend on the bin width */
            h[nh] = (gp_plot_histo_series){f->series_title[k], d->centre, v,
                                           d->hist_seeds > 1 ? v + d->nbins : NULL, d->nbins, 0, 0};
            nh++;
        }
    if (oom) {
        fprintf(stderr, "granpack report: %s: out of memory\n", f->stem);
        r->n_failed++;
    } else     if (write_csv(r, f) == 0 && r->plots) {
        gp_plot_spec spec = {.out_base = f->name, .title = r->paper ? NULL : f->title, .xlabel = f->kind->xlabel,
                             .ylabel = f->kind->ylabel, .ymin = f->ymin, .ymax = f->ymax};
        for (size_t i = 0; i < f->n; i++) { /* x from the outermost bin edges */
            const gp_detail *d = &r->det[f->e[f->idx[i]].group];
            spec.xmin = i == 0 || d->lo[0] < spec.xmin ? d->lo[0] : spec.xmin;
            spec.xmax = i == 0 || d->hi[d->nbins - 1] > spec.xmax ? d->hi[d->nbins - 1] : spec.xmax;
        }
        char err[512] = "out of memory";
        report_plot(r, f, gp_plot_histogram(&spec, h, nh, err, sizeof err), err);
    } else if (!r->plots) {
        printf("  %s.csv  %s\n", f->stem, one_line(f->title));
    }
    for (size_t i = 0; dens && i < nh; i++)
        free(dens[i]);
    free(dens);
    free(h);
}

int gp_report_histograms(gp_report *r, const gp_report_kind *kind, gp_report_entry *e, size_t n)
{
    return each_figure(r, kind, e, n, emit_histograms);
}

long gp_report_end_state(const gp_report *r, size_t point)
{
    long last = -1;
    for (size_t g = 0; g < r->st->n_groups; g++) {
        const gp_stats_group *gr = &r->st->groups[g];
        if (gr->point != point)
            continue;
        if (strcmp(gr->label, "final") == 0)
            return (long)g;
        if (last < 0 || gr->idx >= r->st->groups[last].idx)
            last = (long)g;
    }
    return last;
}

int gp_report_cycle_of(const char *label)
{
    int k = 0;
    char tail;
    return sscanf(label, "cycle %d%c", &k, &tail) == 1 && k > 0 ? k : 0;
}

int gp_report_fit_cycles(gp_report *r)
{
    const gp_stats *st = r->st;
    r->fits = calloc(st->n_points + 1, sizeof *r->fits);
    double *n = malloc((st->n_groups + 1) * sizeof *n), *phi = malloc((st->n_groups + 1) * sizeof *phi);
    int rc = r->fits && n && phi ? 0 : -1;
    for (size_t p = 0; rc == 0 && p < st->n_points; p++) {
        if (strcmp(st->points[p].text[GP_AXIS_METHOD], "III") != 0)
            continue;
        size_t m = 0;
        for (size_t g = 0; g < st->n_groups; g++) {
            int k = st->groups[g].point == p ? gp_report_cycle_of(st->groups[g].label) : 0;
            if (k > 0) {
                n[m] = k;
                phi[m++] = st->groups[g].mean[GP_Q_PHI];
            }
        }
        gp_fit_kww(n, phi, NULL, m, NULL, &r->fits[p][GP_FIT_KWW]);
        gp_fit_log(n, phi, NULL, m, NULL, &r->fits[p][GP_FIT_LOG]);
    }
    free(n);
    free(phi);
    return rc;
}
