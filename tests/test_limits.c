/* test_limits: the limits of common/gp_limits.h are enforced.  Every file the
 * solver reads (a job, a LAMMPS data file) is refused in one line, exit 2,
 * when it is not a regular file (a directory, a FIFO, /dev/zero) or larger
 * than its limit (a sparse file), before it is read: such files used to be
 * read for ever.  A data file's atoms far outside the cell, tilts out of
 * range and atom counts past the limit or the file's length are refused with
 * the file and line; the wrap into the cell ends for any coordinate and gives
 * what the repeated wrap gave, bit for bit.  A real result, with every
 * number at its longest, fits the bound gp_job_parse holds every job to
 * (GP_LIMIT_RESULT_BYTES), and method V stops within the states the bound
 * counts.  A cell far larger than its spheres (a dilute phi0, a vast data
 * file cell) is set up within bounded memory.  Each run of granpack-solve here
 * has an alarm, so that a reader that loops fails the test instead of hanging
 * it. */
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
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>
#include "test_main.h"

#include "exit_codes.h"
#include "coarse.h"
#include "gp_limits.h"
#include "integrate.h"
#include "job.h"
#include "job_json.h"
#include "lammps_io.h"
#include "lmp_compare.h"
#include "run_capture.h"
#include "sim_fixture.h"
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

/* Address space of a run, when not 0 (bytes); not under AddressSanitizer,
 * whose shadow memory takes terabytes of it. */
static rlim_t run_memory;
#if defined(__SANITIZE_ADDRESS__)
#define UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UNDER_ASAN 1
#endif
#endif
#ifndef UNDER_ASAN
#define UNDER_ASAN 0
#endif

/* Runs argv with stdout to /dev/null and stderr into err; the child is
 * killed by SIGALRM after `seconds` (an alarm survives exec), and has at
 * most run_memory of address space.  Returns the exit status, or -1 -
 * signal when it was killed. */
static void limit_child(const void *arg)
{
    if (run_memory && !UNDER_ASAN) {
        struct rlimit lim = {run_memory, run_memory};
        setrlimit(RLIMIT_AS, &lim);
    }
    alarm(*(const unsigned *)arg);
}

static int run_with_alarm(char *const argv[], unsigned seconds, char *err, size_t len)
{
    return gp_test_run_stderr_with(argv, limit_child, &seconds, err, len);
}

/* The message of the last expect_refused. */
static const char *last_err;

/* granpack-solve ARGS exits 2 at once with one line naming `path` and
 * holding `why`. */
static void expect_refused(char *const argv[], const char *path, const char *why)
{
    static char err[4096];
    int rc = run_with_alarm(argv, RUN_ALARM, err, sizeof err);
    printf("  -> exit %d: %s", rc, err);
    if (rc == -1 - SIGALRM)
        printf("  (still reading after %d s)\n", RUN_ALARM);
    assert_int_equal(rc, 2);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, why));
    last_err = err;
}

static void expect_job_file_refused(const char *path, const char *why)
{
    char out[512];
    snprintf(out, sizeof out, "%s/refused.result.json", dir);
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", (char *)path, "-o", out, NULL};
    expect_refused(argv, path, why);
}

static void expect_data_file_refused(const char *path, const char *why)
{
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", (char *)path, "--steps", "1", NULL};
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

/* A result asked onto something that is not a regular file is written into
 * it: a temporary file renamed over it would replace a FIFO, or /dev/null
 * itself when the solver runs as root (it did, under this test's first
 * version, which wrote its results to /dev/null). */
static void test_result_onto_a_fifo_is_written_into_it(void **state)
{
    (void)state;
    char fifo[512], job[512];
    make_fifo("result.fifo", fifo, sizeof fifo);
    snprintf(job, sizeof job, "%s/bad.json", dir);
    /* 20 spheres: the cell soon gets too thin for the list, a quick run-time
     * error (exit 3: every run repeats it) that still writes a result. */
    gp_test_write_text(job, "{\"n_particles\": 20, \"seed\": 1, \"friction\": 0.2, \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"},"
                            " \"protocol\": {\"method\": \"I\", \"pressure\": 0.01}}");
    int rd = open(fifo, O_RDONLY | O_NONBLOCK); /* a reader, so the solver's open does not block */
    assert_true(rd >= 0);
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", job, "-o", fifo, NULL};
    char err[4096];
    int rc = run_with_alarm(argv, RUN_ALARM, err, sizeof err);
    printf("  -> exit %d: %s", rc, err);
    assert_int_equal(rc, GP_SOLVE_EXIT_DETERMINISTIC);
    char got[8192];
    ssize_t n = read(rd, got, sizeof got - 1);
    close(rd);
    got[n > 0 ? n : 0] = '\0';
    struct stat sb;
    assert_int_equal(lstat(fifo, &sb), 0);
    assert_true(S_ISFIFO(sb.st_mode));
    assert_non_null(strstr(got, "\"status\":\"error\""));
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
    gp_test_read_data(path, &box, &p);
    assert_int_equal(p.n, 1);
    gp_particles_free(&p);
    free(text);
}


