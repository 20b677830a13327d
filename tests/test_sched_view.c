/* test_sched_view.c: the view `results` (queue/results_view.c) that
 * sqlite3 and pandas read: one row per job and state, every parameter a
 * column with the job's value, and a view of another build replaced. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <math.h>
#include <sqlite3.h>

#include "queue/store.h"
#include "test_sched_util.h"

/* A campaign of 2 pressures x 3 seeds, seed 2 failing (a job without
 * states), run with the fake solver. */
static char *run_campaign(const char *dir)
{
    char *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "view", 3, "1e-2, 1e-3", "\"kn\": 2, \"max_attempts\": 1");
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_FAIL_SEEDS=2", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    sched_gp(db, env, NULL, "run", NULL);
    free(camp);
    return db;
}

static void test_one_row_per_job_and_state_with_every_parameter(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = run_campaign(dir);
    /* one row per state of the done jobs, one per job without states */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results"),
                     sched_sql_int(db, "SELECT count(*) FROM states") +
                         sched_sql_int(db, "SELECT count(*) FROM jobs WHERE id NOT IN (SELECT job FROM states)"));
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results WHERE job_state = 'failed'"
                                       " AND seed = 2 AND state_label IS NULL"), 2);
    /* the parameters: swept, fixed by the campaign, and defaults the result echoes */
    assert_int_equal(sched_sql_int(db, "SELECT count(DISTINCT pressure) FROM results"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results WHERE n_particles = 20 AND"
                                       " friction = 0.2 AND pdamp = 2.25 AND stress = 'tri' AND"
                                       " method = 'I' AND kn = 2"),
                     sched_sql_int(db, "SELECT count(*) FROM results"));
    /* the measured values are the states table's */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results r JOIN states s ON s.job = r.job"
                                       " AND s.idx = r.state_index WHERE r.phi = s.phi AND r.z = s.z"
                                       " AND r.state_label = s.label"),
                     sched_sql_int(db, "SELECT count(*) FROM states"));
    assert_true(sched_sql_int(db, "SELECT count(*) FROM states") >= 4);
    sched_done(dir, db);
}

/* Every column a user reads is there by name, each once. */
static void test_columns_are_named_and_unique(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = run_campaign(dir);
    sqlite3 *h;
    sqlite3_stmt *q;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    assert_int_equal(sqlite3_prepare_v2(h, "SELECT * FROM results", -1, &q, NULL), SQLITE_OK);
    static const char *const want[] = {"campaign", "job", "seed", "job_state", "n_particles", "method",
                                       "friction", "pressure", "pdamp", "drag", "stress", "kn",
                                       "state_index", "state_label", "phi", "z", "f_slide",
                                       "solver_revision"};
    int n = sqlite3_column_count(q);
    for (size_t w = 0; w < sizeof want / sizeof *want; w++) {
        int found = 0;
        for (int i = 0; i < n; i++)
            found += strcmp(sqlite3_column_name(q, i), want[w]) == 0;
        if (found != 1)
            fail_msg("column %s appears %d times", want[w], found);
    }
    for (int i = 0; i < n; i++)
        for (int k = i + 1; k < n; k++)
            if (strcmp(sqlite3_column_name(q, i), sqlite3_column_name(q, k)) == 0)
                fail_msg("column %s twice", sqlite3_column_name(q, i));
    sqlite3_finalize(q);
    sqlite3_close(h);
    sched_done(dir, db);
}

/* A view another build made (another axis table) is replaced at the next
 * read-write open; a read-only command changes nothing. */
static void test_a_view_of_another_build_is_replaced(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = run_campaign(dir);
    sched_sql_exec(db, "DROP VIEW results; CREATE VIEW results AS SELECT 1 AS old");
    assert_int_equal(sched_gp(db, NULL, NULL, "status", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results"), 1);
    gp_store *s;
    char err[512];
    assert_int_equal(gp_store_open(db, 0, &s, err, sizeof err), 0);
    gp_store_close(s);
    assert_true(sched_sql_int(db, "SELECT count(*) FROM results") > 1);
    sched_done(dir, db);
}

GP_TEST_MAIN("sched_view", NULL, NULL,
             cmocka_unit_test(test_one_row_per_job_and_state_with_every_parameter),
             cmocka_unit_test(test_columns_are_named_and_unique),
             cmocka_unit_test(test_a_view_of_another_build_is_replaced))
