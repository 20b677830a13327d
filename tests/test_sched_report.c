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
#include "test_main.h"
#include "require.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <math.h>

#include "report/plot.h"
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

/* Submits and runs campaigns/demo.json, quick, as campaign "demo". */
static void run_demo(const fixture *f)
{
    char *demo = sched_read("campaigns/demo.json", NULL);
    assert_non_null(demo);
    run_campaign(f, "demo", demo, quick);
    free(demo);
}

static char *report(const fixture *f, const char *campaign)
{
    char *out = NULL;
    int rc = sched_gp(f->db, NULL, &out, "report", "--campaign", campaign, "-o", f->out, NULL);
    if (rc != 0)
        fail_msg("report exit %d: %s", rc, out);
    return out;
}

static char *out_file(const fixture *f, const char *name)
{
    return sched_fmt("%s/%s", f->out, name);
}


/* The report with every gnuplot script kept beside its figure (NAME.gp). */
static char *report_scripts(const fixture *f, const char *campaign, const char *style)
{
    const char *env[] = {"GRANPACK_PLOT_SCRIPTS=1", NULL};
    char *out = NULL;
    int rc = style ? sched_gp(f->db, env, &out, "report", "--campaign", campaign, "--style", style, "-o", f->out, NULL)
                   : sched_gp(f->db, env, &out, "report", "--campaign", campaign, "-o", f->out, NULL);
    if (rc != 0)
        fail_msg("report exit %d: %s", rc, out);
    return out;
}

/* NAME.gp's commands for the PNG (the script repeats them per terminal). */
static char *script(const fixture *f, const char *name)
{
    char *path = sched_fmt("%s/%s.gp", f->out, name), *t = sched_read(path, NULL);
    if (!t)
        fail_msg("missing %s", path);
    char *end = strstr(t, "\nunset output\n");
    assert_non_null(end);
    end[1] = '\0';
    free(path);
    return t;
}

/* The line of text starting with `head`, as a new string ("" when none). */
static char *line_of(const char *text, const char *head)
{
    for (const char *p = text; p && *p; p = strchr(p, '\n') ? strchr(p, '\n') + 1 : NULL)
        if (strncmp(p, head, strlen(head)) == 0)
            return strndup(p, strcspn(p, "\n"));
    return strdup("");
}

static int count(const char *text, const char *needle)
{
    int n = 0;
    for (const char *p = text; (p = strstr(p, needle)); p += strlen(needle))
        n++;
    return n;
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

/* The rows of the report's CSV `name` whose column `col` is `value`. */
static int rows_with(const fixture *f, const char *name, const char *col, const char *value)
{
    char *path = out_file(f, name);
    csv_table t = csv_read(path);
    int c = csv_col(&t, col), n = 0;
    assert_true(c >= 0);
    for (size_t r = 1; r < t.rows; r++)
        n += strcmp(t.cell[r][c], value) == 0;
    csv_free(&t);
    free(path);
    return n;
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
                                       "initial_kinetic_energy", "n_particles", "state", NULL};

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
    run_demo(f);
    char *out = report(f, "demo");
    const char *figs[] = {"phi_pressure", "z_pressure", "phi_fslide", "force_ratio", "stress"};
    for (size_t i = 0; i < sizeof figs / sizeof figs[0]; i++) {
        assert_figure(f, figs[i]);
        assert_non_null(strstr(out, figs[i])); /* and said so */
    }
    /* what the demo does not contain is said, not drawn, and only that:
     * no note of one P_a of a method III it does not have */
    assert_non_null(strstr(out, "no method III results"));
    assert_null(strstr(out, "one P_a of method III"));
    char *none = out_file(f, "phi_cycles_kww.png");
    assert_false(sched_exists(none));
    free(none);
    free(out);
}

/* coarse_series: phi(t), P(t), KE(t) of one seed (the lowest) per point,
 * the points in the tables' numeric order; its CSV has every sample. */
