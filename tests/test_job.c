/* test_job.c: gp_job_parse fills the defaults, echoes every job back to an
 * equal job byte-identically, and rejects each malformed job with one line
 * naming the JSON path of the fault. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <cjson/cJSON.h>

#include "full_job.h"
#include "job.h"
#include "job_json.h"

#define BAROSTAT "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}"
#define HEAD "\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2, " BAROSTAT
#define MINIMAL "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}}"

/* MINIMAL's echo, defaults filled, without its closing brace. */
#define MINIMAL_ECHO                                                                                        \
    "{\"n_particles\":500,\"seed\":1,\"friction\":0.2,"                                                     \
    "\"barostat\":{\"pdamp\":2.25,\"drag\":0,\"stress\":\"tri\"},"                                          \
    "\"protocol\":{\"method\":\"I\",\"pressure\":0.001},"                                                   \
    "\"dt\":0.02,\"phi0\":0.05,\"kn\":1,\"kt\":1,\"gamma_n\":0.5,\"gamma_t\":0.5,"                          \
    "\"initial\":{\"placement\":\"nonoverlapping\"},"                                                       \
    "\"jamming\":{\"ke_tol\":0.0001,\"stress_tol\":0.01,\"shear_tol\":0.001,\"phi_tol\":0.0001,"            \
    "\"check_interval\":10,\"window\":200,\"max_time\":200000},"                                            \
    "\"rattlers\":{\"z_min_frictionless\":4,\"z_min_frictional\":2,"                                        \
    "\"friction_threshold\":0.01},\"histogram_bins\":20"

static const char *const FULL_JOB = GP_TEST_FULL_JOB("");

static void parse_ok(const char *text, gp_job *job)
{
    char err[512];
    int rc = gp_job_parse(text, "job.json", job, err, sizeof err);
    if (rc != 0)
        print_message("unexpected error: %s\n", err);
    assert_int_equal(rc, 0);
}

static char *echo(const gp_job *job)
{
    cJSON *j = gp_job_to_json(job);
    assert_non_null(j);
    char *text = cJSON_PrintUnformatted(j);
    assert_non_null(text);
    cJSON_Delete(j);
    return text;
}

static void assert_optional_string_equal(const char *a, const char *b)
{
    if (a == NULL || b == NULL)
        assert_ptr_equal(a, b);
    else
        assert_string_equal(a, b);
}

/* Field by field, doubles compared exactly (==). */
static void assert_jobs_equal(const gp_job *a, const gp_job *b)
{
    assert_int_equal(a->n_particles, b->n_particles);
    assert_true(a->seed == b->seed);
    assert_true(a->friction == b->friction);
    assert_true(a->pdamp == b->pdamp && a->drag == b->drag);
    assert_int_equal(a->stress, b->stress);
    assert_int_equal(a->protocol.method, b->protocol.method);
    assert_true(a->protocol.pressure == b->protocol.pressure);
    assert_true(a->protocol.p_initial == b->protocol.p_initial);
    assert_int_equal(a->protocol.cycles, b->protocol.cycles);
    assert_int_equal(a->protocol.steps, b->protocol.steps);
    assert_true(a->protocol.dphi == b->protocol.dphi);
    assert_true(a->dt == b->dt && a->phi0 == b->phi0 && a->kn == b->kn && a->kt == b->kt);
    assert_true(a->gamma_n == b->gamma_n && a->gamma_t == b->gamma_t);
    assert_int_equal(a->placement, b->placement);
    assert_int_equal(a->kinetic_kind, b->kinetic_kind);
    assert_true(a->kinetic_value == b->kinetic_value);
    assert_memory_equal(&a->jamming, &b->jamming, sizeof a->jamming);
    assert_int_equal(a->rattlers.z_min_frictionless, b->rattlers.z_min_frictionless);
    assert_int_equal(a->rattlers.z_min_frictional, b->rattlers.z_min_frictional);
    assert_true(a->rattlers.friction_threshold == b->rattlers.friction_threshold);
    assert_int_equal(a->histogram_bins, b->histogram_bins);
    assert_optional_string_equal(a->time_series_path, b->time_series_path);
    assert_true(a->time_series_interval == b->time_series_interval);
    assert_optional_string_equal(a->final_data_path, b->final_data_path);
    assert_optional_string_equal(a->trajectory_path, b->trajectory_path);
    assert_true(a->trajectory_interval == b->trajectory_interval);
}

/* parse -> to_json -> parse gives an equal job, and the second echo is
 * byte-identical to the first. */
static void assert_round_trip(const char *text)
{
    gp_job a, b;
    parse_ok(text, &a);
    char *first = echo(&a);
    parse_ok(first, &b);
    assert_jobs_equal(&a, &b);
    char *second = echo(&b);
    assert_string_equal(first, second);
    free(first);
    free(second);
    gp_job_free(&a);
    gp_job_free(&b);
}

