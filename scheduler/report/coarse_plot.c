/* report/coarse_plot.c: figures of coarse series (see report/coarse_plot.h). */
#include "coarse_plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The panels: what each draws, from which column of the series. */
enum { PANEL_PHI, PANEL_P, PANEL_KE, N_PANELS };
static const char *const COLUMN[N_PANELS] = {"phi", "pressure", "kinetic_energy"};
static const char *const YLABEL[N_PANELS] = {GP_PLOT_LABEL_PHI, "measured pressure P (k_n/d)",
                                             "kinetic energy per particle (k_n d^2)"};
static const char *const LETTER[N_PANELS] = {"(a)", "(b)", "(c)"};

int gp_coarse_plot_has_series(const cJSON *state)
{
    const cJSON *c = cJSON_GetObjectItemCaseSensitive(state, "coarse_series");
    return cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(c, "t")) > 0;
}

/* Numbers of an array, NAN for anything else; n of them. */
static double *numbers(const cJSON *a, size_t n)
{
    double *v = malloc((n + 1) * sizeof *v);
    for (size_t i = 0; v && i < n; i++) {
        const cJSON *x = cJSON_GetArrayItem(a, (int)i);
        v[i] = cJSON_IsNumber(x) ? x->valuedouble : NAN;
    }
    return v;
}

/* Column q of curve c as x, y (NAN where it cannot be drawn: log axes). */
typedef struct {
    double *x, *y, jx, jy; /* jx, jy: the sample at t_jam, NAN when none */
    size_t n, drawn;
} column;

static void column_of(const gp_coarse_curve *c, int q, column *col)
{
    memset(col, 0, sizeof *col);
    col->jx = col->jy = NAN;
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(c->series, "t");
    const cJSON *y = cJSON_GetObjectItemCaseSensitive(c->series, COLUMN[q]);
    int nt = cJSON_GetArraySize(t);
    size_t n = nt < cJSON_GetArraySize(y) ? (size_t)nt : (size_t)cJSON_GetArraySize(y);
    if (!(col->x = numbers(t, n)) || !(col->y = numbers(y, n)))
        return;
    col->n = n;
    for (size_t i = 0; i < n; i++) {
        if (!(col->x[i] > 0) || !isfinite(col->y[i]) || (q != PANEL_PHI && !(col->y[i] > 0)))
            col->x[i] = col->y[i] = NAN;
        else if (col->x[i] == c->t_jam)
            col->jx = col->x[i], col->jy = col->y[i];
        col->drawn += isfinite(col->x[i]);
    }
}

gp_plot_code gp_coarse_plot(const char *out_base, const char *title, const char *caption,
                            const gp_coarse_curve *c, size_t n, char *err, size_t errlen)
{
    column *cols = calloc(N_PANELS * (n + 1), sizeof *cols);
    gp_plot_series *s = calloc(N_PANELS * (n + 1), sizeof *s);
    double *jx = calloc(N_PANELS * (n + 1), sizeof *jx), *jy = calloc(N_PANELS * (n + 1), sizeof *jy);
    char full[1024];
    gp_plot_code rc = GP_PLOT_EIO;
    if (!cols || !s || !jx || !jy) {
        snprintf(err, errlen, "plot %s: out of memory", out_base);
        goto done;
    }
    snprintf(full, sizeof full, "%s%s%s", title ? title : "", caption ? "\n" : "", caption ? caption : "");
    gp_plot_panel p[N_PANELS];
    memset(p, 0, sizeof p);
    for (int q = 0; q < N_PANELS; q++) {
        gp_plot_series *sq = s + (size_t)q * (n + 1);
        size_t ns = 0, nj = 0;
        double *jxq = jx + (size_t)q * (n + 1), *jyq = jy + (size_t)q * (n + 1);
        for (size_t k = 0; k < n; k++) {
            column *col = &cols[(size_t)q * (n + 1) + k];
            column_of(&c[k], q, col);
            if (!col->drawn)
                continue;
            sq[ns] = (gp_plot_series){.title = c[k].title, .x = col->x, .y = col->y, .n = col->n,
                                      .lines = 1, .style = (int)k + 1};
            ns++;
            if (isfinite(col->jx))
                jxq[nj] = col->jx, jyq[nj] = col->jy, nj++;
        }
        if (ns == 0) {
            snprintf(err, errlen, "plot %s: no sample of %s to draw", out_base, COLUMN[q]);
            rc = GP_PLOT_EINVAL;
            goto done;
        }
        if (nj) /* t_jam: one marker series, symbols only */
            sq[ns++] = (gp_plot_series){.title = "t_{jam}", .x = jxq, .y = jyq, .n = nj, .style = 8};
        p[q].axes = (gp_plot_spec){.xlabel = GP_PLOT_LABEL_TIME " since the stage began", .ylabel = YLABEL[q],
                                   .logx = 1, .logy = q != PANEL_PHI};
        p[q].kind = GP_PANEL_POINTS;
        p[q].s = sq;
        p[q].n = ns;
        p[q].x = q / 3.0, p[q].w = 1 / 3.0, p[q].y = 0, p[q].hgt = 1.0 - 70.0 / 650.0;
        p[q].letter = LETTER[q];
    }
    gp_plot_spec spec = {.out_base = out_base, .title = full, .xlabel = "", .ylabel = ""};
    rc = gp_plot_panels(&spec, 1800, 650, p, N_PANELS, err, errlen);
done:
    for (size_t i = 0; cols && i < N_PANELS * (n + 1); i++) {
        free(cols[i].x);
        free(cols[i].y);
    }
    free(cols);
    free(s);
    free(jx);
    free(jy);
    return rc;
}
