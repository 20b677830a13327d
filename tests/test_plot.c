/* test_plot.c: seed-aggregated histograms are the per-bin mean and sample
 * std; the three report figures come out as real PNG and SVG files carrying
 * their axis labels and legend entries; caller strings cannot inject gnuplot
 * or shell commands.  Plot tests skip loudly when gnuplot is not installed.
 * GP_TEST_KEEP_PLOTS=1 keeps the images (the path is printed). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include "test_main.h"
#include "require.h"

#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "report/fit.h"
#include "report/histo.h"
#include "report/plot.h"

#define MIN_IMAGE_BYTES 1024

static char g_dir[256];

/* ---- helpers --------------------------------------------------------- */

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *buf = malloc((size_t)n + 1);
    size_t got = fread(buf, 1, (size_t)n, f);
    fclose(f);
    buf[got] = 0;
    *len = got;
    return buf;
}

static void path_of(char *out, size_t len, const char *base, const char *ext)
{
    snprintf(out, len, "%s/%s%s", g_dir, base, ext);
}

/* Both images exist and are plausible; the SVG text contains every string in need[]. */
static void assert_images(const char *base, const char *const *need, size_t nneed)
{
    char p[512];
    size_t len;
    path_of(p, sizeof p, base, ".png");
    char *png = slurp(p, &len);
    assert_non_null(png);
    assert_true(len > MIN_IMAGE_BYTES);
    assert_memory_equal(png, "\x89PNG\r\n\x1a\n", 8);
    free(png);

    path_of(p, sizeof p, base, ".svg");
    char *svg = slurp(p, &len);
    assert_non_null(svg);
    assert_true(len > MIN_IMAGE_BYTES);
    assert_non_null(strstr(svg, "<svg"));
    for (size_t i = 0; i < nneed; i++) {
        if (!strstr(svg, need[i])) print_message("missing in %s: \"%s\"\n", p, need[i]);
        assert_non_null(strstr(svg, need[i]));
    }
    free(svg);
}

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    return remove(path);
}

