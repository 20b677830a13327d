/* test_sched_hardening.c: the scheduler against hostile and careless input
 * (issue 17): files that are not files or are too large, results that are
 * huge, repetitive or out of range, campaigns past the limits of
 * common/gp_limits.h.  Each test is the reproducer of one finding: it fails
 * (or hangs, and is then killed and failed) without its fix. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <grp.h>
#include <limits.h>
#include <math.h>
#include <time.h>

#include "run/backend.h"
#include "campaign.h"
#include "gp_limits.h"
#include "result.h"
#include "util.h"
#include "test_sched_util.h"

/* ---- helpers ---- */

/* Runs build/granpack ARGS... like sched_gp, but kills it and fails the test
 * when it runs longer than `seconds` (a reader that never stops). */
static int gp_within(double seconds, const char *db, const char *const *env, char **out, ...)
{
    SCHED_GP_ARGV(argv, db, out);
    char log[] = "/tmp/gp-hard-out-XXXXXX";
    int fd = mkstemp(log);
    assert_true(fd >= 0);
    close(fd);
    pid_t pid = sched_spawn(argv, env, log);
    int rc = sched_wait_for(pid, seconds);
    if (rc < 0) {
        kill(-pid, SIGKILL);
        sched_wait(pid);
    }
    if (out)
        *out = sched_read(log, NULL);
    unlink(log);
    if (rc < 0)
        fail_msg("granpack %s ran for more than %g s", argv[3], seconds);
    return rc;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* A result of n method-I-like states with indices 0..n-1 (index of state
 * `repeat_at` repeats state 0's when repeat_at < n), each `extra` spliced
 * into the state object. */
static char *result_text(size_t n, size_t repeat_at, const char *extra)
{
    size_t cap = 256 + n * (256 + strlen(extra)), at = 0;
    char *t = malloc(cap);
    assert_non_null(t);
    at += (size_t)snprintf(t + at, cap - at, "{\"status\": \"ok\", \"error\": null, \"states\": [");
    for (size_t i = 0; i < n; i++)
        at += (size_t)snprintf(t + at, cap - at,
                               "%s{\"label\": \"s\", \"index\": %zu, \"contacts\": 10,"
                               " \"pressure_applied\": 0.001, \"pressure_measured\": 0.001,"
                               " \"phi\": 0.6, \"z\": 4, \"z_all\": 4, \"rattler_fraction\": 0,"
                               " \"f_slide\": 0, \"t_jam\": 1%s}",
                               i ? "," : "", i == repeat_at ? (size_t)0 : i, extra);
    snprintf(t + at, cap - at, "]}");
    return t;
}

/* Whole jobs (the bound is the solver's, from the parsed job). */
#define JOB_WITH(protocol)                                                                            \
    "{\"n_particles\": 20, \"seed\": 1, \"friction\": 0.2,"                                              \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, \"protocol\": " protocol "}"
static const char method_i_job[] = JOB_WITH("{\"method\": \"I\", \"pressure\": 0.001}");

/* ---- files that are not files, or too large (issue 17 items 3 and 7) ---- */

static void test_read_file_refuses_devices_directories_and_large_files(void **state)
{
    (void)state;
    char err[256], *dir = sched_tmpdir();
    size_t len;
    assert_null(gp_util_read_file("/dev/zero", 1 << 20, &len, err, sizeof err));
    assert_non_null(strstr(err, "not a regular file"));
    assert_null(gp_util_read_file(dir, 1 << 20, &len, err, sizeof err));
    assert_string_equal(err, "is a directory");
    /* a FIFO with no writer: refused at once, never opened (which would block) */
    char *fifo = sched_fmt("%s/fifo", dir);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    alarm(10);
    assert_null(gp_util_read_file(fifo, 1 << 20, &len, err, sizeof err));
    alarm(0);
    assert_non_null(strstr(err, "not a regular file (a FIFO)"));
    /* the limit: max bytes read, max + 1 refused before anything is read */
    char *big = sched_fmt("%s/big", dir);
    int fd = open(big, O_WRONLY | O_CREAT, 0644);
    assert_int_equal(ftruncate(fd, 4097), 0);
    close(fd);
    char *t = gp_util_read_file(big, 4097, &len, err, sizeof err);
    assert_non_null(t);
    assert_int_equal(len, 4097);
    free(t);
    assert_null(gp_util_read_file(big, 4096, &len, err, sizeof err));
    assert_string_equal(err, "too large: 4097 bytes, more than the limit of 4096 bytes");
    /* stat says 0 bytes for /proc files: still read, to the end */
    t = gp_util_read_file("/proc/self/status", 1 << 20, &len, err, sizeof err);
    assert_non_null(t);
    assert_true(len > 0 && strstr(t, "Pid:"));
    sched_done(dir, t, fifo, big);
}

static void test_submit_of_dev_zero_or_a_directory_is_refused_at_once(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    /* /dev/zero: 24 GB read in 30 s before the fix */
    assert_int_equal(gp_within(20, db, NULL, &out, "submit", "/dev/zero", NULL), 2);
    assert_string_equal(out, "/dev/zero: cannot read: not a regular file (a character device)\n");
    free(out);
    assert_int_equal(gp_within(20, db, NULL, &out, "submit", "--dry-run", dir, NULL), 2);
    assert_non_null(strstr(out, ": cannot read: is a directory\n"));
    assert_null(strstr(out, "Input/output error"));
    free(out);
    /* one byte past GP_LIMIT_CAMPAIGN_BYTES (a sparse file: nothing of it is read) */
    char *big = sched_fmt("%s/big.json", dir);
    int fd = open(big, O_WRONLY | O_CREAT, 0644);
    assert_int_equal(ftruncate(fd, GP_LIMIT_CAMPAIGN_BYTES + 1), 0);
    close(fd);
    assert_int_equal(gp_within(20, db, NULL, &out, "submit", big, NULL), 2);
    assert_non_null(strstr(out, "big.json: cannot read: too large: 1048577 bytes, more than the "
                                "limit of 1048576 bytes"));
    assert_int_equal(sched_lines(out), 1);
    free(out);
    assert_false(sched_exists(db)); /* nothing was created */
    sched_done(dir, big, db);
}

/* ---- results (issue 17 item 4) ---- */

/* A one-job campaign whose solver's result is a link to `target`; returns
 * granpack run's exit status with its output in *out. */
static int run_with_result(const char *dir, const char *db, const char *target, char **out)
{
    char *camp = sched_campaign(dir, "res", 1, "1e-3", "\"max_attempts\": 1");
    char *from = sched_fmt("FAKE_SOLVE_RESULT_FROM=%s", target);
    const char *env[] = {"FAKE_SOLVE_MS=10", from, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    int rc = gp_within(60, db, env, out, "run", NULL);
    free(from);
    free(camp);
    return rc;
}

static void test_result_too_large_fails_the_attempt_and_stores_nothing(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *big = sched_fmt("%s/big", dir);
    int fd = open(big, O_WRONLY | O_CREAT, 0644);
    assert_int_equal(ftruncate(fd, GP_LIMIT_RESULT_BYTES + 1), 0);
    close(fd);
    char *out;
    assert_int_equal(run_with_result(dir, db, big, &out), 1);
    assert_non_null(strstr(out, "exit 0 but the result file cannot be read: too large: 67108865 "
                                "bytes, more than the limit of 67108864 bytes"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"
                                       " AND result IS NULL AND error LIKE '%too large%'"), 1);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE result IS NOT NULL"), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM states"), 0);
    sched_done(dir, big, db);
}

static void test_result_that_is_dev_zero_fails_the_attempt_at_once(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    assert_int_equal(run_with_result(dir, db, "/dev/zero", &out), 1);
    assert_non_null(strstr(out, "the result file cannot be read: not a regular file"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), 1);
    sched_done(dir, db);
}

static void test_done_result_is_stored_once(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "once", 2, "1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE result IS NOT NULL"), 2);
    /* not a second copy in attempts.result (a 300 MB result was stored twice) */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'done'"
                                       " AND result IS NULL"), 2);
    sched_done(dir, camp, db);
}

