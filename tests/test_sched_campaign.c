/* test_sched_campaign.c: campaign parsing, validation and expansion
 * (scheduler/model/campaign.c), in process. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>
#include <glob.h>
#include <math.h>
#include <string.h>

#include "campaign.h"
#include "job.h"
#include "test_sched_util.h"

static const char issue_example[] =
    "{\"name\": \"demo\", \"n_particles\": 200, \"seeds\": 6,"
    " \"friction\": [0.2], \"initial_kinetic_energy\": [0.0],"
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, 1e-3]},"
    "               {\"method\": \"II\", \"p_initial\": [1e-1], \"pressure\": [1e-3]}]}";

static void test_campaign_expands_cartesian_product_times_seeds(void **state)
{
    (void)state;
    gp_campaign c;
    char err[512];
    assert_int_equal(gp_campaign_parse(issue_example, "ex.json", &c, err, sizeof err), 0);
    assert_int_equal(c.n_points, 3);
    assert_int_equal(c.n_jobs, 18);
    assert_string_equal(c.points[0].v.text[GP_AXIS_METHOD], "I");
    assert_true(c.points[0].v.num[GP_AXIS_PRESSURE] == 1e-2);
    assert_true(c.points[1].v.num[GP_AXIS_PRESSURE] == 1e-3);
    assert_string_equal(c.points[2].v.text[GP_AXIS_METHOD], "II");
    assert_true(c.points[2].v.num[GP_AXIS_P_INITIAL] == 1e-1);
    assert_true(isnan(c.points[0].v.num[GP_AXIS_P_INITIAL]));
    for (size_t i = 0; i < c.n_jobs; i++) {
        assert_int_equal(c.jobs[i].seed, (int)(i % 6) + 1);
        assert_int_equal(c.jobs[i].point, i / 6);
        for (size_t j = 0; j < i; j++)
            assert_string_not_equal(c.jobs[i].key, c.jobs[j].key);
    }
    cJSON *job = cJSON_Parse(c.jobs[13].job_json); /* point 2 (method II), seed 2 */
    assert_non_null(job);
    assert_int_equal(cJSON_GetObjectItem(job, "seed")->valueint, 2);
    assert_int_equal(cJSON_GetObjectItem(job, "n_particles")->valueint, 200);
    cJSON *proto = cJSON_GetObjectItem(job, "protocol");
    assert_string_equal(cJSON_GetObjectItem(proto, "method")->valuestring, "II");
    assert_true(cJSON_GetObjectItem(proto, "p_initial")->valuedouble == 0.1);
    assert_true(cJSON_GetObjectItem(proto, "pressure")->valuedouble == 1e-3);
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "barostat"), "stress")->valuestring, "tri");
    /* the initial_kinetic_energy axis value becomes initial.kinetic_energy */
    assert_true(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "initial"), "kinetic_energy")->valuedouble == 0.0);
    cJSON_Delete(job);
    gp_campaign_free(&c);
}

static void test_campaign_keys_do_not_depend_on_spelling(void **state)
{
    (void)state;
    static const char respelled[] =
        "{\"protocols\": [{\"pressure\": [0.01, 0.001], \"method\": \"I\"},"
        " {\"pressure\": [0.001], \"p_initial\": [0.1], \"method\": \"II\"}],"
        " \"barostat\": {\"stress\": [\"tri\"], \"drag\": [0], \"pdamp\": [2.25]},"
        " \"seeds\": 6, \"n_particles\": 200.0, \"initial_kinetic_energy\": [0],"
        " \"friction\": [2e-1], \"name\": \"demo\"}";
    gp_campaign a, b;
    char err[512];
    assert_int_equal(gp_campaign_parse(issue_example, "a", &a, err, sizeof err), 0);
    assert_int_equal(gp_campaign_parse(respelled, "b", &b, err, sizeof err), 0);
    sched_assert_same_jobs(&a, &b);
    assert_string_equal(a.spec, b.spec);
    gp_campaign_free(&a);
    gp_campaign_free(&b);
}