static void test_report_overlays_phi_t_of_one_seed_per_point(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_demo(f);
    char *out = report(f, "demo");
    assert_figure(f, "coarse_series");
    assert_non_null(strstr(out, "coarse_series"));
    char *path = out_file(f, "coarse_series.csv"), *csv = sched_read(path, NULL);
    assert_non_null(csv);
    long long lowest = sched_sql_int(f->db, "SELECT min(seed) FROM jobs");
    int rows = 0;
    char want_seed[32];
    snprintf(want_seed, sizeof want_seed, ",final,0,6,%lld,", lowest);
    const char *first_p = NULL, *second_p = NULL;
    for (char *line = strchr(csv, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
        rows++;
        assert_non_null(strstr(line, want_seed));
        if (!first_p)
            first_p = strstr(line, "P_a = ");
        else if (!second_p && strstr(line, "P_a = ") && strncmp(strstr(line, "P_a = "), first_p, 10) != 0)
            second_p = strstr(line, "P_a = ");
    }
    assert_int_equal(rows, 2 * 21); /* two points, the fake solver's 21 samples each */
    assert_non_null(first_p);
    assert_non_null(second_p);
    assert_true(strtod(first_p + 6, NULL) < strtod(second_p + 6, NULL)); /* 0.001 before 0.01 */
    free(csv);
    free(out);
    /* A dropped point leaves the overlay and its CSV too. */
    sched_gp_says(f->db, 0, "dropped 1 point", "drop", "--campaign", "demo", "--where", "pressure=1e-3", NULL);
    out = report(f, "demo");
    csv = sched_read(path, NULL);
    assert_non_null(csv);
    rows = 0;
    for (char *line = strchr(csv, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
        rows++;
        assert_null(strstr(line, "P_a = 0.001"));
    }
    assert_int_equal(rows, 21);
    free(csv);
    free(path);
    free(out);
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
    run_demo(f);
    free(report(f, "demo"));
    size_t cols = 0, n = compare_with_export(f, "demo", &cols);
    print_message("demo: %zu values in %zu export columns equal\n", n, cols);
    /* phi, z, f_slide: mean and std of two points in three figures at least */
    assert_true(n >= 2 * 2 * 3);
    assert_true(cols >= 6);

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
    run_demo(f);
    free(report(f, "demo"));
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
        for (size_t a = 0; a < t.cols; a++) /* unique names (fit_log.csv had two "dphi") */
            for (size_t b = a + 1; b < t.cols; b++)
                if (strcmp(t.cell[0][a], t.cell[0][b]) == 0)
                    fail_msg("%s: column %s twice", tables[i], t.cell[0][a]);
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


/* Issue 16's glitches of the phi(P_a) figure: the title names only what
 * every series shares (no P_a,0 for method I's sake, no campaign name), in
 * the axes' glyphs (enhanced text: P_{a,0}, f_{drag}); the legend names what
 * differs; unjoined points have a key of a symbol, not of an error-bar line. */
static void test_report_titles_legends_and_keys(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_campaign(f, "s2",
                 "{\"name\": \"s2\", \"n_particles\": 50, \"seeds\": 2, \"friction\": [0.2],"
                 " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                 " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, 1e-3]},"
                 " {\"method\": \"II\", \"p_initial\": [1e-1], \"pressure\": [1e-3]}]}", quick);
    free(report_scripts(f, "s2", NULL));
    char *gp = script(f, "phi_pressure"), *title = line_of(gp, "set title");
    print_message("%s\n", title);
    assert_non_null(strstr(title, "f_{drag} = 0"));
    assert_non_null(strstr(title, "P_{damp} = 2.25"));
    assert_null(strstr(title, "P_{a,0}")); /* method I has none */
    assert_null(strstr(title, "P_a,0"));
    assert_null(strstr(title, "s2"));      /* the campaign is the file's directory, not the figure's text */
    assert_null(strstr(gp, "noenhanced")); /* titles, labels, keys: all the same markup */
    assert_non_null(strstr(gp, "title 'method I' enhanced"));
    assert_non_null(strstr(gp, "title 'method II, P_{a,0} = 0.1' enhanced"));
    /* the points are not joined: each drawn without a key, whose entry is a symbol */
    assert_int_equal(count(gp, "with yerrorbars"), 2);
    assert_int_equal(count(gp, "with yerrorbars lt 1 notitle") + count(gp, "with yerrorbars lt 2 notitle"), 2);
    assert_int_equal(count(gp, "keyentry with points"), 2);
    assert_int_equal(count(gp, "keyentry with lines") + count(gp, "keyentry with linespoints"), 0);
    free(title);
    free(gp);
    /* the CSV's series names are plain text */
    assert_int_equal(rows_with(f, "phi_pressure.csv", "series", "method II, P_a,0 = 0.1"), 1);
    char *pdf = out_file(f, "phi_pressure.pdf"), *b = sched_read(pdf, NULL);
    assert_non_null(b);
    assert_memory_equal(b, "%PDF", 4);
    free(b);
    free(pdf);
}

/* The stress figure shows the deviation from the applied tensor (1e-5..1e-3
 * of P_a matter, not the diagonal's 1); f_slide's bars are the standard
 * error, cut at 0; the force ratio is a density, whose values do not depend
 * on the bin width. */
static void test_report_stress_deviation_fslide_sem_and_density(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_demo(f);
    free(report_scripts(f, "demo", NULL));

    char *path = out_file(f, "stress.csv");
    csv_table t = csv_read(path);
    int cc = csv_col(&t, "component"), pm = csv_col(&t, "p_ab_mean"), pa = csv_col(&t, "p_applied");
    int dm = csv_col(&t, "deviation_mean"), ps = csv_col(&t, "p_ab_std"), ds = csv_col(&t, "deviation_std");
    assert_true(cc >= 0 && pm >= 0 && pa >= 0 && dm >= 0 && ds >= 0);
    for (size_t r = 1; r < t.rows; r++) {
        const char *c = t.cell[r][cc];
        double want = atof(t.cell[r][pm]) / atof(t.cell[r][pa]) - (c[0] == c[1]);
        /* to the CSV's digits */
        assert_float_equal(atof(t.cell[r][dm]), want, 1e-12 + 3e-5 * fabs(want) + 3e-5 * atof(t.cell[r][pm]));
        double sd = atof(t.cell[r][ps]) / atof(t.cell[r][pa]);
        assert_float_equal(atof(t.cell[r][ds]), sd, 3e-5 * sd);
    }
    csv_free(&t);
    free(path);
    char *gp = script(f, "stress"), *yl = line_of(gp, "set ylabel");
    assert_non_null(strstr(yl, "δ_{ab} P_a"));
    free(yl);
    free(gp);

    path = out_file(f, "phi_fslide.csv");
    t = csv_read(path);
    int fm = csv_col(&t, "f_slide_mean"), fs = csv_col(&t, "f_slide_std"), se = csv_col(&t, "f_slide_sem");
    int lo = csv_col(&t, "f_slide_bar_lo"), hi = csv_col(&t, "f_slide_bar_hi"), n = csv_col(&t, "n");
    assert_true(fm >= 0 && fs >= 0 && se >= 0 && lo >= 0 && hi >= 0);
    assert_true(t.rows > 1);
    for (size_t r = 1; r < t.rows; r++) {
        double mean = atof(t.cell[r][fm]), sem = atof(t.cell[r][fs]) / sqrt(atof(t.cell[r][n]));
        assert_float_equal(atof(t.cell[r][se]), sem, 3e-5 * sem);
        assert_float_equal(atof(t.cell[r][hi]), mean + sem, 3e-5 * mean);
        assert_float_equal(atof(t.cell[r][lo]), fmax(0.0, mean - sem), 3e-5 * mean);
        assert_true(atof(t.cell[r][lo]) >= 0);
    }
    csv_free(&t);
    free(path);
    gp = script(f, "phi_fslide");
    assert_non_null(strstr(gp, "using 1:2:5:6:($2-$3):($2+$3) with xyerrorbars")); /* bar ends from the CSV's */
    free(gp);

    path = out_file(f, "force_ratio.csv");
    t = csv_read(path);
    int bl = csv_col(&t, "bin_lo"), bh = csv_col(&t, "bin_hi"), prm = csv_col(&t, "probability_mean");
    int dnm = csv_col(&t, "density_mean"), prs = csv_col(&t, "probability_std"), dns = csv_col(&t, "density_std");
    assert_true(bl >= 0 && bh >= 0 && prm >= 0 && dnm >= 0 && prs >= 0 && dns >= 0);
    for (size_t r = 1; r < t.rows; r++) {
        double w = atof(t.cell[r][bh]) - atof(t.cell[r][bl]);
        assert_float_equal(atof(t.cell[r][dnm]) * w, atof(t.cell[r][prm]), 3e-5 * atof(t.cell[r][prm]));
        assert_float_equal(atof(t.cell[r][dns]) * w, atof(t.cell[r][prs]), 3e-5 * atof(t.cell[r][prs]));
    }
    csv_free(&t);
    free(path);
    gp = script(f, "force_ratio");
    yl = line_of(gp, "set ylabel");
    assert_non_null(strstr(yl, "probability density"));
    assert_null(strstr(yl, "per bin"));
    free(yl);
    free(gp);
}

/* A method III campaign of three seeds whose phi(N_cycle) follows KWW. */
static void run_cycles(const fixture *f, const char *name, const char *pressures, int cycles)
{
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_KWW=0.60,0.63,4,0.8,0.0004", NULL};
    char *text = sched_fmt("{\"name\": \"%s\", \"n_particles\": 50, \"seeds\": 3, \"friction\": [0.2],"
                           " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                           " \"protocols\": [{\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [%s],"
                           " \"cycles\": [%d]}]}", name, pressures, cycles);
    run_campaign(f, name, text, env);
    free(text);
}

/* The fitted curves' key is in their own colours (no black line); the
 * logarithmic law's figure is on a log N axis, so it differs at sight from
 * the KWW one; alpha and beta against P_a need two P_a. */
static void test_report_fit_keys_log_axis_and_one_pressure(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_cycles(f, "one", "1e-2", 20);
    char *out = report_scripts(f, "one", NULL);
    assert_non_null(strstr(out, "one P_a of method III: no α(P_a), β(P_a) figures"));
    free(out);
    char *alpha = out_file(f, "kww_alpha_pressure.csv"), *beta = out_file(f, "kww_beta_pressure.csv");
    assert_false(sched_exists(alpha));
    assert_false(sched_exists(beta));
    free(alpha);
    free(beta);
    char *kww = script(f, "phi_cycles_kww"), *log = script(f, "phi_cycles_log");
    assert_non_null(strstr(kww, "set key title 'lines: KWW fits'"));
    assert_null(strstr(kww, "rgb 'black'"));
    assert_int_equal(count(kww, "keyentry with linespoints lt 1"), 1); /* symbol and line, the series' colour */
    assert_null(strstr(kww, "set logscale x"));                        /* N = 1..20: linear */
    assert_non_null(strstr(log, "set logscale x"));
    assert_null(strstr(log, "rgb 'black'"));
    free(kww);
    free(log);
}

/* Every -small campaign of campaigns/, run with the fake solver, gets its
 * paper figure with the paper's panels (the numbers here are the fake's; the
 * layouts are what is checked; a panel of another campaign's data is drawn
 * from it, as all are in one database): PNG, SVG, PDF and CSV, one multiplot panel
 * per panel drawn, the paper's panel letters, no campaign name on it; the
 * report of every campaign has a top-level index.  --style paper drops the
 * titles. */
static void test_report_paper_figures_of_the_small_campaigns(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    static const struct {
        const char *name;
        int panels, insets;
        const char *letters;
    } want[] = {
        /* Fig. 3 (b) is fig4-cycles-small's method III, Fig. 7's inset fig7-drag-no-overlap-small */
        {"fig2-stresses-small", 2, 0, "ab"},  {"fig3-methods-small", 3, 0, "abc"},
        {"fig4-cycles-small", 1, 0, ""},      {"fig5-initial-ke-small", 3, 1, "ab"},
        {"fig6-friction-small", 2, 1, ""},    {"fig7-drag-no-overlap-small", 1, 0, ""},
        {"fig7-drag-overlap-small", 2, 1, ""}, {"fig8-force-ratio-small", 3, 0, "abc"},
        {"figS2-methods-no-p0-small", 1, 0, ""}, {"figS3-methods-p0-small", 1, 0, ""},
        {"figS4-stress-modes-small", 2, 0, "ab"},
    };
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_KWW=0.60,0.63,4,0.8,0.002", NULL};
    char *out = NULL;
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        char *path = sched_fmt("campaigns/%s.json", want[i].name);
        assert_int_equal(sched_gp(f->db, env, &out, "submit", path, NULL), 0);
        free(out);
        free(path);
    }
    assert_int_equal(sched_gp(f->db, env, &out, "run", "-j", "2", NULL), 0);
    free(out);
    const char *keep[] = {"GRANPACK_PLOT_SCRIPTS=1", NULL};
    /* the paper figures only: the single plots of these campaigns are the other tests' */
    int rc = sched_gp(f->db, keep, &out, "report", "--paper-only", "-o", f->out, NULL);
    if (rc != 0)
        fail_msg("report: exit %d: %s", rc, out);
    free(out);
    char *top = out_file(f, "index.html");
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        const char *n = want[i].name;
        char *base = sched_fmt("%s/%s/%s_paper", f->out, n, n), *file = NULL;
        const char *ext[] = {"png", "svg", "pdf", "csv", "gp"};
        for (size_t k = 0; k < 5; k++) {
            file = sched_fmt("%s.%s", base, ext[k]);
            if (!sched_exists(file))
                fail_msg("missing %s", file);
            free(file);
        }
        file = sched_fmt("%s.gp", base);
        char *gp = sched_read(file, NULL), *end = strstr(gp, "\nunset output\n");
        end[1] = '\0';
        print_message("%s: %d panels\n", n, count(gp, "set origin"));
        assert_int_equal(count(gp, "set origin"), want[i].panels);
        assert_int_equal(count(gp, "set object 1 rectangle"), want[i].insets);
        for (const char *l = want[i].letters; *l; l++) {
            char *label = sched_fmt("set label 1 '(%c)'", *l);
            assert_int_equal(count(gp, label), 1);
            free(label);
        }
        assert_int_equal(count(gp, "set label 1 '("), (int)strlen(want[i].letters));
        char *title = line_of(gp, "set multiplot");
        assert_non_null(strstr(title, "Fig. "));
        assert_null(strstr(title, n)); /* the campaign names the file, not the figure */
        free(title);
        /* each file of the campaign's page is there */
        char *page = sched_fmt("%s/%s/index.html", f->out, n);
        assert_true(sched_count_in_file(page, "_paper.png\"") == 1);
        assert_true(sched_count_in_file(top, n) >= 1);
        free(page);
        free(gp);
        free(file);
        free(base);
    }
    free(top);
    /* the CSV of Fig. 8 (c): phi(f_slide) of both methods, bars of the standard error cut at 0 */
    char *csvp = sched_fmt("%s/fig8-force-ratio-small/fig8-force-ratio-small_paper.csv", f->out);
    csv_table t = csv_read(csvp);
    int c_panel = csv_col(&t, "panel"), c_lo = csv_col(&t, "x_bar_lo");
    size_t rows3 = 0;
    for (size_t r = 1; r < t.rows; r++)
        if (strcmp(t.cell[r][c_panel], "3") == 0) {
            rows3++;
            assert_true(atof(t.cell[r][c_lo]) >= 0);
        }
    assert_int_equal(rows3, 4); /* two methods x two pressures */
    csv_free(&t);
    free(csvp);

    sched_rm_rf(f->out);
    rc = sched_gp(f->db, keep, &out, "report", "--campaign", "fig5-initial-ke-small", "--style", "paper", "-o",
                  f->out, NULL);
    assert_int_equal(rc, 0);
    free(out);
    char *z = out_file(f, "z_pressure.png"); /* without --paper-only: the single plots too */
    assert_true(sched_exists(z));
    free(z);
    char *gp = script(f, "fig5-initial-ke-small_paper"), *single = script(f, "phi_pressure");
    assert_null(strstr(gp, "multiplot title"));
    assert_null(strstr(single, "set title ("));
    assert_null(strstr(single, "set title '"));
    assert_non_null(strstr(single, "unset title"));
    free(gp);
    free(single);
    sched_gp_says(f->db, 2, "--style poster: expected paper or report", "report", "--style", "poster", "-o",
                  f->out, NULL);
}