static void test_run_refuses_a_hostile_result_and_stores_nothing_of_it(void **state)
{
    (void)state;
    static const char *const message[] = {
        "result: $.states: 2 states, more than a method I job of this protocol can produce (1)",
        "result: $.states[0].contacts: expected a whole number",
    };
    for (size_t k = 0; k < 2; k++) {
        char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *res = sched_fmt("%s/r.json", dir);
        char *t = k == 0 ? result_text(2, 2, "") /* two states of a method I job */
                         : sched_fmt("{\"status\": \"ok\", \"states\": [{\"contacts\": 7.8e24,"
                                     " \"label\": \"final\", \"index\": 0, \"pressure_measured\": 0.001,"
                                     " \"phi\": 0.6, \"z\": 4, \"z_all\": 4, \"rattler_fraction\": 0,"
                                     " \"f_slide\": 0}]}");
        sched_write(res, t);
        char *out;
        assert_int_equal(run_with_result(dir, db, res, &out), 1);
        if (!strstr(out, message[k]))
            fail_msg("case %zu: %s", k, out);
        free(out);
        assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"
                                           " AND result IS NULL"), 1);
        assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE result IS NOT NULL"), 0);
        assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM states"), 0);
        free(t);
        free(res);
        free(db);
        sched_rm_rf(dir);
        free(dir);
    }
}

static void test_result_parse_is_linear_in_its_states(void **state)
{
    (void)state;
    /* 200 000 states: more than 4 minutes before the fix (every index was
     * compared with every earlier one), well under a second now. */
    size_t n = 200000;
    char *t = result_text(n, n, ""), err[512];
    gp_result r;
    double t0 = now_s();
    assert_int_equal(gp_result_parse(t, &r, err, sizeof err), 0);
    double dt = now_s() - t0;
    assert_int_equal(r.n_states, n);
    gp_result_free(&r);
    free(t);
    printf("parsed %zu states in %.2f s\n", n, dt);
    assert_true(dt < 8.0);
    /* the repeat is still found, and named as before */
    t = result_text(1000, 700, "");
    assert_int_equal(gp_result_parse(t, &r, err, sizeof err), -1);
    assert_string_equal(err, "result: $.states[700].index: 0 repeats");
    free(t);
}

