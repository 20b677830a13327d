/* test_sched_drop.c: granpack drop (issue 29, item 3) and run's exit
 * status.  A dropped point leaves table, export, report and the results
 * view, keeps its jobs and attempts, is a campaign version of its own, and
 * comes back with --undo; its queued jobs are cancelled, so run neither runs
 * nor counts them.  run exits 1 only for jobs that failed for good in this
 * run, and says why it exits as it does. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include "test_sched_util.h"

static const char *const fast[] = {"FAKE_SOLVE_MS=10", NULL};

static int table_has(const char *db, const char *needle)
{
    char *out;
    assert_int_equal(sched_gp(db, NULL, &out, "table", "--campaign", "sweep", NULL), 0);
    int has = strstr(out, needle) != NULL;
    free(out);
    return has;
}

static int export_has(const char *db, const char *dir, const char *needle)
{
    char *csv = sched_fmt("%s/e.csv", dir);
    assert_int_equal(sched_gp(db, NULL, NULL, "export", "--campaign", "sweep", "--per-job", "-o", csv, NULL), 0);
    char *text = sched_read(csv, NULL);
    assert_non_null(text);
    int has = strstr(text, needle) != NULL;
    free(text);
    free(csv);
    return has;
}

static void test_dropped_point_leaves_the_results_and_comes_back(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_submit_campaign(db, fast, dir, "sweep", 2, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(db, fast, NULL, "run", "-j", "2", NULL), 0);
    assert_true(table_has(db, " 0.001 "));
    assert_true(export_has(db, dir, ",0.001,"));
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results WHERE pressure = 1e-3"), 2);

    sched_gp_says(db, 0, "dropped 1 point of campaign sweep\n", "drop", "--campaign", "sweep", "--where",
                  "pressure=1e-3", NULL);
    assert_false(table_has(db, " 0.001 "));
    assert_true(table_has(db, " 0.01 "));
    assert_false(export_has(db, dir, ",0.001,"));
    assert_true(export_has(db, dir, ",0.01,"));
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results WHERE pressure = 1e-3"), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results"), 2);
    /* the jobs and attempts stay; the drop is version 2 of the campaign */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts"), 4);
    char *v = sched_sql_text(db, "SELECT version || ' ' || source || ' ' || n_jobs FROM campaign_versions"
                                 " ORDER BY version DESC LIMIT 1");
    assert_string_equal(v, "2 granpack drop --where pressure=1e-3 2");
    free(v);
    /* the report reads the same results */
    char *rep = sched_fmt("%s/report", dir);
    assert_int_equal(sched_gp(db, NULL, &out, "report", "--campaign", "sweep", "-o", rep, NULL), 0);
    free(out);
    char *points = sched_fmt("%s/phi_pressure.csv", rep);
    char *text = sched_read(points, NULL);
    assert_non_null(text);
    assert_null(strstr(text, ",0.001,"));
    assert_non_null(strstr(text, ",0.01,"));
    free(text);

    /* dropping again changes nothing: exit 1, no version */
    sched_gp_says(db, 1, "all of them are dropped already", "drop", "--campaign", "sweep", "--where", "pressure=1e-3",
                  NULL);
    assert_int_equal(sched_sql_int(db, "SELECT max(version) FROM campaign_versions"), 2);
    /* bad input changes nothing: exit 2 */
    assert_int_equal(sched_gp(db, NULL, NULL, "drop", "--campaign", "sweep", "--where", "pressure=1e-5", NULL), 2);
    assert_int_equal(sched_gp(db, NULL, NULL, "drop", "--campaign", "nope", NULL), 2);
    assert_int_equal(sched_gp(db, NULL, NULL, "drop", "--where", "pressure=1e-3", NULL), 2);
    assert_int_equal(sched_gp(db, NULL, NULL, "drop", "--campaign", "sweep", "--where", "seed=1", NULL), 2);
    assert_int_equal(sched_sql_int(db, "SELECT max(version) FROM campaign_versions"), 2);
    /* submitting the same file again keeps it dropped */
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    assert_false(table_has(db, " 0.001 "));

    sched_gp_says(db, 0, "took back 1 point of campaign sweep\n", "drop", "--campaign", "sweep", "--undo", NULL);
    assert_true(table_has(db, " 0.001 "));
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results WHERE pressure = 1e-3"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT max(version) FROM campaign_versions"), 3);
    sched_rm_rf(dir);
    free(dir), free(db), free(camp), free(rep), free(points);
}

/* A point whose jobs failed is dropped: its queued retries are cancelled,
 * and run exits 0 once nothing fails in it. */
static void test_run_exits_1_only_for_failures_of_this_run(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "sweep", 2, "1e-2, 1e-3", "\"max_attempts\": 1");
    const char *env[] = {"FAKE_SOLVE_MS=10", "FAKE_SOLVE_FAIL_SEEDS=2", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "2", NULL), 1);
    assert_non_null(strstr(out, "granpack run: exit 1: 2 jobs failed for good in this run"));
    free(out);
    /* nothing left to run: the old failures are reported, not counted */
    assert_int_equal(sched_gp(db, env, &out, "run", NULL), 0);
    assert_non_null(strstr(out, "2 jobs have failed in earlier runs (granpack status); no job failed in this"
                                " run, exit 0"));
    free(out);
    /* retried, the failed point's jobs fail again; dropped first, they do not run */
    assert_int_equal(sched_gp(db, NULL, NULL, "retry", "--campaign", "sweep", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 2);
    assert_int_equal(sched_gp(db, NULL, &out, "drop", "--campaign", "sweep", "--where", "seed=2", NULL), 2);
    free(out);
    sched_gp_says(db, 0, "dropped 1 point of campaign sweep (1 queued job cancelled)\n", "drop", "--campaign", "sweep",
                  "--where", "pressure=1e-2", NULL);
    assert_int_equal(sched_gp(db, env, &out, "run", NULL), 1); /* the other point's seed 2 fails again */
    assert_non_null(strstr(out, "exit 1: 1 job failed for good in this run"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts"), 5);
    sched_rm_rf(dir);
    free(dir), free(db), free(camp);
}

GP_TEST_MAIN("sched_drop", NULL, NULL,
             cmocka_unit_test(test_dropped_point_leaves_the_results_and_comes_back),
             cmocka_unit_test(test_run_exits_1_only_for_failures_of_this_run))
