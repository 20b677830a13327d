/* report/fit.c: KWW and logarithmic compaction-law fits (see report/fit.h).
 *
 * Both laws share one shape: two linear parameters (p0, p1) and two positive
 * nonlinear ones (p2, p3).  The solver works on the internal vector
 * x = (p0, p1, ln p2, ln p3), so positivity needs no constraint, and the
 * starting point comes from a grid over (p2, p3) with (p0, p1) solved by
 * linear least squares at each node (variable projection).
 * Invariant: a gp_fit_result with converged == 0 holds only NANs. */
#include "fit.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#define NP 4

/* Defaults: GSL manual, "Nonlinear Least-Squares Fitting / Testing for
 * Convergence", suggests xtol ~ 1e-8 for 8 significant digits; we ask for
 * more because phi differences of 1e-4 on 0.6 are the signal. */
#define FIT_MAX_ITER 500
#define FIT_XTOL 1e-10
#define FIT_GTOL 1e-10

/* phi is "constant" when its range is below this fraction of |phi|: far
 * under any DEM noise (seed-to-seed spread ~1e-3). */
#define FIT_CONST_RTOL 1e-12

/* Covariance: columns of R with |R_kk| <= epsrel |R_11| are treated as
 * dependent (gsl_multifit_nlinear_covar); a parameter so dropped is not
 * determined by the data. */
#define FIT_RANK_RTOL 1e-12

/* Log-parameters are clamped before exp() so that a wild trial step cannot
 * overflow; exp(+-300) is inside double range. */
#define FIT_LOG_CLAMP 300.0

/* Grid for starting values. */
#define GRID_N 24

typedef struct {
    const double *n, *phi;
    size_t npts;
} fit_data;

/* One law in internal coordinates: value f and gradient g[4] wrt x. */
typedef void (*law_fn)(const double *x, double n, double *f, double *g);

typedef struct {
    gp_fit_model model;
    law_fn law;
    const char *name;
    const char *pname[NP];
    /* basis of the linear part at fixed (p2, p3): f = p0 u + p1 v */
    void (*basis)(double p2, double p3, double n, double *u, double *v);
} law_desc;

static double clamped_exp(double lx)
{
    if (lx > FIT_LOG_CLAMP) lx = FIT_LOG_CLAMP;
    if (lx < -FIT_LOG_CLAMP) lx = -FIT_LOG_CLAMP;
    return exp(lx);
}

/* KWW: t = (N/alpha)^beta, f = phi_inf - (phi_inf - phi_0) e^-t. */
static void kww_law(const double *x, double n, double *f, double *g)
{
    double beta = clamped_exp(x[3]);
    double t = 0.0, lnt = 0.0;
    if (n > 0.0) {
        lnt = beta * (log(n) - x[2]);
        t = clamped_exp(lnt);
    }
    double e = exp(-t), amp = x[0] - x[1];
    *f = x[0] - amp * e;
    if (!g) return;
    g[0] = 1.0 - e;
    g[1] = e;
    g[2] = amp * e * (-beta * t);   /* dt/d ln alpha = -beta t */
    g[3] = amp * e * (t * lnt);     /* dt/d ln beta = t ln t; 0 at N = 0 */
}

static void kww_basis(double alpha, double beta, double n, double *u, double *v)
{
    double e = n > 0.0 ? exp(-pow(n / alpha, beta)) : 1.0;
    *u = 1.0 - e;  /* coefficient of phi_inf */
    *v = e;        /* coefficient of phi_0 */
}

/* Knight: D = 1 + B ln(1 + N/tau), f = phi_f - dphi / D. */
static void log_law(const double *x, double n, double *f, double *g)
{
    double b = clamped_exp(x[2]), tau = clamped_exp(x[3]);
    double l = log1p(n / tau), d = 1.0 + b * l;
    *f = x[0] - x[1] / d;
    if (!g) return;
    double dfdd = x[1] / (d * d);
    g[0] = 1.0;
    g[1] = -1.0 / d;
    g[2] = dfdd * b * l;                 /* dD/d ln B = B L */
    g[3] = dfdd * b * (-n / (n + tau));  /* dL/d ln tau = -N / (N + tau) */
}