/* Fig. 4 of two P_a: the KWW parameters as an inset, beta on its right axis. */
static void test_report_paper_fig4_inset(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_cycles(f, "fig4-two", "1e-2, 1e-3", 15);
    free(report_scripts(f, "fig4-two", NULL));
    char *gp = script(f, "fig4-two_paper");
    assert_int_equal(count(gp, "set origin"), 2);
    assert_int_equal(count(gp, "set object 1 rectangle"), 1);
    assert_non_null(strstr(gp, "set y2label 'KWW β'"));
    assert_int_equal(count(gp, "axes x1y2"), 1);                /* beta, on the right */
    assert_int_equal(count(gp, "with lines lt 1"), 1);          /* each P_a's KWW curve */
    assert_int_equal(count(gp, "with lines lt 2"), 1);
    free(gp);
    assert_int_equal(rows_with(f, "fig4-two_paper.csv", "series", "α (left axis)"), 2);
}

/* Fig. 2 from time series: campaigns cannot ask for them yet, so the results
 * here are the real solver's, run directly with output.time_series (three
 * 60-sphere packings, one per stress mode, a fraction of a second), stored in
 * place of the fake solver's.  The figure draws each mode's six components
 * over time (a: diagonal, b: off-diagonal) and (c) the first mode's kinetic
 * energy, pressure and phi, every row of the files; ortho's is written every
 * 0.02 tau, more rows than the report keeps, and is thinned to every 2^k-th
 * row over its whole span, not cut. */
