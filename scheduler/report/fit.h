/* report/fit.h: Method III compaction-law fits of phi(N_cycle) (docs/physics.md section 6,
 * paper section "Packing method dependence", Figure "cycles").
 *
 * Two four-parameter laws, fitted by GSL's trust-region nonlinear least squares
 * (gsl_multifit_nlinear, Levenberg-Marquardt subproblem) with analytic
 * Jacobians:
 *   KWW (Kohlrausch 1854, Williams & Watts 1970):
 *       phi(N) = phi_inf - (phi_inf - phi_0) exp(-(N / alpha)^beta)
 *   logarithmic law of Knight et al., Phys. Rev. E 51, 3957 (1995):
 *       phi(N) = phi_f - delta_phi / (1 + B ln(1 + N / tau))
 * alpha, beta, B and tau are kept positive by fitting their logarithms.
 *
 * A result is either fitted (converged != 0: params, errors, residual_std are
 * numbers) or not fitted (converged == 0: every number is NAN and status says
 * why).  No caller ever sees the parameters of a fit that failed. */
#ifndef GP_FIT_H
#define GP_FIT_H

#include <stddef.h>

#define GP_FIT_MAX_PARAMS 4

typedef enum { GP_FIT_KWW = 0, GP_FIT_LOG = 1 } gp_fit_model;

/* Parameter order in gp_fit_result.params / errors. */
enum { GP_KWW_PHI_INF = 0, GP_KWW_PHI_0 = 1, GP_KWW_ALPHA = 2, GP_KWW_BETA = 3 };
enum { GP_LOG_PHI_F = 0, GP_LOG_DPHI = 1, GP_LOG_B = 2, GP_LOG_TAU = 3 };

/* Outcome codes (gp_fit_result.code and the return value of the fit calls). */
typedef enum {
    GP_FIT_OK = 0,         /* converged; numbers are valid */
    GP_FIT_EINVAL = 1,     /* bad input: NULL, non-finite, N < 0, sigma <= 0 */
    GP_FIT_EDEGENERATE = 2,/* too few distinct points, or phi constant */
    GP_FIT_ENOCONV = 3,    /* the solver stopped without meeting its tolerances */
    GP_FIT_ESINGULAR = 4,  /* converged, but the data do not determine every parameter */
    GP_FIT_ENOMEM = 5
} gp_fit_code;

typedef struct {
    gp_fit_model model;
    int converged;                     /* 1: fitted; 0: not fitted (see status) */
    gp_fit_code code;
    char status[192];                  /* "converged after 12 iterations" or the reason it is not fitted */
    size_t n_params;                   /* 4 */
    size_t n_points;                   /* points given */
    size_t n_iter;                     /* solver iterations */
    double params[GP_FIT_MAX_PARAMS];  /* see the GP_KWW_* / GP_LOG_* order */
    double errors[GP_FIT_MAX_PARAMS];  /* one standard error each (see gp_fit_kww) */
    double residual_std;               /* sqrt(sum (phi_i - f(N_i))^2 / (n - p)), in phi units */
    double chi2_reduced;               /* sum w_i r_i^2 / (n - p); w_i = 1 / sigma_i^2, or 1 */
} gp_fit_result;

/* Solver controls; gp_fit_kww / gp_fit_log use gp_fit_default_options(). */
typedef struct {
    size_t max_iter;  /* trust-region iterations before giving up */
    double xtol;      /* relative step tolerance (gsl_multifit_nlinear_test) */
    double gtol;      /* scaled gradient tolerance */
} gp_fit_options;

gp_fit_options gp_fit_default_options(void);

/* Fit KWW to the npts points (n[i], phi[i]).  sigma is NULL (unweighted) or
 * the per-point standard errors (weights 1 / sigma^2).  Starting values come
 * from the data: a grid over (alpha, beta) on which phi_inf and phi_0 are
 * solved linearly, best grid point first.  Errors are the square roots of the
 * diagonal of (J^T W J)^-1 scaled by chi2_reduced (the residual variance);
 * alpha and beta errors are propagated from their log-parameters (delta
 * method).  Needs at least 5 distinct N >= 0 and non-constant phi.
 * Always fills *out; returns out->code.  opt may be NULL for the defaults.
 * Not thread-safe: it turns the GSL error handler off for the duration. */
gp_fit_code gp_fit_kww(const double *n, const double *phi, const double *sigma, size_t npts,
                       const gp_fit_options *opt, gp_fit_result *out);

/* Same contract for the logarithmic law (params phi_f, delta_phi, B, tau). */
gp_fit_code gp_fit_log(const double *n, const double *phi, const double *sigma, size_t npts,
                       const gp_fit_options *opt, gp_fit_result *out);

/* The laws themselves at N >= 0 for physical params (GP_KWW_* / GP_LOG_* order). */
double gp_fit_kww_eval(const double *params, double n);
double gp_fit_log_eval(const double *params, double n);

/* The fitted curve of r at N; NAN when r is not fitted. */
double gp_fit_eval(const gp_fit_result *r, double n);

/* gp_fit_eval with a void context, for gp_plot_series.curve (ctx is a gp_fit_result). */
double gp_fit_curve(double n, const void *ctx);

/* "KWW" / "log (Knight 1995)"; parameter names "phi_inf", "alpha", ... (NULL if i out of range). */
const char *gp_fit_model_name(gp_fit_model m);
const char *gp_fit_param_name(gp_fit_model m, size_t i);

/* Finite-size extrapolation: the weighted straight line
 *     y(N) = y_inf + slope N^-1/2
 * through (N_i, y_i) with weights 1 / err_i^2 (gsl_fit_wlinear), so y_inf
 * is y at N -> infinity.  Errors are the square roots of the covariance's
 * diagonal from the given errors as they are (not rescaled by chi2: chi2
 * against dof = n - 2 says whether the line and the errors agree). */
typedef struct {
    int fitted;                /* 1: the numbers below are valid; 0: not fitted (status says why) */
    char status[128];          /* "fitted: chi2/dof = 1.2", or why not */
    size_t n_points;
    double y_inf, y_inf_err, slope, slope_err;
    double chi2;               /* sum ((y_i - y_inf - slope N_i^-1/2) / err_i)^2 */
    int dof;                   /* n_points - 2 */
} gp_fit_size;

/* Needs two distinct N > 0 or more, every y finite and every err finite and
 * > 0 (a point of one seed has no standard error).  Always fills *out;
 * returns GP_FIT_OK or why not (EINVAL, EDEGENERATE). */
gp_fit_code gp_fit_finite_size(const double *n, const double *y, const double *err, size_t npts,
                               gp_fit_size *out);

#endif