static void log_basis(double b, double tau, double n, double *u, double *v)
{
    *u = 1.0;                                  /* coefficient of phi_f */
    *v = -1.0 / (1.0 + b * log1p(n / tau));    /* coefficient of dphi */
}

static const law_desc KWW = {GP_FIT_KWW, kww_law, "KWW",
                             {"phi_inf", "phi_0", "alpha", "beta"}, kww_basis};
static const law_desc KNIGHT = {GP_FIT_LOG, log_law, "log (Knight 1995)",
                                {"phi_f", "delta_phi", "B", "tau"}, log_basis};

static int law_f(const gsl_vector *x, void *params, gsl_vector *f)
{
    const fit_data *d = ((const void **)params)[0];
    const law_desc *L = ((const void **)params)[1];
    for (size_t i = 0; i < d->npts; i++) {
        double fi;
        L->law(x->data, d->n[i], &fi, NULL);
        gsl_vector_set(f, i, fi - d->phi[i]);
    }
    return GSL_SUCCESS;
}

static int law_df(const gsl_vector *x, void *params, gsl_matrix *J)
{
    const fit_data *d = ((const void **)params)[0];
    const law_desc *L = ((const void **)params)[1];
    for (size_t i = 0; i < d->npts; i++) {
        double fi, g[NP];
        L->law(x->data, d->n[i], &fi, g);
        for (size_t k = 0; k < NP; k++) gsl_matrix_set(J, i, k, g[k]);
    }
    return GSL_SUCCESS;
}

static void set_status(gp_fit_result *r, gp_fit_code code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->status, sizeof r->status, fmt, ap);
    va_end(ap);
    r->code = code;
    r->converged = code == GP_FIT_OK;
    if (!r->converged) {
        for (size_t k = 0; k < NP; k++) r->params[k] = r->errors[k] = NAN;
        r->residual_std = r->chi2_reduced = NAN;
    }
}

gp_fit_options gp_fit_default_options(void)
{
    gp_fit_options o = {FIT_MAX_ITER, FIT_XTOL, FIT_GTOL};
    return o;
}

/* Input checks shared by both laws; returns GP_FIT_OK or sets the status. */
static gp_fit_code check_input(const double *n, const double *phi, const double *sigma,
                               size_t npts, gp_fit_result *r)
{
    if (!n || !phi) {
        set_status(r, GP_FIT_EINVAL, "not fitted: no data (NULL N or phi)");
        return r->code;
    }
    double lo = INFINITY, hi = -INFINITY, scale = 0.0;
    size_t distinct = 0;
    for (size_t i = 0; i < npts; i++) {
        if (!isfinite(n[i]) || !isfinite(phi[i]) || n[i] < 0.0) {
            set_status(r, GP_FIT_EINVAL, "not fitted: point %zu has N = %g, phi = %g (need finite phi, N >= 0)",
                       i, n[i], phi[i]);
            return r->code;
        }
        if (sigma && !(isfinite(sigma[i]) && sigma[i] > 0.0)) {
            set_status(r, GP_FIT_EINVAL, "not fitted: point %zu has sigma = %g (need a finite sigma > 0)", i,
                       sigma[i]);
            return r->code;
        }
        size_t j = 0;  /* quadratic, but a Method III series has tens of points */
        while (j < i && n[j] != n[i]) j++;
        distinct += j == i;
        lo = fmin(lo, phi[i]);
        hi = fmax(hi, phi[i]);
        scale = fmax(scale, fabs(phi[i]));
    }
    if (distinct < NP + 1) {
        set_status(r, GP_FIT_EDEGENERATE, "not fitted: %zu distinct N values, need at least %d for %d parameters",
                   distinct, NP + 1, NP);
        return r->code;
    }
    if (hi - lo <= FIT_CONST_RTOL * scale) {
        set_status(r, GP_FIT_EDEGENERATE, "not fitted: phi is constant (%g) over all %zu points", lo, npts);
        return r->code;
    }
    return GP_FIT_OK;
}

/* Weighted linear least squares for f = a u + b v; returns the weighted SSR
 * or INFINITY when the 2x2 system is singular. */
