/* test_sched_schema.c: the schemas are the truth.  Every campaign in
 * campaigns/ and the job and result JSON that a run produces validate
 * against schemas/ with a real JSON Schema validator (tests/validate-json.py,
 * python3-jsonschema), and the C validator of granpack submit refuses the
 * malformed campaigns that the schema refuses (and accepts what it accepts). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <glob.h>

#include "test_sched_util.h"

#define VALIDATOR "tests/validate-json.py"

static const char *const quiet[] = {"PYTHONWARNINGS=ignore", NULL};

static int schema_check(const char *schema, const char *file, char **out)
{
    char *argv[] = {"/usr/bin/python3", VALIDATOR, (char *)schema, (char *)file, NULL};
    return sched_run(argv, quiet, out);
}

static int c_check(const char *file, char **out)
{
    char *argv[] = {SCHED_GRANPACK, "submit", "--dry-run", (char *)file, NULL};
    return sched_run(argv, NULL, out);
}

static int setup(void **state)
{
    (void)state;
    if (!sched_exists(VALIDATOR) || !sched_exists("/usr/bin/python3")) {
        fprintf(stderr, "test_sched_schema: %s or /usr/bin/python3 missing\n", VALIDATOR);
        return -1;
    }
    return 0;
}

static void test_every_campaign_file_is_valid_for_schema_and_for_c(void **state)
{
    (void)state;
    glob_t g;
    assert_int_equal(glob("campaigns/*.json", 0, NULL, &g), 0);
    assert_true(g.gl_pathc >= 2); /* demo plus the paper's figures */
    /* and the reproduction campaigns (docs/reproduction.md) */
    const size_t top = g.gl_pathc;
    assert_int_equal(glob("campaigns/reproduce/*.json", GLOB_APPEND, NULL, &g), 0);
    assert_true(g.gl_pathc >= top + 10);
    for (size_t i = 0; i < g.gl_pathc; i++) {
        char *out;
        if (schema_check("schemas/campaign.schema.json", g.gl_pathv[i], &out) != 0)
            fail_msg("schema rejects %s: %s", g.gl_pathv[i], out);
        free(out);
        if (c_check(g.gl_pathv[i], &out) != 0)
            fail_msg("granpack submit rejects %s: %s", g.gl_pathv[i], out);
        free(out);
    }
    globfree(&g);
}

static void test_schema_and_c_reject_the_same_malformed_campaigns(void **state)
{
    (void)state;
    char *dir = sched_tmpdir();
    size_t n;
    const sched_bad_campaign *bad = sched_bad_campaigns(&n);
    for (size_t i = 0; i < n; i++) {
        char *path = sched_write_bad_campaign(dir, &bad[i]);
        char *out;
        int rs = schema_check("schemas/campaign.schema.json", path, &out);
        if (rs != 1)
            fail_msg("%s: schema validator exit %d, want 1 (invalid): %s", bad[i].name, rs, out);
        free(out);
        int rc = c_check(path, &out);
        if (rc != 2)
            fail_msg("%s: granpack submit exit %d, want 2: %s", bad[i].name, rc, out);
        free(out);
        free(path);
    }
    sched_rm_rf(dir);
}

