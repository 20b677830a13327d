/* test_sched_lying_solver.c: results are checked before they are believed
 * (issue 28 item 5).  GRANPACK_SOLVE may be any program: a result with
 * another job's echo, a phi of 1.7, an f_slide of 5, a z of -3, a method III
 * state labelled "cycle 7" or a state index of 10^9 fails its attempt with
 * the reason; the result is kept in the attempt for inspection, and nothing
 * of it reaches the states, the tables or the CSVs. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <limits.h>

#include "result.h"
#include "test_sched_util.h"

#define JOB_WITH(protocol)                                                                            \
    "{\"n_particles\": 20, \"seed\": 1, \"friction\": 0.2,"                                              \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, \"protocol\": " protocol "}"
static const char job_i[] = JOB_WITH("{\"method\": \"I\", \"pressure\": 0.001}");
static const char job_iii[] = JOB_WITH("{\"method\": \"III\", \"p_initial\": 0.1, \"pressure\": 0.001, \"cycles\": 2}");

/* One state; `extra` spliced first (cJSON finds the first of repeated keys). */
static char *state_text(const char *label, int index, const char *extra)
{
    return sched_fmt("{%s%s\"label\": \"%s\", \"index\": %d, \"contacts\": 10, \"pressure_applied\": 0.001,"
                     " \"pressure_measured\": 0.001, \"phi\": 0.6, \"z\": 4, \"z_all\": 4,"
                     " \"rattler_fraction\": 0.1, \"f_slide\": 0.2, \"t_jam\": 1}",
                     extra, extra[0] ? ", " : "", label, index);
}

static char *result_of(const char *job, const char *states)
{
    return sched_fmt("{\"status\": \"ok\", \"error\": null, \"job\": %s, \"states\": [%s]}", job, states);
}

/* gp_result_parse_for_job's status, its message in err. */
static int check(const char *job, const char *text, char *err, size_t len)
{
    gp_result r;
    err[0] = '\0';
    int rc = gp_result_parse_for_job(text, job, &r, err, len);
    if (rc == 0)
        gp_result_free(&r);
    else
        assert_int_equal(r.n_states, 0); /* nothing of it is handed on */
    return rc;
}

static void test_numbers_outside_their_physical_range_are_not_believed(void **state)
{
    (void)state;
    static const struct {
        const char *extra, *message;
    } bad[] = {
        {"\"phi\": 1.7", "$.states[0].phi: 1.7, but it must be in (0, 0.75)"},
        {"\"phi\": 0", "$.states[0].phi: 0, but it must be in (0, 0.75)"},
        {"\"f_slide\": 5", "$.states[0].f_slide: 5, but it must be in [0, 1]"},
        {"\"z\": -3", "$.states[0].z: -3, but it must be >= 0"},
        {"\"z_all\": -1", "$.states[0].z_all: -1, but it must be >= 0"},
        {"\"rattler_fraction\": 1.5", "$.states[0].rattler_fraction: 1.5, but it must be in [0, 1]"},
        {"\"pressure_measured\": 0", "$.states[0].pressure_measured: 0, but it must be > 0"},
        {"\"pressure_applied\": -1e-3", "$.states[0].pressure_applied: -0.001, but it must be > 0"},
        {"\"t_jam\": -5", "$.states[0].t_jam: -5, but it must be >= 0"},
    };
    char err[512];
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char *t = result_of(job_i, state_text("final", 0, bad[k].extra));
        int rc = check(job_i, t, err, sizeof err);
        if (rc != 1 || !strstr(err, bad[k].message))
            fail_msg("%s: rc %d, \"%s\"", bad[k].extra, rc, err);
        /* the same without a job to check against */
        gp_result r;
        assert_int_equal(gp_result_parse(t, &r, err, sizeof err), 1);
        free(t);
    }
    /* in range, at the bounds that are allowed */
    char *t = result_of(job_i, state_text("final", 0, "\"rattler_fraction\": 1, \"f_slide\": 0, \"z\": 0"));
    assert_int_equal(check(job_i, t, err, sizeof err), 0);
    free(t);
}

static void test_another_jobs_result_is_not_believed(void **state)
{
    (void)state;
    char err[512];
    const char *s = state_text("final", 0, "");
    /* another seed, another pressure: another job's result */
    char *t = result_of(JOB_WITH("{\"method\": \"I\", \"pressure\": 0.002}"), s);
    assert_int_equal(check(job_i, t, err, sizeof err), 1);
    assert_non_null(strstr(err, "result: $.job: not the job sent (its canonical echo differs from byte"));
    free(t);
    t = result_of(JOB_WITH("{\"method\": \"I\", \"pressure\": 0.001}, \"seed\": 2"), s);
    assert_int_equal(check(job_i, t, err, sizeof err), 1);
    free(t);
    /* no echo, or one that is no job */
    t = sched_fmt("{\"status\": \"ok\", \"states\": [%s]}", s);
    assert_int_equal(check(job_i, t, err, sizeof err), 1);
    assert_string_equal(err, "result: $.job: missing, not the job sent");
    free(t);
    t = result_of("{\"seed\": 1}", s);
    assert_int_equal(check(job_i, t, err, sizeof err), 1);
    assert_non_null(strstr(err, "result: $.job: not the job sent: result: $"));
    free(t);
    /* The same job however written: defaults filled (as granpack-solve
     * echoes it), keys in another order, threads (never echoed) given. */
    t = result_of("{\"protocol\": {\"pressure\": 1e-3, \"method\": \"I\"}, \"seed\": 1, \"n_particles\": 20,"
                  " \"friction\": 0.2, \"dt\": 0.02, \"threads\": 3,"
                  " \"barostat\": {\"stress\": \"tri\", \"drag\": 0.0, \"pdamp\": 2.25}}", s);
    assert_int_equal(check(job_i, t, err, sizeof err), 0);
    free(t);
}