static void test_defaults_are_filled(void **state)
{
    (void)state;
    gp_job job;
    parse_ok(MINIMAL, &job);
    assert_int_equal(job.n_particles, 500);
    assert_true(job.seed == 1);
    assert_true(job.friction == 0.2);
    assert_true(job.pdamp == 2.25 && job.drag == 0.0);
    assert_int_equal(job.stress, GP_STRESS_TRI);
    assert_int_equal(job.protocol.method, GP_METHOD_I);
    assert_true(job.protocol.pressure == 1e-3);
    assert_true(job.protocol.p_initial == 0.0);
    assert_true(job.dt == 0.02 && job.phi0 == 0.05);
    assert_true(job.kn == 1.0 && job.kt == 1.0 && job.gamma_n == 0.5 && job.gamma_t == 0.5);
    assert_int_equal(job.placement, GP_PLACE_NONOVERLAPPING);
    assert_int_equal(job.kinetic_kind, GP_KIN_NONE);
    assert_true(job.jamming.ke_tol == 1e-4 && job.jamming.stress_tol == 1e-2 && job.jamming.phi_tol == 1e-4);
    assert_true(job.jamming.check_interval == 10 && job.jamming.window == 200 && job.jamming.max_time == 2e5);
    assert_int_equal(job.rattlers.z_min_frictionless, 4);
    assert_int_equal(job.rattlers.z_min_frictional, 2);
    assert_true(job.rattlers.friction_threshold == 0.01);
    assert_int_equal(job.histogram_bins, 20);
    assert_null(job.time_series_path);
    assert_null(job.final_data_path);
    assert_null(job.trajectory_path);
    assert_true(job.time_series_interval == 10);
    assert_true(job.trajectory_interval == 10);
    gp_job_free(&job);
}

static void test_method_v_defaults_dphi(void **state)
{
    (void)state;
    gp_job job;
    parse_ok("{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1}}", &job);
    assert_int_equal(job.protocol.method, GP_METHOD_V);
    assert_true(job.protocol.dphi == 0.01);
    assert_true(job.protocol.pressure == 0.0);
    assert_true(job.protocol.p_initial == 0.1);
    gp_job_free(&job);
}

static void test_full_job_is_read(void **state)
{
    (void)state;
    gp_job job;
    parse_ok(FULL_JOB, &job);
    assert_true(job.seed == 9007199254740991UL);
    assert_true(job.friction == 0.1 + 0.2);
    assert_int_equal(job.stress, GP_STRESS_TRI_COUPLE);
    assert_int_equal(job.protocol.method, GP_METHOD_III);
    assert_int_equal(job.protocol.cycles, 100);
    assert_int_equal(job.placement, GP_PLACE_OVERLAPPING);
    assert_int_equal(job.kinetic_kind, GP_KIN_PRESSURE);
    assert_true(job.kinetic_value == 9.5e-4);
    assert_int_equal(job.histogram_bins, 10000);
    assert_string_equal(job.time_series_path, "ts.csv");
    assert_string_equal(job.final_data_path, "final.data");
    assert_true(job.time_series_interval == 0.5);
    assert_string_equal(job.trajectory_path, "traj.dump");
    assert_true(job.trajectory_interval == 2.5);
    gp_job_free(&job);
}

static void test_every_method_round_trips(void **state)
{
    (void)state;
    assert_round_trip(MINIMAL);
    assert_round_trip("{" HEAD ", \"protocol\": {\"method\": \"II\", \"pressure\": 1e-4, \"p_initial\": 1e-3}}");
    assert_round_trip(FULL_JOB);
    assert_round_trip("{" HEAD ", \"protocol\": {\"method\": \"IV\", \"pressure\": 1e-4, \"p_initial\": 0.1, "
                      "\"steps\": 7}, \"initial\": {\"kinetic_energy\": 30}}");
    assert_round_trip("{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 0.005}, "
                      "\"output\": {\"final_data\": \"out/final.data\"}}");
}

static void test_echo_fills_defaults_in_stable_order(void **state)
{
    (void)state;
    gp_job job;
    parse_ok(MINIMAL, &job);
    char *text = echo(&job);
    assert_string_equal(text, MINIMAL_ECHO "}");
    free(text);
    gp_job_free(&job);
}

/* The echo is the job's identity (the scheduler hashes it, checkpoints are
 * matched by it): a job without a trajectory echoes exactly as it did
 * before output.trajectory existed (the text below is that echo), and one
 * with a trajectory echoes its two fields after final_data. */
