/* test_sched_environment.c: a fault of the machine is not a fault of the
 * job (issue 28 item 1).  Before a job starts the runner checks what every
 * job needs (run/preflight.h: the work and outputs directories writable,
 * free space, file descriptors); a failure stops the run with one line and
 * exit 1, and spends no attempt.  A fault found after a job (the outputs
 * directory gone) sends the job back uncharged, and a `ulimit -f` makes
 * writes fail instead of killing the runner. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <limits.h>
#include <sys/resource.h>

#include "test_sched_util.h"

typedef struct {
    const char *const *env;
    int res;
    rlim_t value;
} limit;

/* In the child: the settings and the limit (soft and hard). */
static int apply_limit(const void *arg)
{
    const limit *l = arg;
    sched_apply_env(l->env);
    struct rlimit rl = {l->value, l->value};
    return setrlimit(l->res, &rl);
}

/* Runs build/granpack --db DB ARGS... (NULL-ended) with resource limit
 * `res` set to `value` (soft and hard), output into *out. */
static int gp_limited(const char *db, const char *const *env, int res, rlim_t value, char **out, ...)
{
    SCHED_GP_ARGV(argv, db, out);
    const limit l = {env, res, value};
    return sched_run_with(argv, apply_limit, &l, out);
}

/* Four queued jobs of a campaign that writes a final packing each. */
static void four_jobs(char **dir, char **db)
{
    *dir = sched_tmpdir();
    *db = sched_fmt("%s/g.db", *dir);
    char *camp = sched_campaign(*dir, "env", 4, "1e-3", "\"output\": {\"final_data\": true}");
    assert_int_equal(sched_gp(*db, NULL, NULL, "submit", camp, (char *)NULL), 0);
}

/* Nothing was charged: every job queued, no attempt, no failure. */
static void assert_nothing_charged(const char *db)
{
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 4);
    assert_int_equal(sched_sql_int(db, "SELECT sum(failures) FROM jobs"), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome <> 'interrupted'"), 0);
}

/* The run stopped before any job (its output `out` freed here): nothing
 * charged, and no attempt at all. */
static void stopped_uncharged(const char *db, char *out)
{
    free(out);
    assert_nothing_charged(db);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts"), 0);
}

static void test_a_file_where_the_outputs_directory_should_be_stops_the_run_uncharged(void **state)
{
    (void)state;
    char *dir, *db, *out;
    four_jobs(&dir, &db);
    /* It was: 4 jobs, 12 failures, all failed, in a second. */
    sched_write(sched_fmt("%s.outputs", db), "not a directory\n");
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, env, &out, "run", (char *)NULL), 1);
    if (sched_lines(out) != 1 || !strstr(out, "g.db.outputs: not a directory") || !strstr(out, "none is charged"))
        fail_msg("%s", out);
    stopped_uncharged(db, out);
    sched_done(dir, db);
}

static void test_too_little_free_space_stops_the_run_uncharged(void **state)
{
    (void)state;
    char *dir, *db, *out;
    four_jobs(&dir, &db);
    /* A full filesystem, as the check sees it: more asked than any has. */
    const char *env[] = {"FAKE_SOLVE_MS=10", "GRANPACK_MIN_FREE_MB=1e15", NULL};
    assert_int_equal(sched_gp(db, env, &out, "run", (char *)NULL), 1);
    if (sched_lines(out) != 1 || !strstr(out, "MB free, less than the 1000000000000000 MB a job needs"))
        fail_msg("%s", out);
    stopped_uncharged(db, out);
    sched_done(dir, db);
}

static void test_too_few_file_descriptors_stop_the_run_uncharged(void **state)
{
    (void)state;
    char *dir, *db, *out;
    four_jobs(&dir, &db);
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(gp_limited(db, env, RLIMIT_NOFILE, 14, &out, "run", (char *)NULL), 1);
    if (sched_lines(out) != 1 || !strstr(out, "less than the 16 a job needs (ulimit -n 14)"))
        fail_msg("%s", out);
    stopped_uncharged(db, out);
    sched_done(dir, db);
}

/* A solver that runs the fake one, then leaves a file where the outputs
 * directory was and fails: the machine broke during the job. */
static char *breaking_solver(const char *dir, const char *outputs)
{
    char *fake = sched_fake_path();
    return sched_script(dir, "breaking-solve",
                        sched_fmt("#!/bin/sh\n"
                                  "case \" $* \" in *' -o '*) ;; *) exec '%s' \"$@\";; esac\n"
                                  "'%s' \"$@\"\n"
                                  "rm -rf '%s' && echo full >'%s'\n"
                                  "echo 'cannot write the final packing: No space left on device' >&2\n"
                                  "exit 1\n",
                                  fake, fake, outputs, outputs));
}

static void test_a_fault_of_the_machine_during_a_job_sends_it_back_uncharged(void **state)
{
    (void)state;
    char *dir, *db, *out;
    four_jobs(&dir, &db);
    char *solve = sched_fmt("GRANPACK_SOLVE=%s", breaking_solver(dir, sched_fmt("%s.outputs", db)));
    const char *env[] = {"FAKE_SOLVE_MS=10", solve, NULL};
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "1", (char *)NULL), 1);
    if (!strstr(out, "not a directory (move the file away): stopping; no job is charged for it"))
        fail_msg("%s", out);
    free(out);
    /* The one job that ran is back in the queue with its attempt, uncharged;
     * no other was started. */
    assert_nothing_charged(db);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'interrupted'"
                                       " AND error LIKE 'environment fault, not charged: %'"),
                     1);
    sched_done(dir, db);
}

static void test_a_file_size_limit_does_not_kill_the_runner(void **state)
{
    (void)state;
    char *dir, *db, *out;
    four_jobs(&dir, &db);
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    /* The database's first write past 32 KiB: SIGXFSZ killed the runner. */
    int rc = gp_limited(db, env, RLIMIT_FSIZE, 32 << 10, &out, "run", (char *)NULL);
    if (rc != 1 || !strstr(out, "granpack run: "))
        fail_msg("exit %d: %s", rc, out);
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT sum(failures) FROM jobs"), 0);
    sched_done(dir, db);
}

GP_TEST_MAIN("sched_environment", NULL, NULL,
             cmocka_unit_test(test_a_file_where_the_outputs_directory_should_be_stops_the_run_uncharged),
             cmocka_unit_test(test_too_little_free_space_stops_the_run_uncharged),
             cmocka_unit_test(test_too_few_file_descriptors_stop_the_run_uncharged),
             cmocka_unit_test(test_a_fault_of_the_machine_during_a_job_sends_it_back_uncharged),
             cmocka_unit_test(test_a_file_size_limit_does_not_kill_the_runner))
