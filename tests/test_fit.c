/* test_fit.c: the Method III fits recover known parameters from synthetic
 * noisy data within their own uncertainties, and refuse degenerate input;
 * the finite-size line phi(N^-1/2) is the hand computation's. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include "test_main.h"

#include <math.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "axes.h"
#include "report/fit.h"

#define NPTS 40
#define NOISE 2e-4        /* per-point noise, a typical seed-mean error of phi */
#define NOISE_SEED 20240601UL
#define MAX_SIGMAS 3.0    /* a parameter may miss its true value by this many errors */

typedef double (*law_eval)(const double *params, double n);

/* N = 1..NPTS, phi = law(N) + Gaussian noise from a fixed-seed mt19937. */
static void synth(law_eval law, const double *truth, double noise, unsigned long seed, double *n, double *phi)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, seed);
    for (int i = 0; i < NPTS; i++) {
        n[i] = i + 1;
        phi[i] = law(truth, n[i]) + (noise > 0 ? gsl_ran_gaussian(rng, noise) : 0.0);
    }
    gsl_rng_free(rng);
}

static void assert_recovers(const gp_fit_result *r, const double *truth)
{
    assert_true(r->converged);
    assert_int_equal(r->code, GP_FIT_OK);
    assert_int_equal(r->n_points, NPTS);
    for (size_t k = 0; k < r->n_params; k++) {
        double miss = fabs(r->params[k] - truth[k]);
        print_message("  %-8s fit %.6g +- %.2g, true %.6g (%.2f sigma)\n", gp_fit_param_name(r->model, k),
                      r->params[k], r->errors[k], truth[k], miss / r->errors[k]);
        assert_true(isfinite(r->errors[k]) && r->errors[k] > 0.0);
        assert_true(miss <= MAX_SIGMAS * r->errors[k]);
    }
    /* the residual std estimates the noise: with 36 degrees of freedom its
     * relative spread is about 1/sqrt(72) = 12%, so 30% is a safe band */
    assert_true(r->residual_std > 0.7 * NOISE && r->residual_std < 1.3 * NOISE);
}

static void assert_not_fitted(const gp_fit_result *r, gp_fit_code code, const char *reason_word)
{
    assert_false(r->converged);
    assert_int_equal(r->code, code);
    assert_non_null(strstr(r->status, "not fitted"));
    assert_non_null(strstr(r->status, reason_word));
    for (size_t k = 0; k < GP_FIT_MAX_PARAMS; k++) {
        assert_true(isnan(r->params[k]));
        assert_true(isnan(r->errors[k]));
    }
    assert_true(isnan(r->residual_std));
    assert_true(isnan(gp_fit_eval(r, 10.0)));
}

static const double KWW_TRUTH[4] = {0.64, 0.60, 8.0, 0.6};      /* phi_inf, phi_0, alpha, beta */
static const double LOG_TRUTH[4] = {0.645, 0.045, 0.8, 4.0};    /* phi_f, dphi, B, tau */

typedef gp_fit_code (*law_fit)(const double *n, const double *phi, const double *sigma, size_t npts,
                               const gp_fit_options *opt, gp_fit_result *r);

/* Fits `fit` to law(truth) with the noise of NOISE_SEED, unweighted, and
 * asserts that it converges to truth. */
static void assert_fit_recovers(law_eval law, law_fit fit, const double *truth, gp_fit_result *r)
{
    double n[NPTS], phi[NPTS];
    synth(law, truth, NOISE, NOISE_SEED, n, phi);
    assert_int_equal(fit(n, phi, NULL, NPTS, NULL, r), GP_FIT_OK);
    print_message("  %s\n", r->status);
    assert_recovers(r, truth);
}

static void test_kww_recovers_known_parameters(void **state)
{
    (void)state;
    gp_fit_result r;
    assert_fit_recovers(gp_fit_kww_eval, gp_fit_kww, KWW_TRUTH, &r);
    assert_true(fabs(gp_fit_eval(&r, 20.0) - gp_fit_kww_eval(KWW_TRUTH, 20.0)) < 3 * NOISE);
}

static void test_kww_weighted_by_standard_errors(void **state)
{
    (void)state;
    double n[NPTS], phi[NPTS], sigma[NPTS];
    synth(gp_fit_kww_eval, KWW_TRUTH, NOISE, NOISE_SEED + 1, n, phi);
    for (int i = 0; i < NPTS; i++) sigma[i] = NOISE;
    gp_fit_result r;
    assert_int_equal(gp_fit_kww(n, phi, sigma, NPTS, NULL, &r), GP_FIT_OK);
    assert_recovers(&r, KWW_TRUTH);
    /* true sigmas given: reduced chi^2 near 1 */
    assert_true(r.chi2_reduced > 0.5 && r.chi2_reduced < 1.7);
}