static void test_report_paper_fig2_from_time_series(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    static const char *const modes[] = {"tri", "tri-couple", "ortho"};
    run_campaign(f, "fig2-ts",
                 "{\"name\": \"fig2-ts\", \"n_particles\": 60, \"seeds\": 1, \"friction\": [0.2],"
                 " \"initial_kinetic_energy\": [0.0],"
                 " \"barostat\": {\"pdamp\": [2.0], \"drag\": [0.1], \"stress\": [\"tri\", \"tri-couple\", \"ortho\"]},"
                 " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}]}", quick);
    size_t rows[3];
    for (int m = 0; m < 3; m++) {
        char *job = sched_fmt("%s/job-%s.json", f->dir, modes[m]), *res = sched_fmt("%s/res-%s.json", f->dir, modes[m]);
        char *ts = sched_fmt("%s/ts-%s.txt", f->dir, modes[m]);
        sched_write(job, sched_fmt("{\"barostat\": {\"drag\": 0.1, \"pdamp\": 2.0, \"stress\": \"%s\"}, \"friction\": 0.2,"
                                   " \"initial\": {\"kinetic_energy\": 0}, \"n_particles\": 60,"
                                   " \"protocol\": {\"method\": \"I\", \"pressure\": 0.01}, \"seed\": 1,"
                                   " \"output\": {\"time_series\": \"%s\", \"time_series_interval\": %s}}",
                                   modes[m], ts, m == 2 ? "0.02" : "2"));
        char *argv[] = {GP_BUILD_DIR "/granpack-solve", job, "-o", res, NULL}, *out = NULL;
        int rc = sched_run(argv, NULL, &out);
        if (rc != 0)
            fail_msg("granpack-solve %s: exit %d: %s", modes[m], rc, out);
        free(out);
        rows[m] = (size_t)sched_count_in_file(ts, "\"final\"");
        assert_true(rows[m] > 10);
        /* (readfile() is the sqlite3 shell's, not the library's: the text is bound) */
        sqlite3 *db;
        sqlite3_stmt *q;
        assert_int_equal(sqlite3_open(f->db, &db), SQLITE_OK);
        assert_int_equal(sqlite3_prepare_v2(db, "UPDATE jobs SET result = ?1"
                                                " WHERE json_extract(job, '$.barostat.stress') = ?2", -1, &q, NULL),
                         SQLITE_OK);
        char *text = sched_read(res, NULL);
        assert_non_null(text);
        sqlite3_bind_text(q, 1, text, -1, SQLITE_TRANSIENT);
        free(text);
        sqlite3_bind_text(q, 2, modes[m], -1, SQLITE_STATIC);
        assert_int_equal(sqlite3_step(q), SQLITE_DONE);
        assert_int_equal(sqlite3_changes(db), 1);
        sqlite3_finalize(q);
        sqlite3_close(db);
        sched_reseal(f->db);
        free(job);
        free(res);
        free(ts);
    }
    char *out = report_scripts(f, "fig2-ts", NULL);
    assert_non_null(strstr(out, "fig2-ts_paper"));
    assert_null(strstr(out, "time series: the results carry none"));
    free(out);
    char *gp = script(f, "fig2-ts_paper");
    assert_int_equal(count(gp, "set origin"), 3);
    assert_non_null(strstr(gp, "set y2label 'φ'"));
    assert_int_equal(count(gp, "keyentry with lines"), 3 + 3 + 3); /* modes in (a), (b); KE, P, phi in (c) */
    free(gp);
    char *path = out_file(f, "fig2-ts_paper.csv");
    csv_table t = csv_read(path);
    size_t got[3] = {0}, c_rows = 0;
    double last = 0;
    for (size_t r = 1; r < t.rows; r++) {
        const char *s = t.cell[r][csv_col(&t, "series")];
        for (int m = 0; m < 3; m++)
            got[m] += strcmp(s, modes[m]) == 0; /* each mode's P_xx (and P_xy) carries its name */
        if (strcmp(s, "ortho") == 0)
            last = fmax(last, atof(t.cell[r][csv_col(&t, "x")]));
        c_rows += strcmp(t.cell[r][csv_col(&t, "panel")], "3") == 0;
    }
    assert_true(rows[2] > 4000); /* the report keeps 4000 */
    size_t stride = 1;
    while ((rows[2] + stride - 1) / stride > 4000)
        stride *= 2;
    print_message("ortho: %zu rows, every %zu-th drawn, to t = %g\n", rows[2], stride, last);
    assert_int_equal(got[0], 2 * rows[0]);
    assert_int_equal(got[1], 2 * rows[1]);
    assert_int_equal(got[2], 2 * ((rows[2] + stride - 1) / stride));
    assert_true(last > 0.02 * (double)(rows[2] - stride) * 0.99); /* to the end of the run */
    assert_int_equal(c_rows, 3 * rows[0]);
    csv_free(&t);
    free(path);
}

/* One line on stderr, exit 2, nothing written. */
/* ---- a finite-size study: every table names N --------------------------------- */

/* Method I over N = 100, 20, 40 (listed out of order: a sort as strings,
 * 100 < 20 < 40, shows) and two pressures, three seeds. */
static void run_sizes(const fixture *f)
{
    run_campaign(f, "sizes",
                 "{\"name\": \"sizes\", \"n_particles\": [100, 20, 40], \"seeds\": 3, \"friction\": [0.2],"
                 " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                 " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, 1e-3]}]}", quick);
}

/* The cells of the rows of the first table after `anchor` in page, header
 * row first: cells[row][col] (the text of <th>/<td>, tags inside kept). */
typedef struct {
    size_t rows, cols[64];
    char *cell[64][64];
} html_table;