/* --- a data file's cell, atoms and counts --------------------------------- */

#define DATA_HEAD(natoms, tilt) \
    "title\n\n" natoms " atoms\n0 5 xlo xhi\n0 5 ylo yhi\n0 5 zlo zhi\n" tilt "\nAtoms\n\n"

static void write_data(const char *name, const char *text, char *path, size_t len)
{
    snprintf(path, len, "%s/%s", dir, name);
    gp_test_write_text(path, text);
}

/* The data file is refused with FILE:LINE: and `why`, in the library and
 * by granpack-solve --data (which used to spin in the wrap for these). */
static void expect_data_refused_at(const char *name, const char *text, int line, const char *why)
{
    char path[512], where[600], err[512];
    write_data(name, text, path, sizeof path);
    snprintf(where, sizeof where, "%s:%d: ", path, line);
    expect_data_file_refused(path, where);
    assert_non_null(strstr(last_err, why));
    gp_box box;
    gp_particles p;
    memset(&p, 0, sizeof p);
    assert_int_equal(gp_lammps_read_data(path, &box, &p, 1, err, sizeof err), -1);
    assert_non_null(strstr(err, where));
}

static void expect_data_read(const char *name, const char *text, int natoms)
{
    char path[512];
    write_data(name, text, path, sizeof path);
    gp_box box;
    gp_particles p;
    gp_test_read_data(path, &box, &p);
    assert_int_equal(p.n, natoms);
    gp_particles_free(&p);
}

static void test_data_file_atom_far_outside_the_cell_is_refused(void **state)
{
    (void)state;
    expect_data_refused_at("far_x.data", DATA_HEAD("2", "") "1 1 1 1 1 1 1\n2 1 1 1 1e17 3 3\n", 11,
                           "periods outside the cell along x");
    expect_data_refused_at("far_z.data", DATA_HEAD("1", "") "1 1 1 1 1 1 -1e17\n", 10,
                           "periods outside the cell along z");
    /* 512 periods away either side is read (and wrapped by setup). */
    expect_data_read("near.data", DATA_HEAD("2", "") "1 1 1 1 -2560 1 1\n2 1 1 1 1 1 2564.9\n", 2);
    expect_data_refused_at("just_past.data", DATA_HEAD("1", "") "1 1 1 1 1 -2560.5 1\n", 10,
                           "periods outside the cell along y");
}

static void test_data_file_tilt_out_of_range_is_refused(void **state)
{
    (void)state;
    /* Named at the tilt line (7), though checked once the lengths are known. */
    expect_data_refused_at("tilt_xy.data", DATA_HEAD("1", "1e12 0 0 xy xz yz") "1 1 1 1 1 1 1\n", 7,
                           "tilt xy = 1e+12 is out of range");
    expect_data_refused_at("tilt_yz.data", DATA_HEAD("1", "0 0 -5.5 xy xz yz") "1 1 1 1 1 1 1\n", 7,
                           "tilt yz = -5.5 is out of range");
    expect_data_read("tilt_limit.data", DATA_HEAD("1", "5 -5 5 xy xz yz") "1 1 1 1 1 1 1\n", 1);
    /* Lengths the solver cannot compute with. */
    expect_data_refused_at("huge_box.data",
                           "title\n\n1 atoms\n-1e308 1e308 xlo xhi\n0 5 ylo yhi\n0 5 zlo zhi\n\nAtoms\n\n"
                           "1 1 1 1 1 1 1\n",
                           4, "box length inf is too large");
    expect_data_refused_at("tiny_box.data",
                           "title\n\n1 atoms\n0 5 xlo xhi\n0 1e-310 ylo yhi\n0 5 zlo zhi\n\nAtoms\n\n"
                           "1 1 1 1 1 1 1\n",
                           5, "is too small");
}

