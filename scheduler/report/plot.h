/* report/plot.h: report figures drawn by gnuplot (Debian package gnuplot-nox).
 *
 * Each call writes <out_base>.png (pngcairo, or gnuplot's libgd png terminal
 * when cairo is missing), <out_base>.svg and, when gnuplot has pdfcairo,
 * <out_base>.pdf (vector, for a manuscript) from one generated script and one
 * data file in a private temporary directory, removed afterwards (with
 * $GRANPACK_PLOT_SCRIPTS set the script is kept as <out_base>.gp, for tests
 * and for whoever wants to see how a figure was drawn).  gnuplot is
 * started with fork/exec, never through a shell; file names reach it as
 * script arguments (ARG1..ARG4), not as script text, and every caller string
 * placed in the script (titles, labels) is single-quoted with quotes doubled
 * and control characters blanked, so no input can run commands.
 * Titles, labels and legend entries are gnuplot "enhanced" text, so that a
 * title and an axis write P_{a,0} and f_{drag} with the same subscripts:
 * Greek letters in UTF-8 ("F_s/(μ F_n)", not {/Symbol m}), subscripts as
 * _{...}; text that must appear as written (a campaign's strings) goes
 * through gp_plot_literal first.  Figures need axis labels with units; the
 * GP_PLOT_LABEL_* strings are the ones docs/physics.md implies. */
#ifndef GP_PLOT_H
#define GP_PLOT_H

#include <stddef.h>

/* Axis labels with units (docs/physics.md section 0: d = 1, k_n = 1, pressure in k_n/d). */
#define GP_PLOT_LABEL_PHI "packing fraction φ (dimensionless)"
#define GP_PLOT_LABEL_Z "coordination number Z, rattlers removed (dimensionless)"
#define GP_PLOT_LABEL_PRESSURE "applied pressure P_a (k_n/d)"
#define GP_PLOT_LABEL_NCYCLE "number of compression cycles N_{cycle}"
#define GP_PLOT_LABEL_FORCE_RATIO "F_s/(μ F_n) (dimensionless)"
#define GP_PLOT_LABEL_FORCE_PROB "probability density of F_s/(μ F_n) (dimensionless)"
#define GP_PLOT_LABEL_FSLIDE "fraction of sliding contacts f_{slide} (dimensionless)"
#define GP_PLOT_LABEL_TIME "time t (τ)"

typedef enum {
    GP_PLOT_OK = 0,
    GP_PLOT_EINVAL = 1,      /* bad spec or series (message says which) */
    GP_PLOT_ENOGNUPLOT = 2,  /* gnuplot is not installed / not on PATH */
    GP_PLOT_EIO = 3,         /* temporary files could not be written */
    GP_PLOT_EGNUPLOT = 4     /* gnuplot failed or wrote no image (message has its first error line) */
} gp_plot_code;

typedef struct {
    const char *out_base;  /* writes <out_base>.png and <out_base>.svg */
    const char *title;     /* may be NULL */
    const char *xlabel;    /* required, with units */
    const char *ylabel;    /* required, with units */
    int logx;              /* logarithmic x axis (every x must be > 0) */
    int logy;              /* logarithmic y axis (every y must be > 0) */
    const char *curve_legend; /* gp_plot_fits: one black legend line for all curves, e.g. "KWW fits"; NULL: none */
    const char *const *xtics; /* NULL, or n_xtics labels placed at x = 1 .. n_xtics (a categorical axis) */
    size_t n_xtics;
    double xmin, xmax;     /* xmin < xmax: this x range; otherwise the data's, plus 4% each side */
    int lines;             /* gp_plot_errorbars: join each series' points in the order given (a path) */
    int key_inside;        /* legend inside the axes, top left (an inset); else below them */
    double ymin, ymax;     /* ymin < ymax: this y range; otherwise the data's */
    const char *y2label;   /* a second y axis on the right for series with .y2 set (an inset's β) */
} gp_plot_spec;

/* One data series.  yerr NULL: no error bars (a single seed); a non-finite
 * yerr[i] draws no bar at that point; xerr likewise for horizontal bars.  Points with non-finite x or y are
 * left out.  curve (gp_plot_fits only): the fitted law, sampled smoothly over
 * the series' x range; for a fit pass curve = gp_fit_curve, curve_ctx = the
 * gp_fit_result.  curve_title: its legend entry, or NULL for none (the curve
 * shares the series' colour). */