static html_table html_table_after(const char *page, const char *anchor)
{
    html_table t = {0};
    const char *p = strstr(page, anchor), *end;
    if (!p)
        fail_msg("no %s on the page", anchor);
    p = strstr(p, "<table>");
    assert_non_null(p);
    end = strstr(p, "</table>");
    for (const char *row = strstr(p, "<tr>"); row && row < end && t.rows < 64; row = strstr(row + 4, "<tr>")) {
        const char *row_end = strstr(row, "</tr>");
        size_t c = 0;
        for (const char *cell = row; c < 64 && (cell = strpbrk(cell + 1, "<")) && cell < row_end;) {
            if (strncmp(cell, "<td", 3) != 0 && strncmp(cell, "<th", 3) != 0)
                continue;
            const char *text = strchr(cell, '>') + 1, *close = strstr(text, cell[2] == 'd' ? "</td>" : "</th>");
            t.cell[t.rows][c++] = strndup(text, (size_t)(close - text));
            cell = close;
        }
        t.cols[t.rows++] = c;
    }
    return t;
}

static int html_col(const html_table *t, const char *head)
{
    for (size_t c = 0; c < t->cols[0]; c++)
        if (strcmp(t->cell[0][c], head) == 0)
            return (int)c;
    return -1;
}

/* Issue 30: the page's results tables (means, seeds done) have an N column
 * with each row's own value, rows in numeric order of the axes (pressure,
 * then N); `table` has N too, and export's rows come in the same order. */
static void test_report_tables_name_n_particles(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_sizes(f);
    free(report(f, "sizes"));
    char *path = out_file(f, "index.html"), *page = sched_read(path, NULL);
    assert_non_null(page);
    static const double want_p[] = {1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2};
    static const int want_n[] = {20, 40, 100, 20, 40, 100};
    const char *anchors[] = {"id=\"means\"", "id=\"seeds\""};
    for (size_t k = 0; k < 2; k++) {
        html_table t = html_table_after(page, anchors[k]);
        int cn = html_col(&t, "N<br><code>n_particles</code>"), cp = html_col(&t, "pressure");
        if (cn < 0 || cp < 0)
            fail_msg("%s: no N or pressure column", anchors[k]);
        assert_int_equal(t.rows, 1 + 6);
        for (size_t r = 1; r < t.rows; r++) {
            assert_int_equal(atoi(t.cell[r][cn]), want_n[r - 1]);
            assert_float_equal(atof(t.cell[r][cp]), want_p[r - 1], 1e-12);
        }
        if (k == 0) /* mean, SD and SE named */
            assert_true(html_col(&t, "φ mean") >= 0 && html_col(&t, "φ SD") >= 0 && html_col(&t, "φ SE") >= 0);
        for (size_t r = 0; r < t.rows; r++)
            for (size_t c = 0; c < t.cols[r]; c++)
                free(t.cell[r][c]);
    }
    free(page);
    free(path);

    char *out = NULL;
    assert_int_equal(sched_gp(f->db, NULL, &out, "table", "--campaign", "sizes", NULL), 0);
    char *head = strstr(out, "      N  state"), *row = head ? strchr(head, '\n') : NULL;
    if (!head)
        fail_msg("table has no N column: %s", out);
    assert_non_null(strstr(head, "phi mean ± SD"));
    assert_non_null(strstr(head, "phi SE"));
    for (size_t r = 0; r < 6; r++, row = strchr(row + 1, '\n')) {
        char want[16];
        snprintf(want, sizeof want, " %6d  final", want_n[r]);
        if (strncmp(strstr(row, "  final") - 7, want, strlen(want)) != 0)
            fail_msg("table row %zu: %.120s, want N %d", r, row + 1, want_n[r]);
    }
    free(out);

    char *exp_path = sched_fmt("%s/export.csv", f->dir);
    assert_int_equal(sched_gp(f->db, NULL, NULL, "export", "--campaign", "sizes", "-o", exp_path, NULL), 0);
    csv_table ex = csv_read(exp_path);
    int cn = csv_col(&ex, "n_particles");
    assert_true(cn >= 0 && csv_col(&ex, "phi_sem") >= 0);
    assert_int_equal(ex.rows, 1 + 6);
    for (size_t r = 1; r < ex.rows; r++)
        assert_int_equal(atoi(ex.cell[r][cn]), want_n[r - 1]);
    csv_free(&ex);
    free(exp_path);
}

/* The figure's standard error is SD/sqrt(n) of the per-job values: from
 * export --per-job, recomputed here for each (N, P_a) of phi_pressure.csv. */
static void test_report_figure_csv_carries_the_standard_error(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_sizes(f);
    free(report(f, "sizes"));
    char *jobs_path = sched_fmt("%s/jobs.csv", f->dir);
    assert_int_equal(sched_gp(f->db, NULL, NULL, "export", "--campaign", "sizes", "--per-job", "-o", jobs_path,
                              NULL), 0);
    csv_table jobs = csv_read(jobs_path);
    char *path = out_file(f, "phi_pressure.csv");
    csv_table fig = csv_read(path);
    int fn = csv_col(&fig, "n_particles"), fp = csv_col(&fig, "pressure"), fse = csv_col(&fig, "phi_sem");
    int fsd = csv_col(&fig, "phi_std"), fm = csv_col(&fig, "phi_mean");
    int jn = csv_col(&jobs, "n_particles"), jp = csv_col(&jobs, "pressure"), jphi = csv_col(&jobs, "phi");
    assert_true(fn >= 0 && fp >= 0 && fse >= 0 && fsd >= 0 && fm >= 0 && jn >= 0 && jp >= 0 && jphi >= 0);
    assert_int_equal(fig.rows, 1 + 6);
    for (size_t r = 1; r < fig.rows; r++) {
        double v[16], sum = 0, ss = 0;
        size_t n = 0;
        for (size_t j = 1; j < jobs.rows && n < 16; j++)
            if (strcmp(jobs.cell[j][jn], fig.cell[r][fn]) == 0 && strcmp(jobs.cell[j][jp], fig.cell[r][fp]) == 0)
                sum += v[n++] = atof(jobs.cell[j][jphi]);
        assert_int_equal(n, 3);
        double mean = sum / (double)n;
        for (size_t i = 0; i < n; i++)
            ss += (v[i] - mean) * (v[i] - mean);
        double sd = sqrt(ss / (double)(n - 1)), se = sd / sqrt((double)n);
        assert_float_equal(atof(fig.cell[r][fm]), mean, 1e-9);
        assert_float_equal(atof(fig.cell[r][fsd]), sd, 1e-9 * sd + 1e-15);
        assert_float_equal(atof(fig.cell[r][fse]), se, 1e-9 * se + 1e-15);
        assert_true(se < sd); /* not the SD under another name */
    }
    csv_free(&fig);
    csv_free(&jobs);
    free(path);
    free(jobs_path);
}

/* The blocks of a kept NAME.gp.dat (GRANPACK_PLOT_SCRIPTS): x, y, yerr of
 * each row of block b (series b), n rows at most; returns the rows. */
static size_t plot_block(const char *path, size_t b, double (*xyz)[3], size_t n)
{
    char *t = sched_read(path, NULL);
    if (!t)
        fail_msg("missing %s", path);
    size_t block = 0, m = 0;
    for (char *line = t, *next; line && *line; line = next) {
        next = strchr(line, '\n');
        if (next)
            *next++ = '\0';
        if (!*line) { /* two blank lines end a block */
            if (next && *next == '\n')
                block++, next++;
            continue;
        }
        if (block == b && m < n && sscanf(line, "%lf %lf %lf", &xyz[m][0], &xyz[m][1], &xyz[m][2]) == 3)
            m++;
    }
    free(t);
    return m;
}

