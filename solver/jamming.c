/* jamming.c: the jamming detector (see jamming.h). */
#include "jamming.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Width in ln t of the difference stencil for d ln KE / d ln t: wide enough
 * to smooth the collision noise of a dense packing, narrow enough to place
 * the inflection to ~5 %. */
#define LOG_TIME_STENCIL 0.1

static void interval_empty(gp_jam_interval *v)
{
    v->phi_lo = v->pm_lo = INFINITY;
    v->phi_hi = v->pm_hi = -INFINITY;
    v->stress_held = 1;
    v->shear_sum[0] = v->shear_sum[1] = v->shear_sum[2] = 0.0;
    v->steps = 0;
}

static void interval_add(gp_jam_interval *v, const gp_jam_interval *w)
{
    v->phi_lo = fmin(v->phi_lo, w->phi_lo), v->phi_hi = fmax(v->phi_hi, w->phi_hi);
    v->pm_lo = fmin(v->pm_lo, w->pm_lo), v->pm_hi = fmax(v->pm_hi, w->pm_hi);
    v->stress_held &= w->stress_held;
    for (int a = 0; a < 3; a++)
        v->shear_sum[a] += w->shear_sum[a];
    v->steps += w->steps;
}

void gp_jam_init(gp_jam_detector *d, const gp_jamming *cfg, double pdamp, int fixed_volume)
{
    memset(d, 0, sizeof *d);
    d->cfg = *cfg;
    d->pdamp = pdamp;
    d->fixed_volume = fixed_volume;
    d->peak = -1;
    d->t_jam = NAN;
    d->t_jammed = d->phi_jammed = NAN;
    interval_empty(&d->now);
    interval_empty(&d->last);
}

void gp_jam_free(gp_jam_detector *d)
{
    free(d->t);
    free(d->ke);
    free(d->iv);
    memset(d, 0, sizeof *d);
}

void gp_jam_observe(gp_jam_detector *d, double phi, double pm, int stress_ok, const double shear[3])
{
    d->last = (gp_jam_interval){phi, phi, pm, pm, stress_ok != 0, {shear[0], shear[1], shear[2]}, 1};
    interval_add(&d->now, &d->last);
}

static int push(gp_jam_detector *d, double t, double ke)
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
        gp_jam_interval *v = realloc(d->iv, cap * sizeof *v);
        if (!v)
            return -1;
        d->iv = v;
        d->cap = cap;
    }
    d->t[d->n] = t, d->ke[d->n] = ke, d->iv[d->n] = d->now;
    d->n++;
    return 0;
}

/* Updates the KE peak and the steepest log-log decrease since it.  Once a
 * decrease has brought the KE below ke_tol P, later dips do not move t_jam:
 * the ringing cell's KE dips to ~0 twice a period, and at late times even a
 * small dip is a steep log-log slope. */
static void track_inflection(gp_jam_detector *d, double p_target)
{
    int k = d->n - 1;
    if (!isnan(d->t_jammed) || d->t[k] <= d->pdamp || !(d->ke[k] > 0))
        return;
    if (!isnan(d->t_jam) && d->ke[k] < d->cfg.ke_tol * p_target)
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
    /* A window of more samples than an int counts is never filled. */
    double n = ceil(d->cfg.window / d->cfg.check_interval - 1e-9);
    return n < INT_MAX ? (int)n : INT_MAX;
}

/* Criteria 2 and 3 over the last window's intervals. */
static int settled_over_window(const gp_jam_detector *d, double p_target)
{
    int from = d->n - window_samples(d);
    if (from < 0)
        return 0;
    gp_jam_interval w;
    interval_empty(&w);
    for (int k = from; k < d->n; k++)
        interval_add(&w, &d->iv[k]);
    if (d->fixed_volume ? !(w.pm_hi - w.pm_lo < d->cfg.stress_tol * fabs(w.pm_hi + w.pm_lo) / 2.0)
                        : !w.stress_held)
        return 0;
    for (int a = 0; a < 3; a++)
        if (!(fabs(w.shear_sum[a] / w.steps) < d->cfg.shear_tol * p_target))
            return 0;
    return w.phi_hi - w.phi_lo < d->cfg.phi_tol;
}

int gp_jam_sample(gp_jam_detector *d, double t, double ke, double p_target)
{
    int pushed = push(d, t, ke) == 0;
    d->now = d->last;
    if (!pushed)
        return 0;
    track_inflection(d, p_target);
    if (t <= d->pdamp || t < d->cfg.window || isnan(d->t_jam) || t < 2.0 * d->t_jam)
        return 0;
    if (!(ke < d->cfg.ke_tol * p_target) || !settled_over_window(d, p_target))
        return 0;
    if (isnan(d->t_jammed))
        d->t_jammed = t, d->phi_jammed = d->last.phi_lo; /* the check's own step */
    return 1;
}