static int setup(void **state)
{
    (void)state;
    snprintf(g_dir, sizeof g_dir, "/tmp/gp_test_plot.XXXXXX");
    return mkdtemp(g_dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    const char *keep = getenv("GP_TEST_KEEP_PLOTS");
    if (keep && *keep && strcmp(keep, "0") != 0) {
        fprintf(stderr, "test_plot: images kept in %s\n", g_dir);
        return 0;
    }
    return nftw(g_dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

/* ---- histograms ------------------------------------------------------ */

static void test_histo_aggregate_is_mean_and_sample_std(void **state)
{
    (void)state;
    /* three seeds, four bins; bin 0 holds 0.1, 0.2, 0.3: mean 0.2, sample std 0.1 */
    const double h[3 * 4] = {0.1, 0.2, 0.3, 0.4,
                             0.2, 0.2, 0.2, 0.4,
                             0.3, 0.2, 0.1, 0.4};
    double mean[4], std[4];
    assert_int_equal(gp_histo_aggregate(h, 3, 4, mean, std, NULL), GP_HISTO_OK);
    const double want_mean[4] = {0.2, 0.2, 0.2, 0.4}, want_std[4] = {0.1, 0.0, 0.1, 0.0};
    for (int b = 0; b < 4; b++) {
        assert_float_equal(mean[b], want_mean[b], 1e-15);
        assert_float_equal(std[b], want_std[b], 1e-15);
    }
}

static void test_histo_one_seed_has_unknown_spread(void **state)
{
    (void)state;
    const double h[3] = {0.5, 0.25, 0.25};
    double mean[3], std[3];
    assert_int_equal(gp_histo_aggregate(h, 1, 3, mean, std, NULL), GP_HISTO_OK);
    assert_float_equal(mean[1], 0.25, 0);
    assert_true(isnan(std[1]));
}

static void test_histo_rejects_unnormalised_seed(void **state)
{
    (void)state;
    double h[2 * 3] = {0.5, 0.25, 0.25, 0.0, 0.0, 0.0};  /* seed 1: no contacts */
    double mean[3] = {-1, -1, -1}, std[3];
    size_t bad = 99;
    assert_int_equal(gp_histo_aggregate(h, 2, 3, mean, std, &bad), GP_HISTO_ENOTNORM);
    assert_int_equal(bad, 1);
    assert_float_equal(mean[0], -1, 0);  /* untouched */
    assert_int_equal(gp_histo_normalise(h + 3, 3), GP_HISTO_ENOTNORM);
    h[3] = 2, h[4] = 6;
    assert_int_equal(gp_histo_normalise(h + 3, 3), GP_HISTO_OK);
    assert_float_equal(h[4], 0.75, 1e-15);
    assert_int_equal(gp_histo_aggregate(h, 2, 3, mean, std, NULL), GP_HISTO_OK);
    h[0] = -0.1;
    assert_int_equal(gp_histo_aggregate(h, 2, 3, mean, std, NULL), GP_HISTO_EINVAL);
}

static void test_histo_centres_are_bin_midpoints(void **state)
{
    (void)state;
    double c[4];
    assert_int_equal(gp_histo_centres(0.0, 1.0, 4, c), GP_HISTO_OK);
    assert_float_equal(c[0], 0.125, 1e-15);
    assert_float_equal(c[3], 0.875, 1e-15);
    assert_int_equal(gp_histo_centres(1.0, 1.0, 4, c), GP_HISTO_EINVAL);
}

/* ---- figures ---------------------------------------------------------- */

#define NP 10
#define NSEED 6

/* phi(P_a) for two methods: mean and std over NSEED synthetic seeds. */
static void test_errorbar_plot_has_labels_legend_and_log_axis(void **state)
{
    (void)state;
    REQUIRE_GNUPLOT();
    double p[NP], y[2][NP], e[2][NP];
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 7);
    for (int i = 0; i < NP; i++) {
        p[i] = pow(10.0, -6.0 + 5.0 * i / (NP - 1.0));
        for (int m = 0; m < 2; m++) {
            double v[NSEED], base = 0.62 + 0.004 * m + 0.01 * pow(fabs(log10(p[i]) + 4.0) / 2.0, 2.0) * (m == 0);
            for (int s = 0; s < NSEED; s++) v[s] = base + gsl_ran_gaussian(rng, 1.5e-3);
            double sum = 0, sq = 0;
            for (int s = 0; s < NSEED; s++) sum += v[s];
            y[m][i] = sum / NSEED;
            for (int s = 0; s < NSEED; s++) sq += (v[s] - y[m][i]) * (v[s] - y[m][i]);
            e[m][i] = sqrt(sq / (NSEED - 1));
        }
    }
    gsl_rng_free(rng);
    char base[512];
    path_of(base, sizeof base, "errorbars", "");
    gp_plot_spec spec = {.out_base = base, .title = "phi(P_a), methods I and II, 6 seeds",
                         .xlabel = GP_PLOT_LABEL_PRESSURE, .ylabel = GP_PLOT_LABEL_PHI, .logx = 1};
    gp_plot_series s[2] = {{.title = "method I", .x = p, .y = y[0], .yerr = e[0], .n = NP},
                           {.title = "method II (P_{a,0} = 1e-4)", .x = p, .y = y[1], .yerr = e[1], .n = NP}};
    char err[256] = "";
    int rc = gp_plot_errorbars(&spec, s, 2, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, GP_PLOT_OK);
    /* enhanced text: "P_a" is a P with a subscript a in its own SVG element */
    const char *need[] = {"applied pressure P", "packing fraction φ (dimensionless)", "method I",
                          "method II (P", "6 seeds"};
    assert_images("errorbars", need, sizeof need / sizeof need[0]);
}

/* Method III: phi(N_cycle) for three pressures with their KWW fits. */
static void test_fit_plot_draws_data_and_kww_curves(void **state)
{
    (void)state;
    REQUIRE_GNUPLOT();
    enum { NC = 30, NS = 5 };  /* the paper's five cycling pressures */
    const double truth[NS][4] = {{0.640, 0.600, 8.0, 0.6}, {0.636, 0.599, 12.0, 0.5}, {0.632, 0.598, 20.0, 0.45},
                                 {0.628, 0.601, 6.0, 0.65}, {0.625, 0.603, 3.0, 0.8}};
    const char *titles[NS] = {"P_a = 1e-2", "P_a = 1e-3", "P_a = 1e-4", "P_a = 1e-5", "P_a = 1e-6"};
    double n[NC], y[NS][NC], e[NS][NC];
    gp_fit_result fit[NS];
    gp_plot_series s[NS];
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 11);
    for (int i = 0; i < NC; i++) n[i] = round(pow(10.0, 3.0 * i / (NC - 1.0)));  /* 1..1000 */
    for (int k = 0; k < NS; k++) {
        for (int i = 0; i < NC; i++) {
            y[k][i] = gp_fit_kww_eval(truth[k], n[i]) + gsl_ran_gaussian(rng, 5e-4);
            e[k][i] = 5e-4;
        }
        assert_int_equal(gp_fit_kww(n, y[k], e[k], NC, NULL, &fit[k]), GP_FIT_OK);
        s[k] = (gp_plot_series){.title = titles[k], .x = n, .y = y[k], .yerr = e[k], .n = NC,
                                .curve = gp_fit_curve, .curve_ctx = &fit[k]};
    }
    gsl_rng_free(rng);
    char base[512];
    path_of(base, sizeof base, "fits", "");
    gp_plot_spec spec = {.out_base = base, .title = "Method III: phi(N_cycle) with KWW fits",
                         .xlabel = GP_PLOT_LABEL_NCYCLE, .ylabel = GP_PLOT_LABEL_PHI, .logx = 1,
                         .curve_legend = "KWW fits"};
    char err[256] = "";
    int rc = gp_plot_fits(&spec, s, NS, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, GP_PLOT_OK);
    const char *need[] = {"number of compression cycles N", "packing fraction φ (dimensionless)",
                          " = 1e-2", " = 1e-6", "KWW fits"};
    assert_images("fits", need, sizeof need / sizeof need[0]);
}

/* P(F_s / (mu F_n)) for three pressures, aggregated over seeds. */
static void test_histogram_plot_draws_mean_and_spread(void **state)
{
    (void)state;
    REQUIRE_GNUPLOT();
    enum { NB = 20, NS = 3 };
    double centre[NB], h[NSEED * NB], mean[NS][NB], std[NS][NB];
    const char *titles[NS] = {"P_a = 1e-2", "P_a = 1e-4", "P_a = 1e-6"};
    gp_plot_histo_series hs[NS];
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 3);
    assert_int_equal(gp_histo_centres(0.0, 1.0, NB, centre), GP_HISTO_OK);
    for (int k = 0; k < NS; k++) {
        for (int s = 0; s < NSEED; s++) {
            double *row = h + s * NB;
            for (int b = 0; b < NB; b++)  /* falling density plus a sliding peak in the last bin */
                row[b] = (1.0 - 0.6 * centre[b]) * (1 + 0.3 * gsl_rng_uniform(rng)) +
                         (b == NB - 1) * (2.0 + k) * (1 + 0.3 * gsl_rng_uniform(rng));
            assert_int_equal(gp_histo_normalise(row, NB), GP_HISTO_OK);
        }
        assert_int_equal(gp_histo_aggregate(h, NSEED, NB, mean[k], std[k], NULL), GP_HISTO_OK);
        hs[k] = (gp_plot_histo_series){.title = titles[k], .centre = centre, .mean = mean[k], .std = std[k],
                                       .nbins = NB};
    }
    gsl_rng_free(rng);
    char base[512];
    path_of(base, sizeof base, "histogram", "");
    gp_plot_spec spec = {.out_base = base, .title = "Method I: sliding-force distribution, 6 seeds",
                         .xlabel = GP_PLOT_LABEL_FORCE_RATIO, .ylabel = GP_PLOT_LABEL_FORCE_PROB};
    char err[256] = "";
    int rc = gp_plot_histogram(&spec, hs, NS, err, sizeof err);
    if (rc) print_message("%s\n", err);
    assert_int_equal(rc, GP_PLOT_OK);
    const char *need[] = {"(dimensionless)", "probability density of F", " = 1e-4"};
    assert_images("histogram", need, sizeof need / sizeof need[0]);
}

