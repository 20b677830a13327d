/* test_provenance.c: every result says what made it (solver/include/provenance.h,
 * schemas/result.schema.json "provenance"), both programs print the build's
 * revision, and a checkpoint written by another solver revision is refused
 * by name and the job starts afresh with the same numbers.  The other
 * revision is a second build of the same sources
 * (GP_BUILD_DIR/tests/tools/granpack-solve-other, Makefile). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include "test_main.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "isa.h"
#include "provenance.h"
#include "run_capture.h"
#include "solve_job.h"

#define SOLVER GP_BUILD_DIR "/granpack-solve"
#define OTHER_SOLVER GP_BUILD_DIR "/tests/tools/granpack-solve-other"

/* Long enough (a few seconds) to be stopped part way. */
static const char *const long_job =
    "{\"n_particles\": 400, \"seed\": 3, \"friction\": 0.2,"
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 1, \"stress\": \"tri\"},"
    " \"protocol\": {\"method\": \"III\", \"p_initial\": 1e-1, \"pressure\": 1e-3, \"cycles\": 6}}";

static char dir[] = "/tmp/granpack-test-XXXXXX";

static const char *string_of(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(v) ? v->valuestring : NULL;
}

/* YYYY-MM-DDTHH:MM:SSZ, as a time; -1 when it is not that. */
static time_t utc_of(const char *s)
{
    struct tm tm;
    memset(&tm, 0, sizeof tm);
    const char *end = s ? strptime(s, "%Y-%m-%dT%H:%M:%SZ", &tm) : NULL;
    return end && !*end ? timegm(&tm) : (time_t)-1;
}

static void test_a_result_records_the_build_that_made_it(void **state)
{
    (void)state;
    const char *job = "{\"n_particles\": 60, \"seed\": 1, \"friction\": 0.2,"
                      " \"barostat\": {\"pdamp\": 2.25, \"drag\": 1, \"stress\": \"tri\"},"
                      " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}}";
    const char *const extra[] = {"--threads", "2", NULL};
    cJSON *r = NULL;
    char err[4096];
    time_t before = time(NULL);
    assert_int_equal(gp_test_solve(dir, "prov", job, extra, &r, err, sizeof err), 0);
    time_t after = time(NULL);
    assert_non_null(r);
    const cJSON *p = cJSON_GetObjectItemCaseSensitive(r, "provenance");
    assert_true(cJSON_IsObject(p));
    /* The revision this test was built with is the solver's: one build. */
    assert_string_equal(string_of(p, "revision"), gp_provenance_revision());
    assert_true(strlen(gp_provenance_revision()) > 0);
    assert_string_equal(string_of(p, "compiler"), gp_provenance_compiler());
    assert_string_equal(string_of(p, "flags"), gp_provenance_flags());
    assert_string_equal(string_of(p, "isa"), gp_isa_name(gp_isa_active()));
    assert_int_equal((int)gp_test_number(p, "threads"), 2);
    assert_string_equal(string_of(p, "cjson_version"), gp_provenance_cjson_version());
    assert_string_equal(string_of(p, "gsl_version"), gp_provenance_gsl_version());
    char host[256], cpu[256];
    gp_provenance_host(host, sizeof host);
    gp_provenance_cpu(cpu, sizeof cpu);
    assert_string_equal(string_of(p, "host"), host);
    assert_string_equal(string_of(p, "cpu"), cpu);
    time_t started = utc_of(string_of(p, "started")), ended = utc_of(string_of(p, "ended"));
    printf("  revision %s, %s .. %s on %s (%s)\n", string_of(p, "revision"), string_of(p, "started"),
           string_of(p, "ended"), host, cpu);
    assert_true(started != (time_t)-1 && ended != (time_t)-1);
    assert_true(before - 1 <= started && started <= ended && ended <= after + 1);
    cJSON_Delete(r);
}

/* The first line of `prog --version` that starts with "revision: ". */
static void revision_printed(const char *prog, char *out, size_t len)
{
    char cmd[512];
    snprintf(cmd, sizeof cmd, "%s --version", prog);
    FILE *f = popen(cmd, "r");
    assert_non_null(f);
    char line[512];
    out[0] = '\0';
    while (fgets(line, sizeof line, f))
        if (strncmp(line, "revision: ", 10) == 0 && !out[0])
            snprintf(out, len, "%.*s", (int)strcspn(line + 10, "\n"), line + 10);
    assert_int_equal(pclose(f), 0);
}