static void test_campaign_wide_job_fields_are_copied_into_every_job(void **state)
{
    (void)state;
    static const char text[] =
        "{\"name\": \"wide\", \"n_particles\": 50, \"seeds\": 2, \"friction\": [0, 1],"
        " \"dt\": 0.01, \"histogram_bins\": 10,"
        " \"initial\": {\"placement\": \"overlapping\"},"
        " \"jamming\": {\"ke_tol\": 1e-5, \"max_time\": 1000},"
        " \"rattlers\": {\"z_min_frictional\": 3},"
        " \"barostat\": {\"pdamp\": [2], \"drag\": [0.1], \"stress\": [\"ortho\", \"tri-couple\"]},"
        " \"protocols\": [{\"method\": \"III\", \"p_initial\": [0.1], \"pressure\": [1e-3],"
        " \"cycles\": [10]}], \"max_attempts\": 5, \"time_limit\": 30}";
    gp_campaign c;
    char err[512];
    assert_int_equal(gp_campaign_parse(text, "wide.json", &c, err, sizeof err), 0);
    assert_int_equal(c.n_points, 4);
    assert_int_equal(c.max_attempts, 5);
    assert_true(c.time_limit == 30);
    for (size_t i = 0; i < c.n_jobs; i++) {
        cJSON *job = cJSON_Parse(c.jobs[i].job_json);
        assert_true(cJSON_GetObjectItem(job, "dt")->valuedouble == 0.01);
        assert_int_equal(cJSON_GetObjectItem(job, "histogram_bins")->valueint, 10);
        assert_string_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "initial"), "placement")->valuestring,
                            "overlapping");
        assert_true(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "jamming"), "ke_tol")->valuedouble == 1e-5);
        assert_int_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "rattlers"), "z_min_frictional")->valueint, 3);
        assert_int_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "protocol"), "cycles")->valueint, 10);
        assert_null(cJSON_GetObjectItem(job, "max_attempts")); /* scheduler fields stay out of jobs */
        assert_null(cJSON_GetObjectItem(job, "name"));
        cJSON_Delete(job);
    }
    gp_campaign_free(&c);
}

/* Every job the scheduler writes must be one the solver's own parser accepts. */
/* threads is the scheduler's: read into the campaign, in no job's JSON or
 * key and no point's key, so the same campaign with other threads is the
 * same jobs and points, byte for byte. */
static void test_threads_is_an_execution_setting_outside_jobs_and_keys(void **state)
{
    (void)state;
    char *with = strdup(issue_example);
    char *brace = strrchr(with, '}');
    *brace = '\0';
    char *threaded = sched_fmt("%s, \"threads\": 8}", with);
    gp_campaign a, b;
    char err[512];
    assert_int_equal(gp_campaign_parse(issue_example, "a.json", &a, err, sizeof err), 0);
    assert_int_equal(gp_campaign_parse(threaded, "b.json", &b, err, sizeof err), 0);
    assert_int_equal(a.threads, 1); /* the default */
    assert_int_equal(b.threads, 8);
    assert_int_equal(a.n_points, b.n_points);
    for (size_t i = 0; i < a.n_points; i++)
        assert_string_equal(a.points[i].key, b.points[i].key);
    sched_assert_same_jobs(&a, &b);
    for (size_t i = 0; i < b.n_jobs; i++)
        assert_null(strstr(b.jobs[i].job_json, "threads"));
    gp_campaign_free(&a);
    gp_campaign_free(&b);
    const char *bad[] = {"0", "257", "1.5", "\"2\"", "-1"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char *text = sched_fmt("%s, \"threads\": %s}", with, bad[i]);
        gp_campaign c;
        if (gp_campaign_parse(text, "t.json", &c, err, sizeof err) == 0)
            fail_msg("threads %s accepted", bad[i]);
        if (strncmp(err, "t.json: $.threads: ", 19) != 0 || strchr(err, '\n'))
            fail_msg("threads %s: \"%s\"", bad[i], err);
        free(text);
    }
    free(with);
    free(threaded);
}