/* A file name and titles full of quotes, backquotes, $() and newlines are
 * plotted literally; nothing is executed (run in g_dir, where a command
 * that ran would create "pwned"). */
static void test_plot_strings_cannot_inject_commands(void **state)
{
    (void)state;
    REQUIRE_GNUPLOT();
    const double x[3] = {1, 2, 3}, y[3] = {0.60, 0.61, 0.615};
    char cwd[512];
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(g_dir), 0);
    const char *title = "a'; system('touch pwned'); print '\n`touch pwned`";
    gp_plot_spec spec = {.out_base = "it's `touch pwned` $(touch pwned)", .title = title,
                         .xlabel = "x (dimensionless)", .ylabel = "y (dimensionless)"};
    gp_plot_series s = {.title = title, .x = x, .y = y, .n = 3};
    char err[256] = "";
    int rc1 = gp_plot_errorbars(&spec, &s, 1, err, sizeof err);
    if (rc1) print_message("%s\n", err);
    int made1 = access("it's `touch pwned` $(touch pwned).png", F_OK) == 0;
    /* a relative name starting with '|' is a file, not a pipe */
    spec.out_base = "|touch pwned";
    int rc2 = gp_plot_errorbars(&spec, &s, 1, err, sizeof err);
    if (rc2) print_message("%s\n", err);
    int made2 = access("|touch pwned.svg", F_OK) == 0;
    int pwned = access("pwned", F_OK) == 0;
    assert_int_equal(chdir(cwd), 0);
    assert_int_equal(rc1, GP_PLOT_OK);
    assert_int_equal(rc2, GP_PLOT_OK);
    assert_true(made1 && made2);
    assert_false(pwned);
}