static void test_echo_without_trajectory_is_unchanged(void **state)
{
    (void)state;
    static const char *const OUTPUT = ", \"output\": {\"time_series\": \"ts.csv\", \"final_data\": \"f.data\"}";
    static const char *const BEFORE = MINIMAL_ECHO ","
        "\"output\":{\"time_series\":\"ts.csv\",\"time_series_interval\":10,\"final_data\":\"f.data\"";
    char text[1024], want[1024];
    gp_job job;
    snprintf(text, sizeof text, "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}%s}", OUTPUT);
    parse_ok(text, &job);
    char *got = echo(&job);
    snprintf(want, sizeof want, "%s}}", BEFORE);
    assert_string_equal(got, want);
    free(got);
    gp_job_free(&job);

    snprintf(text, sizeof text, "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"output\": "
             "{\"time_series\": \"ts.csv\", \"final_data\": \"f.data\", \"trajectory\": \"t.dump\"}}");
    parse_ok(text, &job);
    got = echo(&job);
    snprintf(want, sizeof want, "%s,\"trajectory\":\"t.dump\",\"trajectory_interval\":10}}", BEFORE);
    assert_string_equal(got, want);
    free(got);
    gp_job_free(&job);
}

/* The holds are echoed only by a job that holds (either not 0), both of
 * them then, after max_time: a job without a hold keeps the echo it had
 * before holds existed (test_echo_fills_defaults_in_stable_order).  A
 * stage's hold is the larger of hold_time and hold_pressure_time / P. */
static void test_holds_are_echoed_only_by_a_job_that_holds(void **state)
{
    (void)state;
    gp_job plain, zero, held, again;
    parse_ok(MINIMAL, &plain);
    parse_ok("{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
             "\"jamming\": {\"hold_time\": 0, \"hold_pressure_time\": 0}}", &zero);
    parse_ok("{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
             "\"jamming\": {\"hold_pressure_time\": 0.5}}", &held);
    assert_false(gp_job_holds(&plain));
    assert_false(gp_job_holds(&zero));
    assert_true(gp_job_holds(&held));
    char *a = echo(&plain), *b = echo(&zero), *c = echo(&held);
    assert_null(strstr(a, "hold_"));
    assert_string_equal(a, b);
    assert_non_null(strstr(c, "\"max_time\":200000,\"hold_time\":0,\"hold_pressure_time\":0.5},"));
    parse_ok(c, &again);
    char *d = echo(&again);
    assert_string_equal(c, d);
    assert_true(gp_job_stage_hold(&plain, 1e-3) == 0.0 && gp_job_stage_hold(&plain, NAN) == 0.0);
    assert_true(gp_job_stage_hold(&held, 1e-3) == 500.0);
    assert_true(gp_job_stage_hold(&held, NAN) == 0.0); /* a volume stage: hold_time only */
    held.jamming.hold_time = 800.0;
    assert_true(gp_job_stage_hold(&held, 1e-3) == 800.0 && gp_job_stage_hold(&held, 1e-2) == 800.0);
    assert_true(gp_job_stage_hold(&held, 1e-4) == 5000.0 && gp_job_stage_hold(&held, NAN) == 800.0);
    free(a), free(b), free(c), free(d);
    gp_job_free(&plain), gp_job_free(&zero), gp_job_free(&held), gp_job_free(&again);
    /* method V: only its stage at p_initial has a pressure to scale by */
    gp_job v;
    parse_ok("{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 1e-2}, "
             "\"jamming\": {\"hold_pressure_time\": 1000}}", &v);
    assert_true(gp_job_stage_hold(&v, v.protocol.p_initial) == 1e5);
    gp_job_free(&v);
}

/* cJSON's own printer would write 0.30000000000000004 as 0.3 and 2^53 - 1
 * as 9.00719925474099e+15: the echo must not. */
static void test_numbers_round_trip_exactly(void **state)
{
    (void)state;
    const double values[] = {0.1, 1e-3, 0.1 + 0.2, 1.0 / 3.0, 2.0 / 3.0, 1e-300, 4.9e-324, 1e300, 123456.789e-7};
    for (size_t i = 0; i < sizeof values / sizeof values[0]; i++) {
        gp_job a, b;
        parse_ok(MINIMAL, &a);
        a.friction = values[i];
        a.protocol.pressure = values[i];
        a.seed = 9007199254740991UL;
        char *text = echo(&a);
        parse_ok(text, &b);
        if (b.friction != values[i])
            print_message("%.17g came back as %.17g from %s\n", values[i], b.friction, text);
        assert_true(b.friction == values[i]);
        assert_true(b.protocol.pressure == values[i]);
        assert_true(b.seed == 9007199254740991UL);
        free(text);
        gp_job_free(&a);
        gp_job_free(&b);
    }
}

/* Parses MINIMAL with "threads": value added, checks that it reads as
 * expected (MINIMAL itself as 0) and that the echo is the same bytes as
 * MINIMAL's, without "threads". */
