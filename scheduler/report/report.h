/* report.h: the figures and tables of `granpack report` for one campaign.
 *
 * A figure is built from *entries*: (parameter point, aggregated state)
 * pairs, each with the x, y and error values it is drawn at.  Entries are
 * split into figures and, within a figure, into series by the parameters
 * (dimensions) each kind of figure names; legend entries name the
 * dimensions that vary within the figure, titles the ones that do not.
 * Every figure NAME is written as NAME.png, NAME.svg (report/plot.h) and NAME.csv
 * (its numbers, formatted as `granpack export` formats them: report/csv.h).
 *
 * Which state stands for a point ("end state"): "final" where the protocol
 * has one (I, II), else its last state (III: the last cycle, IV: the last
 * step, V: the last volume step). */
#ifndef GP_REPORT_H
#define GP_REPORT_H

#include <stddef.h>
#include "detail.h"
#include "fit.h"
#include "stats.h"

/* Parameter dimensions of a point: its axes (axes.h, dimension d is axis
 * d, in that order titles name them), then GP_DIM_NCYCLE, the cycle number
 * of a method III state (absent for other methods). */
typedef enum {
    GP_DIM_METHOD = GP_AXIS_METHOD, GP_DIM_P_INITIAL = GP_AXIS_P_INITIAL,
    GP_DIM_PRESSURE = GP_AXIS_PRESSURE, GP_DIM_CYCLES = GP_AXIS_CYCLES, GP_DIM_STEPS = GP_AXIS_STEPS,
    GP_DIM_DPHI = GP_AXIS_DPHI, GP_DIM_FRICTION = GP_AXIS_FRICTION, GP_DIM_KE = GP_AXIS_KE,
    GP_DIM_PDAMP = GP_AXIS_PDAMP, GP_DIM_DRAG = GP_AXIS_DRAG, GP_DIM_STRESS = GP_AXIS_STRESS,
    GP_DIM_NCYCLE = GP_N_AXES, GP_DIM_COUNT
} gp_report_dim;

#define GP_DIM(d) (1ull << (d))
#define GP_DIM_ALL ((1ull << GP_DIM_COUNT) - 1ull)
_Static_assert(GP_DIM_COUNT < 64, "dimension masks are 64 bits");

#define GP_REPORT_LOG_WIDE 2

typedef struct {
    size_t point;            /* index into stats.points */
    long group;              /* index into stats.groups and detail; -1 for none (a fit) */
    int n_cycle;             /* method III: the state's cycle number; else 0 */
    int comp;                /* stress figures: the pressure-tensor component; else -1 */
    double x, xerr, y, yerr; /* where it is drawn (NaN: not drawn; errors NaN: no bar) */
    double xlo, xhi;         /* NaN, or the ends of the horizontal bar (instead of x -+ xerr) */
} gp_report_entry;

/* One series of a finite-size study (report --x n_particles): the end
 * states at each N of one combination of the other axes, extrapolated to
 * N -> infinity along y_inf + slope N^-1/2 (report/fit.h). */
typedef struct {
    char series[256];        /* its legend entry (enhanced text), the axes that differ between series */
    size_t point;            /* one of its points: the values of its other axes */
    double n_min, n_max;
    gp_fit_size fit;
} gp_report_size_fit;

typedef struct {
    const gp_stats *st;
    const gp_detail *det;    /* st->n_groups, parallel to st->groups */
    gp_fit_result (*fits)[2];/* per point: [GP_FIT_KWW], [GP_FIT_LOG]; method III only */
    const char *dir;         /* output directory */
    const char *campaign;    /* campaign name: names the paper figure's files */
    int plots;               /* 0: gnuplot missing, write tables only */
    int paper;               /* --style paper: no titles */
    int paper_only;          /* --paper-only: the paper's figure, not the single plots */
    int pdf;                 /* gnuplot writes PDFs too (pdfcairo) */
    const char *db;          /* the database (time series paths relative to its directory) */
    long long campaign_id;
    /* --x: a figure of quantity y_quantity (GP_Q_*) against axis x_axis
     * (-1: none), one series per value of series_axis (-1: of every other
     * axis that varies); bars one standard error, or one SD with bars_sd */
    int x_axis, series_axis, y_quantity, bars_sd;
    gp_report_size_fit *size_fits;   /* --x n_particles: per series (free()), for the page */
    size_t n_size_fits;
    int n_figures, n_tables, n_failed;
    /* One caption per figure drawn (gp_report_caption), for the page. */
    char **caption_stem, **caption;
    size_t n_captions;
} gp_report;