static double linear_pair(const law_desc *L, double p2, double p3, const double *n, const double *phi,
                          const double *w, size_t npts, double *a, double *b)
{
    double suu = 0, suv = 0, svv = 0, suy = 0, svy = 0;
    for (size_t i = 0; i < npts; i++) {
        double u, v, wi = w ? w[i] : 1.0;
        L->basis(p2, p3, n[i], &u, &v);
        suu += wi * u * u; suv += wi * u * v; svv += wi * v * v;
        suy += wi * u * phi[i]; svy += wi * v * phi[i];
    }
    double det = suu * svv - suv * suv;
    if (!(fabs(det) > 1e-14 * suu * svv)) return INFINITY;
    *a = (svv * suy - suv * svy) / det;
    *b = (suu * svy - suv * suy) / det;
    double ssr = 0;
    for (size_t i = 0; i < npts; i++) {
        double u, v, wi = w ? w[i] : 1.0;
        L->basis(p2, p3, n[i], &u, &v);
        double r = *a * u + *b * v - phi[i];
        ssr += wi * r * r;
    }
    return ssr;
}

/* Starting point x0 (internal coordinates): best node of a log-spaced grid.
 * p2 spans the N range of the data widened by 10 either way (alpha is a
 * cycle count; for the log law the same span serves B); p3 spans 0.1..3 for
 * beta (experiments: 0.14 < beta < 0.65, paper section 3.1) and the N range
 * for tau. */
static int start_values(const law_desc *L, const double *n, const double *phi, const double *w,
                        size_t npts, double *x0)
{
    double nmin = INFINITY, nmax = 0;
    for (size_t i = 0; i < npts; i++) {
        if (n[i] > 0) nmin = fmin(nmin, n[i]);
        nmax = fmax(nmax, n[i]);
    }
    double p2lo = nmin / 10, p2hi = nmax * 10, p3lo = 0.1, p3hi = 3.0;
    if (L->model == GP_FIT_LOG) {
        p2lo = 1e-2; p2hi = 1e2;
        p3lo = nmin / 10; p3hi = nmax * 10;
    }
    double best = INFINITY;
    for (int i = 0; i < GRID_N; i++) {
        double p2 = p2lo * pow(p2hi / p2lo, i / (GRID_N - 1.0));
        for (int j = 0; j < GRID_N; j++) {
            double p3 = p3lo * pow(p3hi / p3lo, j / (GRID_N - 1.0)), a = 0, b = 0;
            double ssr = linear_pair(L, p2, p3, n, phi, w, npts, &a, &b);
            if (ssr < best) {
                best = ssr;
                x0[0] = a; x0[1] = b; x0[2] = log(p2); x0[3] = log(p3);
            }
        }
    }
    return isfinite(best) ? 0 : -1;
}

/* Physical parameters, errors and residual statistics from the converged
 * workspace; fails when a parameter is not determined (singular J^T W J). */
static gp_fit_code finish(gsl_multifit_nlinear_workspace *ws, const double *n, const double *phi,
                          size_t npts, const law_desc *L, gp_fit_result *r)
{
    const gsl_vector *x = gsl_multifit_nlinear_position(ws);
    const gsl_vector *fw = gsl_multifit_nlinear_residual(ws);  /* sqrt(w) (f - phi) */
    gsl_matrix *covar = gsl_matrix_alloc(NP, NP);
    if (!covar) {
        set_status(r, GP_FIT_ENOMEM, "not fitted: out of memory");
        return r->code;
    }
    gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(ws), FIT_RANK_RTOL, covar);
    double chi2, ssr = 0, dof = (double)(npts - NP);
    gsl_blas_ddot(fw, fw, &chi2);
    for (size_t i = 0; i < npts; i++) {
        double fi;
        L->law(x->data, n[i], &fi, NULL);
        ssr += (fi - phi[i]) * (fi - phi[i]);
    }
    r->chi2_reduced = chi2 / dof;
    r->residual_std = sqrt(ssr / dof);
    for (size_t k = 0; k < NP; k++) {
        double var = gsl_matrix_get(covar, k, k), xk = gsl_vector_get(x, k);
        if (!(var > 0.0 && isfinite(var) && isfinite(xk))) {
            gsl_matrix_free(covar);
            set_status(r, GP_FIT_ESINGULAR, "not fitted: %s stopped after %zu iterations but %s is not determined "
                       "by the data (singular Jacobian)", L->name, r->n_iter, L->pname[k]);
            return r->code;
        }
        double se = sqrt(fmax(var, 0.0) * r->chi2_reduced);
        if (k < 2) {
            r->params[k] = xk;
            r->errors[k] = se;
        } else {  /* p = e^x, sigma_p = p sigma_x (delta method) */
            r->params[k] = clamped_exp(xk);
            r->errors[k] = r->params[k] * se;
        }
    }
    gsl_matrix_free(covar);
    return GP_FIT_OK;
}