static void test_kww_decreasing_data_and_n_zero(void **state)
{
    (void)state;
    /* loosening under cycling: phi_inf < phi_0, with a point at N = 0 */
    const double truth[4] = {0.59, 0.62, 3.0, 0.9};
    double n[NPTS], phi[NPTS];
    synth(gp_fit_kww_eval, truth, NOISE, NOISE_SEED + 2, n, phi);
    n[0] = 0.0;
    phi[0] = truth[1];
    gp_fit_result r;
    assert_int_equal(gp_fit_kww(n, phi, NULL, NPTS, NULL, &r), GP_FIT_OK);
    assert_recovers(&r, truth);
}

static void test_log_recovers_known_parameters(void **state)
{
    (void)state;
    gp_fit_result r;
    assert_fit_recovers(gp_fit_log_eval, gp_fit_log, LOG_TRUTH, &r);
}

static void test_kww_beats_log_on_kww_data(void **state)
{
    (void)state;
    /* the paper's comparison: the true law has the smaller residual std */
    double n[NPTS], phi[NPTS];
    synth(gp_fit_kww_eval, KWW_TRUTH, NOISE / 4, NOISE_SEED, n, phi);
    gp_fit_result k, l;
    assert_int_equal(gp_fit_kww(n, phi, NULL, NPTS, NULL, &k), GP_FIT_OK);
    int rc = gp_fit_log(n, phi, NULL, NPTS, NULL, &l);
    print_message("  KWW residual std %.3g; log: %s, residual std %.3g\n", k.residual_std, l.status,
                  l.residual_std);
    assert_true(rc != GP_FIT_OK || k.residual_std < l.residual_std);
}

static void test_two_points_not_fitted(void **state)
{
    (void)state;
    const double n[2] = {1, 2}, phi[2] = {0.60, 0.61};
    gp_fit_result r;
    assert_int_equal(gp_fit_kww(n, phi, NULL, 2, NULL, &r), GP_FIT_EDEGENERATE);
    assert_not_fitted(&r, GP_FIT_EDEGENERATE, "distinct N");
    assert_int_equal(gp_fit_log(n, phi, NULL, 2, NULL, &r), GP_FIT_EDEGENERATE);
    assert_not_fitted(&r, GP_FIT_EDEGENERATE, "distinct N");
}

static void test_repeated_n_counts_once(void **state)
{
    (void)state;
    /* six points but only three distinct N: four parameters are not fixed */
    const double n[6] = {1, 1, 2, 2, 3, 3}, phi[6] = {0.60, 0.601, 0.61, 0.611, 0.62, 0.619};
    gp_fit_result r;
    assert_int_equal(gp_fit_kww(n, phi, NULL, 6, NULL, &r), GP_FIT_EDEGENERATE);
    assert_not_fitted(&r, GP_FIT_EDEGENERATE, "distinct N");
}

static void test_constant_phi_not_fitted(void **state)
{
    (void)state;
    double n[NPTS], phi[NPTS];
    for (int i = 0; i < NPTS; i++) n[i] = i + 1, phi[i] = 0.62;
    gp_fit_result r;
    assert_int_equal(gp_fit_kww(n, phi, NULL, NPTS, NULL, &r), GP_FIT_EDEGENERATE);
    assert_not_fitted(&r, GP_FIT_EDEGENERATE, "constant");
    assert_int_equal(gp_fit_log(n, phi, NULL, NPTS, NULL, &r), GP_FIT_EDEGENERATE);
    assert_not_fitted(&r, GP_FIT_EDEGENERATE, "constant");
}

static void test_bad_input_not_fitted(void **state)
{
    (void)state;
    double n[NPTS], phi[NPTS], sigma[NPTS];
    synth(gp_fit_kww_eval, KWW_TRUTH, NOISE, NOISE_SEED, n, phi);
    for (int i = 0; i < NPTS; i++) sigma[i] = NOISE;
    gp_fit_result r;
    sigma[5] = 0.0;
    assert_int_equal(gp_fit_kww(n, phi, sigma, NPTS, NULL, &r), GP_FIT_EINVAL);
    assert_not_fitted(&r, GP_FIT_EINVAL, "sigma");
    phi[3] = NAN;
    assert_int_equal(gp_fit_kww(n, phi, NULL, NPTS, NULL, &r), GP_FIT_EINVAL);
    assert_not_fitted(&r, GP_FIT_EINVAL, "point 3");
    assert_int_equal(gp_fit_log(NULL, phi, NULL, NPTS, NULL, &r), GP_FIT_EINVAL);
    assert_not_fitted(&r, GP_FIT_EINVAL, "NULL");
}

