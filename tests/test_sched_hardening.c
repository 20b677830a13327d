/* test_sched_hardening.c: the scheduler against hostile and careless input
 * (issue 17): files that are not files or are too large, results that are
 * huge, repetitive or out of range, campaigns past the limits of
 * solver/gp_limits.h.  Each test is the reproducer of one finding: it fails
 * (or hangs, and is then killed and failed) without its fix. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "campaign.h"
#include "gp_limits.h"
#include "util.h"
#include "test_sched_util.h"

/* ---- helpers ---- */

/* Runs build/granpack ARGS... like sched_gp, but kills it and fails the test
 * when it runs longer than `seconds` (a reader that never stops). */
static int gp_within(double seconds, const char *db, const char *const *env, char **out, ...)
{
    char *argv[16] = {SCHED_GRANPACK, "--db", (char *)db};
    int n = 3;
    va_list ap;
    va_start(ap, out);
    for (char *a; n < 15 && (a = va_arg(ap, char *));)
        argv[n++] = a;
    va_end(ap);
    argv[n] = NULL;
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

/* The number of lines of a message ("a\n" is one). */
static int lines(const char *text)
{
    int n = 0;
    for (const char *p = text; p && *p; p++)
        n += *p == '\n';
    return n;
}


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
    free(t);
    free(fifo);
    free(big);
    sched_rm_rf(dir);
    free(dir);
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
    assert_int_equal(lines(out), 1);
    free(out);
    assert_false(sched_exists(db)); /* nothing was created */
    free(big);
    free(db);
    sched_rm_rf(dir);
    free(dir);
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
    free(big);
    free(db);
    sched_rm_rf(dir);
    free(dir);
}

static void test_result_that_is_dev_zero_fails_the_attempt_at_once(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    assert_int_equal(run_with_result(dir, db, "/dev/zero", &out), 1);
    assert_non_null(strstr(out, "the result file cannot be read: not a regular file"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), 1);
    free(db);
    sched_rm_rf(dir);
    free(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_read_file_refuses_devices_directories_and_large_files),
        cmocka_unit_test(test_submit_of_dev_zero_or_a_directory_is_refused_at_once),
        cmocka_unit_test(test_result_too_large_fails_the_attempt_and_stores_nothing),
        cmocka_unit_test(test_result_that_is_dev_zero_fails_the_attempt_at_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
