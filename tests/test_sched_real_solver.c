/* test_sched_real_solver.c: granpack end to end with the real solver,
 * build/granpack-solve: a tiny campaign (N = 100, method I at P = 1e-3,
 * 2 seeds, drag 1) is submitted, run, tabulated and exported; its results
 * validate against schemas/result.schema.json; and a run stopped by SIGTERM
 * part way and resumed exports the same per-job CSV as an uninterrupted run;
 * a job that cannot jam (max_time far too short) runs once, not max_attempts
 * times; show --plot draws a real job's coarse series.  A job the solver
 * refuses (exit 2) fails the test, naming the solver's message: that is the
 * break between the two programs this test is here to catch.  Skips, loudly,
 * only while the solver is not built. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include "test_sched_util.h"

#define REAL_SOLVER GP_BUILD_DIR "/granpack-solve"

/* Barostat drag: small packings at drag 0 can keep the cell's shear
 * oscillating above the jamming tolerance for 10^4 tau; with drag these jam
 * in about 2 s, long enough for the runs below to interrupt them. */
static const char tiny[] =
    "{\"name\": \"tiny\", \"n_particles\": 100, \"seeds\": 2, \"friction\": [0.2],"
    " \"initial_kinetic_energy\": [0.0], \"jamming\": {\"max_time\": 20000},"
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [1.0], \"stress\": [\"tri\"]},"
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}],"
    " \"time_limit\": 120, \"max_attempts\": 1}";

static const char *const real_env[] = {"GRANPACK_SOLVE=" REAL_SOLVER, NULL};

static int gp(const char *db, char **out, const char *a, const char *b, const char *c)
{
    char *argv[] = {SCHED_GRANPACK, "--db", (char *)db, (char *)a, (char *)b, (char *)c, NULL};
    return sched_run(argv, real_env, out);
}

/* Skips the calling test, loudly, while the solver is not built. */
static void skip_unless_solver_built(void)
{
    if (access(REAL_SOLVER, X_OK) != 0) {
        fprintf(stderr, "SKIPPED: %s is not built\n", REAL_SOLVER);
        skip();
    }
}

/* Fails when the real solver refused a job (exit 2): the scheduler's jobs
 * and the solver's contract have come apart. */
static void fail_if_solver_refused_jobs(const char *db)
{
    long long rejected = sched_sql_int(db, "SELECT count(*) FROM attempts WHERE exit_code = 2");
    if (rejected > 0)
        fail_msg("%s refused %lld job(s) of the scheduler (exit 2): %s", REAL_SOLVER, rejected,
                 sched_sql_text(db, "SELECT stderr_tail FROM attempts WHERE exit_code = 2"));
}

/* Writes the tiny campaign to camp, submits it to db and runs it with the
 * real solver; fails when the solver refused a job or the run failed. */
static void submit_and_run_tiny(const char *db, const char *camp)
{
    sched_write(camp, tiny);
    assert_int_equal(gp(db, NULL, "submit", camp, NULL), 0);
    char *out;
    int rc = gp(db, &out, "run", "-j", "2");
    fail_if_solver_refused_jobs(db);
    if (rc != 0)
        fail_msg("granpack run exit %d: %s", rc, out);
    free(out);
}

static void test_real_solver_runs_tiny_campaign_end_to_end(void **state)
{
    (void)state;
    skip_unless_solver_built();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *camp = sched_fmt("%s/tiny.json", dir);
    submit_and_run_tiny(db, camp);
    char *out;
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM states"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM states WHERE phi < 0.5 OR phi > 0.75"), 0);
    assert_int_equal(gp(db, &out, "table", NULL, NULL), 0);
    assert_non_null(strstr(out, "2/2"));
    free(out);
    assert_int_equal(gp(db, &out, "export", NULL, NULL), 0);
    assert_non_null(strstr(out, "tiny,I,0.2,0.001,"));
    free(out);
    /* the real results match the result schema */
    for (long long id = 1; id <= 2; id++) {
        char *q = sched_fmt("SELECT result FROM jobs WHERE id = %lld", id);
        char *res = sched_sql_text(db, q), *path = sched_fmt("%s/r%lld.json", dir, id);
        sched_write(path, res);
        char *argv[] = {"/usr/bin/python3", "tests/validate-json.py", "schemas/result.schema.json",
                        path, NULL};
        const char *quiet[] = {"PYTHONWARNINGS=ignore", NULL};
        if (sched_run(argv, quiet, &out) != 0)
            fail_msg("result of job %lld: %s", id, out);
        free(out);
        free(q);
        free(res);
        free(path);
    }
    sched_rm_rf(dir);
}