static void test_iteration_limit_reported_not_converged(void **state)
{
    (void)state;
    double n[NPTS], phi[NPTS];
    synth(gp_fit_kww_eval, KWW_TRUTH, NOISE, NOISE_SEED, n, phi);
    gp_fit_options o = gp_fit_default_options();
    o.max_iter = 1;
    gp_fit_result r;
    assert_int_equal(gp_fit_kww(n, phi, NULL, NPTS, &o, &r), GP_FIT_ENOCONV);
    print_message("  %s\n", r.status);
    assert_not_fitted(&r, GP_FIT_ENOCONV, "did not converge");
}

static void test_kww_on_pure_log_growth_not_fitted(void **state)
{
    (void)state;
    /* phi = a + b ln N is the beta -> 0 limit of KWW: no finite parameters
     * minimise the residual, so the solver runs away and must say so */
    double n[NPTS], phi[NPTS];
    for (int i = 0; i < NPTS; i++) n[i] = i + 1, phi[i] = 0.60 + 0.005 * log(n[i]);
    gp_fit_result r;
    assert_int_not_equal(gp_fit_kww(n, phi, NULL, NPTS, NULL, &r), GP_FIT_OK);
    print_message("  %s\n", r.status);
    assert_false(r.converged);
    assert_true(isnan(r.params[GP_KWW_BETA]) && isnan(r.errors[GP_KWW_BETA]));
    assert_non_null(strstr(r.status, "not fitted"));
}

static void test_eval_matches_formulas(void **state)
{
    (void)state;
    /* KWW at N = alpha: phi_inf - (phi_inf - phi_0) / e */
    assert_float_equal(gp_fit_kww_eval(KWW_TRUTH, 8.0), 0.64 - 0.04 * exp(-1.0), 1e-15);
    assert_float_equal(gp_fit_kww_eval(KWW_TRUTH, 0.0), 0.60, 1e-15);
    /* Knight at N = tau (e - 1): phi_f - dphi / (1 + B) */
    assert_float_equal(gp_fit_log_eval(LOG_TRUTH, 4.0 * (M_E - 1.0)), 0.645 - 0.045 / 1.8, 1e-15);
    assert_string_equal(gp_fit_param_name(GP_FIT_KWW, GP_KWW_BETA), "beta");
    assert_string_equal(gp_fit_param_name(GP_FIT_LOG, GP_LOG_TAU), "tau");
    assert_null(gp_fit_param_name(GP_FIT_LOG, 4));
}

/* fit_kww.csv and fit_log.csv put a point's axis columns beside the fit's
 * parameters: no parameter may be named as an axis (the log law's "dphi"
 * once stood beside method V's dphi axis), nor twice. */
static void test_fit_parameter_names_are_not_axis_names(void **state)
{
    (void)state;
    const gp_fit_model models[] = {GP_FIT_KWW, GP_FIT_LOG};
    for (int m = 0; m < 2; m++)
        for (size_t k = 0; gp_fit_param_name(models[m], k); k++) {
            const char *p = gp_fit_param_name(models[m], k);
            for (int a = 0; a < GP_N_AXES; a++)
                if (strcmp(p, gp_axes[a].name) == 0)
                    fail_msg("%s parameter %s is also an axis", gp_fit_model_name(models[m]), p);
            for (size_t j = 0; j < k; j++)
                assert_string_not_equal(p, gp_fit_param_name(models[m], j));
        }
}

/* ---- finite-size extrapolation ------------------------------------------------ */

static const double size_n[] = {250, 500, 1000, 2000, 4000};
static const double size_err[] = {0.002, 0.0015, 0.001, 0.0008, 0.0005};

/* The textbook weighted least-squares line (Bevington, ch. 6) through
 * (N^-1/2, y) with weights 1/err^2: intercept, its error and chi2, computed
 * here from the sums, not by GSL. */
static void line_by_hand(const double *y, double *a, double *sa, double *b, double *chi2)
{
    double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
    for (size_t i = 0; i < 5; i++) {
        double x = 1 / sqrt(size_n[i]), w = 1 / (size_err[i] * size_err[i]);
        S += w, Sx += w * x, Sy += w * y[i], Sxx += w * x * x, Sxy += w * x * y[i];
    }
    double d = S * Sxx - Sx * Sx;
    *a = (Sxx * Sy - Sx * Sxy) / d;
    *b = (S * Sxy - Sx * Sy) / d;
    *sa = sqrt(Sxx / d);
    *chi2 = 0;
    for (size_t i = 0; i < 5; i++) {
        double r = (y[i] - *a - *b / sqrt(size_n[i])) / size_err[i];
        *chi2 += r * r;
    }
}