static void test_schema_and_c_accept_the_same_valid_campaigns(void **state)
{
    (void)state;
    static const char *const good[] = {
        "{\"name\": \"all-methods\", \"n_particles\": 50, \"seeds\": 1, \"friction\": [0, 0.2],"
        " \"initial_kinetic_energy\": [0, 15000],"
        " \"jamming\": {\"max_time\": 1000}, \"rattlers\": {\"z_min_frictional\": 3},"
        " \"initial\": {\"placement\": \"overlapping\"}, \"dt\": 0.01, \"phi0\": 0.1,"
        " \"histogram_bins\": 10, \"max_attempts\": 1, \"time_limit\": 60, \"threads\": 256,"
        " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0], \"stress\": [\"tri\", \"iso\"]},"
        " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]},"
        "  {\"method\": \"II\", \"p_initial\": [1e-1], \"pressure\": [1e-3]},"
        "  {\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"cycles\": [3]},"
        "  {\"method\": \"IV\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"steps\": [4]},"
        "  {\"method\": \"V\", \"p_initial\": [1e-2], \"dphi\": [0.01]}]}",
        "{\"name\": \"kp\", \"description\": \"kinetic pressure, no axis\", \"n_particles\": 2,"
        " \"seeds\": 1, \"friction\": [1], \"initial\": {\"kinetic_pressure\": 1e-2},"
        " \"barostat\": {\"pdamp\": [2], \"drag\": [1], \"stress\": [\"ortho\"]},"
        " \"protocols\": [{\"method\": \"V\", \"p_initial\": [1e-2]}]}",
    };
    char *dir = sched_tmpdir();
    for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
        char *path = sched_fmt("%s/good%zu.json", dir, i);
        sched_write(path, good[i]);
        char *out;
        if (schema_check("schemas/campaign.schema.json", path, &out) != 0)
            fail_msg("schema rejects good campaign %zu: %s", i, out);
        free(out);
        if (c_check(path, &out) != 0)
            fail_msg("granpack submit rejects good campaign %zu: %s", i, out);
        free(out);
        free(path);
    }
    sched_rm_rf(dir);
}

/* The job files granpack writes and the results the (fake) solver returns. */
static void test_jobs_and_results_of_a_run_match_their_schemas(void **state)
{
    (void)state;
    if (!sched_exists("schemas/job.schema.json") || !sched_exists("schemas/result.schema.json")) {
        fprintf(stderr, "SKIPPED: schemas/job.schema.json or result.schema.json not there yet\n");
        skip();
    }
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_fmt("%s/all.json", dir);
    sched_write(camp, "{\"name\": \"all\", \"n_particles\": 20, \"seeds\": 2, \"friction\": [0.2],"
                      " \"initial_kinetic_energy\": [0], \"jamming\": {\"max_time\": 100},"
                      " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0], \"stress\": [\"tri\"]},"
                      " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]},"
                      "  {\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"cycles\": [2]},"
                      "  {\"method\": \"V\", \"p_initial\": [1e-2]}]}");
    char *sub[] = {SCHED_GRANPACK, "--db", db, "submit", camp, NULL};
    assert_int_equal(sched_run(sub, NULL, NULL), 0);
    const char *env[] = {"FAKE_SOLVE_MS=20", NULL};
    char *run[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
    assert_int_equal(sched_run(run, env, NULL), 0);
    long long n = sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'");
    assert_int_equal(n, 6);
    for (long long id = 1; id <= n; id++) {
        char *q = sched_fmt("SELECT job FROM jobs WHERE id = %lld", id);
        char *job = sched_sql_text(db, q), *jp = sched_fmt("%s/job%lld.json", dir, id);
        free(q);
        q = sched_fmt("SELECT result FROM jobs WHERE id = %lld", id);
        char *res = sched_sql_text(db, q), *rp = sched_fmt("%s/result%lld.json", dir, id);
        assert_non_null(job);
        assert_non_null(res);
        sched_write(jp, job);
        sched_write(rp, res);
        char *out;
        if (schema_check("schemas/job.schema.json", jp, &out) != 0)
            fail_msg("job %lld does not match schemas/job.schema.json: %s", id, out);
        free(out);
        if (schema_check("schemas/result.schema.json", rp, &out) != 0)
            fail_msg("result %lld does not match schemas/result.schema.json: %s", id, out);
        free(out);
        free(q);
        free(job);
        free(res);
        free(jp);
        free(rp);
    }
    sched_rm_rf(dir);
}

GP_TEST_MAIN("sched_schema", setup, NULL,
             cmocka_unit_test(test_every_campaign_file_is_valid_for_schema_and_for_c),
             cmocka_unit_test(test_schema_and_c_reject_the_same_malformed_campaigns),
             cmocka_unit_test(test_schema_and_c_accept_the_same_valid_campaigns),
             cmocka_unit_test(test_jobs_and_results_of_a_run_match_their_schemas))