static void test_real_solver_interrupted_and_resumed_exports_same_csv(void **state)
{
    (void)state;
    skip_unless_solver_built();
    char *dir = sched_tmpdir(), *camp = sched_fmt("%s/tiny.json", dir);
    char *db = sched_fmt("%s/stopped.db", dir), *ref = sched_fmt("%s/ref.db", dir);
    sched_write(camp, tiny);
    assert_int_equal(gp(db, NULL, "submit", camp, NULL), 0);
    assert_int_equal(gp(ref, NULL, "submit", camp, NULL), 0);
    int ref_rc = gp(ref, NULL, "run", "-j", "2");
    fail_if_solver_refused_jobs(ref);
    assert_int_equal(ref_rc, 0);
    /* stop twice part way (SIGTERM: the solvers checkpoint), then finish */
    for (int k = 0; k < 2; k++) {
        char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
        pid_t pid = sched_spawn(argv, real_env, NULL);
        sched_sleep(0.3);
        kill(pid, SIGTERM);
        int st = sched_wait_for(pid, 60);
        assert_true(st == 128 + SIGTERM || st == 0);
    }
    assert_int_equal(gp(db, NULL, "run", "-j", "2"), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    /* it really was interrupted (exit 75 after a checkpoint, or killed while stopping) */
    assert_true(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'interrupted'") >= 1);
    printf("interrupted attempts that exited 75 (checkpointed): %lld\n",
           sched_sql_int(db, "SELECT count(*) FROM attempts WHERE exit_code = 75"));
    char *a, *b;
    assert_int_equal(gp(db, &a, "export", "--per-job", NULL), 0);
    assert_int_equal(gp(ref, &b, "export", "--per-job", NULL), 0);
    assert_string_equal(a, b);
    free(a);
    free(b);
    sched_rm_rf(dir);
}

/* Issue 14: the solver's exit 3 says that every run fails so (a run is
 * deterministic): one attempt, not max_attempts, and the reason kept. */
static void test_job_that_cannot_jam_runs_once(void **state)
{
    (void)state;
    skip_unless_solver_built();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *camp = sched_fmt("%s/stuck.json", dir);
    sched_write(camp, "{\"name\": \"stuck\", \"n_particles\": 100, \"seeds\": 2, \"friction\": [0.2],"
                      " \"jamming\": {\"max_time\": 1},"
                      " \"barostat\": {\"pdamp\": [2.25], \"drag\": [1.0], \"stress\": [\"tri\"]},"
                      " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}], \"max_attempts\": 3}");
    assert_int_equal(gp(db, NULL, "submit", camp, NULL), 0);
    char *out;
    assert_int_equal(gp(db, &out, "run", "-j", "2"), 1);
    free(out);
    fail_if_solver_refused_jobs(db);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed' AND exit_code = 3"
                                       " AND error LIKE '%did not jam within max_time 1 tau%not retried)'"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'failed_for_good'"), 2);
    /* `retry` still requeues it on request */
    assert_int_equal(gp(db, NULL, "retry", "--campaign", "stuck"), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 2);
    sched_done(dir, camp, db);
}

/* The first bytes of a file: n of them into b; how many were read. */
static size_t head_of(const char *path, char *b, size_t n)
{
    FILE *f = fopen(path, "rb");
    size_t got = f ? fread(b, 1, n, f) : 0;
    if (f)
        fclose(f);
    return got;
}

/* show --plot: a real job's coarse series drawn as a PNG and an SVG; a job
 * whose result has no series, and one without a result, refused in one
 * line with exit 2; -o without --plot a usage error. */
static void test_show_plot_draws_the_coarse_series_of_a_real_job(void **state)
{
    (void)state;
    skip_unless_solver_built();
    if (system("command -v gnuplot >/dev/null 2>&1") != 0) {
        fprintf(stderr, "SKIPPED: gnuplot is not on PATH; install gnuplot-nox (.ci/packages)\n");
        skip();
    }
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *camp = sched_fmt("%s/tiny.json", dir);
    submit_and_run_tiny(db, camp);
    char *out;
    int rc;
    char *base = sched_fmt("%s/job1", dir), *png = sched_fmt("%s.png", base), *svg = sched_fmt("%s.svg", base);
    char *arg_o = sched_fmt("%s.png", base);
    char *plot[] = {SCHED_GRANPACK, "--db", db, "show", "1", "--plot", "-o", arg_o, NULL};
    rc = sched_run(plot, real_env, &out);
    if (rc != 0)
        fail_msg("show --plot exit %d: %s", rc, out);
    assert_non_null(strstr(out, "wrote"));
    free(out);
    char b[16];
    assert_int_equal(head_of(png, b, 8), 8);
    assert_memory_equal(b, "\x89PNG\r\n\x1a\n", 8);
    char *text = sched_read(svg, NULL);
    assert_non_null(text);
    assert_non_null(strstr(text, "<svg"));
    assert_non_null(strstr(text, "</svg>"));
    free(text);
    /* A result without the series: as one made before results kept it. */
    sched_sql_exec(db, "UPDATE jobs SET result = json_remove(result, '$.states[0].coarse_series')"
                   " WHERE id = 2");
    sched_reseal(db);
    char *plot2[] = {SCHED_GRANPACK, "--db", db, "show", "2", "--plot", "-o", base, NULL};
    assert_int_equal(sched_run(plot2, real_env, &out), 2);
    assert_non_null(strstr(out, "job 2's result has no coarse series to plot"));
    free(out);
    /* A job without a result: a new campaign, not run. */
    char *queued = sched_fmt("%s/queued.json", dir);
    sched_write(queued, "{\"name\": \"queued\", \"n_particles\": 100, \"seeds\": 1, \"friction\": [0.2],"
                        " \"barostat\": {\"pdamp\": [2.25], \"drag\": [1.0], \"stress\": [\"tri\"]},"
                        " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}");
    assert_int_equal(gp(db, NULL, "submit", queued, NULL), 0);
    char *plot3[] = {SCHED_GRANPACK, "--db", db, "show", "3", "--plot", NULL};
    assert_int_equal(sched_run(plot3, real_env, &out), 2);
    assert_non_null(strstr(out, "job 3 has no result (it is queued): nothing to plot"));
    free(out);
    char *no_plot[] = {SCHED_GRANPACK, "--db", db, "show", "1", "-o", base, NULL};
    assert_int_equal(sched_run(no_plot, real_env, &out), 2);
    assert_non_null(strstr(out, "-o goes with --plot"));
    free(out);
    unlink(png);
    unlink(svg);
    char *pdf = sched_fmt("%s.pdf", base);
    unlink(pdf);
    free(pdf);
    unlink(queued);
    free(queued);
    free(base);
    free(png);
    free(svg);
    free(arg_o);
    sched_done(dir, camp, db);
}

GP_TEST_MAIN("sched_real_solver", NULL, NULL,
             cmocka_unit_test(test_real_solver_runs_tiny_campaign_end_to_end),
             cmocka_unit_test(test_real_solver_interrupted_and_resumed_exports_same_csv),
             cmocka_unit_test(test_job_that_cannot_jam_runs_once),
             cmocka_unit_test(test_show_plot_draws_the_coarse_series_of_a_real_job))