/* Starting values, trust-region iterations, then finish(): the whole fit
 * once the input is known to be sound and the workspace exists. */
static void solve(const law_desc *L, const double *n, const double *phi, gsl_vector *wts, size_t npts,
                  const gp_fit_options *o, gsl_vector *x0, gsl_multifit_nlinear_workspace *ws, gp_fit_result *r)
{
    if (start_values(L, n, phi, wts ? wts->data : NULL, npts, x0->data) != 0) {
        set_status(r, GP_FIT_EDEGENERATE, "not fitted: no starting values (the data fix no %s curve)", L->name);
        return;
    }
    fit_data d = {n, phi, npts};
    const void *ctx[2] = {&d, L};
    gsl_multifit_nlinear_fdf fdf = {.f = law_f, .df = law_df, .fvv = NULL, .n = npts, .p = NP,
                                    .params = (void *)ctx};
    int info = 0;
    int st = wts ? gsl_multifit_nlinear_winit(x0, wts, &fdf, ws) : gsl_multifit_nlinear_init(x0, &fdf, ws);
    if (st == GSL_SUCCESS) st = gsl_multifit_nlinear_driver(o->max_iter, o->xtol, o->gtol, 0.0, NULL, NULL, &info, ws);
    r->n_iter = gsl_multifit_nlinear_niter(ws);
    if (st != GSL_SUCCESS) {
        /* the driver also answers EMAXITER when its first step made no progress */
        const char *why = st == GSL_EMAXITER && r->n_iter < o->max_iter ? "no step reduced the residual"
                                                                           : gsl_strerror(st);
        /* where it was heading tells the user more than the code: typically a
         * KWW run-away to beta -> 0 when the data fix no finite curve */
        const double *x = gsl_multifit_nlinear_position(ws)->data;
        set_status(r, GP_FIT_ENOCONV, "not fitted: %s did not converge after %zu iterations (%s); last iterate "
                   "%s = %.3g, %s = %.3g", L->name, r->n_iter, why, L->pname[2], clamped_exp(x[2]),
                   L->pname[3], clamped_exp(x[3]));
        return;
    }
    if (finish(ws, n, phi, npts, L, r) == GP_FIT_OK)
        set_status(r, GP_FIT_OK, "%s converged after %zu iterations (%s)", L->name, r->n_iter,
                   info == 1 ? "step below xtol" : "gradient below gtol");
}

static gp_fit_code run_fit(const law_desc *L, const double *n, const double *phi, const double *sigma,
                           size_t npts, const gp_fit_options *opt, gp_fit_result *r)
{
    memset(r, 0, sizeof *r);
    r->model = L->model;
    r->n_params = NP;
    r->n_points = npts;
    if (check_input(n, phi, sigma, npts, r) != GP_FIT_OK) return r->code;
    gp_fit_options o = opt ? *opt : gp_fit_default_options();

    /* GSL's default handler aborts the process; a library reports instead.
     * Off from the first allocation to the last free, then restored. */
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    gsl_vector *x0 = gsl_vector_alloc(NP), *wts = sigma ? gsl_vector_alloc(npts) : NULL;
    gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
    fp.trs = gsl_multifit_nlinear_trs_lm;
    gsl_multifit_nlinear_workspace *ws = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, npts, NP);
    if (!x0 || (sigma && !wts) || !ws) {
        set_status(r, GP_FIT_ENOMEM, "not fitted: out of memory");
    } else {
        for (size_t i = 0; sigma && i < npts; i++) gsl_vector_set(wts, i, 1.0 / (sigma[i] * sigma[i]));
        solve(L, n, phi, wts, npts, &o, x0, ws, r);
    }
    gsl_multifit_nlinear_free(ws);
    gsl_vector_free(wts);
    gsl_vector_free(x0);
    gsl_set_error_handler(old);
    return r->code;
}