/* One kind of figure: how entries become figures, series and CSV columns. */
typedef struct gp_report_kind gp_report_kind;
struct gp_report_kind {
    const char *stem;        /* file name stem, e.g. "phi_pressure" */
    const char *what;        /* title head, e.g. "φ(P_a)" */
    const char *xlabel, *ylabel;
    int logx, logy;          /* log axes; logx GP_REPORT_LOG_WIDE: only when x spans two decades */
    unsigned long long figure_dims;    /* dimensions that start a new figure */
    unsigned long long series_dims;    /* dimensions that start a new series within a figure */
    int fit_model;           /* -1, or GP_FIT_KWW / GP_FIT_LOG: draw the point's fitted curve */
    const char *const *xtics;/* categorical x axis labels, or NULL */
    size_t n_xtics;
    int lines;               /* join the points of a series (a path) */
    const char *bars;        /* what the error bars are, for the caption; NULL: what says it after "bars: " */
    int dodge;               /* spread the series sideways where they share x values */
    unsigned long long legend_dims;    /* name a series when nothing varies within the figure (0: the method) */
    /* CSV value columns after the common ones: header names when e is NULL */
    void (*columns)(const gp_report *r, const gp_report_entry *e, void *csv);
};

/* The end state of point i (its group index), or -1 when it has none. */
long gp_report_end_state(const gp_report *r, size_t point);

/* The cycle number of a method III state ("cycle 7" -> 7), or 0. */
int gp_report_cycle_of(const char *label);

/* Fits KWW and the logarithmic law to phi(N_cycle) (seed means, unweighted)
 * of every method III point; r->fits gets a new array (free()).  Returns 0,
 * or -1 when out of memory. */
int gp_report_fit_cycles(gp_report *r);

/* Splits entries by kind->figure_dims, then series; writes NAME.csv and,
 * when r->plots, NAME.png and NAME.svg for each figure with a drawable
 * point; prints one line per file set on stdout.  On a categorical x axis
 * (kind->xtics) the series are spread sideways so their bars do not hide
 * each other.  Returns 0, or -1 after printing why (the report goes on). */
int gp_report_points(gp_report *r, const gp_report_kind *kind, gp_report_entry *e, size_t n);

/* The same for histograms: one series per entry, drawn from its detail's
 * aggregated force-ratio histogram; the CSV has one row per bin. */
int gp_report_histograms(gp_report *r, const gp_report_kind *kind, gp_report_entry *e, size_t n);

/* All figures and tables of the campaign in r (report/report_figs.c), then the
 * paper's figure of the campaign (report/report_paper.c). */
int gp_report_write(gp_report *r);

/* The paper's figure laid out as the paper draws it, when the campaign is
 * one of campaigns/ (its name starts with fig2..fig8 or figS2..figS4): NAME
 * is CAMPAIGN_paper (.png, .svg, .pdf, .csv).  Returns 0, or -1 after
 * printing why. */
int gp_report_paper(gp_report *r);

/* DIR/index.html of the report in r (r->dir, r->db; report/report_html.c): the
 * figures, the table of means and SDs, the fits, the seeds done per point,
 * the failed jobs with their reasons, the provenance (solver versions,
 * hosts, run times) and the campaign file.  Returns 0, or -1 after
 * printing why. */
int gp_report_html(const gp_report *r, long long campaign);

/* DIR/index.html linking each campaign's DIR/NAME/index.html. */
int gp_report_html_index(const char *dir, const gp_campaign_counts *c, size_t n);

/* Records the caption of figure `stem` (enhanced text allowed: it is shown
 * plain): what it shows, then the campaign, the seeds behind each point
 * (seeds_lo..seeds_hi; 0 when it names none) and what its error bars are
 * (NULL: it has none).  Out of memory loses the caption, nothing else. */
void gp_report_caption(gp_report *r, const char *stem, const char *what, int seeds_lo, int seeds_hi,
                       const char *bars);

/* The caption recorded for figure `stem`, or NULL. */
const char *gp_report_caption_of(const gp_report *r, const char *stem);

/* Frees the captions. */
void gp_report_captions_free(gp_report *r);

/* "μ = 0.2, P_{damp} = 2.25": the parameters (less those in exclude) that
 * every point's end state has, with one value, as a title (enhanced text). */
void gp_report_fixed(const gp_report *r, unsigned long long exclude, char *out, size_t len);

/* Markup of gnuplot's enhanced text (P_{a,0}) as plain text (P_a,0), for
 * CSVs and the terminal. */
void gp_report_plain(const char *markup, char *out, size_t len);

/* The histogram of d as a density: a new array (free()) of the per-bin mean
 * over the bin width, then the std likewise; NULL when out of memory. */
double *gp_report_density(const gp_detail *d);

#endif