static void test_data_file_atom_counts_past_the_limit_or_the_file_are_refused(void **state)
{
    (void)state;
    expect_data_refused_at("many.data", DATA_HEAD("1000001", "") "1 1 1 1 1 1 1\n", 3,
                           "number of atoms must be 1..1000000");
    /* Within the limit, but more atoms than the file has lines for: refused
     * before the rows are allocated. */
    expect_data_refused_at("few_lines.data", DATA_HEAD("1000000", "") "1 1 1 1 1 1 1\n", 3,
                           "1000000 atoms cannot be in a file of");
}

/* --- the wrap into the cell ----------------------------------------------- */

/* gp_sim_wrap as it was: LAMMPS's pbc repeated until in [0, 1). */
static void old_wrap(const gp_box *box, double x[3])
{
    double f[3];
    gp_box_to_frac(box, x, f);
    for (int a = 0; a < 3; a++) {
        while (f[a] < 0.0)
            f[a] += 1.0;
        while (f[a] >= 1.0) {
            f[a] -= 1.0;
            if (f[a] < 0.0)
                f[a] = 0.0;
        }
    }
    gp_box_from_frac(box, f, x);
}

static void tilted_sim(gp_sim *s, int n)
{
    memset(s, 0, sizeof *s);
    double lo[3] = {-1.25, 0.5, 2.0}, hi[3] = {3.5, 4.75, 5.5};
    gp_box_set(&s->box, lo, hi, 1.5, -1.0, 0.75);
    assert_int_equal(gp_particles_alloc(&s->p, n), 0);
}

static void test_wrap_gives_the_repeated_wrap_bit_for_bit(void **state)
{
    (void)state;
    enum { N = 200000 };
    gp_sim s;
    tilted_sim(&s, N);
    double (*want)[3] = malloc(N * sizeof *want);
    srand(7);
    for (int i = 0; i < N; i++) {
        double f[3], x[3];
        for (int a = 0; a < 3; a++) {
            /* Up to 4 periods away, and near the faces (the rounding cases). */
            double u = (double)rand() / RAND_MAX;
            switch (i % 4) {
            case 0: f[a] = -4.0 + 9.0 * u; break;
            case 1: f[a] = (rand() % 9 - 4) + 1e-17 * (u - 0.5); break;
            case 2: f[a] = nextafter((double)(rand() % 9 - 4), (u < 0.5) ? -INFINITY : INFINITY); break;
            default: f[a] = (rand() % 9 - 4) * (1.0 + 1e-16 * (u - 0.5)); break;
            }
        }
        gp_box_from_frac(&s.box, f, x);
        s.p.x[i] = want[i][0] = x[0];
        s.p.y[i] = want[i][1] = x[1];
        s.p.z[i] = want[i][2] = x[2];
        old_wrap(&s.box, want[i]);
    }
    gp_sim_wrap(&s);
    int differ = 0;
    for (int i = 0; i < N; i++)
        differ += memcmp(&s.p.x[i], &want[i][0], sizeof(double)) != 0 ||
                  memcmp(&s.p.y[i], &want[i][1], sizeof(double)) != 0 ||
                  memcmp(&s.p.z[i], &want[i][2], sizeof(double)) != 0;
    printf("  %d of %d positions differ from the repeated wrap\n", differ, N);
    assert_int_equal(differ, 0);
    free(want);
    gp_sim_free(&s);
}

static void test_wrap_ends_for_any_coordinate(void **state)
{
    (void)state;
    /* The repeated wrap never ended for these (f + 1 == f from 2^53 on). */
    const double far[] = {1e17, -1e17, 1e300, -1e300, 4503599627370497.5, -9007199254740993.0};
    enum { N = sizeof far / sizeof far[0] };
    gp_sim s;
    tilted_sim(&s, N + 2);
    for (int i = 0; i < N; i++) {
        s.p.x[i] = far[i];
        s.p.y[i] = 1.0;
        s.p.z[i] = -far[i];
    }
    s.p.x[N] = INFINITY, s.p.y[N] = s.p.z[N] = 3.0;
    s.p.x[N + 1] = NAN, s.p.y[N + 1] = s.p.z[N + 1] = 3.0;
    alarm(RUN_ALARM); /* a wrap that loops ends the test binary */
    gp_sim_wrap(&s);
    alarm(0);
    for (int i = 0; i < N; i++) {
        double x[3] = {s.p.x[i], s.p.y[i], s.p.z[i]}, f[3];
        gp_box_to_frac(&s.box, x, f);
        for (int a = 0; a < 3; a++)
            assert_true(f[a] > -1e-9 && f[a] < 1.0 + 1e-9);
    }
    assert_true(isnan(s.p.x[N]) && isnan(s.p.x[N + 1]));
    gp_sim_free(&s);
}