/* Without --x, an axis with three or more values (N: 20, 40, 100) gets a
 * phi and a Z figure against it; one with two (pressure, which has
 * phi_pressure anyway) gets none. */
static void test_report_draws_every_axis_of_three_values_by_default(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_sizes(f);
    free(report(f, "sizes"));
    assert_figure(f, "phi_vs_n_particles");
    assert_figure(f, "z_vs_n_particles");
    char *csv = out_file(f, "z_vs_n_particles.csv"), *text = sched_read(csv, NULL);
    assert_non_null(text);
    assert_non_null(strstr(text, "z_mean"));
    assert_non_null(strstr(text, "z_sem"));
    free(text);
    free(csv);
    char *none = sched_fmt("%s/phi_vs_pressure.png", f->out);
    assert_false(sched_exists(none));
    free(none);
}

/* --x N --series pressure draws phi against N, one joined series per P_a
 * in numeric order, spread sideways at the shared N, bars the standard
 * error (said in the title and the y label), or the SD with --error sd. */
static void test_report_versus_any_axis(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_sizes(f);
    const char *keep[] = {"GRANPACK_PLOT_SCRIPTS=1", NULL};
    static const char *const bars[] = {"se", "sd"};
    for (size_t k = 0; k < 2; k++) {
        char *out = NULL;
        int rc = sched_gp(f->db, keep, &out, "report", "--campaign", "sizes", "--x", "N", "--series", "pressure",
                          "--error", bars[k], "-o", f->out, NULL);
        if (rc != 0)
            fail_msg("report exit %d: %s", rc, out);
        free(out);
        assert_figure(f, "phi_vs_n_particles");
        char *path = out_file(f, "phi_vs_n_particles.csv");
        csv_table t = csv_read(path);
        int cs = csv_col(&t, "series"), cn = csv_col(&t, "n_particles"), cm = csv_col(&t, "phi_mean");
        int ce = csv_col(&t, k == 0 ? "phi_sem" : "phi_std");
        assert_true(cs >= 0 && cn >= 0 && cm >= 0 && ce >= 0);
        assert_int_equal(t.rows, 1 + 6);
        static const int want_n[] = {20, 40, 100};
        char *dat = out_file(f, "phi_vs_n_particles.gp.dat");
        for (size_t b = 0; b < 2; b++) {
            double xyz[8][3];
            assert_int_equal(plot_block(dat, b, xyz, 8), 3);
            for (size_t i = 0; i < 3; i++) {
                size_t r = 1 + 3 * b + i;
                assert_string_equal(t.cell[r][cs], b == 0 ? "P_a = 0.001" : "P_a = 0.01");
                assert_int_equal(atoi(t.cell[r][cn]), want_n[i]);
                /* left of N for the first series, right for the second, by less than the gap to the next N */
                double dx = xyz[i][0] - want_n[i];
                assert_true(b == 0 ? dx < 0 : dx > 0);
                assert_true(fabs(dx) < 0.5 * 20);
                assert_float_equal(xyz[i][1], atof(t.cell[r][cm]), 1e-9);
                assert_float_equal(xyz[i][2], atof(t.cell[r][ce]), 1e-9 * xyz[i][2]);
            }
        }
        char *gp = script(f, "phi_vs_n_particles"), *title = line_of(gp, "set title"), *yl = line_of(gp, "set ylabel");
        assert_int_equal(count(gp, "with yerrorlines"), 2);
        assert_non_null(strstr(title, k == 0 ? "standard error" : "SD over seeds"));
        assert_non_null(strstr(yl, k == 0 ? "±1 SE" : "±1 SD"));
        free(title);
        free(yl);
        free(gp);
        free(dat);
        csv_free(&t);
        free(path);
    }
    /* finite size: per P_a, the weighted line through (N^-1/2, phi_mean) with
     * weights 1/phi_sem^2, as the textbook sums give it, in finite_size.csv
     * and on the page */
    char *fig_path = out_file(f, "phi_vs_n_particles.csv"), *size_path = out_file(f, "finite_size.csv");
    csv_table fig = csv_read(fig_path), fs = csv_read(size_path);
    int cs = csv_col(&fig, "series"), cn = csv_col(&fig, "n_particles"), cm = csv_col(&fig, "phi_mean");
    int ce = csv_col(&fig, "phi_sem"), ss = csv_col(&fs, "series"), si = csv_col(&fs, "phi_inf");
    int se = csv_col(&fs, "phi_inf_err"), sc = csv_col(&fs, "chi2"), sd = csv_col(&fs, "dof"), sn = csv_col(&fs, "n_particles");
    assert_true(si >= 0 && se >= 0 && sc >= 0 && sd >= 0 && sn >= 0);
    assert_int_equal(fs.rows, 1 + 2);
    for (size_t r = 1; r < fs.rows; r++) {
        double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0, x[3], y[3], w[3];
        size_t m = 0;
        for (size_t i = 1; i < fig.rows && m < 3; i++)
            if (strcmp(fig.cell[i][cs], fs.cell[r][ss]) == 0) {
                x[m] = 1 / sqrt(atof(fig.cell[i][cn]));
                y[m] = atof(fig.cell[i][cm]);
                w[m] = 1 / pow(atof(fig.cell[i][ce]), 2);
                S += w[m], Sx += w[m] * x[m], Sy += w[m] * y[m], Sxx += w[m] * x[m] * x[m];
                Sxy += w[m] * x[m] * y[m];
                m++;
            }
        assert_int_equal(m, 3);
        double d = S * Sxx - Sx * Sx, a = (Sxx * Sy - Sx * Sxy) / d, b = (S * Sxy - Sx * Sy) / d, chi2 = 0;
        for (size_t i = 0; i < m; i++)
            chi2 += w[i] * pow(y[i] - a - b * x[i], 2);
        assert_float_equal(atof(fs.cell[r][si]), a, 1e-7);
        assert_float_equal(atof(fs.cell[r][se]), sqrt(Sxx / d), 1e-7 * sqrt(Sxx / d));
        assert_float_equal(atof(fs.cell[r][sc]), chi2, 1e-6 * chi2 + 1e-9);
        assert_int_equal(atoi(fs.cell[r][sd]), 1);
        assert_string_equal(fs.cell[r][sn], ""); /* a series has every N */
        assert_string_equal(fs.cell[r][csv_col(&fs, "status")], "fitted");
    }
    char *page_path = out_file(f, "index.html"), *page = sched_read(page_path, NULL);
    html_table ht = html_table_after(page, "id=\"finite-size\"");
    assert_int_equal(ht.rows, 1 + 2);
    int hv = html_col(&ht, "phi<sub>∞</sub>");
    assert_true(hv >= 0);
    assert_float_equal(atof(ht.cell[1][hv]), atof(fs.cell[1][si]), 1e-5);
    for (size_t r = 0; r < ht.rows; r++)
        for (size_t c = 0; c < ht.cols[r]; c++)
            free(ht.cell[r][c]);
    assert_figure(f, "phi_vs_n_inv_sqrt");
    free(page);
    free(page_path);
    csv_free(&fig);
    csv_free(&fs);
    free(fig_path);
    free(size_path);

    /* only numeric axes on x; --series and --y need --x */
    const char *bad[][4] = {{"--x", "method", NULL, NULL}, {"--x", "nosuch", NULL, NULL},
                            {"--series", "pressure", NULL, NULL}, {"--x", "N", "--y", "psi"},
                            {"--x", "N", "--error", "2sd"}, {"--x", "N", "--series", "N"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char *out = NULL;
        assert_int_equal(sched_gp(f->db, NULL, &out, "report", "-o", f->out, bad[i][0], bad[i][1], bad[i][2],
                                  bad[i][3], NULL), 2);
        free(out);
    }
}

/* Campaign "mt" submitted from mt-300.json with jamming.max_time 300 (a
 * fixed field), extended from mt-both.json with max_time [300, 5000] (a
 * raised limit: --extend only adds, so the file keeps the 300 jobs), and
 * run.  The 300 point was made by version 1, so its point JSON has no
 * max_time: only its job says 300. */
static void run_max_time(const fixture *f)
{
    static const char *const fake[] = {"FAKE_SOLVE_MS=10", NULL};
    const char *text = "{\"name\": \"mt\", \"n_particles\": 30, \"seeds\": 2, \"friction\": [0.2],"
                       " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                       " \"jamming\": {\"max_time\": %s},"
                       " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}]}";
    char *v1 = sched_fmt("%s/mt-300.json", f->dir), *v2 = sched_fmt("%s/mt-both.json", f->dir), *out = NULL;
    sched_write(v1, sched_fmt(text, "300"));
    sched_write(v2, sched_fmt(text, "[300, 5000]"));
    assert_int_equal(sched_gp(f->db, fake, &out, "submit", v1, NULL), 0);
    free(out);
    assert_int_equal(sched_gp(f->db, fake, &out, "submit", "--extend", v2, NULL), 0);
    assert_non_null(strstr(out, "2 new"));
    free(out);
    int rc = sched_gp(f->db, fake, &out, "run", "-j", "2", NULL);
    if (rc != 0)
        fail_msg("run: exit %d: %s", rc, out);
    free(out);
    free(v1);
    free(v2);
}

/* Issue 29: a fixed field changed by --extend (max_time 300, then 300 and
 * 5000) is a column of `table`, `export`, the page's tables and the
 * report's CSVs, each row with its own value; before, the 300 row showed
 * "-" (its point JSON has no max_time) and looked like no limit at all. */
static void test_extended_fixed_field_is_a_column_everywhere(void **state)
{
    fixture *f = *state;
    run_max_time(f);
    static const char *const want[] = {"300", "5000"};

    char *out = NULL;
    assert_int_equal(sched_gp(f->db, NULL, &out, "table", "--campaign", "mt", NULL), 0);
    char *head = strstr(out, "method "), *line = head;
    assert_non_null(head);
    /* the axis columns are single words: the k-th word of the header heads the k-th of a row */
    int k = -1, w = 0;
    for (const char *p = head; *p && *p != '\n'; w++) {
        p += strspn(p, " ");
        size_t len = strcspn(p, " \n");
        if (len == 8 && strncmp(p, "max_time", 8) == 0)
            k = w;
        p += len;
    }
    if (k < 0)
        fail_msg("table has no max_time column: %s", out);
    for (size_t r = 0; r < 2; r++) {
        line = strchr(line, '\n');
        assert_non_null(line);
        line++;
        const char *p = line;
        for (int i = 0; i < k; i++) {
            p += strspn(p, " ");
            p += strcspn(p, " \n");
        }
        p += strspn(p, " ");
        if (strncmp(p, want[r], strlen(want[r])) != 0 || p[strlen(want[r])] != ' ')
            fail_msg("table row %zu: %.100s, want max_time %s", r, line, want[r]);
    }
    free(out);

    char *exp_path = sched_fmt("%s/export.csv", f->dir);
    assert_int_equal(sched_gp(f->db, NULL, NULL, "export", "--campaign", "mt", "-o", exp_path, NULL), 0);
    csv_table ex = csv_read(exp_path);
    int c = csv_col(&ex, "jamming_max_time");
    assert_true(c >= 0);
    assert_int_equal(ex.rows, 1 + 2);
    for (size_t r = 1; r < ex.rows; r++)
        assert_string_equal(ex.cell[r][c], want[r - 1]);
    csv_free(&ex);
    free(exp_path);

    if (!gp_plot_available()) {
        fprintf(stderr, "SKIPPED the report part of %s: gnuplot is not on PATH\n", __func__);
        return;
    }
    free(report(f, "mt"));
    char *path = out_file(f, "index.html"), *page = sched_read(path, NULL);
    assert_non_null(page);
    const char *anchors[] = {"id=\"means\"", "id=\"seeds\""};
    for (size_t a = 0; a < 2; a++) {
        html_table t = html_table_after(page, anchors[a]);
        int cm = html_col(&t, "max_time<br><code>jamming_max_time</code>");
        if (cm < 0)
            fail_msg("%s: no max_time column", anchors[a]);
        assert_int_equal(t.rows, 1 + 2);
        for (size_t r = 1; r < t.rows; r++)
            assert_string_equal(t.cell[r][cm], want[r - 1]);
        for (size_t r = 0; r < t.rows; r++)
            for (size_t i = 0; i < t.cols[r]; i++)
                free(t.cell[r][i]);
    }
    free(page);
    free(path);
    path = out_file(f, "phi_pressure.csv");
    csv_table fig = csv_read(path);
    c = csv_col(&fig, "jamming_max_time");
    assert_true(c >= 0);
    assert_int_equal(fig.rows, 1 + 2);
    assert_true(strcmp(fig.cell[1][c], fig.cell[2][c]) != 0);
    for (size_t r = 1; r < fig.rows; r++)
        assert_true(strcmp(fig.cell[r][c], "300") == 0 || strcmp(fig.cell[r][c], "5000") == 0);
    csv_free(&fig);
    free(path);
}

/* The same scenario through the job commands: `jobs` labels the 300 jobs
 * "max-time 300" (and --json gives their jamming_max_time), and `drop
 * --where jamming_max_time=300` (docs/guide.md's own example of a fixed
 * setting raised with --extend) finds the old point; before, the label was
 * "-" and the drop matched no job (exit 2). */
static void test_extended_fixed_field_labels_and_selects_jobs(void **state)
{
    fixture *f = *state;
    run_max_time(f);
    char *out = NULL;
    assert_int_equal(sched_gp(f->db, NULL, &out, "jobs", "--campaign", "mt", NULL), 0);
    assert_int_equal(count(out, "max-time 300 "), 2);
    assert_int_equal(count(out, "max-time 5000 "), 2);
    free(out);
    assert_int_equal(sched_gp(f->db, NULL, &out, "jobs", "--campaign", "mt", "--json", NULL), 0);
    cJSON *list = cJSON_Parse(out);
    assert_int_equal(cJSON_GetArraySize(list), 4);
    int at300 = 0;
    const cJSON *j;
    cJSON_ArrayForEach(j, list) {
        const cJSON *v = cJSON_GetObjectItem(cJSON_GetObjectItem(j, "axes"), "jamming_max_time");
        assert_true(cJSON_IsNumber(v));
        at300 += v->valuedouble == 300;
    }
    assert_int_equal(at300, 2);
    cJSON_Delete(list);
    free(out);
    int rc = sched_gp(f->db, NULL, &out, "drop", "--campaign", "mt", "--where", "jamming_max_time=300", NULL);
    if (rc != 0)
        fail_msg("drop --where jamming_max_time=300: exit %d: %s", rc, out);
    free(out);
    char *exp_path = sched_fmt("%s/export.csv", f->dir);
    assert_int_equal(sched_gp(f->db, NULL, NULL, "export", "--campaign", "mt", "-o", exp_path, NULL), 0);
    csv_table ex = csv_read(exp_path);
    int c = csv_col(&ex, "jamming_max_time");
    assert_true(c >= 0);
    assert_int_equal(ex.rows, 1 + 1);
    assert_string_equal(ex.cell[1][c], "5000");
    csv_free(&ex);
    free(exp_path);
}

/* Issue 30: the page's campaign file is the newest version's: its number,
 * the file it was submitted from and its time.  Version 1's time is set to
 * 2001 here (and the campaigns row's, which kept it), so that a page that
 * showed the first submission's time with the newest name fails. */
static void test_report_names_the_newest_campaign_version(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_max_time(f);
    sched_sql_exec(f->db, "UPDATE campaign_versions SET submitted = 1e9 WHERE version = 1;"
                   " UPDATE campaigns SET submitted = 1e9");
    double newest = atof(sched_sql_text(f->db, "SELECT submitted FROM campaign_versions WHERE version = 2"));
    assert_true(newest > 1e9 + 86400);
    free(report(f, "mt"));
    char *path = out_file(f, "index.html"), *page = sched_read(path, NULL);
    assert_non_null(page);
    const char *sec = strstr(page, "id=\"campaign\"");
    assert_non_null(sec);
    char *want = sched_fmt("Version 2 (of 2), submitted from <code>%s/mt-both.json</code>, ", f->dir);
    if (!strstr(sec, want))
        fail_msg("the campaign section does not say \"%s\": %.300s", want, sec);
    char when[64];
    time_t t = (time_t)newest;
    struct tm tm;
    strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", gmtime_r(&t, &tm));
    assert_non_null(strstr(sec, when));
    assert_null(strstr(page, "2001-09-09"));
    assert_null(strstr(sec, "mt-300.json"));
    /* the text shown is the newest: max_time 300 and 5000 */
    assert_non_null(strstr(sec, "5000"));
    free(want);
    free(page);
    free(path);
}

/* The y range of a figure's kept script: its last "set yrange [lo:hi]"
 * (a histogram's script sets [0:*] first); 0 when it has none. */
static int script_yrange(const char *gp, double *lo, double *hi)
{
    const char *last = NULL;
    for (const char *p = gp; (p = strstr(p, "set yrange [")); p++)
        last = p;
    return last && sscanf(last, "set yrange [%lf:%lf]", lo, hi) == 2;
}

/* Issue 30: panels that compare share a scale.  A size sweep draws a
 * stress figure and a force-ratio figure per N; the figures of each family
 * have one y range, and it takes in every figure's data and bars (the
 * stress range no wider than the data plus the 4% margins).  Before, each
 * figure's range was its own data's (no yrange in the script). */
static void test_report_figures_of_one_family_share_their_y_range(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    run_sizes(f);
    free(report_scripts(f, "sizes", NULL));
    static const char *const family[] = {"stress", "force_ratio"};
    static const int sizes[] = {20, 40, 100};
    for (size_t k = 0; k < 2; k++) {
        double lo0 = 0, hi0 = 0, dmin = INFINITY, dmax = -INFINITY;
        for (size_t i = 0; i < 3; i++) {
            char *name = sched_fmt("%s_n-particles-%d", family[k], sizes[i]), *gp = script(f, name);
            double lo, hi;
            if (!script_yrange(gp, &lo, &hi))
                fail_msg("%s.gp sets no y range", name);
            if (i == 0) {
                lo0 = lo;
                hi0 = hi;
            } else if (lo != lo0 || hi != hi0) {
                fail_msg("%s.gp: y range [%g:%g], not the family's [%g:%g]", name, lo, hi, lo0, hi0);
            }
            char *csv = sched_fmt("%s/%s.csv", f->out, name);
            csv_table t = csv_read(csv);
            int cm = csv_col(&t, k == 0 ? "deviation_mean" : "density_mean");
            int cs = csv_col(&t, k == 0 ? "deviation_std" : "density_std");
            assert_true(cm >= 0 && cs >= 0 && t.rows > 1);
            for (size_t r = 1; r < t.rows; r++) {
                double m = atof(t.cell[r][cm]), sd = atof(t.cell[r][cs]);
                dmin = fmin(dmin, m - sd);
                dmax = fmax(dmax, m + sd);
            }
            csv_free(&t);
            free(csv);
            free(gp);
            free(name);
        }
        double tol = 1e-6 * (hi0 - lo0);
        assert_true(hi0 >= dmax - tol);
        if (k == 0) {
            assert_true(lo0 <= dmin + tol);
            assert_true(dmin - lo0 <= 0.05 * (hi0 - lo0) && hi0 - dmax <= 0.05 * (hi0 - lo0));
        } else {
            assert_true(lo0 == 0);
        }
    }
}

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
    sched_gp_says(f->db, 0, "usage: granpack report", "report", "--help", NULL);
}

GP_TEST_MAIN("sched_report", NULL, NULL,
             cmocka_unit_test_setup_teardown(test_report_demo_writes_png_svg_and_csv, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_overlays_phi_t_of_one_seed_per_point, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_csv_numbers_equal_export, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_histograms_and_tensors_are_seed_means, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_kww_fit_recovers_the_law_of_the_cycles, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_degenerate_cycles_not_fitted, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_method_v_path, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_bad_arguments_exit_2, setup, teardown),
             cmocka_unit_test_setup_teardown(test_extended_fixed_field_is_a_column_everywhere, setup, teardown),
             cmocka_unit_test_setup_teardown(test_extended_fixed_field_labels_and_selects_jobs, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_names_the_newest_campaign_version, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_figures_of_one_family_share_their_y_range, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_tables_name_n_particles, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_draws_every_axis_of_three_values_by_default, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_figure_csv_carries_the_standard_error, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_versus_any_axis, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_titles_legends_and_keys, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_stress_deviation_fslide_sem_and_density, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_fit_keys_log_axis_and_one_pressure, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_paper_figures_of_the_small_campaigns, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_paper_fig4_inset, setup, teardown),
             cmocka_unit_test_setup_teardown(test_report_paper_fig2_from_time_series, setup, teardown))
