/* report/coarse_plot.h: figures of results' coarse series (the solver's
 * coarse.h, result.schema.json states[].coarse_series): phi(t), P(t) and
 * KE(t) of stages on log-log axes, each curve's t_jam marked, in three
 * panels side by side (report/plot.h draws them).  `granpack show JOB
 * --plot` draws one job's states; `granpack report` one seed per point. */
#ifndef GP_COARSE_PLOT_H
#define GP_COARSE_PLOT_H

#include <stddef.h>

#include <cjson/cJSON.h>

#include "plot.h"

/* One curve: a state's coarse_series object and its t_jam (NAN: none). */
typedef struct {
    const char *title;       /* legend entry (enhanced text: pass it through gp_plot_literal) */
    const cJSON *series;     /* {"t": [...], "phi": [...], "pressure": [...], "kinetic_energy": [...]} */
    double t_jam;
} gp_coarse_curve;

/* Whether a state object carries a coarse series with at least one sample. */
int gp_coarse_plot_has_series(const cJSON *state);

/* Draws the curves into <out_base>.png and .svg (and .pdf where gnuplot has
 * it) under `title` and `caption` (a line below the title; may be NULL).
 * Samples that cannot go on a log axis (P or KE <= 0) are left out.  On
 * failure err holds one line. */
gp_plot_code gp_coarse_plot(const char *out_base, const char *title, const char *caption,
                            const gp_coarse_curve *c, size_t n, char *err, size_t errlen);

#endif
