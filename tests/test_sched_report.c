/* test_sched_report.c: granpack report on campaigns run with the stand-in
 * solver (build/tests/tools/fake_solve, whose results have the real
 * solver's shape): its images are real PNG and SVG files, every number its
 * CSVs share with `granpack export` is the same text, histograms and
 * pressure tensors are seed means of the stored results, method III fits
 * recover the law the fake solver followed and a degenerate series is "not
 * fitted", method V's path is drawn, and bad arguments are one line and
 * exit 2.  Image checks skip loudly when gnuplot is not installed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <cjson/cJSON.h>
#include <dirent.h>
#include <math.h>

#include "plot.h"
#include "test_sched_util.h"

/* ---- running -------------------------------------------------------------- */

typedef struct {
    char *dir, *db, *out;
} fixture;

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    f->dir = sched_tmpdir();
    f->db = sched_fmt("%s/g.db", f->dir);
    f->out = sched_fmt("%s/report", f->dir);
    *state = f;
    return 0;
}

static int teardown(void **state)
{
    fixture *f = *state;
    sched_rm_rf(f->dir);
    free(f->dir);
    free(f->db);
    free(f->out);
    free(f);
    return 0;
}

static const char *const quick[] = {"FAKE_SOLVE_MS=0", NULL};

/* Submits the campaign text and runs it to the end. */
static void run_campaign(const fixture *f, const char *name, const char *text, const char *const *env)
{
    char *path = sched_fmt("%s/%s.json", f->dir, name), *out = NULL;
    sched_write(path, text);
    int rc = sched_gp(f->db, env, &out, "submit", path, NULL);
    if (rc != 0)
        fail_msg("submit %s: exit %d: %s", name, rc, out);
    free(out);
    rc = sched_gp(f->db, env, &out, "run", "-j", "2", NULL);
    if (rc != 0)
        fail_msg("run %s: exit %d: %s", name, rc, out);
    free(out);
    free(path);
}

static char *report(const fixture *f, const char *campaign)
{
    char *out = NULL;
    int rc = sched_gp(f->db, NULL, &out, "report", "--campaign", campaign, "-o", f->out, NULL);
    if (rc != 0)
        fail_msg("report exit %d: %s", rc, out);
    return out;
}

#define REQUIRE_GNUPLOT()                                                                               \
    do {                                                                                                \
        if (!gp_plot_available()) {                                                                     \
            fprintf(stderr, "SKIPPED %s: gnuplot is not on PATH; install gnuplot-nox (.ci/packages)\n", \
                    __func__);                                                                          \
            skip();                                                                                     \
        }                                                                                               \
    } while (0)

static char *out_file(const fixture *f, const char *name)
{
    return sched_fmt("%s/%s", f->out, name);
}

/* ---- a small RFC 4180 reader ------------------------------------------------ */

typedef struct {
    size_t rows, cols;
    char ***cell; /* cell[row][col]; row 0 is the header */
} csv_table;

/* One field starting at *p; advances past it and its separator; *eol set at a line end. */
static char *csv_field(const char **p, int *eol)
{
    size_t cap = 64, n = 0;
    char *v = malloc(cap);
    const char *s = *p;
    int quoted = *s == '"';
    if (quoted)
        s++;
    for (;; s++) {
        if (quoted && *s == '"' && s[1] == '"') {
            s++;
        } else if (quoted && *s == '"') {
            quoted = 0;
            continue;
        } else if (!quoted && (*s == ',' || *s == '\r' || *s == '\n' || !*s)) {
            break;
        }
        if (n + 2 > cap)
            v = realloc(v, cap *= 2);
        v[n++] = *s;
    }
    v[n] = '\0';
    *eol = *s != ',';
    if (*s == ',')
        s++;
    else if (*s == '\r' && s[1] == '\n')
        s += 2;
    else if (*s)
        s++;
    *p = s;
    return v;
}