static void assert_threads_read_but_never_echoed(const char *value, int expected)
{
    char text[512];
    snprintf(text, sizeof text, "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"threads\": %s}",
             value);
    gp_job plain, threaded;
    parse_ok(MINIMAL, &plain);
    assert_int_equal(plain.threads, 0); /* not given: the command line or environment decides */
    parse_ok(text, &threaded);
    assert_int_equal(threaded.threads, expected);
    char *a = echo(&plain), *b = echo(&threaded);
    assert_null(strstr(b, "threads"));
    assert_string_equal(a, b);
    free(a);
    free(b);
    gp_job_free(&plain);
    gp_job_free(&threaded);
}

/* threads is read, but it is an execution setting: the echo (the job's
 * identity, and the key of its checkpoints) is the same bytes with or
 * without it. */
static void test_threads_is_read_but_never_echoed(void **state)
{
    (void)state;
    assert_threads_read_but_never_echoed("256", 256);
}

/* "auto" is the one word threads takes, and it is not echoed either. */
static void test_threads_auto_is_read_but_never_echoed(void **state)
{
    (void)state;
    assert_threads_read_but_never_echoed("\"auto\"", GP_JOB_THREADS_AUTO);
}

static void test_names_of_modes_and_methods(void **state)
{
    (void)state;
    assert_string_equal(gp_stress_mode_name(GP_STRESS_TRI), "tri");
    assert_string_equal(gp_stress_mode_name(GP_STRESS_TRI_COUPLE), "tri-couple");
    assert_string_equal(gp_stress_mode_name(GP_STRESS_ORTHO), "ortho");
    assert_string_equal(gp_stress_mode_name(GP_STRESS_ISO), "iso");
    assert_string_equal(gp_method_name(GP_METHOD_I), "I");
    assert_string_equal(gp_method_name(GP_METHOD_III), "III");
    assert_string_equal(gp_method_name(GP_METHOD_V), "V");
}

/* ---- rejections -------------------------------------------------------- */

typedef struct {
    const char *name;
    const char *text;
    const char *expect; /* must appear in the message, right after "job.json: " */
} bad_case;