typedef struct {
    const char *title;     /* legend entry, required */
    const double *x, *y, *yerr;
    size_t n;
    double (*curve)(double x, const void *ctx);
    const void *curve_ctx;
    const char *curve_title;
    const double *xerr;    /* NULL: no horizontal error bars */
    const double *xlo, *xhi; /* NULL, or horizontal bars from xlo[i] to xhi[i] (instead of xerr) */
    int dash;              /* 0: solid; 1..3: the dash type of a drawn line (--, ..): a second key */
    int style;             /* 0: the series' position picks colour and symbol; k > 0: style k - 1 */
    int y2;                /* drawn against the right y axis (spec.y2label) */
    int lines;             /* join its points with lines (a time series: with no symbols) */
    int nokey;             /* no legend entry (another series' entry, or the axis label, says what it is) */
} gp_plot_series;

/* One aggregated histogram (see gp_histo_aggregate): bin centres, per-bin
 * mean and std over seeds (std NULL or non-finite: no bar). */
typedef struct gp_plot_histo_series {
    const char *title;     /* legend entry, required */
    const double *centre, *mean, *std;
    size_t nbins;
    int dash, style;       /* as in gp_plot_series */
} gp_plot_histo_series;

/* One panel of a multi-panel figure (gp_plot_panels): its axes, what it
 * draws (s for GP_PANEL_POINTS and GP_PANEL_FITS, h for GP_PANEL_HISTO),
 * where it lies on the canvas (fractions of width and height from the
 * bottom left) and its letter, "(a)", at the top left. */
typedef enum { GP_PANEL_POINTS, GP_PANEL_FITS, GP_PANEL_HISTO } gp_plot_panel_kind;
typedef struct {
    gp_plot_spec axes;     /* labels, log axes, ranges, key; out_base and title unused */
    gp_plot_panel_kind kind;
    const gp_plot_series *s;
    const struct gp_plot_histo_series *h;
    size_t n;
    double x, y, w, hgt;
    const char *letter;
    int inset;             /* drawn over the previous panel: a filled white background, a smaller font */
    int hide_xtics;        /* no x label, tick labels or key (the panel below shares the x axis and the series) */
} gp_plot_panel;

/* A figure of several panels in one gnuplot multiplot: spec gives the
 * output, the canvas (width, height in pixels; 0: 1200 x 800) and title. */
gp_plot_code gp_plot_panels(const gp_plot_spec *spec, int width, int height, const gp_plot_panel *p,
                            size_t np, char *err, size_t errlen);

/* s as enhanced text that prints as written (_ ^ { } @ & ~ \ escaped) into
 * out[len].  Returns out. */
char *gp_plot_literal(const char *s, char *out, size_t len);

/* 1 when a gnuplot binary can be run from PATH, else 0. */
int gp_plot_available(void);

/* 1 when that gnuplot has the pdfcairo terminal (NAME.pdf is written). */
int gp_plot_pdf_available(void);

/* Points with error bars, one colour and symbol per series, legend outside
 * the axes; each legend entry shows what is drawn (a symbol for unjoined
 * points, symbol and line for a path or a fitted series).  On failure err
 * (errlen bytes, may be NULL) holds one line. */
gp_plot_code gp_plot_errorbars(const gp_plot_spec *spec, const gp_plot_series *s, size_t ns, char *err,
                               size_t errlen);

/* As gp_plot_errorbars, plus each series' curve as a smooth line in its
 * colour; a series whose curve is NULL is drawn as points only. */
gp_plot_code gp_plot_fits(const gp_plot_spec *spec, const gp_plot_series *s, size_t ns, char *err,
                          size_t errlen);

/* Histograms as steps through the bin means, error bars of one std at the
 * bin centres; the probability axis starts at 0.  Give spec->xmin, xmax the
 * outer bin edges, or the outer half bins are cut off. */
gp_plot_code gp_plot_histogram(const gp_plot_spec *spec, const gp_plot_histo_series *h, size_t nh, char *err,
                               size_t errlen);

#endif
