/* test_limits: the limits of solver/gp_limits.h are enforced.  Every file the
 * solver reads (a job, a LAMMPS data file) is refused in one line, exit 2,
 * when it is not a regular file (a directory, a FIFO, /dev/zero) or larger
 * than its limit (a sparse file), before it is read: such files used to be
 * read for ever.  Each run of granpack-solve here has an alarm, so that a
 * reader that loops fails the test instead of hanging it. */
#include <fcntl.h>
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>

#include "gp_limits.h"
#include "lammps_io.h"
#include "lmp_compare.h"
#include "run_capture.h"
#include "solve_job.h"

static char dir[256];

static int make_dir(void **state)
{
    (void)state;
    return gp_test_tempdir(dir, sizeof dir);
}

static int remove_dir(void **state)
{
    (void)state;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* Seconds any one run may take: each here is refused at once. */
#define RUN_ALARM 20

/* Runs argv with stdout to /dev/null and stderr into err; the child is
 * killed by SIGALRM after `seconds` (an alarm survives exec).  Returns the
 * exit status, or -1 - signal when it was killed. */
static int run_with_alarm(char *const argv[], unsigned seconds, char *err, size_t len)
{
    char path[] = "/tmp/granpack-limits-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 1);
        dup2(fd, 2);
        alarm(seconds);
        execv(argv[0], argv);
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    lseek(fd, 0, SEEK_SET);
    ssize_t n = read(fd, err, len - 1);
    err[n > 0 ? n : 0] = '\0';
    close(fd);
    unlink(path);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1 - WTERMSIG(status);
}

/* granpack-solve ARGS exits 2 at once with one line naming `path` and
 * holding `why`. */
static void expect_refused(char *const argv[], const char *path, const char *why)
{
    char err[4096];
    int rc = run_with_alarm(argv, RUN_ALARM, err, sizeof err);
    printf("  -> exit %d: %s", rc, err);
    if (rc == -1 - SIGALRM)
        printf("  (still reading after %d s)\n", RUN_ALARM);
    assert_int_equal(rc, 2);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, why));
}

static void expect_job_file_refused(const char *path, const char *why)
{
    char *argv[] = {"build/granpack-solve", (char *)path, "-o", "/dev/null", NULL};
    expect_refused(argv, path, why);
}

static void expect_data_file_refused(const char *path, const char *why)
{
    char *argv[] = {"build/granpack-solve", "--data", (char *)path, "--steps", "1", NULL};
    expect_refused(argv, path, why);
}

/* A FIFO with no writer, and sparse files of `bytes` (all zero). */
static void make_fifo(const char *name, char *path, size_t len)
{
    snprintf(path, len, "%s/%s", dir, name);
    unlink(path);
    assert_int_equal(mkfifo(path, 0600), 0);
}

static void make_sparse(const char *name, off_t bytes, char *path, size_t len)
{
    snprintf(path, len, "%s/%s", dir, name);
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    assert_true(fd >= 0);
    close(fd);
    assert_int_equal(truncate(path, bytes), 0);
}

/* --- files that are not regular, or too large ----------------------------- */

static void test_job_file_that_is_not_a_regular_file_is_refused(void **state)
{
    (void)state;
    char fifo[512];
    expect_job_file_refused("/dev/zero", "character device");
    expect_job_file_refused(dir, "directory");
    make_fifo("job.fifo", fifo, sizeof fifo);
    expect_job_file_refused(fifo, "FIFO");
}

static void test_job_file_larger_than_its_limit_is_refused_before_it_is_read(void **state)
{
    (void)state;
    char big[512], small[512];
    make_sparse("big.json", GP_LIMIT_JOB_BYTES + 1, big, sizeof big);
    expect_job_file_refused(big, "more than the 1048576 a job file may have");
    /* Within the limit, but zeros: not a text file. */
    make_sparse("zeros.json", 1000, small, sizeof small);
    expect_job_file_refused(small, "NUL byte");
}

static void test_data_file_that_is_not_a_regular_file_is_refused(void **state)
{
    (void)state;
    char fifo[512];
    expect_data_file_refused("/dev/zero", "character device");
    expect_data_file_refused(dir, "directory");
    make_fifo("data.fifo", fifo, sizeof fifo);
    expect_data_file_refused(fifo, "FIFO");
}

static void test_data_file_larger_than_its_limit_is_refused_before_it_is_read(void **state)
{
    (void)state;
    char big[512], zeros[512], where[600];
    make_sparse("big.data", GP_LIMIT_DATA_BYTES + 1, big, sizeof big);
    expect_data_file_refused(big, "more than the 1073741824 a data file may have");
    /* Within the limit, but zeros: the first line is neither read to its
     * end nor taken for a title. */
    make_sparse("zeros.data", 10L << 20, zeros, sizeof zeros);
    snprintf(where, sizeof where, "%s:1: a NUL byte", zeros);
    expect_data_file_refused(zeros, where);
}

static void test_data_file_lines_longer_than_the_limit_are_refused(void **state)
{
    (void)state;
    /* A title line too: it used to be read to its end however long. */
    char path[512], where[600];
    size_t n = GP_LIMIT_LINE_CHARS + 2;
    char *text = malloc(n + 200);
    memset(text, 't', n);
    snprintf(text + n, 200, "\n\n1 atoms\n0 5 xlo xhi\n0 5 ylo yhi\n0 5 zlo zhi\n\nAtoms\n\n1 1 1 1 1 1 1\n");
    snprintf(path, sizeof path, "%s/long_title.data", dir);
    gp_test_write_text(path, text);
    snprintf(where, sizeof where, "%s:1: line longer than %d", path, GP_LIMIT_LINE_CHARS);
    expect_data_file_refused(path, where);
    /* Exactly at the limit, the title is read. */
    text[GP_LIMIT_LINE_CHARS] = '\n';
    memmove(text + GP_LIMIT_LINE_CHARS + 1, text + n, strlen(text + n) + 1);
    gp_test_write_text(path, text);
    gp_box box;
    gp_particles p;
    char err[512];
    memset(&p, 0, sizeof p);
    int rc = gp_lammps_read_data(path, &box, &p, err, sizeof err);
    if (rc)
        printf("  %s\n", err);
    assert_int_equal(rc, 0);
    assert_int_equal(p.n, 1);
    gp_particles_free(&p);
    free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_job_file_that_is_not_a_regular_file_is_refused),
        cmocka_unit_test(test_job_file_larger_than_its_limit_is_refused_before_it_is_read),
        cmocka_unit_test(test_data_file_that_is_not_a_regular_file_is_refused),
        cmocka_unit_test(test_data_file_larger_than_its_limit_is_refused_before_it_is_read),
        cmocka_unit_test(test_data_file_lines_longer_than_the_limit_are_refused),
    };
    return cmocka_run_group_tests(tests, make_dir, remove_dir);
}
