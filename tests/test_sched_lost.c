/* test_sched_lost.c: dead runners are seen (issue 29, point 4): after kill -9
 * of a runner, granpack status shows its jobs as lost, will be reclaimed, not
 * running, until a run reclaims them (attempt outcome 'abandoned'); a runner
 * elsewhere is lost once its lease expires, not before. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <cjson/cJSON.h>
#include <signal.h>

#include "test_sched_util.h"

/* status --json: campaign 0's count of `key`. */
static int status_count(const char *db, const char *key)
{
    char *out;
    assert_int_equal(sched_gp(db, NULL, &out, "status", "--json", NULL), 0);
    cJSON *root = cJSON_Parse(out);
    assert_non_null(root);
    cJSON *c = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "campaigns"), 0);
    int n = cJSON_GetObjectItem(c, key)->valueint;
    cJSON_Delete(root);
    free(out);
    return n;
}

static void test_jobs_of_a_killed_runner_are_lost_until_reclaimed(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *log = sched_fmt("%s/run.log", dir), *out;
    char *camp = sched_campaign(dir, "lost", 2, "1e-3", NULL);
    const char *slow[] = {"FAKE_SOLVE_MS=20000", "GRANPACK_LEASE_SECONDS=60", NULL};
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
    pid_t pid = sched_spawn(argv, slow, log);
    for (int i = 0; i < 500 && sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'") != 2; i++)
        sched_sleep(0.02);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'"), 2);
    /* alive: running, none lost */
    assert_int_equal(status_count(db, "running"), 2);
    assert_int_equal(status_count(db, "lost"), 0);
    kill(pid, SIGKILL);
    sched_wait(pid);
    kill(-pid, SIGKILL); /* its solvers, should any outlive it */

    /* its rows still say running; status says lost */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'"), 2);
    assert_int_equal(sched_gp(db, NULL, &out, "status", NULL), 0);
    assert_non_null(strstr(out, "  lost, will be reclaimed: job 1 (lost): its runner is gone (runner process is gone)"));
    assert_non_null(strstr(out, "  lost, will be reclaimed: job 2 (lost)"));
    assert_non_null(strstr(out, "lost                            2        0        0        0        0         0\n"));
    free(out);
    assert_int_equal(status_count(db, "running"), 0);
    assert_int_equal(status_count(db, "lost"), 2);

    /* the next run reclaims them: done, the lost attempts kept as abandoned */
    assert_int_equal(sched_gp(db, NULL, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'abandoned'"), 2);
    assert_int_equal(sched_gp(db, NULL, &out, "status", NULL), 0);
    assert_null(strstr(out, "lost,"));
    free(out);
    assert_int_equal(status_count(db, "lost"), 0);
    sched_done(dir, db, log, camp);
}

static void test_a_runner_elsewhere_is_lost_once_its_lease_expired(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "far", 2, "1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    sqlite3 *h;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    /* job 1 held by a runner of another host, its lease good for long */
    assert_int_equal(sqlite3_exec(h, "UPDATE jobs SET state = 'running', owner_host = 'elsewhere.invalid',"
                                     " owner_pid = 1, started = CAST(strftime('%s', 'now') AS REAL), lease_expires = CAST(strftime('%s', 'now') AS REAL) + 3600"
                                     " WHERE id = 1", NULL, NULL, NULL), SQLITE_OK);
    assert_int_equal(status_count(db, "running"), 1);
    assert_int_equal(status_count(db, "lost"), 0);
    assert_int_equal(sqlite3_exec(h, "UPDATE jobs SET lease_expires = CAST(strftime('%s', 'now') AS REAL) - 5 WHERE id = 1", NULL, NULL,
                                  NULL), SQLITE_OK);
    sqlite3_close(h);
    assert_int_equal(status_count(db, "running"), 0);
    assert_int_equal(status_count(db, "lost"), 1);
    assert_int_equal(sched_gp(db, NULL, &out, "status", "--json", NULL), 0);
    assert_non_null(strstr(out, "\"why\":\t\"lease expired\""));
    free(out);
    assert_int_equal(sched_gp(db, NULL, &out, "status", NULL), 0);
    assert_non_null(strstr(out, "lost, will be reclaimed: job 1 (far): its runner is gone (lease expired)"));
    free(out);
    sched_done(dir, db, camp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_jobs_of_a_killed_runner_are_lost_until_reclaimed),
        cmocka_unit_test(test_a_runner_elsewhere_is_lost_once_its_lease_expired),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
