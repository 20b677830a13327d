/* test_docs_example.c: the analysis example of the documentation,
 * docs/examples/finite_size.py (README "A 5-minute tour", docs/database.md),
 * runs on a finished database with nothing but Python's standard library,
 * and its table says what granpack's own does: per number of particles and
 * pressure, the seeds done, the mean and SD of phi and Z equal `granpack
 * export`'s, and SE = SD / sqrt(n).  The database is made with the fake
 * solver (tests/tools/fake_solve.c), seed 4 failing, so a job that is not
 * done must be left out.  Run from the repository root, as every test. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <math.h>

#include "test_sched_util.h"

#define EXAMPLE "docs/examples/finite_size.py"
#define MAX_ROWS 16
#define MAX_COLS 40

typedef struct {
    int ncols, nrows;
    char *names[MAX_COLS];
    char *cells[MAX_ROWS][MAX_COLS];
} csv_table;

/* Parses simple CSV (no quoted fields: these tables have none) in place;
 * lines before the one starting with `first_column` are skipped (none are
 * expected). */
static void csv_parse(char *text, const char *first_column, csv_table *t)
{
    memset(t, 0, sizeof *t);
    char *line = strstr(text, first_column);
    assert_non_null(line);
    int row = -1;
    while (line && *line) {
        char *end = strchr(line, '\n');
        if (end)
            *end = '\0';
        if (*line) {
            assert_true(row < MAX_ROWS);
            int c = 0;
            for (char *f = line, *comma; f; f = comma ? comma + 1 : NULL, c++) {
                comma = strchr(f, ',');
                if (comma)
                    *comma = '\0';
                assert_true(c < MAX_COLS);
                if (row < 0)
                    t->names[c] = f;
                else
                    t->cells[row][c] = f;
            }
            if (row < 0)
                t->ncols = c;
            else
                assert_int_equal(c, t->ncols);
            row++;
        }
        line = end ? end + 1 : NULL;
    }
    t->nrows = row;
}

static int csv_col(const csv_table *t, const char *name)
{
    for (int c = 0; c < t->ncols; c++)
        if (strcmp(t->names[c], name) == 0)
            return c;
    fail_msg("no column %s", name);
    return -1;
}

static double csv_num(const csv_table *t, int row, const char *name)
{
    const char *s = t->cells[row][csv_col(t, name)];
    char *end;
    double v = strtod(s, &end);
    if (!*s || *end)
        fail_msg("column %s row %d: \"%s\" is no number", name, row, s);
    return v;
}

static void assert_close(double a, double b, const char *what)
{
    if (!(fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b))))
        fail_msg("%s: %.12g (the example) against %.12g", what, a, b);
}

static int have_python3(void)
{
    char *argv[] = {"/usr/bin/env", "python3", "-c", "import sqlite3, csv, statistics", NULL};
    return sched_run(argv, NULL, NULL) == 0;
}

/* N = 20, 30 x P = 1e-2, 1e-3, four seeds, seed 4 failed: a finished database. */
static char *finished_database(const char *dir)
{
    char *db = sched_fmt("%s/fs.db", dir);
    char *camp = sched_fmt("%s/fs.json", dir);
    sched_write(camp, "{\"name\": \"fs\", \"n_particles\": [20, 30], \"seeds\": 4, \"friction\": [0.2],"
                      " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                      " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, 1e-3]}], \"max_attempts\": 1}");
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_FAIL_SEEDS=4", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    sched_gp(db, env, NULL, "run", NULL); /* exits 1: seed 4 failed */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 12);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), 4);
    return db;
}

static void test_example_table_equals_granpack_export(void **state)
{
    (void)state;
    if (!have_python3()) {
        printf("SKIPPED LOUDLY: python3 is not installed (apt-get install python3)\n");
        skip();
    }
    char *dir = sched_tmpdir(), *db = finished_database(dir);

    char *out = NULL;
    char *argv[] = {"/usr/bin/env", "python3", EXAMPLE, "--campaign", "fs", db, NULL};
    int rc = sched_run(argv, NULL, &out);
    if (rc != 0)
        fail_msg("%s exited %d: %s", EXAMPLE, rc, out ? out : "");
    printf("%s", out);
    char *exported = NULL;
    assert_int_equal(sched_gp(db, NULL, &exported, "export", "--campaign", "fs", NULL), 0);

    csv_table ex, gp;
    csv_parse(out, "campaign,n_particles,pressure,n,", &ex);
    csv_parse(exported, "campaign,", &gp);
    assert_int_equal(ex.nrows, 4);
    assert_int_equal(gp.nrows, 4);
    for (int r = 0; r < gp.nrows; r++) {
        double n_particles = csv_num(&gp, r, "n_particles"), pressure = csv_num(&gp, r, "pressure");
        int m = -1;
        for (int e = 0; e < ex.nrows; e++)
            if (csv_num(&ex, e, "n_particles") == n_particles && csv_num(&ex, e, "pressure") == pressure) {
                assert_int_equal(m, -1); /* one row per N and P */
                m = e;
            }
        if (m < 0)
            fail_msg("the example has no row for N = %g, P = %g", n_particles, pressure);
        double n = csv_num(&ex, m, "n");
        assert_true(n == 3); /* the done seeds; seed 4 failed */
        assert_true(n == csv_num(&gp, r, "n"));
        assert_close(csv_num(&ex, m, "phi_mean"), csv_num(&gp, r, "phi_mean"), "phi_mean");
        assert_close(csv_num(&ex, m, "phi_sd"), csv_num(&gp, r, "phi_std"), "phi_sd");
        assert_close(csv_num(&ex, m, "z_mean"), csv_num(&gp, r, "z_mean"), "z_mean");
        assert_close(csv_num(&ex, m, "z_sd"), csv_num(&gp, r, "z_std"), "z_sd");
        assert_close(csv_num(&ex, m, "phi_se"), csv_num(&ex, m, "phi_sd") / sqrt(n), "phi_se");
        assert_close(csv_num(&ex, m, "z_se"), csv_num(&ex, m, "z_sd") / sqrt(n), "z_se");
        /* and the database itself: the mean of the done jobs' phi */
        char *sql = sched_fmt("SELECT printf('%%.17g', avg(phi)) FROM results WHERE job_state = 'done'"
                              " AND n_particles = %.17g AND pressure = %.17g",
                              n_particles, pressure);
        char *avg = sched_sql_text(db, sql);
        assert_non_null(avg);
        assert_close(csv_num(&ex, m, "phi_mean"), strtod(avg, NULL), "phi_mean against the database");
    }
    sched_done(dir, db, out, exported);
}

/* A campaign without done jobs is a one-line error, not an empty table. */
static void test_example_without_done_jobs_fails(void **state)
{
    (void)state;
    if (!have_python3())
        skip();
    char *dir = sched_tmpdir(), *db = finished_database(dir);
    char *out = NULL;
    char *argv[] = {"/usr/bin/env", "python3", EXAMPLE, "--campaign", "no-such-campaign", db, NULL};
    assert_int_equal(sched_run(argv, NULL, &out), 1);
    assert_non_null(strstr(out, "no done jobs"));
    sched_done(dir, db, out);
}

GP_TEST_MAIN("docs_example", NULL, NULL,
             cmocka_unit_test(test_example_table_equals_granpack_export),
             cmocka_unit_test(test_example_without_done_jobs_fails))