static void test_both_programs_print_the_revision(void **state)
{
    (void)state;
    char got[256], want[300];
    revision_printed(SOLVER, got, sizeof got);
    assert_string_equal(got, gp_provenance_revision());
    revision_printed(GP_BUILD_DIR "/granpack", got, sizeof got);
    assert_string_equal(got, gp_provenance_revision());
    revision_printed(OTHER_SOLVER, got, sizeof got);
    snprintf(want, sizeof want, "%s-other", gp_provenance_revision());
    assert_string_equal(got, want);
}

/* Runs `solver JOB -o RESULT --checkpoint CKPT`; with `stop` it is sent
 * SIGTERM once it has written a checkpoint (it then writes a last one and
 * exits 75).  Returns the exit status; stderr into err. */
static int run_with_checkpoint(const char *solver, const char *name, int stop, char *err, size_t len)
{
    char job[512], result[512], ckpt[512], log[512];
    snprintf(job, sizeof job, "%s/%s.json", dir, name);
    snprintf(result, sizeof result, "%s/%s.result.json", dir, name);
    snprintf(ckpt, sizeof ckpt, "%s/%s.ckpt", dir, name);
    snprintf(log, sizeof log, "%s/%s.stderr", dir, name);
    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        if (!freopen("/dev/null", "w", stdout) || !freopen(log, "w", stderr))
            _exit(127);
        execl(solver, solver, job, "-o", result, "--checkpoint", ckpt, "--checkpoint-interval", "0.05",
              (char *)NULL);
        _exit(127);
    }
    struct stat sb;
    for (int k = 0; stop && k < 6000 && stat(ckpt, &sb) != 0; k++) {
        struct timespec d = {0, 10000000L};
        nanosleep(&d, NULL);
    }
    if (stop)
        kill(pid, SIGTERM);
    int status = 0;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    char *text = gp_test_slurp(log);
    snprintf(err, len, "%s", text ? text : "");
    free(text);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static char *states_of(const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s.result.json", dir, name);
    cJSON *r = gp_test_read_json(path);
    char *states = cJSON_PrintUnformatted(cJSON_GetObjectItemCaseSensitive(r, "states"));
    cJSON_Delete(r);
    assert_non_null(states);
    return states;
}

static void test_a_checkpoint_of_another_revision_starts_the_job_afresh(void **state)
{
    (void)state;
    char err[4096], path[512];
    /* The uninterrupted run. */
    snprintf(path, sizeof path, "%s/whole.json", dir);
    gp_test_write_text(path, long_job);
    assert_int_equal(run_with_checkpoint(SOLVER, "whole", 0, err, sizeof err), 0);
    char *want = states_of("whole");
    /* The other build stops part way and leaves its checkpoint... */
    snprintf(path, sizeof path, "%s/cross.json", dir);
    gp_test_write_text(path, long_job);
    int rc = run_with_checkpoint(OTHER_SOLVER, "cross", 1, err, sizeof err);
    snprintf(path, sizeof path, "%s/cross.ckpt", dir);
    struct stat sb;
    if (rc != 75 || stat(path, &sb) != 0)
        printf("  the other build: exit %d, %s", rc, err);
    assert_int_equal(rc, 75);
    assert_int_equal(stat(path, &sb), 0);
    /* ...which this build refuses by name, in one line, and runs afresh to
     * the uninterrupted run's numbers. */
    rc = run_with_checkpoint(SOLVER, "cross", 0, err, sizeof err);
    printf("  %s", err);
    assert_int_equal(rc, 0);
    assert_int_equal(gp_test_count_lines(err), 1);
    char expect[600];
    snprintf(expect, sizeof expect, "checkpoint of solver revision %s-other (this is %s)", gp_provenance_revision(),
             gp_provenance_revision());
    assert_non_null(strstr(err, expect));
    assert_non_null(strstr(err, "afresh"));
    char *got = states_of("cross");
    assert_string_equal(got, want);
    free(got);
    free(want);
}

static int setup(void **state)
{
    (void)state;
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

GP_TEST_MAIN("provenance", setup, teardown,
             cmocka_unit_test(test_a_result_records_the_build_that_made_it),
             cmocka_unit_test(test_both_programs_print_the_revision),
             cmocka_unit_test(test_a_checkpoint_of_another_revision_starts_the_job_afresh))
