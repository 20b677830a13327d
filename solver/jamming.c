/* jamming.c: the jamming detector (see jamming.h). */
#include "jamming.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Width in ln t of the difference stencil for d ln KE / d ln t: wide enough
 * to smooth the collision noise of a dense packing, narrow enough to place
 * the inflection to ~5 %. */
#define LOG_TIME_STENCIL 0.1

void gp_jam_init(gp_jam_detector *d, const gp_jamming *cfg, double pdamp)
{
    memset(d, 0, sizeof *d);
    d->cfg = *cfg;
    d->pdamp = pdamp;
    d->peak = -1;
    d->t_jam = NAN;
}

void gp_jam_free(gp_jam_detector *d)
{
    free(d->t);
    free(d->ke);
    free(d->phi);
    free(d->pm);
    memset(d, 0, sizeof *d);
}

static int push(gp_jam_detector *d, double t, double ke, double phi, double pm)
{
    if (d->n == d->cap) {
        int cap = d->cap ? 2 * d->cap : 256;
        double *a = realloc(d->t, cap * sizeof *a);
        if (!a)
            return -1;
        d->t = a;
        if (!(a = realloc(d->ke, cap * sizeof *a)))
            return -1;
        d->ke = a;
        if (!(a = realloc(d->phi, cap * sizeof *a)))
            return -1;
        d->phi = a;
        if (!(a = realloc(d->pm, cap * sizeof *a)))
            return -1;
        d->pm = a;
        d->cap = cap;
    }
    d->t[d->n] = t, d->ke[d->n] = ke, d->phi[d->n] = phi, d->pm[d->n] = pm;
    d->n++;
    return 0;
}

/* Updates the KE peak and the steepest log-log decrease since it. */
static void track_inflection(gp_jam_detector *d)
{
    int k = d->n - 1;
    if (d->t[k] <= d->pdamp || !(d->ke[k] > 0))
        return;
    if (d->peak < 0 || d->ke[k] > d->ke[d->peak]) {
        d->peak = k;
        d->best_slope = 0.0;
        d->t_jam = NAN;
        return;
    }
    double lt = log(d->t[k]);
    int j = k - 1;
    while (j > d->peak && log(d->t[j - 1]) >= lt - LOG_TIME_STENCIL)
        j--;
    if (j < d->peak || !(d->ke[j] > 0) || d->t[j] <= 0)
        return;
    double dl = lt - log(d->t[j]);
    if (dl <= 0)
        return;
    double slope = (log(d->ke[k]) - log(d->ke[j])) / dl;
    if (slope < d->best_slope) {
        d->best_slope = slope;
        d->t_jam = sqrt(d->t[k] * d->t[j]);
    }
}

/* Samples per window: they are check_interval apart. */
static int window_samples(const gp_jam_detector *d)
{
    return (int)ceil(d->cfg.window / d->cfg.check_interval);
}

int gp_jam_pressure_settled(const gp_jam_detector *d, double pm)
{
    int k = d->n - window_samples(d);
    return k >= 0 && fabs(pm - d->pm[k]) < d->cfg.stress_tol * fabs(pm);
}

int gp_jam_sample(gp_jam_detector *d, double t, double ke, double phi, double pm, double p_target,
                  int stress_ok)
{
    if (push(d, t, ke, phi, pm))
        return 0;
    track_inflection(d);
    if (t <= d->pdamp || t < d->cfg.window || isnan(d->t_jam) || t < 2.0 * d->t_jam)
        return 0;
    if (!(ke < d->cfg.ke_tol * p_target) || !stress_ok)
        return 0;
    int k = d->n - 1 - window_samples(d); /* phi a window ago */
    if (k < 0)
        return 0;
    return fabs(phi - d->phi[k]) < d->cfg.phi_tol;
}