static void test_result_numbers_out_of_range_are_refused(void **state)
{
    (void)state;
    static const struct {
        const char *what, *extra, *message;
    } bad[] = {
        /* spliced before the good fields: cJSON finds the first of repeated keys */
        {"contacts 7.8e24 (UBSan: out of long long's range)", "\"contacts\": 7.8e24",
         "result: $.states[0].contacts: expected a whole number from 0 to 9007199254740992, got 7.7999999999999995e+24"},
        {"negative contacts", "\"contacts\": -1", "$.states[0].contacts: expected a whole number"},
        {"fractional index", "\"index\": 1.5", "$.states[0].index: expected a whole number"},
        {"index past int", "\"index\": 1e10", "$.states[0].index: expected a whole number from 0 to 2147483647"},
        {"phi that overflows", "\"phi\": 1e999", "$.states[0].phi: must be a finite number"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char *t = sched_fmt("{\"status\": \"ok\", \"states\": [{%s, \"label\": \"s\", \"index\": 0,"
                            " \"contacts\": 10, \"pressure_measured\": 0.001, \"phi\": 0.6,"
                            " \"z\": 4, \"z_all\": 4, \"rattler_fraction\": 0, \"f_slide\": 0}]}",
                            bad[k].extra);
        char err[512] = "";
        gp_result r;
        int rc = gp_result_parse(t, &r, err, sizeof err);
        if (rc != -1 || !strstr(err, bad[k].message))
            fail_msg("%s: rc %d, \"%s\"", bad[k].what, rc, err);
        free(t);
    }
}

/* A result of n states labelled as `job`'s protocol labels them (fmt with
 * the index, indices from `first`), its job echoed. */
static char *shaped_result(const char *job, size_t n, const char *fmt, size_t first)
{
    char *t = result_text(n, n, ""), *at;
    for (size_t i = 0; i < n; i++) {
        char from[64], to[64];
        snprintf(from, sizeof from, "\"label\": \"s\", \"index\": %zu,", i);
        snprintf(to, sizeof to, fmt, i + first);
        at = strstr(t, from);
        assert_non_null(at);
        char *next = sched_fmt("%.*s\"label\": \"%s\", \"index\": %zu,%s", (int)(at - t), t, to, i + first,
                               at + strlen(from));
        free(t);
        t = next;
    }
    char *whole = sched_fmt("{\"job\": %s, %s", job, t + 1);
    free(t);
    return whole;
}

static void test_result_with_more_states_than_its_job_is_refused(void **state)
{
    (void)state;
    char err[512], *t = result_text(2, 2, "");
    gp_result r;
    assert_int_equal(gp_result_parse_for_job(t, method_i_job, &r, err, sizeof err), -1);
    assert_string_equal(err, "result: $.states: 2 states, more than a method I job of this "
                             "protocol can produce (1)");
    free(t);
    t = shaped_result(method_i_job, 1, "final", 0);
    assert_int_equal(gp_result_parse_for_job(t, method_i_job, &r, err, sizeof err), 0);
    gp_result_free(&r);
    free(t);
    /* method III: cycles states; IV: steps + 1; V: step 0 and at most
     * ceil(1 / dphi) volume steps (gp_job_max_states) */
    const char *iii5 = JOB_WITH("{\"method\": \"III\", \"p_initial\": 0.1, \"pressure\": 0.001, \"cycles\": 5}");
    const char *iii6 = JOB_WITH("{\"method\": \"III\", \"p_initial\": 0.1, \"pressure\": 0.001, \"cycles\": 6}");
    const char *iv5 = JOB_WITH("{\"method\": \"IV\", \"p_initial\": 0.1, \"pressure\": 0.001, \"steps\": 5}");
    const char *v4 = JOB_WITH("{\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 0.25}");
    const char *v5 = JOB_WITH("{\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 0.2}");
    t = shaped_result(iii5, 6, "cycle %zu", 1);
    assert_int_equal(gp_result_parse_for_job(t, iii5, &r, err, sizeof err), -1);
    free(t);
    t = shaped_result(iii6, 6, "cycle %zu", 1);
    assert_int_equal(gp_result_parse_for_job(t, iii6, &r, err, sizeof err), 0);
    gp_result_free(&r);
    free(t);
    t = shaped_result(iv5, 6, "step %zu", 0);
    assert_int_equal(gp_result_parse_for_job(t, iv5, &r, err, sizeof err), 0);
    gp_result_free(&r);
    free(t);
    t = shaped_result(v4, 6, "step %zu", 0);
    assert_int_equal(gp_result_parse_for_job(t, v4, &r, err, sizeof err), -1); /* 1 + 4 */
    assert_string_equal(err, "result: $.states: 6 states, more than a method V job of this protocol can "
                             "produce (5)");
    free(t);
    t = shaped_result(v5, 6, "step %zu", 0);
    assert_int_equal(gp_result_parse_for_job(t, v5, &r, err, sizeof err), 0); /* 1 + 5 */
    gp_result_free(&r);
    /* a job that does not parse bounds nothing: refused */
    assert_int_equal(gp_result_parse_for_job(t, "{\"protocol\": {\"method\": \"III\"}}", &r, err, sizeof err), -1);
    assert_non_null(strstr(err, "its job does not parse"));
    free(t);
}

static void test_result_of_too_many_values_is_refused_before_parsing(void **state)
{
    (void)state;
    /* 30 MB of "0," is 15 M values: 1.2 GB of cJSON nodes */
    size_t n = 15u << 20;
    char *t = malloc(2 * n + 64);
    assert_non_null(t);
    size_t at = (size_t)sprintf(t, "{\"status\": \"ok\", \"pad\": [");
    for (size_t i = 0; i < n; i++, at += 2)
        memcpy(t + at, "0,", 2);
    strcpy(t + at, "0]}");
    char err[512];
    gp_result r;
    assert_int_equal(gp_result_parse(t, &r, err, sizeof err), -1);
    assert_non_null(strstr(err, "result: too large: "));
    assert_non_null(strstr(err, "values or more, more than the limit of 4194304"));
    free(t);
}

/* ---- campaigns past the limits (issue 17 items 3 and 5) ---- */

/* A campaign whose friction axis is `n_friction` values i * 1e-6 (the last
 * one repeating the first when dup), times `n_pressure` pressures p0 + i * 1e-6. */
static char *axis_campaign_from(size_t n_friction, int dup, size_t n_pressure, int seeds, double p0)
{
    size_t cap = 1024 + 16 * (n_friction + n_pressure), at = 0;
    char *t = malloc(cap);
    assert_non_null(t);
    at += (size_t)snprintf(t + at, cap - at, "{\"name\": \"wide\", \"n_particles\": 20, \"seeds\": %d, "
                           "\"friction\": [", seeds);
    for (size_t i = 0; i < n_friction; i++)
        at += (size_t)snprintf(t + at, cap - at, "%s%.6g", i ? "," : "",
                               dup && i + 1 == n_friction ? 0.0 : (double)i * 1e-6);
    at += (size_t)snprintf(t + at, cap - at, "], \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], "
                           "\"stress\": [\"tri\"]}, \"protocols\": [{\"method\": \"I\", \"pressure\": [");
    for (size_t i = 0; i < n_pressure; i++)
        at += (size_t)snprintf(t + at, cap - at, "%s%.6g", i ? "," : "", p0 + (double)i * 1e-6);
    snprintf(t + at, cap - at, "]}]}");
    return t;
}

static char *axis_campaign(size_t n_friction, int dup, size_t n_pressure, int seeds)
{
    return axis_campaign_from(n_friction, dup, n_pressure, seeds, 1e-3);
}

static void test_dry_run_of_five_million_jobs_is_refused_before_expanding(void **state)
{
    (void)state;
    /* 1000 frictions x 500 pressures x 10 seeds: 1.8 GB and 34 s before the fix */
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *path = sched_fmt("%s/c.json", dir);
    char *t = axis_campaign(1000, 0, 500, 10), *out;
    sched_write(path, t);
    double t0 = now_s();
    assert_int_equal(gp_within(20, db, NULL, &out, "submit", "--dry-run", path, NULL), 2);
    printf("refused in %.2f s\n", now_s() - t0);
    assert_non_null(strstr(out, "c.json: $: the campaign expands to more than 100000 jobs (points x "
                                "seeds), the limit\n"));
    free(out);
    free(t);
    /* at the limit it is valid: 1000 x 100 x 1 */
    t = axis_campaign(1000, 0, 100, 1);
    char err[512];
    gp_campaign c;
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), 0);
    assert_int_equal(c.n_jobs, GP_LIMIT_CAMPAIGN_JOBS);
    gp_campaign_free(&c);
    free(t);
    t = axis_campaign(1000, 0, 101, 1);
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
    sched_done(dir, t, path, db);
}