/* --- the result's size ---------------------------------------------------- */

/* The longest number job_run.c prints: %.17g of a negative subnormal. */
#define LONGEST_NUMBER -1.2345678901234567e-308

static void inflate_numbers(cJSON *item)
{
    for (cJSON *c = item->child; c; c = c->next) {
        if (cJSON_IsNumber(c) || cJSON_IsNull(c)) {
            /* A null stands for a number that was not finite. */
            cJSON *n = cJSON_CreateNumber(LONGEST_NUMBER);
            if (c->string)
                n->string = strdup(c->string);
            cJSON_ReplaceItemViaPointer(item, c, n);
            c = n;
        } else {
            inflate_numbers(c);
        }
    }
}

/* Every state's coarse series (coarse.h) as long as a stage of the job's
 * longest can make it. */
static void lengthen_coarse_series(cJSON *r, const gp_job *job)
{
    int most = gp_coarse_max_samples(gp_job_stage_steps(job));
    cJSON *st;
    cJSON_ArrayForEach(st, cJSON_GetObjectItem(r, "states"))
    {
        cJSON *c = cJSON_GetObjectItem(st, "coarse_series"), *col;
        cJSON_ArrayForEach(col, c)
        {
            assert_true(cJSON_GetArraySize(col) <= most);
            while (cJSON_GetArraySize(col) < most)
                cJSON_AddItemToArray(col, cJSON_CreateNumber(0));
        }
    }
}

/* The result with every number but the job echo's at its longest, every
 * coarse series as long as it can be, "error"
 * and "protocol_end" the longest strings they can be (255 characters that
 * cJSON escapes to 6 bytes each) and the echo as the solver prints it: the
 * longest result of these states.  Its length with the newline. */
static size_t worst_case_length(const cJSON *result, const gp_job *job)
{
    cJSON *r = cJSON_Duplicate(result, 1);
    lengthen_coarse_series(r, job);
    cJSON *echo = gp_job_to_json(job);
    char *echo_text = cJSON_PrintUnformatted(echo);
    char controls[256];
    memset(controls, 1, 255);
    controls[255] = '\0';
    cJSON_DeleteItemFromObject(r, "job");
    cJSON_DeleteItemFromObject(r, "error");
    cJSON_DeleteItemFromObject(r, "protocol_end");
    inflate_numbers(r);
    cJSON_AddRawToObject(r, "job", echo_text);
    cJSON_AddStringToObject(r, "error", controls);
    cJSON_AddStringToObject(r, "protocol_end", controls);
    char *text = cJSON_PrintUnformatted(r);
    size_t n = strlen(text) + 1;
    free(text);
    free(echo_text);
    cJSON_Delete(echo);
    cJSON_Delete(r);
    return n;
}

/* Runs the job and checks its result against gp_job_max_result_bytes: the
 * result as written, and its worst case, fit, and the bound is not loose by
 * more than 2 kB.  Returns the result (delete it). */
static cJSON *solve_within_bound(const char *name, const char *text)
{
    gp_job job;
    char err[512], path[600];
    int rc = gp_job_parse(text, name, &job, err, sizeof err);
    if (rc)
        printf("  %s\n", err);
    assert_int_equal(rc, 0);
    cJSON *result;
    rc = gp_test_solve(dir, name, text, NULL, &result, err, sizeof err);
    if (rc)
        printf("  exit %d: %s", rc, err);
    assert_int_equal(rc, 0);
    assert_non_null(result);
    snprintf(path, sizeof path, "%s/%s.result.json", dir, name);
    char *written = gp_test_slurp(path);
    size_t actual = strlen(written), worst = worst_case_length(result, &job);
    double bound = gp_job_max_result_bytes(&job);
    int states = cJSON_GetArraySize(cJSON_GetObjectItem(result, "states"));
    printf("  %d states (at most %.0f): %zu bytes written, %zu at worst, bound %.0f\n", states,
           gp_job_max_states(&job), actual, worst, bound);
    assert_true(states <= gp_job_max_states(&job));
    assert_true((double)actual <= bound);
    assert_true((double)worst <= bound);
    assert_true(bound - (double)worst < 2048.0);
    free(written);
    gp_job_free(&job);
    return result;
}

