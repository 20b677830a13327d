/* test_sched_rerun.c: reruns (issue 29, point 1): retry --done --campaign
 * --where requeues exactly the done jobs of those points, their old attempts
 * and results stay in the history, the rerun gives the same results and no
 * table counts a job twice; retry and cancel say why they skip each job, exit
 * 1 when they could do nothing asked, and 2 (the database untouched) for an
 * unknown job or a --where that matches none. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include "test_sched_util.h"

#define PRESSURE_1E3 "SELECT j.id FROM jobs j JOIN points p ON p.id = j.point" \
                     " WHERE json_extract(p.axes, '$.pressure') = 0.001"

static void test_retry_done_where_reruns_those_jobs_and_keeps_their_history(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_submit_campaign(db, NULL, dir, "sweep", 2, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);
    long long first = sched_sql_int(db, "SELECT min(id) FROM (" PRESSURE_1E3 ")");
    char *id = sched_fmt("%lld", first);

    /* Done jobs are not retried or cancelled by accident: each skip says why,
     * the exit is 1, nothing is written. */
    size_t len = 0;
    char *before = sched_read(db, &len);
    sched_gp_says(db, 1, sched_fmt("job %lld: done (use retry --done)\n", first), "retry", id, (char *)NULL);
    sched_gp_says(db, 1, sched_fmt("job %lld: done (nothing to cancel)\n", first), "cancel", id, (char *)NULL);
    sched_gp_says(db, 1, "skipped 4 jobs: done (nothing to cancel)", "cancel", "--campaign", "sweep", (char *)NULL);
    sched_gp_says(db, 1, "skipped 4 jobs: done (use retry --done)", "retry", "--campaign", "sweep", (char *)NULL);
    /* Bad input: exit 2 and one line naming it. */
    sched_gp_says(db, 2, "no job 99\n", "retry", "--done", "99", (char *)NULL);
    sched_gp_says(db, 2, "no job of campaign sweep matches --where pressure=5", "retry", "--done", "--campaign",
            "sweep", "--where", "pressure=5", (char *)NULL);
    sched_gp_says(db, 2, "--where: no axis \"presure\"", "retry", "--done", "--campaign", "sweep", "--where",
            "presure=1e-3", (char *)NULL);
    sched_gp_says(db, 2, "--where and --campaign go together", "retry", "--done", "--where", "pressure=1e-3",
                  (char *)NULL);
    sched_gp_says(db, 2, "say which jobs", "retry", "--done", (char *)NULL); /* never all by default */
    assert_true(sched_same_file(before, len, db));
    free(before);

    char *phi_before = sched_sql_text(db, "SELECT group_concat(phi || ' ' || z, ';') FROM (SELECT s.phi, s.z"
                                          " FROM states s WHERE s.job IN (" PRESSURE_1E3 ") ORDER BY s.job, s.idx)");
    assert_non_null(phi_before);

    /* Exactly the two jobs of pressure 1e-3 are requeued (1e-3 as a number). */
    sched_gp_says(db, 0, "requeued 2 jobs\n", "retry", "--done", "--campaign", "sweep", "--where", "pressure=0.001",
            (char *)NULL);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued' AND id IN (" PRESSURE_1E3
                                       ")"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    /* Their results leave the tables, their attempts stay, with the results. */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM states WHERE job IN (" PRESSURE_1E3 ")"), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE result IS NOT NULL"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'rerun' AND json_valid(result)"
                                       " AND job IN (" PRESSURE_1E3 ")"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts"), 4);
    /* The second time, the jobs are queued: nothing to do. */
    sched_gp_says(db, 1, "already queued", "retry", "--done", "--campaign", "sweep", "--where", "pressure=1e-3",
            (char *)NULL);

    assert_int_equal(sched_gp(db, NULL, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts"), 6);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'done'"), 4);
    /* The rerun gives the same results, and the old result matches the new. */
    char *phi_after = sched_sql_text(db, "SELECT group_concat(phi || ' ' || z, ';') FROM (SELECT s.phi, s.z"
                                         " FROM states s WHERE s.job IN (" PRESSURE_1E3 ") ORDER BY s.job, s.idx)");
    assert_non_null(phi_after);
    assert_string_equal(phi_before, phi_after);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts a JOIN jobs j ON j.id = a.job"
                                       " WHERE a.outcome = 'rerun'"
                                       " AND json_extract(a.result, '$.states') = json_extract(j.result, '$.states')"),
                     2);
    /* No job counts twice: two seeds per point in the table and the view. */
    assert_int_equal(sched_gp(db, NULL, &out, "table", NULL), 0);
    assert_non_null(strstr(out, " 2/2 "));
    assert_null(strstr(out, " 4/2 "));
    assert_null(strstr(out, " 0/2 "));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results WHERE campaign = 'sweep'"), 4);
    /* show lists both attempts of the rerun job. */
    assert_int_equal(sched_gp(db, NULL, &out, "show", id, NULL), 0);
    assert_non_null(strstr(out, "rerun"));
    assert_non_null(strstr(out, "2 attempts"));
    free(out);
    free(phi_before), free(phi_after);
    sched_done(dir, db, camp, id);
}

/* A rerun starts its job's chain afresh: the wall time of the attempts before
 * it does not count against the campaign's time_limit.  One 2 s attempt fits
 * the 3.5 s limit with room for a slow start (a sanitized build on a busy
 * machine), two do not. */
static void test_rerun_is_not_charged_the_old_attempts_time(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "slow", 1, "1e-3", "\"time_limit\": 3.5");
    const char *env[] = {"FAKE_SOLVE_MS=2000", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    sched_gp_says(db, 0, "requeued 1 job\n", "retry", "--done", "1", (char *)NULL);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 1);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'out_of_time'"), 0);
    sched_done(dir, db, camp);
}

/* cancel and retry of job ids: the ones they can act on are, the others say
 * why; exit 0 when something was done. */
static void test_mixed_ids_act_on_some_and_say_why_for_the_rest(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_submit_campaign(db, NULL, dir, "mixed", 3, "1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "cancel", "3", NULL), 0);
    sched_gp_says(db, 0, "job 3: already cancelled\ncancelled 2 jobs\n", "cancel", "1", "2", "3", (char *)NULL);
    sched_gp_says(db, 0, "requeued 1 job\n", "retry", "1", (char *)NULL);
    sched_gp_says(db, 0, "job 1: already queued\nrequeued 2 jobs\n", "retry", "1", "2", "3", (char *)NULL);
    sched_gp_says(db, 2, "\"x\" is not a job id", "cancel", "x", (char *)NULL);
    sched_gp_says(db, 2, "no job 7", "cancel", "1", "7", (char *)NULL);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 3);
    sched_done(dir, db, camp);
}

GP_TEST_MAIN("sched_rerun", NULL, NULL,
             cmocka_unit_test(test_retry_done_where_reruns_those_jobs_and_keeps_their_history),
             cmocka_unit_test(test_rerun_is_not_charged_the_old_attempts_time),
             cmocka_unit_test(test_mixed_ids_act_on_some_and_say_why_for_the_rest))