static csv_table csv_read(const char *path)
{
    csv_table t = {0};
    char *text = sched_read(path, NULL);
    if (!text)
        fail_msg("cannot read %s", path);
    const char *p = text;
    while (*p) {
        char **row = NULL;
        size_t n = 0;
        int eol = 0;
        while (!eol) {
            row = realloc(row, (n + 1) * sizeof *row);
            row[n++] = csv_field(&p, &eol);
        }
        if (t.rows == 0)
            t.cols = n;
        else if (n != t.cols)
            fail_msg("%s: row %zu has %zu fields, the header %zu", path, t.rows, n, t.cols);
        t.cell = realloc(t.cell, (t.rows + 1) * sizeof *t.cell);
        t.cell[t.rows++] = row;
    }
    free(text);
    return t;
}

static void csv_free(csv_table *t)
{
    for (size_t r = 0; r < t->rows; r++) {
        for (size_t c = 0; c < t->cols; c++)
            free(t->cell[r][c]);
        free(t->cell[r]);
    }
    free(t->cell);
}

/* Column index of name, or -1. */
static int csv_col(const csv_table *t, const char *name)
{
    for (size_t c = 0; c < t->cols; c++)
        if (strcmp(t->cell[0][c], name) == 0)
            return (int)c;
    return -1;
}

/* ---- checks ------------------------------------------------------------------- */

static void assert_png(const char *path)
{
    size_t len = 0;
    char *b = sched_read(path, &len);
    if (!b)
        fail_msg("missing %s", path);
    assert_true(len > 8);
    assert_memory_equal(b, "\x89PNG\r\n\x1a\n", 8);
    free(b);
}

static void assert_svg(const char *path)
{
    size_t len = 0;
    char *b = sched_read(path, &len);
    if (!b)
        fail_msg("missing %s", path);
    assert_true(len > 0);
    assert_true(strncmp(b, "<?xml", 5) == 0);
    assert_non_null(strstr(b, "<svg"));
    free(b);
}

/* NAME.png, NAME.svg and NAME.csv exist; the images are real. */
static void assert_figure(const fixture *f, const char *name)
{
    char *png = sched_fmt("%s/%s.png", f->out, name), *svg = sched_fmt("%s/%s.svg", f->out, name);
    char *csv = sched_fmt("%s/%s.csv", f->out, name);
    assert_png(png);
    assert_svg(svg);
    if (!sched_exists(csv))
        fail_msg("missing %s", csv);
    free(png);
    free(svg);
    free(csv);
}

/* The point columns and state: the key of a row in export's summary. */
static const char *const key_cols[] = {"campaign", "method", "friction", "pressure", "p_initial", "cycles",
                                       "steps", "dphi", "pdamp", "drag", "stress",
                                       "initial_kinetic_energy", "state", NULL};

static char *row_key(const csv_table *t, size_t r)
{
    char *k = strdup("");
    for (size_t i = 0; key_cols[i]; i++) {
        int c = csv_col(t, key_cols[i]);
        if (c < 0)
            fail_msg("no column %s", key_cols[i]);
        char *next = sched_fmt("%s|%s", k, t->cell[r][c]);
        free(k);
        k = next;
    }
    return k;
}

/* Every figure CSV of the report (header starts with "series"): each value in
 * a column export also has (phi_mean, z_std, ...) is the same text as in
 * export's row for that point and state.  Returns how many were compared. */