static void test_expanded_jobs_pass_the_solver_job_parser(void **state)
{
    (void)state;
    static const char text[] =
        "{\"name\": \"all-methods\", \"n_particles\": 50, \"seeds\": 1, \"friction\": [0.2],"
        " \"initial_kinetic_energy\": [0, 15000],"
        " \"jamming\": {\"max_time\": 1000},"
        " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0], \"stress\": [\"tri\", \"iso\"]},"
        " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]},"
        "  {\"method\": \"II\", \"p_initial\": [1e-1], \"pressure\": [1e-3]},"
        "  {\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"cycles\": [3]},"
        "  {\"method\": \"IV\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"steps\": [4]},"
        "  {\"method\": \"V\", \"p_initial\": [1e-2], \"dphi\": [0.01]}]}";
    gp_campaign c;
    char err[512];
    assert_int_equal(gp_campaign_parse(text, "m.json", &c, err, sizeof err), 0);
    assert_int_equal(c.n_jobs, 20);
    for (size_t i = 0; i < c.n_jobs; i++) {
        gp_job job;
        int rc = gp_job_parse(c.jobs[i].job_json, "job", &job, err, sizeof err);
        if (rc != 0)
            fail_msg("solver rejects expanded job %s: %s", c.jobs[i].job_json, err);
        gp_job_free(&job);
    }
    gp_campaign_free(&c);
}

static void test_every_campaign_file_expands_to_jobs_the_solver_accepts(void **state)
{
    (void)state;
    glob_t g;
    assert_int_equal(glob("campaigns/*.json", 0, NULL, &g), 0);
    for (size_t k = 0; k < g.gl_pathc; k++) {
        gp_campaign c;
        char err[512];
        if (gp_campaign_load(g.gl_pathv[k], &c, err, sizeof err) != 0)
            fail_msg("%s", err);
        for (size_t i = 0; i < c.n_jobs; i++) {
            gp_job job;
            if (gp_job_parse(c.jobs[i].job_json, g.gl_pathv[k], &job, err, sizeof err) != 0)
                fail_msg("solver rejects a job of %s: %s", g.gl_pathv[k], err);
            gp_job_free(&job);
        }
        gp_campaign_free(&c);
    }
    globfree(&g);
}

static void test_malformed_campaign_message_names_file_path_and_problem(void **state)
{
    (void)state;
    size_t n;
    const sched_bad_campaign *bad = sched_bad_campaigns(&n);
    for (size_t i = 0; i < n; i++) {
        gp_campaign c;
        char err[512] = "";
        int rc = gp_campaign_parse(bad[i].text, "bad.json", &c, err, sizeof err);
        if (rc == 0)
            fail_msg("%s: accepted", bad[i].name);
        char *want = sched_fmt("bad.json: %s: ", bad[i].path);
        if (strncmp(err, want, strlen(want)) != 0)
            fail_msg("%s: message \"%s\" does not start with \"%s\"", bad[i].name, err, want);
        assert_null(strchr(err, '\n'));
        assert_true(strlen(err) > strlen(want) + 5); /* says what is wrong */
        assert_int_equal(c.n_jobs, 0);
        assert_null(c.jobs);
        free(want);
    }
}

static void test_p_initial_must_exceed_every_pressure(void **state)
{
    (void)state;
    static const char text[] =
        "{\"name\": \"x\", \"n_particles\": 20, \"seeds\": 1, \"friction\": [0.2],"
        " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0], \"stress\": [\"tri\"]},"
        " \"protocols\": [{\"method\": \"II\", \"p_initial\": [1e-1, 1e-3], \"pressure\": [1e-3]}]}";
    gp_campaign c;
    char err[512];
    assert_int_equal(gp_campaign_parse(text, "x.json", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "x.json: $.protocols[0].p_initial[1]: must exceed"));
}

static void test_same_point_twice_is_refused(void **state)
{
    (void)state;
    static const char text[] =
        "{\"name\": \"x\", \"n_particles\": 20, \"seeds\": 1, \"friction\": [0.2],"
        " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0], \"stress\": [\"tri\"]},"
        " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]},"
        " {\"method\": \"I\", \"pressure\": [1e-2, 1e-3]}]}";
    gp_campaign c;
    char err[512];
    assert_int_equal(gp_campaign_parse(text, "x.json", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "given twice"));
}

#define HOLD_CAMPAIGN(jamming)                                                                       \
    "{\"name\": \"hold\", \"n_particles\": 500, \"seeds\": 2, \"friction\": [0.2],"                 \
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"                     \
    " \"jamming\": " jamming ", \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-4, 1e-3]}]}"