#define RESULT_HEAD                                                                                        \
    "{\"n_particles\": 60, \"seed\": 3, \"friction\": 0.2, \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.1, " \
    "\"stress\": \"tri\"}, "

static void test_real_results_fit_the_bound_on_their_size(void **state)
{
    (void)state;
    char text[2048];
    snprintf(text, sizeof text,
             RESULT_HEAD "\"protocol\": {\"method\": \"III\", \"p_initial\": 0.1, \"pressure\": 0.01, \"cycles\": 3}, "
                         "\"histogram_bins\": 50, \"output\": {\"time_series\": \"%s/bound.ts\", "
                         "\"final_data\": \"%s/bound.data\"}}",
             dir, dir);
    cJSON_Delete(solve_within_bound("bound_iii", text));
    cJSON_Delete(solve_within_bound("bound_iv", RESULT_HEAD "\"protocol\": {\"method\": \"IV\", \"p_initial\": 0.1, "
                                                            "\"pressure\": 0.01, \"steps\": 2}}"));
}

/* Method V makes at most ceil(1 / dphi) volume steps, the states the bound
 * counts, even from a packing denser than phi = 1 (p_initial 3 gives 2.85),
 * which used to be dilated on while it stayed jammed. */
static void test_method_v_stops_within_the_states_of_the_bound(void **state)
{
    (void)state;
    cJSON *r = solve_within_bound(
        "bound_v", "{\"n_particles\": 200, \"seed\": 1, \"friction\": 0.0, \"barostat\": {\"pdamp\": 2.25, "
                   "\"drag\": 0.5, \"stress\": \"iso\"}, \"protocol\": {\"method\": \"V\", \"p_initial\": 3, "
                   "\"dphi\": 0.45}, \"dt\": 0.01, \"phi0\": 0.3, \"initial\": {\"placement\": \"overlapping\"}, "
                   "\"jamming\": {\"max_time\": 1500, \"window\": 50, \"check_interval\": 5}}");
    const cJSON *states = cJSON_GetObjectItem(r, "states");
    double phi0 = cJSON_GetNumberValue(cJSON_GetObjectItem(cJSON_GetArrayItem(states, 0), "phi"));
    const char *end = cJSON_GetStringValue(cJSON_GetObjectItem(r, "protocol_end"));
    printf("  phi %.3f at p_initial; %s\n", phi0, end ? end : "(no protocol_end)");
    assert_true(phi0 > 1.0 + 3 * 0.45); /* so that it stays jammed */
    assert_int_equal(cJSON_GetArraySize(states), 1 + 3);
    assert_non_null(end);
    assert_int_equal(strncmp(end, "stopped after 3 volume steps", 28), 0);
    cJSON_Delete(r);
}

/* --- cells far larger than their spheres ---------------------------------- */

#define TWO_GB ((rlim_t)2 << 30)

/* N = 2000 at phi0 = 1e-6: a cube 1015 d wide.  The placement grid had a
 * bin per d^3 (4 GB) and the neighbour grid 780^3 bins (2 GB, and as much
 * again to sort by them); both are capped per sphere, and the run gets as
 * far as its physics takes it within 2 GB. */
static void test_dilute_job_is_set_up_within_bounded_memory(void **state)
{
    (void)state;
    char path[512], out[600], err[4096];
    snprintf(path, sizeof path, "%s/dilute.json", dir);
    snprintf(out, sizeof out, "%s/dilute.result.json", dir);
    gp_test_write_text(path, "{\"n_particles\": 2000, \"seed\": 1, \"friction\": 0.2, \"barostat\": {\"pdamp\": 2.25, "
                             "\"drag\": 0.0, \"stress\": \"tri\"}, \"protocol\": {\"method\": \"I\", \"pressure\": "
                             "1e-2}, \"phi0\": 1e-6, \"jamming\": {\"max_time\": 10}}");
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", path, "-o", out, NULL};
    run_memory = TWO_GB;
    int rc = run_with_alarm(argv, RUN_ALARM, err, sizeof err);
    run_memory = 0;
    printf("  -> exit %d: %s", rc, err);
    assert_null(strstr(err, "out of memory"));
    assert_int_equal(rc, GP_SOLVE_EXIT_DETERMINISTIC); /* the physics of so dilute a start fails it (every run), not memory */
    char *result = gp_test_slurp(out);
    assert_non_null(result);
    assert_non_null(strstr(result, "\"status\":\"error\""));
    free(result);
}