static void test_plot_rejects_bad_spec_without_running_gnuplot(void **state)
{
    (void)state;
    const double x[3] = {0, 1, 2}, y[3] = {0.6, 0.61, 0.62};
    char base[512], err[256];
    path_of(base, sizeof base, "bad", "");
    gp_plot_series s = {.title = "s", .x = x, .y = y, .n = 3};
    gp_plot_spec spec = {.out_base = base, .xlabel = "N_cycle", .ylabel = "phi (dimensionless)", .logx = 1};
    assert_int_equal(gp_plot_errorbars(&spec, &s, 1, err, sizeof err), GP_PLOT_EINVAL);
    assert_non_null(strstr(err, "log axis"));
    spec.logx = 0;
    spec.ylabel = "";
    assert_int_equal(gp_plot_errorbars(&spec, &s, 1, err, sizeof err), GP_PLOT_EINVAL);
    assert_non_null(strstr(err, "axis labels"));
    spec.ylabel = "phi";
    s.title = NULL;
    assert_int_equal(gp_plot_fits(&spec, &s, 1, err, sizeof err), GP_PLOT_EINVAL);
    assert_non_null(strstr(err, "title"));
    char png[600];
    snprintf(png, sizeof png, "%s.png", base);
    assert_int_equal(access(png, F_OK), -1);
}

static void test_plot_reports_missing_gnuplot(void **state)
{
    (void)state;
    const double x[3] = {1, 2, 3}, y[3] = {0.6, 0.61, 0.62};
    char base[512], err[256] = "";
    path_of(base, sizeof base, "nognuplot", "");
    gp_plot_series s = {.title = "s", .x = x, .y = y, .n = 3};
    gp_plot_spec spec = {.out_base = base, .xlabel = "x (dimensionless)", .ylabel = "y (dimensionless)"};
    char *path = getenv("PATH") ? strdup(getenv("PATH")) : NULL;
    setenv("PATH", g_dir, 1);  /* a directory with no gnuplot in it */
    int avail = gp_plot_available();
    int rc = gp_plot_errorbars(&spec, &s, 1, err, sizeof err);
    if (path) setenv("PATH", path, 1); else unsetenv("PATH");
    free(path);
    assert_false(avail);
    assert_int_equal(rc, GP_PLOT_ENOGNUPLOT);
    assert_non_null(strstr(err, "gnuplot-nox"));
}

GP_TEST_MAIN("plot", setup, teardown,
             cmocka_unit_test(test_histo_aggregate_is_mean_and_sample_std),
             cmocka_unit_test(test_histo_one_seed_has_unknown_spread),
             cmocka_unit_test(test_histo_rejects_unnormalised_seed),
             cmocka_unit_test(test_histo_centres_are_bin_midpoints),
             cmocka_unit_test(test_errorbar_plot_has_labels_legend_and_log_axis),
             cmocka_unit_test(test_fit_plot_draws_data_and_kww_curves),
             cmocka_unit_test(test_histogram_plot_draws_mean_and_spread),
             cmocka_unit_test(test_plot_strings_cannot_inject_commands),
             cmocka_unit_test(test_plot_rejects_bad_spec_without_running_gnuplot),
             cmocka_unit_test(test_plot_reports_missing_gnuplot))