static const bad_case BAD[] = {
    {"not JSON", "{\"n_particles\": 500,\n \"seed\": 1,\n \"friction\" 0.2}", "not valid JSON near line 3, column 13"},
    {"truncated", "{" HEAD, "not valid JSON near line 1"},
    {"trailing text", MINIMAL " x", "not valid JSON near line 1"},
    {"NaN text", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": NaN}}", "not valid JSON near line 1"},
    {"Infinity text", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": -Infinity}}",
     "not valid JSON near line 1"},
    {"number with leading zero", "{\"n_particles\": 0500, \"seed\": 1}",
     "not valid JSON near line 1, column 17: malformed number"},
    {"number ending in a point", "{\"n_particles\": 500, \"seed\": 1.}", "not valid JSON near line 1, column 30"},
    {"root not an object", "[1, 2]", "$: must be an object, got an array"},
    {"n_particles a string", "{\"n_particles\": \"500\", \"seed\": 1}", "$.n_particles: must be an integer 2..1000000"},
    {"n_particles below 2", "{\"n_particles\": 1, \"seed\": 1}", "$.n_particles: must be an integer 2..1000000, got 1"},
    {"n_particles not an integer", "{\"n_particles\": 1.5, \"seed\": 1}", "$.n_particles: must be an integer 2..1000000"},
    {"n_particles too large", "{\"n_particles\": 3e9, \"seed\": 1}", "$.n_particles: "},
    {"missing seed", "{\"n_particles\": 500, \"friction\": 0.2}", "$.seed: missing required key"},
    {"negative seed", "{\"n_particles\": 500, \"seed\": -1}", "$.seed: must be an integer >= 0, got -1"},
    {"seed beyond 2^53", "{\"n_particles\": 500, \"seed\": 1e17}", "$.seed: "},
    {"friction overflows", "{\"n_particles\": 500, \"seed\": 1, \"friction\": 1e400}", "$.friction: "},
    {"friction true", "{\"n_particles\": 500, \"seed\": 1, \"friction\": true}", "$.friction: must be a number >= 0, got true"},
    {"missing barostat", "{\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2}", "$.barostat: missing"},
    {"pdamp zero", "{\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2, \"barostat\": {\"pdamp\": 0}}", "$.barostat.pdamp: must be a number > 0, got 0"},
    {"unknown stress mode", "{\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2, \"barostat\": {\"pdamp\": 1, "
     "\"drag\": 0, \"stress\": \"foo\"}}",
     "$.barostat.stress: unknown stress mode \"foo\" (expected tri, tri-couple, ortho, iso)"},
    {"unknown key at top", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"temperature\": 1}",
     "$: unknown key \"temperature\""},
    {"unknown key nested", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3, \"couple\": 1}}",
     "$.protocol: unknown key \"couple\""},
    {"duplicate key", "{" HEAD ", \"seed\": 2, \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}}",
     "$.seed: duplicate key"},
    {"missing protocol", "{" HEAD "}", "$.protocol: missing"},
    {"unknown method", "{" HEAD ", \"protocol\": {\"method\": \"VI\", \"pressure\": 1e-3}}",
     "$.protocol.method: unknown method \"VI\" (expected I, II, III, IV, V)"},
    {"negative pressure", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": -1}}",
     "$.protocol.pressure: must be a number > 0, got -1"},
    {"missing pressure", "{" HEAD ", \"protocol\": {\"method\": \"II\", \"p_initial\": 1e-3}}",
     "$.protocol.pressure: missing required key"},
    {"pressure for method V", "{" HEAD ", \"protocol\": {\"method\": \"V\", \"pressure\": 1e-3, \"p_initial\": 0.1}}",
     "$.protocol.pressure: not allowed for method V"},
    {"p_initial for method I", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3, \"p_initial\": 0.1}}",
     "$.protocol.p_initial: not allowed for method I"},
    {"missing p_initial", "{" HEAD ", \"protocol\": {\"method\": \"IV\", \"pressure\": 1e-3, \"steps\": 3}}",
     "$.protocol.p_initial: missing required key"},
    {"p_initial below pressure", "{" HEAD ", \"protocol\": {\"method\": \"II\", \"pressure\": 1e-3, \"p_initial\": 1e-4}}",
     "$.protocol.p_initial: must be > pressure (0.001) for method II, got 0.0001"},
    {"p_initial equal to pressure", "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, "
     "\"p_initial\": 1e-3, \"cycles\": 2}}",
     "$.protocol.p_initial: must be > pressure"},
    {"cycles zero", "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"cycles\": 0}}",
     "$.protocol.cycles: must be an integer 1..10000, got 0"},
    {"missing cycles", "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1}}",
     "$.protocol.cycles: missing required key"},
    {"cycles for method II", "{" HEAD ", \"protocol\": {\"method\": \"II\", \"pressure\": 1e-3, \"p_initial\": 0.1, "
     "\"cycles\": 2}}",
     "$.protocol.cycles: not allowed for method II"},
    {"steps not an integer", "{" HEAD ", \"protocol\": {\"method\": \"IV\", \"pressure\": 1e-3, \"p_initial\": 0.1, "
     "\"steps\": 2.5}}",
     "$.protocol.steps: must be an integer 1..10000"},
    {"dphi zero", "{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 0}}",
     "$.protocol.dphi: must be a number >= 0.0001 and < 0.5, got 0"},
    {"dphi one half", "{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 0.5}}",
     "$.protocol.dphi: must be a number >= 0.0001 and < 0.5, got 0.5"},
    /* The limits of gp_limits.h (a job past one used to run out of memory, or write a result
     * the scheduler refuses). */
    {"n_particles past the limit", "{\"n_particles\": 1000001, \"seed\": 1}",
     "$.n_particles: must be an integer 2..1000000, got 1000001"},
    {"n_particles 2^31 - 1", "{\"n_particles\": 2147483647, \"seed\": 1}",
     "$.n_particles: must be an integer 2..1000000, got 2147483647"},
    {"cycles past the limit", "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1, "
     "\"cycles\": 10001}}",
     "$.protocol.cycles: must be an integer 1..10000, got 10001"},
    {"cycles 2^31 - 1", "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1, "
     "\"cycles\": 2147483647}}",
     "$.protocol.cycles: must be an integer 1..10000, got 2147483647"},
    {"steps past the limit", "{" HEAD ", \"protocol\": {\"method\": \"IV\", \"pressure\": 1e-3, \"p_initial\": 0.1, "
     "\"steps\": 10001}}",
     "$.protocol.steps: must be an integer 1..10000, got 10001"},
    {"dphi below the limit", "{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 5e-5}}",
     "$.protocol.dphi: must be a number >= 0.0001 and < 0.5, got 5e-05"},
    {"max_time past the limit", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"jamming\": {\"max_time\": 1.5e8}}",
     "$.jamming.max_time: must be a number > 0 and <= 100000000, got 150000000"},
    {"negative hold_time", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"jamming\": {\"hold_time\": -1}}",
     "$.jamming.hold_time: must be a number >= 0, got -1"},
    {"negative hold_pressure_time", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"jamming\": {\"hold_pressure_time\": -0.5}}",
     "$.jamming.hold_pressure_time: must be a number >= 0, got -0.5"},
    {"hold_time as long as max_time", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"jamming\": {\"max_time\": 1000, \"hold_time\": 1000}}",
     "$.jamming.hold_time: must be < jamming.max_time (1000), got 1000"},
    /* The paper's 10^6 tau at 1e-4 needs a max_time above it. */
    {"hold_pressure_time past max_time", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-4}, "
     "\"jamming\": {\"hold_pressure_time\": 100}}",
     "$.jamming.hold_pressure_time: holds the stage at protocol.pressure 0.0001 for 1000000 tau "
     "(hold_pressure_time / pressure), which must be < jamming.max_time (200000): got 100"},
    /* II-IV: the longest hold is at pressure, below p_initial (3000 tau there). */
    {"hold_pressure_time past max_time at the lower pressure", "{" HEAD ", \"protocol\": {\"method\": \"II\", "
     "\"p_initial\": 0.1, \"pressure\": 1e-3}, \"jamming\": {\"hold_pressure_time\": 300}}",
     "$.jamming.hold_pressure_time: holds the stage at protocol.pressure 0.001 for 300000 tau"},
    {"hold_pressure_time past max_time at p_initial in method V", "{" HEAD ", \"protocol\": {\"method\": \"V\", "
     "\"p_initial\": 1e-2}, \"jamming\": {\"hold_pressure_time\": 2000}}",
     "$.jamming.hold_pressure_time: holds the stage at protocol.p_initial 0.01 for 200000 tau "
     "(hold_pressure_time / p_initial), which must be < jamming.max_time (200000): got 2000"},
    {"stage of too many steps", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"dt\": 1e-5, "
     "\"jamming\": {\"max_time\": 1e8, \"check_interval\": 1e3}}",
     "$.jamming.max_time: max_time / dt is 10000000000000 time steps per stage, more than 1000000000000: lower "
     "jamming.max_time or raise dt"},
    {"stage of too many checks", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"jamming\": {\"max_time\": 1e8, \"check_interval\": 1}}",
     "$.jamming.check_interval: max_time / check_interval is 100000000 jamming checks per stage, more than "
     "10000000: raise jamming.check_interval or lower jamming.max_time"},
    {"result too large for III", "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, "
     "\"p_initial\": 0.1, \"cycles\": 200}, \"histogram_bins\": 10000}",
     "$.protocol.cycles: the result could take "},
    {"result too large for IV", "{" HEAD ", \"protocol\": {\"method\": \"IV\", \"pressure\": 1e-3, "
     "\"p_initial\": 0.1, \"steps\": 10000}, \"histogram_bins\": 1000}",
     "$.protocol.steps: the result could take "},
    {"result too large for V", "{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 1e-4}, "
     "\"histogram_bins\": 1000}",
     "$.protocol.dphi: the result could take "},
    {"dphi for method I", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3, \"dphi\": 0.01}}",
     "$.protocol.dphi: not allowed for method I"},
    {"phi0 one half", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"phi0\": 0.5}", "$.phi0: "},
    {"dt zero", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"dt\": 0}", "$.dt: "},
    {"both kinetic energy and pressure", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"initial\": {\"kinetic_energy\": 1, \"kinetic_pressure\": 1e-3}}",
     "$.initial: give at most one of kinetic_energy and kinetic_pressure"},
    {"unknown placement", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"initial\": {\"placement\": \"lattice\"}}",
     "$.initial.placement: unknown placement \"lattice\""},
    {"negative kinetic energy", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"initial\": {\"kinetic_energy\": -1}}",
     "$.initial.kinetic_energy: must be a number >= 0, got -1"},
    {"jamming not an object", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"jamming\": 5}",
     "$.jamming: must be an object, got 5"},
    {"ke_tol zero", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"jamming\": {\"ke_tol\": 0}}",
     "$.jamming.ke_tol: must be a number > 0"},
    {"z_min not an integer", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"rattlers\": {\"z_min_frictional\": 1.5}}",
     "$.rattlers.z_min_frictional: must be an integer >= 0"},
    {"histogram_bins zero", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"histogram_bins\": 0}",
     "$.histogram_bins: must be an integer 1..10000, got 0"},
    {"histogram_bins too many", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"histogram_bins\": 10001}",
     "$.histogram_bins: must be an integer 1..10000, got 10001"},
    {"trajectory interval below dt", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"output\": {\"trajectory\": \"t.dump\", \"trajectory_interval\": 1e-300}}",
     "$.output.trajectory_interval: must be at least dt (0.02): one frame a step at most, got 1e-300"},
    {"time series interval below dt", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"dt\": 0.5, "
     "\"output\": {\"time_series\": \"s.txt\", \"time_series_interval\": 0.25}}",
     "$.output.time_series_interval: must be at least dt (0.5): one row a step at most, got 0.25"},
    {"threads zero", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"threads\": 0}",
     "$.threads: must be an integer 1..256 or \"auto\", got 0"},
    {"threads too many", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"threads\": 257}",
     "$.threads: must be an integer 1..256 or \"auto\", got 257"},
    {"threads not an integer", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"threads\": 2.5}",
     "$.threads: must be an integer 1..256 or \"auto\", got 2.5 (not an integer)"},
    {"threads a string", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"threads\": \"4\"}",
     "$.threads: must be an integer 1..256 or \"auto\", got string \"4\""},
    {"empty time series path", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"output\": {\"time_series\": \"\"}}",
     "$.output.time_series: must be a non-empty string"},
    {"interval without time series", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"output\": {\"final_data\": \"f.data\", \"time_series_interval\": 5}}",
     "$.output.time_series_interval: given without $.output.time_series"},
    {"empty trajectory path", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"output\": {\"trajectory\": \"\"}}",
     "$.output.trajectory: must be a non-empty string"},
    {"trajectory interval zero", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"output\": {\"trajectory\": \"t.dump\", \"trajectory_interval\": 0}}",
     "$.output.trajectory_interval: must be a number > 0, got 0"},
    {"interval without trajectory", "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
     "\"output\": {\"time_series\": \"ts.csv\", \"trajectory_interval\": 5}}",
     "$.output.trajectory_interval: given without $.output.trajectory"},
};