static void test_long_axes_are_checked_in_n_log_n(void **state)
{
    (void)state;
    /* 100 000 distinct values with a repeat at the end: 5e9 comparisons of
     * every pair before the fix; the same message now */
    size_t n = 100000;
    char *t = axis_campaign(n, 1, 1, 1), err[512];
    assert_true(strlen(t) < GP_LIMIT_CAMPAIGN_BYTES);
    gp_campaign c;
    double t0 = now_s();
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
    double dt = now_s() - t0;
    printf("duplicate found in %.2f s\n", dt);
    assert_string_equal(err, "c.json: $.friction[99999]: duplicate value 0 (also at index 0)");
    assert_true(dt < 2.0);
    free(t);
    /* every p_initial against every pressure: against the largest, once */
    t = sched_fmt("{\"name\": \"p\", \"n_particles\": 20, \"seeds\": 1, \"friction\": [0.2],"
                  " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                  " \"protocols\": [{\"method\": \"II\", \"p_initial\": [0.5, 0.2, 0.3],"
                  " \"pressure\": [0.1, 0.25, 0.2]}]}");
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
    assert_string_equal(err, "c.json: $.protocols[0].p_initial[1]: must exceed every pressure of the "
                             "entry (0.20000000000000001 <= pressure 0.25)");
    free(t);
}

static void test_scheduler_limits_are_one_line_errors(void **state)
{
    (void)state;
    static const struct {
        const char *field, *message;
    } bad[] = {
        {"\"seeds\": 10001", "c.json: $.seeds: must be from 1 to 10000 (got 10001)"},
        {"\"seeds\": 1, \"max_attempts\": 101", "c.json: $.max_attempts: must be from 1 to 100 (got 101)"},
        /* 1e308 was accepted, and (int)ceil(1e308 / 60) dropped Slurm's --time */
        {"\"seeds\": 1, \"time_limit\": 1e308",
         "c.json: $.time_limit: must be > 0 and at most 31622400 (got 1e+308)"},
        /* rules only the solver's parser knows: refused at submit, not as a failed job */
        {"\"seeds\": 1, \"jamming\": {\"max_time\": 1e8, \"check_interval\": 1}",
         "c.json: $.protocols[0]: granpack-solve would refuse a job of this entry: job: $.jamming.check_interval: "
         "max_time / check_interval is 100000000 jamming checks per stage, more than 10000000: raise "
         "jamming.check_interval or lower jamming.max_time"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char *t = sched_fmt("{\"name\": \"l\", \"n_particles\": 20, %s, \"friction\": [0.2],"
                            " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                            " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", bad[k].field);
        char err[512];
        gp_campaign c;
        assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
        assert_string_equal(err, bad[k].message);
        free(t);
    }
    /* 1000 cycles of 10^4-bin histograms: a result past GP_LIMIT_RESULT_BYTES */
    char err[512];
    gp_campaign c;
    assert_int_equal(gp_campaign_parse("{\"name\": \"l\", \"n_particles\": 20, \"seeds\": 1, \"friction\": [0.2],"
                                       " \"histogram_bins\": 10000, \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0],"
                                       " \"stress\": [\"tri\"]}, \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]},"
                                       " {\"method\": \"III\", \"p_initial\": [0.1], \"pressure\": [1e-3], \"cycles\": [1000]}]}",
                                       "c.json", &c, err, sizeof err), -1);
    printf("  %s\n", err);
    assert_non_null(strstr(err, "c.json: $.protocols[1]: granpack-solve would refuse a job of this entry: job: "));
    assert_non_null(strstr(err, "histogram_bins"));
    /* what an older granpack may have stored still gives Slurm a limit */
    assert_int_equal(gp_backend_slurm_minutes(1e308), 527040);
    assert_int_equal(gp_backend_slurm_minutes(GP_LIMIT_TIME_LIMIT), 527040);
    assert_int_equal(gp_backend_slurm_minutes(61), 2);
    assert_int_equal(gp_backend_slurm_minutes(0), 0);
    assert_int_equal(gp_backend_slurm_minutes(NAN), 0);
}

/* ---- names and strings (issue 17 item 7) ---- */

/* A valid one-point campaign with `name` (JSON text, quoted) and `extra`. */
static char *named_campaign(const char *name, const char *extra)
{
    return sched_fmt("{\"name\": %s, \"n_particles\": 20, \"seeds\": 2, \"friction\": [0.2],"
                     " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                     " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]%s}", name, extra);
}

static void test_name_with_nul_does_not_merge_into_another_campaign(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *a = sched_fmt("%s/a.json", dir), *b = sched_fmt("%s/b.json", dir), *out;
    /* before the fix "a\u0000b" read as "a": its point was added to campaign a */
    char *ta = named_campaign("\"a\"", "");
    char *tb = sched_fmt("{\"name\": \"a\\u0000b\", \"n_particles\": 20, \"seeds\": 2, \"friction\": [0.3],"
                   " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                   " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}");
    sched_write(a, ta);
    sched_write(b, tb);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", a, NULL), 0);
    assert_int_equal(sched_gp(db, NULL, &out, "submit", b, NULL), 2);
    assert_non_null(strstr(out, "b.json: $.name: a string holds \\u0000 (a NUL character), which is "
                                "not allowed\n"));
    assert_int_equal(sched_lines(out), 1);
    free(out);
    /* campaign "a" is as it was: its one point and two jobs */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM campaigns"), 1);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 2);
    /* any string, any key: the path of the first one */
    char err[512];
    gp_campaign c;
    char *t = named_campaign("\"n\"", ", \"jamming\": {\"max_time\\u0000x\": 5}");
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
    assert_string_equal(err, "c.json: $.jamming.max_time: a string holds \\u0000 (a NUL character), "
                             "which is not allowed");
    free(t);
    t = named_campaign("\"n\"", ", \"description\": [\"x\", \"ok \\\\u0000 is text\", \"y\\u0000\"]");
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
    assert_string_equal(err, "c.json: $.description[2]: a string holds \\u0000 (a NUL character), "
                             "which is not allowed");
    sched_done(dir, t, ta, tb, a, b, db);
}

static void test_name_and_description_lengths_are_limited(void **state)
{
    (void)state;
    char name[GP_LIMIT_NAME_CHARS + 4], err[1024];
    memset(name, 'n', sizeof name);
    name[0] = '"';
    name[GP_LIMIT_NAME_CHARS + 1] = '"';
    name[GP_LIMIT_NAME_CHARS + 2] = '\0';
    gp_campaign c;
    char *t = named_campaign(name, "");
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), 0);
    assert_int_equal(strlen(c.name), GP_LIMIT_NAME_CHARS);
    gp_campaign_free(&c);
    free(t);
    name[GP_LIMIT_NAME_CHARS + 1] = 'n';
    name[GP_LIMIT_NAME_CHARS + 2] = '"';
    name[GP_LIMIT_NAME_CHARS + 3] = '\0';
    t = named_campaign(name, "");
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "c.json: $.name: must be 1 to 100 letters"));
    free(t);
    char *desc = malloc(GP_LIMIT_STRING_CHARS + 16);
    assert_non_null(desc);
    memset(desc, 'd', GP_LIMIT_STRING_CHARS + 1);
    desc[GP_LIMIT_STRING_CHARS + 1] = '\0';
    char *extra = sched_fmt(", \"description\": \"%s\"", desc);
    t = named_campaign("\"n\"", extra);
    assert_int_equal(gp_campaign_parse(t, "c.json", &c, err, sizeof err), -1);
    assert_string_equal(err, "c.json: $.description: longer than 4096 characters");
    free(t);
    free(extra);
    free(desc);
}