static void test_states_must_be_the_methods_in_order(void **state)
{
    (void)state;
    char err[512];
    static const struct {
        const char *job;
        const char *labels[3];
        int index[3];
        const char *message; /* NULL: believed */
    } cases[] = {
        {job_iii, {"cycle 1", "cycle 2"}, {1, 2}, NULL},
        {job_iii, {"cycle 1", "cycle 7"}, {1, 2}, "$.states[1]: \"cycle 7\" index 2, but method III's state 1 is \"cycle 2\" index 2"},
        {job_iii, {"cycle 2", "cycle 1"}, {2, 1}, "$.states[0]: \"cycle 2\" index 2, but method III's state 0 is \"cycle 1\" index 1"},
        {job_iii, {"cycle 1"}, {1}, "$.states: 1 states, but a method III job of this protocol produces 2"},
        {job_i, {"final"}, {1000000000}, "$.states[0]: \"final\" index 1000000000, but method I's state 0 is \"final\" index 0"},
        {job_i, {"initial"}, {0}, "$.states[0]: \"initial\" index 0"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char *states = sched_fmt("%s", "");
        for (size_t i = 0; i < 3 && cases[k].labels[i]; i++)
            states = sched_fmt("%s%s%s", states, i ? ", " : "", state_text(cases[k].labels[i], cases[k].index[i], ""));
        char *t = result_of(cases[k].job, states);
        int rc = check(cases[k].job, t, err, sizeof err);
        if (cases[k].message ? rc != 1 || !strstr(err, cases[k].message) : rc != 0)
            fail_msg("case %zu: rc %d, \"%s\"", k, rc, err);
        free(t);
    }
}

/* A solver that runs the fake one and then rewrites its result with sed
 * expression `edit` (a wrapper, as GRANPACK_SOLVE may name any program). */
static char *lying_solver(const char *dir, const char *edit)
{
    return sched_script(dir, "lying-solve",
                        sched_fmt("#!/bin/sh\n"
                                  "out=\n"
                                  "for a in \"$@\"; do [ \"$prev\" = -o ] && out=$a; prev=$a; done\n"
                                  "'%s' \"$@\"; rc=$?\n"
                                  "[ -n \"$out\" ] && [ -f \"$out\" ] && sed -i -e '%s' \"$out\"\n"
                                  "exit $rc\n",
                                  sched_fake_path(), edit));
}

static void test_run_keeps_a_lying_result_for_inspection_and_never_aggregates_it(void **state)
{
    (void)state;
    static const struct {
        const char *edit, *message;
    } lies[] = {
        /* cJSON_Print writes "key":<TAB>value; a number, not the coarse series' arrays */
        {"s/\"phi\":\t[0-9][0-9.e+-]*/\"phi\":\t1.7/", "$.states[0].phi: 1.7, but it must be in (0, 0.75)"},
        {"s/\"f_slide\":\t[0-9][0-9.e+-]*/\"f_slide\":\t5/", "$.states[0].f_slide: 5, but it must be in [0, 1]"},
        {"0,/\"seed\":\t[0-9]*/s//\"seed\":\t77/", "$.job: not the job sent"},
        {"s/\"index\":\t0/\"index\":\t1000000000/", "index 1000000000, but method I's state 0 is \"final\" index 0"},
    };
    for (size_t k = 0; k < sizeof lies / sizeof lies[0]; k++) {
        char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
        char *camp = sched_campaign(dir, "lie", 1, "1e-3", "\"max_attempts\": 1");
        char *solve = sched_fmt("GRANPACK_SOLVE=%s", lying_solver(dir, lies[k].edit));
        const char *env[] = {"FAKE_SOLVE_MS=10", solve, NULL}, *honest[] = {"FAKE_SOLVE_MS=10", NULL};
        assert_int_equal(sched_gp(db, honest, NULL, "submit", camp, (char *)NULL), 0);
        char *out;
        assert_int_equal(sched_gp(db, env, &out, "run", (char *)NULL), 1);
        if (!strstr(out, lies[k].message))
            fail_msg("case %zu: %s", k, out);
        free(out);
        /* failed with the reason, the result kept in its attempt ... */
        assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed' AND result IS NULL"), 1);
        assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'failed'"
                                           " AND json_valid(result) AND (error LIKE '%, but %'"
                                           " OR error LIKE '%not the job sent%')"),
                         1);
        /* ... and in no table: no state, no row of the CSV */
        assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM states"), 0);
        char *csv = sched_fmt("%s/points.csv", dir);
        assert_int_equal(sched_gp(db, honest, NULL, "export", "--per-job", "-o", csv, (char *)NULL), 0);
        assert_int_equal(sched_count_in_file(csv, "\n"), 1); /* the header only */
        sched_done(dir, db, camp);
    }
}

GP_TEST_MAIN("sched_lying_solver", NULL, NULL,
             cmocka_unit_test(test_numbers_outside_their_physical_range_are_not_believed),
             cmocka_unit_test(test_another_jobs_result_is_not_believed),
             cmocka_unit_test(test_states_must_be_the_methods_in_order),
             cmocka_unit_test(test_run_keeps_a_lying_result_for_inspection_and_never_aggregates_it))