static void test_rejects_with_path(void **state)
{
    const bad_case *c = *state;
    gp_job job;
    char err[512];
    char want[512];
    memset(&job, 0x5a, sizeof job);
    int rc = gp_job_parse(c->text, "job.json", &job, err, sizeof err);
    if (rc == 0)
        gp_job_free(&job);
    assert_int_equal(rc, -1);
    snprintf(want, sizeof want, "job.json: %s", c->expect);
    if (strncmp(err, want, strlen(want)) != 0)
        print_message("case \"%s\"\n  got:  %s\n  want: %s...\n", c->name, err, want);
    assert_true(strncmp(err, want, strlen(want)) == 0);
    assert_null(strchr(err, '\n'));
    assert_null(job.time_series_path); /* *job was cleared: nothing to free */
    assert_null(job.final_data_path);
}

static void test_nan_text_is_called_out(void **state)
{
    (void)state;
    gp_job job;
    char err[512];
    assert_int_equal(gp_job_parse("{\"friction\": NaN}", "job.json", &job, err, sizeof err), -1);
    assert_string_equal(err, "job.json: not valid JSON near line 1, column 14: NaN is not a JSON number "
                             "(JSON has no NaN or Infinity; give a finite number)");
}

static void test_failure_allocates_nothing(void **state)
{
    (void)state;
    /* Paths are read before the fault (the interval rule comes last). */
    const char *text = "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"output\": "
                       "{\"time_series\": \"a.csv\", \"final_data\": \"b.data\", \"time_series_interval\": -1}}";
    gp_job job;
    char err[512];
    assert_int_equal(gp_job_parse(text, "job.json", &job, err, sizeof err), -1);
    assert_null(job.time_series_path);
    assert_null(job.final_data_path);
    text = "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"output\": "
           "{\"trajectory\": \"t.dump\", \"trajectory_interval\": -1}}";
    assert_int_equal(gp_job_parse(text, "job.json", &job, err, sizeof err), -1);
    assert_null(job.trajectory_path);
    /* Nor when the limits that tie fields together fail, after the copies. */
    text = "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"cycles\": "
           "10000}, \"histogram_bins\": 10000, \"output\": {\"time_series\": \"a.csv\", \"final_data\": \"b.data\"}}";
    assert_int_equal(gp_job_parse(text, "job.json", &job, err, sizeof err), -1);
    assert_non_null(strstr(err, "$.protocol.cycles: the result could take"));
    assert_null(job.time_series_path);
    assert_null(job.final_data_path);
}