/* ---- every error one line (issue 17 item 7) ---- */

static void test_errors_quoting_control_characters_are_one_line(void **state)
{
    (void)state;
    char out[64];
    gp_util_one_line("a\nb\r\x1b[31m\tc\x7f", out, sizeof out);
    assert_string_equal(out, "a\\nb\\r\\x1b[31m\\tc\\x7f");
    gp_util_one_line("abcdef", out, 4); /* truncates, never splits an escape */
    assert_string_equal(out, "abc");
    gp_util_one_line("ab\n", out, 4);
    assert_string_equal(out, "ab");

    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *path = sched_fmt("%s/nl.json", dir);
    char *t = named_campaign("\"two\\nlines\"", ""), *text;
    sched_write(path, t);
    assert_int_equal(sched_gp(db, NULL, &text, "submit", path, NULL), 2);
    assert_non_null(strstr(text, "nl.json: $.name: must be 1 to 100 letters"));
    assert_non_null(strstr(text, "(got \"two\\nlines\")\n"));
    assert_int_equal(sched_lines(text), 1);
    free(text);
    /* a stored error (the solver's words) printed by status */
    char *camp = sched_campaign(dir, "st", 1, "1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    sched_sql_exec(db, "UPDATE jobs SET state = 'failed', failures = 1,"
                   " error = 'first line' || char(10) || 'second line'");
    assert_int_equal(sched_gp(db, NULL, &text, "status", NULL), 0);
    assert_non_null(strstr(text, "  failed: job 1 (st seed 1, 1 attempt): first line\\nsecond line\n"));
    sched_done(dir, text, camp, t, path, db);
}

/* ---- secrets (issue 17 item 7) ---- */

static void test_show_escapes_controls_that_reorder_text(void **state)
{
    (void)state;
    static const char *const cases[][2] = {
        {"evil\xe2\x80\xaetxt.exe", "evil\\u202etxt.exe"},         /* right-to-left override */
        {"a\xe2\x81\xa6" "b\xe2\x81\xa9" "c", "a\\u2066b\\u2069c"}, /* isolates */
        {"\xe2\x80\x8f\xd8\x9c\xc2\x85", "\\u200f\\u061c\\u0085"}, /* RLM, ALM, C1 NEL */
        {"mean \xc2\xb1 SD \xe2\x80\xa6", "mean \xc2\xb1 SD \xe2\x80\xa6"}, /* other UTF-8 stays */
        {"cut \xe2\x80", "cut \xe2\x80"},                           /* a truncated sequence */
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char out[256];
        gp_util_one_line(cases[k][0], out, sizeof out);
        assert_string_equal(out, cases[k][1]);
    }
    /* show printed a campaign file's name with its override as it was */
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "rlo", 1, "1e-3", NULL), *evil = sched_fmt("%s/evil\xe2\x80\xaenosj.json", dir);
    assert_int_equal(rename(camp, evil), 0);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", evil, NULL), 0);
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--campaign", "rlo", NULL), 0);
    assert_non_null(strstr(out, "evil\\u202enosj.json"));
    assert_null(strstr(out, "\xe2\x80\xae"));
    free(out);
    sched_done(dir, db, camp, evil);
}