static size_t compare_with_export(const fixture *f, const char *campaign, size_t *compared_cols)
{
    char *exp_path = sched_fmt("%s/export.csv", f->dir);
    assert_int_equal(sched_gp(f->db, NULL, NULL, "export", "--campaign", campaign, "-o", exp_path, NULL), 0);
    csv_table ex = csv_read(exp_path);
    assert_true(ex.rows > 1);
    char **keys = calloc(ex.rows, sizeof *keys);
    for (size_t r = 1; r < ex.rows; r++)
        keys[r] = row_key(&ex, r);
    size_t compared = 0;
    unsigned long long cols_seen = 0;
    DIR *d = opendir(f->out);
    assert_non_null(d);
    for (struct dirent *de; (de = readdir(d));) {
        size_t len = strlen(de->d_name);
        if (len < 5 || strcmp(de->d_name + len - 4, ".csv") != 0)
            continue;
        char *path = out_file(f, de->d_name);
        csv_table t = csv_read(path);
        if (t.rows > 0 && strcmp(t.cell[0][0], "series") == 0 && csv_col(&t, "state") >= 0) {
            for (size_t r = 1; r < t.rows; r++) {
                if (!*t.cell[r][csv_col(&t, "state")])
                    continue; /* a fit row (alpha, beta): no state */
                char *k = row_key(&t, r);
                size_t er = 1;
                while (er < ex.rows && strcmp(keys[er], k) != 0)
                    er++;
                if (er == ex.rows)
                    fail_msg("%s row %zu (%s) is not in export", de->d_name, r, k);
                for (size_t c = 0; c < ex.cols; c++) {
                    const char *name = ex.cell[0][c];
                    int rc = csv_col(&t, name), quantity = strstr(name, "_mean") || strstr(name, "_std");
                    if (rc < 0 || !quantity)
                        continue;
                    if (strcmp(t.cell[r][rc], ex.cell[er][c]) != 0)
                        fail_msg("%s row %zu, %s: report \"%s\", export \"%s\"", de->d_name, r, name,
                                 t.cell[r][rc], ex.cell[er][c]);
                    compared++;
                    cols_seen |= 1ULL << c;
                }
                /* n is the seeds done: the same in both */
                assert_string_equal(t.cell[r][csv_col(&t, "n")], ex.cell[er][csv_col(&ex, "n")]);
                free(k);
            }
        }
        csv_free(&t);
        free(path);
    }
    closedir(d);
    *compared_cols = (size_t)__builtin_popcountll(cols_seen);
    for (size_t r = 1; r < ex.rows; r++)
        free(keys[r]);
    free(keys);
    csv_free(&ex);
    free(exp_path);
    return compared;
}

/* ---- the tests ------------------------------------------------------------------ */

static void test_report_demo_writes_png_svg_and_csv(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    char *demo = sched_read("campaigns/demo.json", NULL);
    assert_non_null(demo);
    run_campaign(f, "demo", demo, quick);
    char *out = report(f, "demo");
    const char *figs[] = {"phi_pressure", "z_pressure", "phi_fslide", "force_ratio", "stress"};
    for (size_t i = 0; i < sizeof figs / sizeof figs[0]; i++) {
        assert_figure(f, figs[i]);
        assert_non_null(strstr(out, figs[i])); /* and said so */
    }
    /* what the demo does not contain is said, not drawn */
    assert_non_null(strstr(out, "no method III results"));
    char *none = out_file(f, "phi_cycles_kww.png");
    assert_false(sched_exists(none));
    free(none);
    free(out);
    free(demo);
}

static const char methods_campaign[] =
    "{\"name\": \"methods\", \"n_particles\": 50, \"seeds\": 3, \"friction\": [0.2],"
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\", \"ortho\"]},"
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, 1e-3]},"
    "  {\"method\": \"II\", \"p_initial\": [1e-1], \"pressure\": [1e-3]},"
    "  {\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [1e-2, 1e-3], \"cycles\": [12]},"
    "  {\"method\": \"IV\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"steps\": [3]},"
    "  {\"method\": \"V\", \"p_initial\": [1e-1], \"dphi\": [0.01]}]}";

static void test_report_csv_numbers_equal_export(void **state)
{
    fixture *f = *state;
    char *demo = sched_read("campaigns/demo.json", NULL);
    run_campaign(f, "demo", demo, quick);
    free(report(f, "demo"));
    size_t cols = 0, n = compare_with_export(f, "demo", &cols);
    print_message("demo: %zu values in %zu export columns equal\n", n, cols);
    /* phi, z, f_slide: mean and std of two points in three figures at least */
    assert_true(n >= 2 * 2 * 3);
    assert_true(cols >= 6);
    free(demo);

    /* every method, several stress modes and frictions */
    sched_rm_rf(f->out);
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_KWW=0.60,0.63,4,0.8,0.002", NULL};
    run_campaign(f, "methods", methods_campaign, env);
    free(report(f, "methods"));
    n = compare_with_export(f, "methods", &cols);
    print_message("methods: %zu values in %zu export columns equal\n", n, cols);
    assert_true(n > 100);
    assert_true(cols >= 8); /* phi, z, f_slide and pressure_measured, mean and std */
}