/* phi = 0.64 - 0.2 N^-1/2 exactly: the line is found, chi2 is 0; then
 * each point moved by one error, alternately up and down: the intercept
 * stays within its uncertainty of 0.64 and every number is the hand
 * computation's. */
static void test_finite_size_extrapolation_known_answer(void **state)
{
    (void)state;
    double y[5];
    for (size_t i = 0; i < 5; i++)
        y[i] = 0.64 - 0.2 / sqrt(size_n[i]);
    gp_fit_size f;
    assert_int_equal(gp_fit_finite_size(size_n, y, size_err, 5, &f), GP_FIT_OK);
    assert_true(f.fitted);
    assert_float_equal(f.y_inf, 0.64, 1e-12);
    assert_float_equal(f.slope, -0.2, 1e-10);
    assert_float_equal(f.chi2, 0, 1e-18);
    assert_int_equal(f.dof, 3);
    double a, sa, b, chi2;
    line_by_hand(y, &a, &sa, &b, &chi2);
    assert_float_equal(f.y_inf_err, sa, 1e-12 * sa);

    for (size_t i = 0; i < 5; i++)
        y[i] += (i % 2 ? -1 : 1) * size_err[i];
    assert_int_equal(gp_fit_finite_size(size_n, y, size_err, 5, &f), GP_FIT_OK);
    line_by_hand(y, &a, &sa, &b, &chi2);
    print_message("  phi_inf = %.6f ± %.6f, slope %.4f, chi2 %.4f (by hand %.4f)\n", f.y_inf, f.y_inf_err,
                  f.slope, f.chi2, chi2);
    assert_float_equal(f.y_inf, a, 1e-12);
    assert_float_equal(f.y_inf_err, sa, 1e-12 * sa);
    assert_float_equal(f.slope, b, 1e-10);
    assert_float_equal(f.chi2, chi2, 1e-9 * chi2);
    assert_true(chi2 > 1); /* the points are off the line: not the exact case again */
    assert_true(fabs(f.y_inf - 0.64) < f.y_inf_err);
}

/* One N, a point of one seed (no standard error), or N = 0: not fitted, no numbers. */
static void test_finite_size_refuses_what_is_no_line(void **state)
{
    (void)state;
    const double n1[] = {1000, 1000, 1000}, y[] = {0.63, 0.631, 0.632}, e[] = {0.001, 0.001, 0.001};
    const double e_nan[] = {0.001, NAN, 0.001}, n0[] = {0, 500, 1000};
    gp_fit_size f;
    assert_int_equal(gp_fit_finite_size(n1, y, e, 3, &f), GP_FIT_EDEGENERATE);
    assert_false(f.fitted);
    assert_true(isnan(f.y_inf) && isnan(f.y_inf_err) && isnan(f.chi2));
    assert_int_equal(gp_fit_finite_size(size_n, y, e_nan, 3, &f), GP_FIT_EINVAL);
    assert_false(f.fitted);
    assert_non_null(strstr(f.status, "standard error"));
    assert_int_equal(gp_fit_finite_size(n0, y, e, 3, &f), GP_FIT_EINVAL);
    assert_true(isnan(f.y_inf));
}

GP_TEST_MAIN("fit", NULL, NULL,
             cmocka_unit_test(test_kww_recovers_known_parameters),
             cmocka_unit_test(test_fit_parameter_names_are_not_axis_names),
             cmocka_unit_test(test_kww_weighted_by_standard_errors),
             cmocka_unit_test(test_kww_decreasing_data_and_n_zero),
             cmocka_unit_test(test_log_recovers_known_parameters),
             cmocka_unit_test(test_kww_beats_log_on_kww_data),
             cmocka_unit_test(test_two_points_not_fitted),
             cmocka_unit_test(test_repeated_n_counts_once),
             cmocka_unit_test(test_constant_phi_not_fitted),
             cmocka_unit_test(test_bad_input_not_fitted),
             cmocka_unit_test(test_iteration_limit_reported_not_converged),
             cmocka_unit_test(test_kww_on_pure_log_growth_not_fitted),
             cmocka_unit_test(test_eval_matches_formulas),
             cmocka_unit_test(test_finite_size_extrapolation_known_answer),
             cmocka_unit_test(test_finite_size_refuses_what_is_no_line))