static void test_urls_in_messages_hide_their_credentials(void **state)
{
    (void)state;
    static const char *const cases[][2] = {
        {"https://user:secret@hooks.example/services/x?token=abc#frag", "https://hooks.example"},
        {"http://127.0.0.1:6820", "http://127.0.0.1:6820"},
        {"http://u@h/p@q", "http://h"}, /* an '@' after the host is the path's */
        {"http://h/p#top", "http://h"},
        /* a Slack-style webhook: the token is the path */
        {"https://hooks.slack.com/services/T0000/B0000/XXXXSECRETXXXX", "https://hooks.slack.com"},
        /* malformed: none of it is shown */
        {"u:p@host", "(a URL not of the form scheme://host)"},
        {"http://user:secret@", "(a URL not of the form scheme://host)"},
        {"://secret@h", "(a URL not of the form scheme://host)"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char out[256];
        gp_util_redact_url(cases[k][0], out, sizeof out);
        assert_string_equal(out, cases[k][1]);
    }
    /* the webhook's failure, logged as the run goes on: no password, no token */
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "hook", 1, "1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(gp_within(60, db, env, &out, "run", "--notify",
                               "http://user:secret@127.0.0.1:1/hook?token=abc", NULL), 0);
    assert_non_null(strstr(out, "notification to http://127.0.0.1:1 failed"));
    assert_null(strstr(out, "secret"));
    assert_null(strstr(out, "abc"));
    free(out);
    char *camp2 = sched_campaign(dir, "hook2", 1, "1e-3", NULL);
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp2, NULL), 0);
    free(camp2);
    assert_int_equal(gp_within(60, db, env, &out, "run", "--notify",
                               "http://127.0.0.1:1/services/T0000/B0000/XXXXSECRETXXXX", NULL), 0);
    assert_non_null(strstr(out, "notification to http://127.0.0.1:1 failed"));
    assert_null(strstr(out, "XXXXSECRETXXXX"));
    free(out);
    assert_int_equal(sched_gp(db, env, &out, "run", "--notify", "ftp://user:secret@h/", NULL), 2);
    assert_non_null(strstr(out, "not \"ftp://h\""));
    assert_null(strstr(out, "secret"));
    free(out);
    assert_int_equal(sched_gp(db, env, &out, "run", "--notify", "user:secret@h/token", NULL), 2);
    assert_non_null(strstr(out, "not \"(a URL not of the form scheme://host)\""));
    assert_null(strstr(out, "secret"));
    free(out);
    /* slurmrestd's: a submission that cannot connect (a new job, queued) */
    free(camp);
    camp = sched_campaign(dir, "rest", 1, "1e-3", NULL);
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    const char *jwt[] = {"SLURM_JWT=x", NULL};
    assert_int_equal(gp_within(60, db, jwt, &out, "run", "--campaign", "rest", "--backend", "slurm",
                               "--slurm-rest", "http://user:secret@127.0.0.1:1", NULL), 1);
    assert_non_null(strstr(out, "slurmrestd http://127.0.0.1:1 POST /slurm/v0.0.38/job/submit: "));
    assert_null(strstr(out, "secret"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE error LIKE '%secret%'"), 0);
    /* what slurm_tasks.via stores of a --slurm-rest URL: no password, query or fragment */
    static const char *const stored[][2] = {
        {"http://user:secret@127.0.0.1:6820/api?token=abc#x", "http://127.0.0.1:6820/api"},
        {"http://127.0.0.1:6820", "http://127.0.0.1:6820"},
        {"sbatch", "sbatch"},
    };
    for (size_t k = 0; k < sizeof stored / sizeof stored[0]; k++) {
        char v[256];
        gp_util_url_without_secrets(stored[k][0], v, sizeof v);
        assert_string_equal(v, stored[k][1]);
    }
    sched_done(dir, camp, db);
}

static void test_solvers_do_not_get_the_slurm_token(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *log = sched_fmt("%s/solve.log", dir);
    char *camp = sched_campaign(dir, "jwt", 1, "1e-3", NULL);
    char *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    const char *env[] = {"FAKE_SOLVE_MS=10", "SLURM_JWT=not-for-solvers", log_env, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    assert_int_equal(sched_count_in_file(log, "SLURM_JWT unset"), 1);
    assert_int_equal(sched_count_in_file(log, "SLURM_JWT set"), 0);
    /* nor one that a Slurm task runs (sbatch's --export=ALL passes the token on) */
    char *prefix = sched_fmt("%s/c1-task", dir), *job = sched_fmt("%s.job.json", prefix);
    char *script = sched_fmt("%s/array.sh", dir), solver[PATH_MAX];
    assert_non_null(realpath(SCHED_FAKE, solver));
    char *text = sched_fmt("#!/granpack slurm-task\nsolver\t%s\ntask\t%s\n", solver, prefix);
    sched_write(script, text);
    sched_write(job, "{\"seed\": 1, \"protocol\": {\"method\": \"I\", \"pressure\": 0.001}}");
    /* 300 ms: a task without a limit line runs its solver to the end, never
     * stops it (it once did after a millisecond). */
    const char *task_env[] = {"FAKE_SOLVE_MS=300", "SLURM_JWT=not-for-solvers", "SLURM_ARRAY_TASK_ID=0",
                              log_env, NULL};
    char *argv[] = {SCHED_GRANPACK, "slurm-task", script, NULL};
    assert_int_equal(sched_run(argv, task_env, NULL), 0);
    char *end = sched_read(sched_fmt("%s.end.json", prefix), NULL);
    assert_non_null(end);
    assert_non_null(strstr(end, "\"timed_out\":false"));
    assert_non_null(strstr(end, "\"exit_code\":0"));
    free(end);
    assert_int_equal(sched_count_in_file(log, "SLURM_JWT unset"), 2);
    assert_int_equal(sched_count_in_file(log, "SLURM_JWT set"), 0);
    sched_done(dir, text, script, job, prefix, log_env, camp, log, db);
}

/* ---- a read-only database (issue 17 item 7) ---- */

/* Runs granpack --db DB ARGS... where nothing may be written: as root (for
 * whom file modes do not count) as the user nobody, else as ourselves, the
 * directory and the database having been made read-only by the caller. */
static int drop_privileges(const void *arg)
{
    (void)arg;
    if (fchmod(1, 0666) != 0) /* the output file, which the user nobody must write */
        return -1;
    return geteuid() == 0 && (setgroups(0, NULL) != 0 || setgid(65534) != 0 || setuid(65534) != 0);
}

static int gp_unprivileged(const char *db, char **out, ...)
{
    SCHED_GP_ARGV(argv, db, out);
    return sched_run_with(argv, drop_privileges, NULL, out);
}

static void test_reading_commands_work_on_a_read_only_database(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "ro", 2, "1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    char *report_dir = sched_tmpdir();
    assert_int_equal(chmod(report_dir, 0777), 0);
    char *report_out = sched_fmt("%s/r", report_dir);
    assert_int_equal(chmod(db, 0444), 0);
    assert_int_equal(chmod(dir, 0555), 0);
    if (geteuid() == 0)
        printf("(as root: the read-only commands run as the user nobody, for whom modes count)\n");
    /* before the fix: "prepare: attempt to write a readonly database", exit 1 */
    assert_int_equal(gp_unprivileged(db, &out, "status", NULL), 0);
    assert_non_null(strstr(out, "ro "));
    free(out);
    assert_int_equal(gp_unprivileged(db, &out, "table", NULL), 0);
    assert_non_null(strstr(out, "2/2"));
    free(out);
    assert_int_equal(gp_unprivileged(db, &out, "export", NULL), 0);
    assert_non_null(strstr(out, "\r\nro,I,0.2,0.001,"));
    free(out);
    int rc = gp_unprivileged(db, &out, "report", "-o", report_out, NULL);
    if (rc != 0 || strstr(out, "readonly"))
        fail_msg("report: exit %d: %s", rc, out);
    free(out);
    /* nothing was created next to it (no -wal, no -shm) */
    char *wal = sched_fmt("%s-wal", db), *shm = sched_fmt("%s-shm", db);
    assert_false(sched_exists(wal));
    assert_false(sched_exists(shm));
    /* and a command that writes still says it cannot */
    assert_int_equal(gp_unprivileged(db, &out, "cancel", "--all", NULL), 1);
    assert_non_null(strstr(out, "readonly"));
    free(out);
    assert_int_equal(chmod(dir, 0755), 0);
    free(wal);
    free(shm);
    free(report_out);
    sched_rm_rf(report_dir);
    sched_done(dir, report_dir, camp, db);
}

static void test_a_wal_that_cannot_be_read_is_refused_not_shown_stale(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "wal", 2, "1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    /* A change that is only in the -wal: both jobs cancelled. */
    sqlite3 *h;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    assert_int_equal(sqlite3_exec(h, "PRAGMA wal_autocheckpoint = 0; UPDATE jobs SET state = 'cancelled'", NULL,
                                  NULL, NULL), SQLITE_OK);
    /* The copy of the database and its -wal, without its -shm, on a read-only "mount". */
    char *ro = sched_tmpdir(), *copy = sched_fmt("%s/g.db", ro);
    char *argv_db[] = {"/bin/cp", db, copy, NULL}, *argv_wal[] = {"/bin/cp", sched_fmt("%s-wal", db),
                                                                   sched_fmt("%s-wal", copy), NULL};
    assert_int_equal(sched_run(argv_db, NULL, NULL), 0);
    assert_int_equal(sched_run(argv_wal, NULL, NULL), 0);
    sqlite3_close(h);
    assert_true(sched_exists(sched_fmt("%s-wal", copy)));
    assert_int_equal(chmod(copy, 0444), 0);
    assert_int_equal(chmod(sched_fmt("%s-wal", copy), 0444), 0);
    assert_int_equal(chmod(ro, 0555), 0);
    /* It showed both jobs queued, and an export of nothing, exit 0. */
    assert_int_equal(gp_unprivileged(copy, &out, "status", NULL), 1);
    if (!strstr(out, "g.db: its -wal holds changes that cannot be read here") || strstr(out, "queued  "))
        fail_msg("%s", out);
    free(out);
    assert_int_equal(gp_unprivileged(copy, &out, "export", NULL), 1);
    free(out);
    assert_false(sched_exists(sched_fmt("%s-shm", copy)));
    assert_int_equal(chmod(ro, 0755), 0);
    sched_rm_rf(ro);
    sched_done(dir, ro, camp, db, copy);
}

/* ---- empty lists (issue 17 item 7: qsort and bsearch with NULL and 0) ---- */

/* A directory of stand-ins for sbatch (takes the script, answers job id
 * 4242), squeue (lists nothing: every task long gone), scancel, scontrol. */
static char *fake_slurm(const char *dir)
{
    char *bin = sched_fmt("%s/bin", dir);
    assert_int_equal(mkdir(bin, 0755), 0);
    static const char *const tools[][2] = {
        {"sbatch", "#!/bin/sh\ncat >/dev/null\necho 4242\n"},
        {"squeue", "#!/bin/sh\nexit 0\n"},
        {"scancel", "#!/bin/sh\nexit 0\n"},
        {"scontrol", "#!/bin/sh\nexit 1\n"},
    };
    for (size_t k = 0; k < 4; k++) {
        char *f = sched_fmt("%s/%s", bin, tools[k][0]);
        sched_write(f, tools[k][1]);
        assert_int_equal(chmod(f, 0755), 0);
        free(f);
    }
    return bin;
}

static void test_slurm_listing_nothing_is_no_crash(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *bin = fake_slurm(dir), *out;
    char *camp = sched_campaign(dir, "gone", 1, "1e-3", "\"max_attempts\": 1");
    char *path = sched_fmt("PATH=%s:%s", bin, getenv("PATH"));
    const char *env[] = {path, "GRANPACK_SLURM_POLL_SECONDS=0.2", "GRANPACK_SLURM_LOST_SECONDS=0.5", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    /* before the fix: SIGSEGV in strtok (squeue's empty answer was NULL),
     * and qsort and bsearch were given NULL */
    assert_int_equal(gp_within(60, db, env, &out, "run", "--backend", "slurm", NULL), 1);
    assert_non_null(strstr(out, "lost: Slurm task 4242_0 ended (no longer listed) without an end record"));
    assert_null(strstr(out, "runtime error"));
    sched_done(dir, out, path, camp, bin, db);
}

/* Issue 28 item 2: Slurm lists a task as COMPLETED before its end record is
 * visible here (a shared filesystem's attribute cache, emulated: the task
 * runs 1.5 s after squeue first says it is over).  It was lost at once, and
 * its attempt charged; it gets GRANPACK_SLURM_END_GRACE_SECONDS. */
static void test_a_completed_slurm_task_whose_end_record_lags_is_not_lost(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *bin = fake_slurm(dir), *out;
    char granpack[PATH_MAX];
    assert_non_null(realpath(SCHED_GRANPACK, granpack));
    char *sbatch = sched_fmt("%s/sbatch", bin), *done = sched_fmt("%s/task.done", dir);
    sched_write(sbatch, sched_fmt("#!/bin/sh\n"
                                  "cat >'%s/script'\n"
                                  "(sleep 1.5; SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_JOB_ID=4242 '%s' slurm-task"
                                  " '%s/script'; : >'%s') </dev/null >'%s/task.log' 2>&1 &\n"
                                  "echo 4242\n",
                                  dir, granpack, dir, done, dir));
    char *squeue = sched_fmt("%s/squeue", bin);
    sched_write(squeue, "#!/bin/sh\necho '4242|0|4242|COMPLETED|x'\n");
    char *camp = sched_campaign(dir, "lag", 1, "1e-3", "\"max_attempts\": 1");
    char *path = sched_fmt("PATH=%s:%s", bin, getenv("PATH"));
    const char *env[] = {path, "FAKE_SOLVE_MS=10", "GRANPACK_SLURM_POLL_SECONDS=0.2",
                         "GRANPACK_SLURM_END_GRACE_SECONDS=30", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    int rc = gp_within(60, db, env, &out, "run", "--backend", "slurm", NULL);
    for (int i = 0; i < 300 && !sched_exists(done); i++) /* the task, whatever the runner did */
        sched_sleep(0.1);
    if (rc != 0 || sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'") != 1)
        fail_msg("exit %d: %s", rc, out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts"), 1);
    sched_done(dir, out, path, camp, bin, db, sbatch, squeue, done);
}

static void test_runner_left_holding_nothing_stops_its_solver(void **state)
{
    (void)state;
    /* Its one job cancelled, the runner's heartbeat renews no lease: the
     * list of the jobs it holds is empty (NULL), and bsearch must not see
     * it (UBSan: "null pointer passed as argument 2"). */
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *log = sched_fmt("%s/run.log", dir);
    char *camp = sched_campaign(dir, "cancel", 1, "1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=20000", "GRANPACK_LEASE_SECONDS=0.4", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", NULL};
    pid_t pid = sched_spawn(argv, env, log);
    for (int i = 0; i < 500 && sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'") != 1; i++)
        sched_sleep(0.02);
    assert_int_equal(sched_gp(db, NULL, NULL, "cancel", "--all", NULL), 0);
    int rc = sched_wait_for(pid, 30);
    if (rc < 0)
        kill(-pid, SIGKILL), sched_wait(pid);
    char *out = sched_read(log, NULL);
    if (rc != 0 || !strstr(out, "stopped: its job was cancelled or reclaimed") || strstr(out, "runtime error"))
        fail_msg("exit %d: %s", rc, out);
    sched_done(dir, out, camp, log, db);
}

/* ---- stored data bounded (issue 17: any loop or allocation driven by it) ---- */

static void test_campaign_grown_by_submissions_stays_within_the_job_limit(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *path = sched_fmt("%s/w.json", dir);
    /* 600 frictions x 100 pressures: 60 000 jobs, then with other pressures:
     * --extend only adds, so a file of other points is refused and a
     * campaign holds no more jobs than its newest file expands to. */
    char *t = axis_campaign(600, 0, 100, 1);
    sched_write(path, t);
    free(t);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", path, NULL), 0);
    t = axis_campaign_from(600, 0, 100, 1, 2e-3); /* the same name, other points */
    sched_write(path, t);
    free(t);
    sched_gp_says(db, 2, "w.json: --extend only adds jobs, and this file leaves out 60000 of the jobs "
                         "campaign \"wide\" has; nothing was written",
                  "submit", "--extend", path, NULL);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 60000);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM points"), 60000);
    sched_done(dir, path, db);
}

static void test_report_refuses_a_huge_stored_result_unparsed(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "old", 1, "1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    /* as an older granpack stored it: 5 M values (400 MB of cJSON nodes) */
    sched_sql_exec(db, "UPDATE jobs SET result = '{\"states\": [' ||"
                   " replace(hex(zeroblob(5000000)), '00', '0,') || '0]}'");
    sched_reseal(db);
    char *report = sched_fmt("%s/report", dir);
    assert_int_equal(gp_within(60, db, NULL, &out, "report", "-o", report, NULL), 1);
    assert_non_null(strstr(out, "job 1: stored result larger than the limits (67108864 bytes, "
                                "4194304 values)"));
    sched_done(dir, out, report, camp, db);
}

GP_TEST_MAIN("sched_hardening", NULL, NULL,
             cmocka_unit_test(test_read_file_refuses_devices_directories_and_large_files),
             cmocka_unit_test(test_submit_of_dev_zero_or_a_directory_is_refused_at_once),
             cmocka_unit_test(test_result_too_large_fails_the_attempt_and_stores_nothing),
             cmocka_unit_test(test_result_that_is_dev_zero_fails_the_attempt_at_once),
             cmocka_unit_test(test_done_result_is_stored_once),
             cmocka_unit_test(test_run_refuses_a_hostile_result_and_stores_nothing_of_it),
             cmocka_unit_test(test_result_parse_is_linear_in_its_states),
             cmocka_unit_test(test_result_numbers_out_of_range_are_refused),
             cmocka_unit_test(test_result_with_more_states_than_its_job_is_refused),
             cmocka_unit_test(test_result_of_too_many_values_is_refused_before_parsing),
             cmocka_unit_test(test_dry_run_of_five_million_jobs_is_refused_before_expanding),
             cmocka_unit_test(test_long_axes_are_checked_in_n_log_n),
             cmocka_unit_test(test_scheduler_limits_are_one_line_errors),
             cmocka_unit_test(test_name_with_nul_does_not_merge_into_another_campaign),
             cmocka_unit_test(test_name_and_description_lengths_are_limited),
             cmocka_unit_test(test_errors_quoting_control_characters_are_one_line),
             cmocka_unit_test(test_show_escapes_controls_that_reorder_text),
             cmocka_unit_test(test_urls_in_messages_hide_their_credentials),
             cmocka_unit_test(test_solvers_do_not_get_the_slurm_token),
             cmocka_unit_test(test_reading_commands_work_on_a_read_only_database),
             cmocka_unit_test(test_a_wal_that_cannot_be_read_is_refused_not_shown_stale),
             cmocka_unit_test(test_slurm_listing_nothing_is_no_crash),
             cmocka_unit_test(test_a_completed_slurm_task_whose_end_record_lags_is_not_lost),
             cmocka_unit_test(test_runner_left_holding_nothing_stops_its_solver),
             cmocka_unit_test(test_campaign_grown_by_submissions_stays_within_the_job_limit),
             cmocka_unit_test(test_report_refuses_a_huge_stored_result_unparsed))
