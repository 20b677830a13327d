/* plot.h: report figures drawn by gnuplot (Debian package gnuplot-nox).
 *
 * Each call writes <out_base>.png (pngcairo, or gnuplot's libgd png terminal
 * when cairo is missing) and <out_base>.svg from one generated script and one
 * data file in a private temporary directory, removed afterwards.  gnuplot is
 * started with fork/exec, never through a shell; file names reach it as
 * script arguments (ARG1..ARG3), not as script text, and every caller string
 * placed in the script (titles, labels) is single-quoted with quotes doubled
 * and control characters blanked, so no input can run commands.
 * Caller text is drawn literally (gnuplot's "enhanced" markup is off for
 * every title and label; only the 10^n ticks of log axes use it): write
 * "F_s/(μ F_n)" in UTF-8, not "F_s/({/Symbol m} F_n)".  Figures need axis labels with
 * units; the GP_PLOT_LABEL_* strings are the ones docs/physics.md implies. */
#ifndef GP_PLOT_H
#define GP_PLOT_H

#include <stddef.h>

/* Axis labels with units (docs/physics.md section 0: d = 1, k_n = 1, pressure in k_n/d). */
#define GP_PLOT_LABEL_PHI "packing fraction φ (dimensionless)"
#define GP_PLOT_LABEL_Z "coordination number Z, rattlers removed (dimensionless)"
#define GP_PLOT_LABEL_PRESSURE "applied pressure P_a (k_n/d)"
#define GP_PLOT_LABEL_NCYCLE "number of compression cycles N_cycle"
#define GP_PLOT_LABEL_FORCE_RATIO "F_s/(μ F_n) (dimensionless)"
#define GP_PLOT_LABEL_FORCE_PROB "P(F_s/(μ F_n)), fraction of contacts per bin"
#define GP_PLOT_LABEL_FSLIDE "fraction of sliding contacts f_slide (dimensionless)"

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
} gp_plot_series;

/* One aggregated histogram (see gp_histo_aggregate): bin centres, per-bin
 * mean and std over seeds (std NULL or non-finite: no bar). */
typedef struct {
    const char *title;     /* legend entry, required */
    const double *centre, *mean, *std;
    size_t nbins;
} gp_plot_histo_series;

/* 1 when a gnuplot binary can be run from PATH, else 0. */
int gp_plot_available(void);

/* Points with error bars, one colour and symbol per series, legend outside
 * the axes.  On failure err (errlen bytes, may be NULL) holds one line. */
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