gp_fit_code gp_fit_kww(const double *n, const double *phi, const double *sigma, size_t npts,
                       const gp_fit_options *opt, gp_fit_result *out)
{
    return run_fit(&KWW, n, phi, sigma, npts, opt, out);
}

gp_fit_code gp_fit_log(const double *n, const double *phi, const double *sigma, size_t npts,
                       const gp_fit_options *opt, gp_fit_result *out)
{
    return run_fit(&KNIGHT, n, phi, sigma, npts, opt, out);
}

static double eval_physical(const law_desc *L, const double *params, double n)
{
    double x[NP] = {params[0], params[1], log(params[2]), log(params[3])}, f;
    L->law(x, n, &f, NULL);
    return f;
}

double gp_fit_kww_eval(const double *params, double n)
{
    return eval_physical(&KWW, params, n);
}

double gp_fit_log_eval(const double *params, double n)
{
    return eval_physical(&KNIGHT, params, n);
}

double gp_fit_eval(const gp_fit_result *r, double n)
{
    if (!r || !r->converged) return NAN;
    return r->model == GP_FIT_KWW ? gp_fit_kww_eval(r->params, n) : gp_fit_log_eval(r->params, n);
}

double gp_fit_curve(double n, const void *ctx)
{
    return gp_fit_eval(ctx, n);
}

const char *gp_fit_model_name(gp_fit_model m)
{
    return m == GP_FIT_KWW ? KWW.name : m == GP_FIT_LOG ? KNIGHT.name : NULL;
}

const char *gp_fit_param_name(gp_fit_model m, size_t i)
{
    if (i >= NP) return NULL;
    return m == GP_FIT_KWW ? KWW.pname[i] : m == GP_FIT_LOG ? KNIGHT.pname[i] : NULL;
}

gp_fit_code gp_fit_finite_size(const double *n, const double *y, const double *err, size_t npts,
                               gp_fit_size *out)
{
    memset(out, 0, sizeof *out);
    out->n_points = npts;
    out->y_inf = out->y_inf_err = out->slope = out->slope_err = out->chi2 = NAN;
    out->dof = (int)npts - 2;
    double *x = malloc((npts + 1) * sizeof *x), *w = malloc((npts + 1) * sizeof *w);
    gp_fit_code code = x && w ? GP_FIT_OK : GP_FIT_ENOMEM;
    size_t distinct = 0;
    for (size_t i = 0; code == GP_FIT_OK && i < npts; i++) {
        if (!(n[i] > 0) || !isfinite(y[i]) || !isfinite(err[i]) || !(err[i] > 0)) {
            snprintf(out->status, sizeof out->status, "point %zu (N = %g) has no value or no standard error"
                     " (one seed?)", i, n[i]);
            code = GP_FIT_EINVAL;
            break;
        }
        x[i] = 1.0 / sqrt(n[i]);
        w[i] = 1.0 / (err[i] * err[i]);
        size_t j = 0;
        while (j < i && n[j] != n[i])
            j++;
        distinct += j == i;
    }
    if (code == GP_FIT_OK && distinct < 2) {
        snprintf(out->status, sizeof out->status, "%zu distinct N: a line needs two", distinct);
        code = GP_FIT_EDEGENERATE;
    }
    double c0, c1, cov00, cov01, cov11, chisq;
    if (code == GP_FIT_OK && gsl_fit_wlinear(x, 1, w, 1, y, 1, npts, &c0, &c1, &cov00, &cov01, &cov11, &chisq) != 0) {
        snprintf(out->status, sizeof out->status, "the weighted fit failed");
        code = GP_FIT_EDEGENERATE;
    }
    if (code == GP_FIT_OK) {
        out->fitted = 1;
        out->y_inf = c0;
        out->y_inf_err = sqrt(cov00);
        out->slope = c1;
        out->slope_err = sqrt(cov11);
        out->chi2 = chisq;
        if (out->dof > 0)
            snprintf(out->status, sizeof out->status, "fitted: chi2/dof = %.3g", chisq / out->dof);
        else /* a line through two points: nothing left to test it */
            snprintf(out->status, sizeof out->status, "fitted: two sizes, no chi2 test");
    } else if (code == GP_FIT_ENOMEM) {
        snprintf(out->status, sizeof out->status, "out of memory");
    }
    free(x);
    free(w);
    return code;
}