/* Two spheres in a cell 2000 d wide: the grid had 1024^3 bins (4 GB, and
 * 27 * 10^9 bin visits per rebuild); it is capped per sphere.  In one 10^10
 * wide, the bin count was converted to int before it was capped (undefined:
 * -fsanitize=float-cast-overflow reports it). */
static void test_vast_data_file_cell_is_set_up_within_bounded_memory(void **state)
{
    (void)state;
    static const char *const lengths[] = {"2000", "1e10"};
    for (int k = 0; k < 2; k++) {
        char path[512], text[512], err[4096];
        snprintf(text, sizeof text,
                 "title\n\n2 atoms\n0 %s xlo xhi\n0 %s ylo yhi\n0 %s zlo zhi\n\nAtoms\n\n"
                 "1 1 1 1 1 1 1\n2 1 1 1 1.9 1.2 1\n",
                 lengths[k], lengths[k], lengths[k]);
        write_data(k ? "vaster.data" : "vast.data", text, path, sizeof path);
        char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", path, "--steps", "20", "--stress", "none", NULL};
        run_memory = TWO_GB;
        int rc = run_with_alarm(argv, RUN_ALARM, err, sizeof err);
        run_memory = 0;
        printf("  %s: exit %d: %s%s", lengths[k], rc, err, err[0] ? "" : "\n");
        assert_int_equal(rc, 0);
    }
}

/* Values that made doubles into ints out of their range (undefined: a
 * build with -fsanitize=float-cast-overflow, which -fsanitize=undefined
 * leaves out in GCC, reported them): a jamming window of 2e301 checks (20
 * tau, a check every 1e-300 tau) and a phi0 of 1e-300 (a cube 1e100 wide,
 * of 1e100 placement bins a side).  Each runs to its outcome: the window is
 * never filled, and the cell collapses. */
static void test_extreme_job_values_run_to_their_outcome(void **state)
{
    (void)state;
    static const struct {
        const char *name, *fields, *outcome;
    } cases[] = {
        {"window", "\"jamming\": {\"max_time\": 600, \"window\": 20, \"check_interval\": 1e-300}",
         "did not jam within max_time 600 tau"},
        {"phi0", "\"phi0\": 1e-300, \"jamming\": {\"max_time\": 1}", "periodic cell thinner than"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char job[1024], err[4096];
        snprintf(job, sizeof job,
                 "{\"n_particles\": 60, \"seed\": 1, \"friction\": 0.2, \"barostat\": {\"pdamp\": 2.25, \"drag\": "
                 "0.0, \"stress\": \"tri\"}, \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}, %s}",
                 cases[k].fields);
        cJSON *r;
        int rc = gp_test_solve(dir, cases[k].name, job, NULL, &r, err, sizeof err);
        printf("  %s: exit %d: %s", cases[k].name, rc, err);
        assert_int_equal(rc, GP_SOLVE_EXIT_DETERMINISTIC);
        assert_int_equal(gp_test_count_lines(err), 1);
        assert_non_null(strstr(err, cases[k].outcome));
        assert_non_null(r);
        cJSON_Delete(r);
    }
}

GP_TEST_MAIN("limits", make_dir, remove_dir,
             cmocka_unit_test(test_job_file_that_is_not_a_regular_file_is_refused),
             cmocka_unit_test(test_result_onto_a_fifo_is_written_into_it),
             cmocka_unit_test(test_job_file_larger_than_its_limit_is_refused_before_it_is_read),
             cmocka_unit_test(test_data_file_that_is_not_a_regular_file_is_refused),
             cmocka_unit_test(test_data_file_larger_than_its_limit_is_refused_before_it_is_read),
             cmocka_unit_test(test_data_file_lines_longer_than_the_limit_are_refused),
             cmocka_unit_test(test_data_file_atom_far_outside_the_cell_is_refused),
             cmocka_unit_test(test_data_file_tilt_out_of_range_is_refused),
             cmocka_unit_test(test_data_file_atom_counts_past_the_limit_or_the_file_are_refused),
             cmocka_unit_test(test_wrap_gives_the_repeated_wrap_bit_for_bit),
             cmocka_unit_test(test_wrap_ends_for_any_coordinate),
             cmocka_unit_test(test_real_results_fit_the_bound_on_their_size),
             cmocka_unit_test(test_method_v_stops_within_the_states_of_the_bound),
             cmocka_unit_test(test_dilute_job_is_set_up_within_bounded_memory),
             cmocka_unit_test(test_vast_data_file_cell_is_set_up_within_bounded_memory),
             cmocka_unit_test(test_extreme_job_values_run_to_their_outcome))