/* A path of n copies of `piece` (JSON text). */
static char *job_with_path(const char *piece, size_t n)
{
    size_t len = strlen(piece) * n + 512;
    char *t = malloc(len);
    size_t k = (size_t)snprintf(t, len, "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, "
                                        "\"output\": {\"final_data\": \"");
    for (size_t i = 0; i < n; i++)
        k += (size_t)snprintf(t + k, len - k, "%s", piece);
    snprintf(t + k, len - k, "\"}}");
    return t;
}

static void test_paths_are_limited_in_characters(void **state)
{
    (void)state;
    gp_job job;
    char err[512];
    /* 4096 characters of two bytes each: as JSON Schema's maxLength counts. */
    char *t = job_with_path("\u00e9", 4096);
    parse_ok(t, &job);
    assert_int_equal(strlen(job.final_data_path), 8192);
    gp_job_free(&job);
    free(t);
    t = job_with_path("a", 4097);
    assert_int_equal(gp_job_parse(t, "job.json", &job, err, sizeof err), -1);
    assert_string_equal(err, "job.json: $.output.final_data: must be at most 4096 characters, got 4097");
    free(t);
}

/* The paper's largest study and every field at its limit are accepted, with
 * a result bound that fits. */
static void test_jobs_at_the_limits_are_accepted(void **state)
{
    (void)state;
    static const char *const ok[] = {
        /* Fig. 4: N = 10^4, 1000 cycles of method III, 20 bins. */
        "{\"n_particles\": 10000, \"seed\": 1, \"friction\": 0.2, " BAROSTAT ", \"protocol\": {\"method\": "
        "\"III\", \"p_initial\": 0.1, \"pressure\": 1e-6, \"cycles\": 1000}, \"jamming\": {\"max_time\": 1e7}}",
        "{\"n_particles\": 1000000, \"seed\": 1, \"friction\": 0.2, " BAROSTAT ", \"protocol\": {\"method\": "
        "\"III\", \"p_initial\": 0.1, \"pressure\": 1e-6, \"cycles\": 10000}, \"jamming\": {\"max_time\": 1e8}}",
        "{" HEAD ", \"protocol\": {\"method\": \"IV\", \"p_initial\": 0.1, \"pressure\": 1e-3, \"steps\": 10000}}",
        "{" HEAD ", \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 1e-4}}",
        "{" HEAD ", \"protocol\": {\"method\": \"II\", \"p_initial\": 0.1, \"pressure\": 1e-3}, "
        "\"histogram_bins\": 10000}",
        "{" HEAD ", \"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}, \"dt\": 1e-4, "
        "\"jamming\": {\"max_time\": 1e8, \"check_interval\": 10}}",
    };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        gp_job job;
        parse_ok(ok[i], &job);
        double bound = gp_job_max_result_bytes(&job);
        print_message("  %.0f states, result at most %.0f bytes\n", gp_job_max_states(&job), bound);
        assert_true(bound <= 64.0 * 1024 * 1024);
        if (i == 0) /* about 2 kB a state, and at most 17 kB of coarse series (167 samples) */
            assert_true(bound - gp_job_max_states(&job) * gp_job_max_coarse_bytes(&job) < 4e6 &&
                        gp_job_max_coarse_bytes(&job) < 17e3);
        gp_job_free(&job);
    }
}

