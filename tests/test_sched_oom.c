/* test_sched_oom.c: memory that runs out while a campaign is read or
 * expands is a fault of the machine, not bad input (issue 28 item 10): exit
 * 1 and "out of memory", not exit 2.  The allocation fails by the linker's
 * --wrap=calloc and --wrap=malloc, in this test binary only (Makefile):
 * granpack itself has no such hook.  (cJSON allocates through the hooks of
 * gp_input_parse_json, whose malloc is granpack's, so it fails here too.) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <fcntl.h>

#include "cli/cli.h"
#include "job.h"
#include "test_sched_util.h"

void *__real_calloc(size_t n, size_t size);
void *__wrap_calloc(size_t n, size_t size);

/* calloc of this many elements or more fails while armed (the expansion's
 * array of jobs; nothing else granpack submit allocates is as long). */
static size_t fail_from;

void *__wrap_calloc(size_t n, size_t size)
{
    if (fail_from && n >= fail_from)
        return NULL;
    return __real_calloc(n, size);
}

void *__real_malloc(size_t n);
void *__wrap_malloc(size_t n);

/* malloc of a size in [fail_size - 2, fail_size + 2] fails while armed: cJSON's
 * copy of the campaign's one string of that length. */
static size_t fail_size;

void *__wrap_malloc(size_t n)
{
    if (fail_size && n + 2 >= fail_size && n <= fail_size + 2)
        return NULL;
    return __real_malloc(n);
}

typedef struct {
    const char *db, *campaign;
    size_t from;
} failing_submit;

/* In the child: granpack submit, calloc failing from s->from elements. */
static int submit_in_child(const void *arg)
{
    const failing_submit *s = arg;
    gp_cli_global_db = s->db;
    fail_from = s->from;
    char *argv[] = {"submit", (char *)s->campaign, NULL};
    int rc = gp_cmd_submit(2, argv);
    fflush(NULL);
    return rc;
}

/* Runs granpack --db DB submit CAMPAIGN in a child with calloc failing from
 * `from` elements; its output into *err.  Returns the exit status. */
static int submit_failing(const char *db, const char *campaign, size_t from, char **err)
{
    const failing_submit s = {db, campaign, from};
    return sched_run_with(NULL, submit_in_child, &s, err);
}

static void test_out_of_memory_expanding_a_campaign_is_no_bad_input(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *err;
    char *camp = sched_campaign(dir, "big", 2000, "1e-3", NULL); /* 2000 jobs */
    /* It was: exit 2, the code of a campaign at fault. */
    int rc = submit_failing(db, camp, 2000, &err);
    if (rc != 1 || !strstr(err, "big.json: $: out of memory expanding 1 points"))
        fail_msg("exit %d: %s", rc, err);
    free(err);
    assert_int_equal(access(db, F_OK), -1); /* nothing stored */
    /* With the memory it needs, the same campaign is queued. */
    assert_int_equal(submit_failing(db, camp, 0, &err), 0);
    free(err);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 2000);
    sched_done(dir, db, camp);
}

static void test_out_of_memory_parsing_a_campaign_is_no_bad_input(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *err;
    char *desc = calloc(3334, 1);
    assert_non_null(desc);
    memset(desc, 'x', 3333);
    char *camp = sched_campaign(dir, "told", 1, "1e-3", sched_fmt("\"description\": \"%s\"", desc));
    free(desc);
    /* It was: "not valid JSON (syntax error ...)", exit 2. */
    fail_size = 3334;
    int rc = submit_failing(db, camp, 0, &err);
    fail_size = 0;
    if (rc != 1 || !strstr(err, "told.json: $: out of memory reading the campaign"))
        fail_msg("exit %d: %s", rc, err);
    free(err);
    assert_int_equal(access(db, F_OK), -1); /* nothing stored */
    assert_int_equal(submit_failing(db, camp, 0, &err), 0);
    free(err);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 1);
    sched_done(dir, db, camp);
}

/* The solver's reading of a job: memory is GP_JOB_NOMEM (granpack-solve
 * exits 1 for it), not a bad job (2). */
static void test_out_of_memory_parsing_a_job_is_no_bad_job(void **state)
{
    (void)state;
    char *path = calloc(3334, 1), why[512];
    assert_non_null(path);
    memset(path, 'x', 3333);
    char *text = sched_fmt("{\"n_particles\": 20, \"output\": {\"final_data\": \"%s\"}}", path);
    free(path);
    gp_job job;
    fail_size = 3334;
    int rc = gp_job_parse(text, "j.json", &job, why, sizeof why);
    fail_size = 0;
    assert_int_equal(rc, GP_JOB_NOMEM);
    assert_non_null(strstr(why, "j.json: out of memory reading the job"));
    rc = gp_job_parse(text, "j.json", &job, why, sizeof why); /* with the memory: the job's own verdict */
    assert_int_not_equal(rc, GP_JOB_NOMEM);
    if (rc == 0)
        gp_job_free(&job);
    free(text);
}

GP_TEST_MAIN("sched_oom", NULL, NULL,
             cmocka_unit_test(test_out_of_memory_expanding_a_campaign_is_no_bad_input),
             cmocka_unit_test(test_out_of_memory_parsing_a_campaign_is_no_bad_input),
             cmocka_unit_test(test_out_of_memory_parsing_a_job_is_no_bad_job))