/* Mean and sample std over the seeds of element k of the end state's
 * `what` (pressure_tensor, or the histogram's probability) in the stored
 * results of the points at pressure p. */
static void seed_stats(const fixture *f, double p, const char *what, int k, double *mean, double *sd)
{
    sqlite3 *h;
    sqlite3_stmt *q;
    assert_int_equal(sqlite3_open_v2(f->db, &h, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
    assert_int_equal(sqlite3_prepare_v2(h, "SELECT j.result FROM jobs j JOIN points p ON p.id = j.point"
                                           " WHERE p.pressure = ?1 AND j.state = 'done'", -1, &q, NULL),
                     SQLITE_OK);
    sqlite3_bind_double(q, 1, p);
    double v[64];
    int n = 0;
    while (n < 64 && sqlite3_step(q) == SQLITE_ROW) {
        cJSON *r = cJSON_Parse((const char *)sqlite3_column_text(q, 0));
        cJSON *st = cJSON_GetArrayItem(cJSON_GetObjectItem(r, "states"), 0);
        const cJSON *a = strcmp(what, "pressure_tensor") == 0
                             ? cJSON_GetObjectItem(st, what)
                             : cJSON_GetObjectItem(cJSON_GetObjectItem(st, "force_ratio_histogram"), what);
        v[n++] = cJSON_GetArrayItem(a, k)->valuedouble;
        cJSON_Delete(r);
    }
    sqlite3_finalize(q);
    sqlite3_close(h);
    assert_int_equal(n, 6);
    double s = 0, ss = 0;
    for (int i = 0; i < n; i++)
        s += v[i];
    *mean = s / n;
    for (int i = 0; i < n; i++)
        ss += (v[i] - *mean) * (v[i] - *mean);
    *sd = sqrt(ss / (n - 1));
}

static void test_report_histograms_and_tensors_are_seed_means(void **state)
{
    fixture *f = *state;
    char *demo = sched_read("campaigns/demo.json", NULL);
    run_campaign(f, "demo", demo, quick);
    free(report(f, "demo"));
    free(demo);
    char *path = out_file(f, "force_ratio.csv");
    csv_table t = csv_read(path);
    int cp = csv_col(&t, "pressure"), clo = csv_col(&t, "bin_lo"), cm = csv_col(&t, "probability_mean");
    int cs = csv_col(&t, "probability_std"), cn = csv_col(&t, "seeds_in_histogram");
    assert_true(cp >= 0 && clo >= 0 && cm >= 0 && cs >= 0 && cn >= 0);
    assert_int_equal(t.rows, 1 + 2 * 2); /* two pressures, two bins */
    for (size_t r = 1; r < t.rows; r++) {
        double mean, sd, p = atof(t.cell[r][cp]);
        int bin = atof(t.cell[r][clo]) > 0.25;
        seed_stats(f, p, "probability", bin, &mean, &sd);
        assert_float_equal(atof(t.cell[r][cm]), mean, 1e-9 * mean);
        assert_float_equal(atof(t.cell[r][cs]), sd, 1e-9 * sd);
        assert_string_equal(t.cell[r][cn], "6");
    }
    csv_free(&t);
    free(path);

    path = out_file(f, "stress.csv");
    t = csv_read(path);
    cp = csv_col(&t, "pressure");
    int cc = csv_col(&t, "component"), pm = csv_col(&t, "p_ab_mean"), ps = csv_col(&t, "p_ab_std");
    assert_int_equal(t.rows, 1 + 2 * 6);
    const char *comp[] = {"xx", "yy", "zz", "xy", "xz", "yz"};
    for (size_t r = 1; r < t.rows; r++) {
        int k = 0;
        while (k < 6 && strcmp(comp[k], t.cell[r][cc]) != 0)
            k++;
        assert_true(k < 6);
        double mean, sd;
        seed_stats(f, atof(t.cell[r][cp]), "pressure_tensor", k, &mean, &sd);
        assert_float_equal(atof(t.cell[r][pm]), mean, 1e-9 * fabs(mean));
        assert_float_equal(atof(t.cell[r][ps]), sd, 1e-9 * sd);
    }
    csv_free(&t);
    free(path);
}

/* fake_solve draws phi(N_cycle) = 0.63 - 0.03 exp(-(N / 4)^0.8) plus noise
 * of width 0.0004: the report's KWW fit finds alpha and beta within three
 * of its standard errors, and the curve is drawn. */
static void test_report_kww_fit_recovers_the_law_of_the_cycles(void **state)
{
    fixture *f = *state;
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_KWW=0.60,0.63,4,0.8,0.0004", NULL};
    run_campaign(f, "cycles",
                 "{\"name\": \"cycles\", \"n_particles\": 50, \"seeds\": 6, \"friction\": [0.2],"
                 " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                 " \"protocols\": [{\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [1e-2, 1e-3],"
                 " \"cycles\": [30]}]}", env);
    char *out = report(f, "cycles");
    free(out);
    char *path = out_file(f, "fit_kww.csv");
    csv_table t = csv_read(path);
    assert_int_equal(t.rows, 3);
    const char *param[] = {"phi_inf", "phi_0", "alpha", "beta"};
    const double truth[] = {0.63, 0.60, 4.0, 0.8};
    for (size_t r = 1; r < t.rows; r++) {
        assert_string_equal(t.cell[r][csv_col(&t, "status")], "fitted");
        assert_string_equal(t.cell[r][csv_col(&t, "cycles_fitted")], "30");
        for (int k = 0; k < 4; k++) {
            char *err = sched_fmt("%s_err", param[k]);
            double v = atof(t.cell[r][csv_col(&t, param[k])]), e = atof(t.cell[r][csv_col(&t, err)]);
            print_message("row %zu: %s = %g +- %g (truth %g)\n", r, param[k], v, e, truth[k]);
            assert_true(e > 0);
            assert_true(fabs(v - truth[k]) < 3 * e);
            free(err);
        }
    }
    csv_free(&t);
    free(path);
    if (gp_plot_available()) {
        assert_figure(f, "phi_cycles_kww");
        assert_figure(f, "phi_cycles_log");
        assert_figure(f, "kww_alpha_pressure");
        assert_figure(f, "kww_beta_pressure");
        char *svg = out_file(f, "phi_cycles_kww.svg");
        assert_true(sched_count_in_file(svg, "KWW fits") >= 1); /* the curve's legend entry */
        free(svg);
    } else {
        fprintf(stderr, "SKIPPED image checks of %s: gnuplot is not on PATH\n", __func__);
    }
}

/* Three cycles (fewer points than the four parameters need) and a constant
 * phi: neither is fitted, and the CSVs say so with no numbers. */
static void test_report_degenerate_cycles_not_fitted(void **state)
{
    fixture *f = *state;
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_KWW=0.61,0.61,4,0.8,0", NULL};
    run_campaign(f, "flat",
                 "{\"name\": \"flat\", \"n_particles\": 50, \"seeds\": 3, \"friction\": [0.2],"
                 " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                 " \"protocols\": [{\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [1e-2],"
                 " \"cycles\": [3, 8]}]}", env);
    char *out = report(f, "flat");
    assert_non_null(strstr(out, "no KWW fit converged"));
    free(out);
    const char *tables[] = {"fit_kww.csv", "fit_log.csv"};
    for (int i = 0; i < 2; i++) {
        char *path = out_file(f, tables[i]);
        csv_table t = csv_read(path);
        assert_int_equal(t.rows, 3);
        int status = csv_col(&t, "status"), detail = csv_col(&t, "detail"), resid = csv_col(&t, "residual_std");
        for (size_t r = 1; r < t.rows; r++) {
            assert_string_equal(t.cell[r][status], "not fitted");
            for (int c = status + 1; c <= resid; c++) /* parameters, errors, residual: no numbers */
                assert_string_equal(t.cell[r][c], "");
        }
        assert_non_null(strstr(t.cell[1][detail], "distinct N"));
        assert_non_null(strstr(t.cell[2][detail], "constant"));
        csv_free(&t);
        free(path);
    }
    char *path = out_file(f, "phi_cycles_kww.csv");
    csv_table t = csv_read(path);
    assert_int_equal(t.rows, 1 + 3 + 8);
    for (size_t r = 1; r < t.rows; r++) {
        assert_string_equal(t.cell[r][csv_col(&t, "kww_status")], "not fitted");
        assert_string_equal(t.cell[r][csv_col(&t, "kww_phi")], "");
    }
    csv_free(&t);
    free(path);
    char *alpha = out_file(f, "kww_alpha_pressure.png");
    assert_false(sched_exists(alpha));
    free(alpha);
}

/* Method V (the real solver's shape: "step k", pressure_applied null after
 * step 0) is drawn on the pressure path with IV, and kept off phi(P_a). */
static void test_report_method_v_path(void **state)
{
    fixture *f = *state;
    run_campaign(f, "volume",
                 "{\"name\": \"volume\", \"n_particles\": 50, \"seeds\": 3, \"friction\": [0.2],"
                 " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                 " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]},"
                 " {\"method\": \"IV\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"steps\": [2]},"
                 " {\"method\": \"V\", \"p_initial\": [1e-1], \"dphi\": [0.01]}]}", quick);
    free(report(f, "volume"));
    char *path = out_file(f, "path_pressure.csv");
    csv_table t = csv_read(path);
    int m = csv_col(&t, "method"), st = csv_col(&t, "state");
    int v = 0, iv = 0;
    for (size_t r = 1; r < t.rows; r++) {
        v += strcmp(t.cell[r][m], "V") == 0;
        iv += strcmp(t.cell[r][m], "IV") == 0;
        assert_string_not_equal(t.cell[r][m], "I");
    }
    assert_int_equal(v, 4);  /* step 0 .. 3 */
    assert_int_equal(iv, 3); /* step 0 .. 2 */
    assert_string_equal(t.cell[1][st], "step 0");
    csv_free(&t);
    free(path);
    path = out_file(f, "phi_pressure.csv");
    t = csv_read(path);
    for (size_t r = 1; r < t.rows; r++)
        assert_string_not_equal(t.cell[r][csv_col(&t, "method")], "V");
    csv_free(&t);
    free(path);
    if (gp_plot_available())
        assert_figure(f, "path_pressure");
}