static void test_long_unknown_key_stays_one_line(void **state)
{
    (void)state;
    gp_job job;
    char err[64];
    assert_int_equal(gp_job_parse("{\"a\\nb\": 1}", "job.json", &job, err, sizeof err), -1);
    assert_null(strchr(err, '\n'));
    assert_true(strncmp(err, "job.json: $: unknown key \"a\\u000ab\"", 35) == 0);
}

int main(void)
{
    static const struct CMUnitTest fixed[] = {
        cmocka_unit_test(test_defaults_are_filled),
        cmocka_unit_test(test_method_v_defaults_dphi),
        cmocka_unit_test(test_full_job_is_read),
        cmocka_unit_test(test_every_method_round_trips),
        cmocka_unit_test(test_echo_fills_defaults_in_stable_order),
        cmocka_unit_test(test_echo_without_trajectory_is_unchanged),
        cmocka_unit_test(test_numbers_round_trip_exactly),
        cmocka_unit_test(test_threads_is_read_but_never_echoed),
        cmocka_unit_test(test_threads_auto_is_read_but_never_echoed),
        cmocka_unit_test(test_holds_are_echoed_only_by_a_job_that_holds),
        cmocka_unit_test(test_names_of_modes_and_methods),
        cmocka_unit_test(test_nan_text_is_called_out),
        cmocka_unit_test(test_failure_allocates_nothing),
        cmocka_unit_test(test_long_unknown_key_stays_one_line),
        cmocka_unit_test(test_paths_are_limited_in_characters),
        cmocka_unit_test(test_jobs_at_the_limits_are_accepted),
    };
    enum { NFIXED = sizeof fixed / sizeof fixed[0], NBAD = sizeof BAD / sizeof BAD[0] };
    static char names[NBAD][128];
    static struct CMUnitTest tests[NFIXED + NBAD];
    memcpy(tests, fixed, sizeof fixed);
    /* One test per malformed case, named after it: test_rejects_negative_pressure. */
    for (size_t i = 0; i < NBAD; i++) {
        snprintf(names[i], sizeof names[i], "test_rejects_%s", BAD[i].name);
        for (char *p = names[i]; *p; p++)
            if (*p == ' ' || *p == '^')
                *p = '_';
        tests[NFIXED + i] = (struct CMUnitTest){names[i], test_rejects_with_path, NULL, NULL, (void *)&BAD[i]};
    }
    return _cmocka_run_group_tests("job", tests, NFIXED + NBAD, NULL, NULL);
}