/* The paper's hold (10^6 tau at P = 1e-4, as 1 / P): one value is copied
 * into every job (no axis, but other keys than without it); a list is an
 * axis; a hold the solver would refuse (longer than max_time at the lowest
 * pressure) is refused at submit, naming the field. */
static void test_jamming_holds_are_job_fields_and_axes(void **state)
{
    (void)state;
    gp_campaign fixed, swept, plain;
    char err[512];
    assert_int_equal(gp_campaign_parse(HOLD_CAMPAIGN("{\"hold_pressure_time\": 100, \"max_time\": 2e6}"), "h.json",
                                       &fixed, err, sizeof err), 0);
    assert_int_equal(gp_campaign_parse(HOLD_CAMPAIGN("{\"max_time\": 2e6}"), "h.json", &plain, err, sizeof err), 0);
    assert_int_equal(fixed.n_points, 2);
    for (size_t i = 0; i < fixed.n_jobs; i++) {
        cJSON *job = cJSON_Parse(fixed.jobs[i].job_json);
        assert_true(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "jamming"), "hold_pressure_time")->valuedouble == 100);
        cJSON_Delete(job);
        assert_true(isnan(fixed.points[fixed.jobs[i].point].v.num[GP_AXIS_HOLD_PRESSURE_TIME]));
        assert_string_not_equal(fixed.jobs[i].key, plain.jobs[i].key);
    }
    assert_int_equal(gp_campaign_parse(HOLD_CAMPAIGN("{\"hold_pressure_time\": [0, 100], \"hold_time\": 50,"
                                                     " \"max_time\": 2e6}"), "h.json", &swept, err, sizeof err), 0);
    assert_int_equal(swept.n_points, 4);
    for (size_t i = 0; i < swept.n_jobs; i++) {
        const gp_campaign_point *pt = &swept.points[swept.jobs[i].point];
        cJSON *job = cJSON_Parse(swept.jobs[i].job_json), *jm = cJSON_GetObjectItem(job, "jamming");
        assert_true(cJSON_GetObjectItem(jm, "hold_pressure_time")->valuedouble ==
                    pt->v.num[GP_AXIS_HOLD_PRESSURE_TIME]);
        assert_true(cJSON_GetObjectItem(jm, "hold_time")->valuedouble == 50);
        cJSON_Delete(job);
    }
    gp_campaign_free(&fixed);
    gp_campaign_free(&swept);
    gp_campaign_free(&plain);
    gp_campaign c;
    assert_int_equal(gp_campaign_parse(HOLD_CAMPAIGN("{\"hold_pressure_time\": 100}"), "h.json", &c, err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "granpack-solve would refuse a job of this entry: job: $.jamming.hold_pressure_time: "
                                "holds the stage at protocol.pressure 0.0001 for 1000000 tau"));
    assert_int_equal(gp_campaign_parse(HOLD_CAMPAIGN("{\"hold_time\": [-1, 5]}"), "h.json", &c, err, sizeof err), -1);
    assert_string_equal(err, "h.json: $.jamming.hold_time[0]: must be >= 0 (got -1)");
    assert_int_equal(gp_campaign_parse(HOLD_CAMPAIGN("{\"hold_time\": -1}"), "h.json", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "$.jamming.hold_time"));
}

GP_TEST_MAIN("sched_campaign", NULL, NULL,
             cmocka_unit_test(test_campaign_expands_cartesian_product_times_seeds),
             cmocka_unit_test(test_campaign_keys_do_not_depend_on_spelling),
             cmocka_unit_test(test_campaign_wide_job_fields_are_copied_into_every_job),
             cmocka_unit_test(test_threads_is_an_execution_setting_outside_jobs_and_keys),
             cmocka_unit_test(test_expanded_jobs_pass_the_solver_job_parser),
             cmocka_unit_test(test_every_campaign_file_expands_to_jobs_the_solver_accepts),
             cmocka_unit_test(test_malformed_campaign_message_names_file_path_and_problem),
             cmocka_unit_test(test_p_initial_must_exceed_every_pressure),
             cmocka_unit_test(test_same_point_twice_is_refused),
             cmocka_unit_test(test_jamming_holds_are_job_fields_and_axes))