/* One line on stderr, exit 2, nothing written. */
static void test_report_bad_arguments_exit_2(void **state)
{
    fixture *f = *state;
    char *out = NULL;
    assert_int_equal(sched_gp(f->db, NULL, &out, "submit", "campaigns/demo.json", NULL), 0);
    free(out);
    const char *cases[][5] = {
        {"report", NULL},                                  /* no -o */
        {"report", "--bogus", "-o", "x", NULL},            /* unknown option */
        {"report", "-o", "x", "extra", NULL},              /* stray argument */
        {"report", "--campaign", "nosuch", "-o", "x"},     /* unknown campaign */
        {"report", "-o", NULL},                            /* -o without its value */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int rc = sched_gp(f->db, NULL, &out, cases[i][0], cases[i][1], cases[i][2], cases[i][3], cases[i][4], NULL);
        if (rc != 2)
            fail_msg("case %zu: exit %d (want 2): %s", i, rc, out);
        assert_true(strncmp(out, "granpack report: ", 17) == 0);
        assert_non_null(strchr(out, '\n'));
        assert_string_equal(strchr(out, '\n'), "\n"); /* exactly one line */
        free(out);
    }
    assert_false(sched_exists("x"));
    assert_int_equal(sched_gp(f->db, NULL, &out, "report", "--help", NULL), 0);
    assert_non_null(strstr(out, "usage: granpack report"));
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_report_demo_writes_png_svg_and_csv, setup, teardown),
        cmocka_unit_test_setup_teardown(test_report_csv_numbers_equal_export, setup, teardown),
        cmocka_unit_test_setup_teardown(test_report_histograms_and_tensors_are_seed_means, setup, teardown),
        cmocka_unit_test_setup_teardown(test_report_kww_fit_recovers_the_law_of_the_cycles, setup, teardown),
        cmocka_unit_test_setup_teardown(test_report_degenerate_cycles_not_fitted, setup, teardown),
        cmocka_unit_test_setup_teardown(test_report_method_v_path, setup, teardown),
        cmocka_unit_test_setup_teardown(test_report_bad_arguments_exit_2, setup, teardown),
    };
    return cmocka_run_group_tests_name("sched_report", tests, NULL, NULL);
}
