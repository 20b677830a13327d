/* test_job_schema.c: the C job parser and schemas/job.schema.json agree.
 * Every malformed job is rejected by both gp_job_parse and
 * tests/validate-json.py, except where two fields are compared, which JSON
 * Schema cannot express and only the C side rejects (p_initial <= pressure,
 * the steps and checks of a stage, the result's worst-case size); a job at
 * every limit of gp_limits.h is accepted by both; a full valid job and the
 * gp_job_to_json echo validate, and so does a result carrying that echo
 * (schemas/result.schema.json, resolving its $ref to the job schema).
 * Skips loudly when /usr/bin/python3 has no jsonschema. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include <cjson/cJSON.h>

#include "full_job.h"
#include "job.h"
#include "job_json.h"

#define HEAD "\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2, " \
             "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}"
#define PROTO_I "\"protocol\": {\"method\": \"I\", \"pressure\": 1e-3}"
#define WITH_I(extra) "{" HEAD ", " PROTO_I ", " extra "}"
#define WITH_PROTOCOL(proto) "{" HEAD ", \"protocol\": {" proto "}}"

/* Strings of 4096 and 4097 characters. */
#define S16 "aaaaaaaaaaaaaaaa"
#define S256 S16 S16 S16 S16 S16 S16 S16 S16 S16 S16 S16 S16 S16 S16 S16 S16
#define S4096 S256 S256 S256 S256 S256 S256 S256 S256 S256 S256 S256 S256 S256 S256 S256 S256

/* Every field at its limit (gp_limits.h): both sides accept it. */
static const char *const LIMITS_JOB =
    "{\"n_particles\": 1000000, \"seed\": 1, \"friction\": 0.2,\n"
    " \"barostat\": {\"pdamp\": 2, \"drag\": 0.1, \"stress\": \"tri\"},\n"
    " \"protocol\": {\"method\": \"III\", \"pressure\": 1e-4, \"p_initial\": 0.1, \"cycles\": 10000},\n"
    " \"jamming\": {\"max_time\": 1e8}, \"histogram_bins\": 20,\n"
    " \"output\": {\"time_series\": \"" S4096 "\", \"final_data\": \"" S4096 "\"}}";
static const char *const LIMITS_JOB_V =
    "{\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2,\n"
    " \"barostat\": {\"pdamp\": 2, \"drag\": 0.1, \"stress\": \"tri\"},\n"
    " \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 1e-4}}";

static const char *const FULL_JOB = GP_TEST_FULL_JOB(" \"threads\": 256,");

enum { BOTH_REJECT, ONLY_C_REJECTS };

typedef struct {
    const char *name;
    const char *text;
    const char *c_path; /* in the C message, right after "job.json: " */
    int who;
} job_case;

static const job_case CASES[] = {
    {"not_json", "{\"n_particles\": 500,", "not valid JSON", BOTH_REJECT},
    {"nan_text", WITH_PROTOCOL("\"method\": \"I\", \"pressure\": NaN"), "not valid JSON", BOTH_REJECT},
    {"infinity_text", WITH_PROTOCOL("\"method\": \"I\", \"pressure\": Infinity"), "not valid JSON", BOTH_REJECT},
    {"number_too_large", WITH_I("\"dt\": 1e400"), "$.dt: ", BOTH_REJECT},
    {"number_with_leading_zero", WITH_I("\"histogram_bins\": 020"), "not valid JSON", BOTH_REJECT},
    {"duplicate_key", WITH_I("\"seed\": 2"), "$.seed: duplicate key", BOTH_REJECT},
    {"root_not_object", "[1, 2, 3]", "$: ", BOTH_REJECT},
    {"wrong_type_n_particles", "{\"n_particles\": \"500\", \"seed\": 1, \"friction\": 0.2, "
     "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.n_particles: ", BOTH_REJECT},
    {"n_particles_below_2", "{\"n_particles\": 1, \"seed\": 1, \"friction\": 0.2, "
     "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.n_particles: ", BOTH_REJECT},
    {"n_particles_not_integer", "{\"n_particles\": 1.5, \"seed\": 1, \"friction\": 0.2, "
     "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.n_particles: ", BOTH_REJECT},
    {"negative_seed", "{\"n_particles\": 500, \"seed\": -1, \"friction\": 0.2, "
     "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.seed: ", BOTH_REJECT},
    {"missing_friction", "{\"n_particles\": 500, \"seed\": 1, "
     "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.friction: ", BOTH_REJECT},
    {"negative_friction", "{\"n_particles\": 500, \"seed\": 1, \"friction\": -0.1, "
     "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.friction: ", BOTH_REJECT},
    {"pdamp_zero", "{\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2, "
     "\"barostat\": {\"pdamp\": 0, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.barostat.pdamp: ", BOTH_REJECT},
    {"unknown_stress_mode", "{\"n_particles\": 500, \"seed\": 1, \"friction\": 0.2, "
     "\"barostat\": {\"pdamp\": 2, \"drag\": 0, \"stress\": \"foo\"}, " PROTO_I "}",
     "$.barostat.stress: ", BOTH_REJECT},
    {"unknown_key_top", WITH_I("\"temperature\": 1"), "$: unknown key \"temperature\"", BOTH_REJECT},
    {"unknown_key_nested", WITH_I("\"jamming\": {\"ke_tol\": 1e-4, \"patience\": 3}"),
     "$.jamming: unknown key \"patience\"", BOTH_REJECT},
    {"unknown_method", WITH_PROTOCOL("\"method\": \"VI\", \"pressure\": 1e-3"), "$.protocol.method: ", BOTH_REJECT},
    {"negative_pressure", WITH_PROTOCOL("\"method\": \"I\", \"pressure\": -1"), "$.protocol.pressure: ", BOTH_REJECT},
    {"missing_pressure", WITH_PROTOCOL("\"method\": \"I\""), "$.protocol.pressure: ", BOTH_REJECT},
    {"pressure_for_method_v", WITH_PROTOCOL("\"method\": \"V\", \"pressure\": 1e-3, \"p_initial\": 0.1"),
     "$.protocol.pressure: ", BOTH_REJECT},
    {"p_initial_for_method_i", WITH_PROTOCOL("\"method\": \"I\", \"pressure\": 1e-3, \"p_initial\": 0.1"),
     "$.protocol.p_initial: ", BOTH_REJECT},
    {"missing_p_initial", WITH_PROTOCOL("\"method\": \"II\", \"pressure\": 1e-3"), "$.protocol.p_initial: ",
     BOTH_REJECT},
    {"p_initial_below_pressure_ii", WITH_PROTOCOL("\"method\": \"II\", \"pressure\": 1e-3, \"p_initial\": 1e-4"),
     "$.protocol.p_initial: must be > pressure", ONLY_C_REJECTS},
    {"p_initial_equal_pressure_iii",
     WITH_PROTOCOL("\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 1e-3, \"cycles\": 2"),
     "$.protocol.p_initial: must be > pressure", ONLY_C_REJECTS},
    {"p_initial_below_pressure_iv",
     WITH_PROTOCOL("\"method\": \"IV\", \"pressure\": 1e-2, \"p_initial\": 1e-3, \"steps\": 4"),
     "$.protocol.p_initial: must be > pressure", ONLY_C_REJECTS},
    {"cycles_zero", WITH_PROTOCOL("\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"cycles\": 0"),
     "$.protocol.cycles: ", BOTH_REJECT},
    {"missing_cycles", WITH_PROTOCOL("\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1"),
     "$.protocol.cycles: ", BOTH_REJECT},
    {"cycles_for_method_iv",
     WITH_PROTOCOL("\"method\": \"IV\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"steps\": 2, \"cycles\": 2"),
     "$.protocol.cycles: ", BOTH_REJECT},
    {"steps_not_integer", WITH_PROTOCOL("\"method\": \"IV\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"steps\": 2.5"),
     "$.protocol.steps: ", BOTH_REJECT},
    {"dphi_zero", WITH_PROTOCOL("\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 0"), "$.protocol.dphi: ",
     BOTH_REJECT},
    {"dphi_negative", WITH_PROTOCOL("\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": -0.01"), "$.protocol.dphi: ",
     BOTH_REJECT},
    {"dphi_one_half", WITH_PROTOCOL("\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 0.5"), "$.protocol.dphi: ",
     BOTH_REJECT},
    {"dphi_for_method_ii", WITH_PROTOCOL("\"method\": \"II\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"dphi\": 0.01"),
     "$.protocol.dphi: ", BOTH_REJECT},
    {"phi0_one_half", WITH_I("\"phi0\": 0.5"), "$.phi0: ", BOTH_REJECT},
    {"both_kinetic_energy_and_pressure", WITH_I("\"initial\": {\"kinetic_energy\": 1, \"kinetic_pressure\": 1e-3}"),
     "$.initial: ", BOTH_REJECT},
    {"unknown_placement", WITH_I("\"initial\": {\"placement\": \"lattice\"}"), "$.initial.placement: ", BOTH_REJECT},
    {"check_interval_zero", WITH_I("\"jamming\": {\"check_interval\": 0}"), "$.jamming.check_interval: ",
     BOTH_REJECT},
    {"z_min_not_integer", WITH_I("\"rattlers\": {\"z_min_frictionless\": 3.5}"), "$.rattlers.z_min_frictionless: ",
     BOTH_REJECT},
    {"histogram_bins_zero", WITH_I("\"histogram_bins\": 0"), "$.histogram_bins: ", BOTH_REJECT},
    {"histogram_bins_too_many", WITH_I("\"histogram_bins\": 10001"), "$.histogram_bins: ", BOTH_REJECT},
    {"threads_zero", WITH_I("\"threads\": 0"), "$.threads: ", BOTH_REJECT},
    {"threads_too_many", WITH_I("\"threads\": 257"), "$.threads: ", BOTH_REJECT},
    {"threads_not_integer", WITH_I("\"threads\": 1.5"), "$.threads: ", BOTH_REJECT},
    {"empty_output_path", WITH_I("\"output\": {\"final_data\": \"\"}"), "$.output.final_data: ", BOTH_REJECT},
    /* Past the limits of gp_limits.h. */
    {"n_particles_too_many", "{\"n_particles\": 1000001, \"seed\": 1, \"friction\": 0.2, "
     "\"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"}, " PROTO_I "}",
     "$.n_particles: ", BOTH_REJECT},
    {"cycles_too_many",
     WITH_PROTOCOL("\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"cycles\": 10001"),
     "$.protocol.cycles: ", BOTH_REJECT},
    {"steps_too_many", WITH_PROTOCOL("\"method\": \"IV\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"steps\": 10001"),
     "$.protocol.steps: ", BOTH_REJECT},
    {"dphi_too_small", WITH_PROTOCOL("\"method\": \"V\", \"p_initial\": 0.1, \"dphi\": 5e-5"), "$.protocol.dphi: ",
     BOTH_REJECT},
    {"max_time_too_long", WITH_I("\"jamming\": {\"max_time\": 1.5e8}"), "$.jamming.max_time: ", BOTH_REJECT},
    {"path_too_long", WITH_I("\"output\": {\"final_data\": \"" S4096 "a\"}"), "$.output.final_data: ", BOTH_REJECT},
    /* Limits on two fields together: only granpack-solve. */
    {"stage_too_many_steps", WITH_I("\"dt\": 1e-5, \"jamming\": {\"max_time\": 1e8, \"check_interval\": 1e3}"),
     "$.jamming.max_time: max_time / dt is", ONLY_C_REJECTS},
    {"stage_too_many_checks", WITH_I("\"jamming\": {\"max_time\": 1e8, \"check_interval\": 1}"),
     "$.jamming.check_interval: max_time / check_interval is", ONLY_C_REJECTS},
    {"result_too_large",
     "{" HEAD ", \"protocol\": {\"method\": \"III\", \"pressure\": 1e-3, \"p_initial\": 0.1, \"cycles\": 200}, "
     "\"histogram_bins\": 10000}",
     "$.protocol.cycles: the result could take", ONLY_C_REJECTS},
    {"interval_without_time_series", WITH_I("\"output\": {\"time_series_interval\": 5}"),
     "$.output.time_series_interval: ", BOTH_REJECT},
    {"interval_without_trajectory", WITH_I("\"output\": {\"final_data\": \"f.data\", \"trajectory_interval\": 5}"),
     "$.output.trajectory_interval: ", BOTH_REJECT},
    {"empty_trajectory_path", WITH_I("\"output\": {\"trajectory\": \"\"}"), "$.output.trajectory: ", BOTH_REJECT},
};
enum { NCASES = sizeof CASES / sizeof CASES[0] };

/* Shared by all tests: where the files are, and the validator's verdicts. */
static struct {
    char root[1024];     /* repository root (holds tests/validate-json.py) */
    char dir[64];        /* temporary folder of the case files */
    int have_jsonschema; /* /usr/bin/python3 can import jsonschema */
    int bad_rc;          /* validator exit status over all case files */
    char *bad_out;       /* its output: one line per invalid file */
} g;

static int find_root(void)
{
    const char *env = getenv("GP_SOURCE_DIR");
    char from_file[1024];
    snprintf(from_file, sizeof from_file, "%s", __FILE__);
    char *slash = strrchr(from_file, '/');
    if (slash)
        snprintf(slash, sizeof from_file - (size_t)(slash - from_file), "/..");
    else
        snprintf(from_file, sizeof from_file, "..");
    const char *candidates[] = {env, ".", from_file};
    for (size_t i = 0; i < 3; i++) {
        char probe[1200];
        if (candidates[i] == NULL)
            continue;
        snprintf(probe, sizeof probe, "%s/tests/validate-json.py", candidates[i]);
        if (access(probe, R_OK) == 0) {
            snprintf(g.root, sizeof g.root, "%s", candidates[i]);
            return 0;
        }
    }
    return -1;
}

static void case_file(size_t i, char *buf, size_t n)
{
    snprintf(buf, n, "%s/%s.json", g.dir, CASES[i].name);
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* Runs tests/validate-json.py on `files` (space-separated); returns its exit
 * status and its output (malloc'd) in *out. */
static int run_validator(const char *schema, const char *files, char **out)
{
    size_t len = strlen(g.root) * 2 + strlen(schema) + strlen(files) + 64;
    char *cmd = malloc(len);
    snprintf(cmd, len, "'%s/tests/validate-json.py' '%s/%s' %s 2>&1", g.root, g.root, schema, files);
    FILE *p = popen(cmd, "r");
    free(cmd);
    if (p == NULL)
        return -1;
    size_t cap = 4096, used = 0, got;
    char *buf = malloc(cap);
    while ((got = fread(buf + used, 1, cap - used - 1, p)) > 0) {
        used += got;
        if (cap - used < 1024)
            buf = realloc(buf, cap *= 2);
    }
    buf[used] = '\0';
    int status = pclose(p);
    *out = buf;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static int group_setup(void **state)
{
    (void)state;
    if (find_root()) {
        fprintf(stderr, "test_job_schema: cannot find tests/validate-json.py (set GP_SOURCE_DIR)\n");
        return -1;
    }
    g.have_jsonschema = system("/usr/bin/python3 -c 'import jsonschema' >/dev/null 2>&1") == 0;
    if (!g.have_jsonschema)
        fprintf(stderr, "test_job_schema: SKIPPING schema checks: /usr/bin/python3 lacks jsonschema "
                        "(apt-get install python3-jsonschema)\n");
    snprintf(g.dir, sizeof g.dir, "/tmp/gp-job-schema-XXXXXX");
    if (mkdtemp(g.dir) == NULL)
        return -1;
    static char files[NCASES * 128];
    size_t used = 0;
    files[0] = '\0';
    for (size_t i = 0; i < NCASES; i++) {
        char path[256];
        case_file(i, path, sizeof path);
        FILE *f = fopen(path, "w");
        if (f == NULL)
            return -1;
        fputs(CASES[i].text, f);
        fclose(f);
        used += (size_t)snprintf(files + used, sizeof files - used, "'%s' ", path);
    }
    if (g.have_jsonschema)
        g.bad_rc = run_validator("schemas/job.schema.json", files, &g.bad_out);
    return 0;
}

static int group_teardown(void **state)
{
    (void)state;
    char cmd[128];
    free(g.bad_out);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g.dir);
    if (getenv("GP_KEEP_SCHEMA_CASES")) { /* to look at the files by hand */
        fprintf(stderr, "kept %s\n", g.dir);
        return 0;
    }
    return system(cmd) == 0 ? 0 : -1;
}

static void skip_without_jsonschema(void)
{
    if (!g.have_jsonschema) {
        print_message("SKIP: /usr/bin/python3 lacks jsonschema (apt-get install python3-jsonschema)\n");
        skip();
    }
}

/* Whether the validator printed a line for `path`: "PATH: ...". */
static const char *validator_line(const char *out, const char *path)
{
    size_t n = strlen(path);
    for (const char *line = out; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL)
        if (strncmp(line, path, n) == 0 && line[n] == ':')
            return line;
    return NULL;
}

static void test_case_rejected_by_c_and_by_schema_as_promised(void **state)
{
    const job_case *c = *state;
    size_t i = (size_t)(c - CASES);
    gp_job job;
    char err[512], want[256], path[256];
    int rc = gp_job_parse(c->text, "job.json", &job, err, sizeof err);
    if (rc == 0)
        gp_job_free(&job);
    assert_int_equal(rc, -1);
    snprintf(want, sizeof want, "job.json: %s", c->c_path);
    if (strncmp(err, want, strlen(want)) != 0)
        print_message("C message: %s\nwanted:    %s...\n", err, want);
    assert_true(strncmp(err, want, strlen(want)) == 0);
    assert_null(strchr(err, '\n'));

    skip_without_jsonschema();
    case_file(i, path, sizeof path);
    const char *line = validator_line(g.bad_out, path);
    assert_int_equal(g.bad_rc, 1);
    if (c->who == BOTH_REJECT) {
        if (line == NULL)
            print_message("the schema accepted %s:\n%s\n", c->name, c->text);
        assert_non_null(line);
    } else {
        /* These compare two values: JSON Schema cannot say it. */
        if (line != NULL)
            print_message("the schema now rejects %s (update this test): %.200s\n", c->name, line);
        assert_null(line);
    }
}

static void test_valid_full_job_and_its_echo_validate(void **state)
{
    (void)state;
    skip_without_jsonschema();
    gp_job full, minimal, limits, limits_v;
    char err[512], files[2000], p_full[256], p_echo[256], p_min[256], p_min_echo[256], p_lim[256], p_lim_v[256];
    assert_int_equal(gp_job_parse(FULL_JOB, "full.json", &full, err, sizeof err), 0);
    assert_int_equal(gp_job_parse(WITH_I("\"initial\": {\"kinetic_energy\": 0}"), "min.json", &minimal, err,
                                  sizeof err),
                     0);
    assert_int_equal(gp_job_parse(LIMITS_JOB, "limits.json", &limits, err, sizeof err), 0);
    assert_int_equal(gp_job_parse(LIMITS_JOB_V, "limits-v.json", &limits_v, err, sizeof err), 0);
    gp_job_free(&limits);
    gp_job_free(&limits_v);
    cJSON *e1 = gp_job_to_json(&full), *e2 = gp_job_to_json(&minimal);
    char *t1 = cJSON_Print(e1), *t2 = cJSON_Print(e2);
    snprintf(p_full, sizeof p_full, "%s/full.json", g.dir);
    snprintf(p_echo, sizeof p_echo, "%s/full-echo.json", g.dir);
    snprintf(p_min, sizeof p_min, "%s/minimal.json", g.dir);
    snprintf(p_min_echo, sizeof p_min_echo, "%s/minimal-echo.json", g.dir);
    write_file(p_full, FULL_JOB);
    write_file(p_echo, t1);
    write_file(p_min, WITH_I("\"initial\": {\"kinetic_energy\": 0}"));
    write_file(p_min_echo, t2);
    snprintf(p_lim, sizeof p_lim, "%s/limits.json", g.dir);
    snprintf(p_lim_v, sizeof p_lim_v, "%s/limits-v.json", g.dir);
    write_file(p_lim, LIMITS_JOB);
    write_file(p_lim_v, LIMITS_JOB_V);
    snprintf(files, sizeof files, "'%s' '%s' '%s' '%s' '%s' '%s'", p_full, p_echo, p_min, p_min_echo, p_lim, p_lim_v);
    char *out = NULL;
    int rc = run_validator("schemas/job.schema.json", files, &out);
    if (rc != 0)
        print_message("validator (exit %d):\n%s", rc, out);
    assert_int_equal(rc, 0);
    free(out);
    free(t1);
    free(t2);
    cJSON_Delete(e1);
    cJSON_Delete(e2);
    gp_job_free(&full);
    gp_job_free(&minimal);
}

/* A result in the format of schemas/result.schema.json with one state. */
static char *result_text(const char *job_json, const char *status, const char *error)
{
    static const char *const fmt =
        "{\"solver_version\": \"0.1\", \"status\": \"%s\", \"error\": %s, \"job\": %s,\n"
        " \"provenance\": {\"revision\": \"a1b2c3d\", \"compiler\": \"gcc 12.2.0\", \"flags\": \"-O3\",\n"
        "   \"isa\": \"avx2\", \"threads\": 4, \"cjson_version\": \"1.7.15\", \"gsl_version\": \"2.7.1\",\n"
        "   \"host\": \"node1\", \"cpu\": \"AMD EPYC\", \"started\": \"2026-12-15T11:50:07Z\",\n"
        "   \"ended\": \"2026-12-15T11:53:27Z\"},\n"
        " \"steps\": 120000, \"wall_seconds\": 12.5, \"us_per_particle_step\": 0.21, \"threads\": 4,\n"
        " \"self_check\": {\"max_momentum\": 1e-13, \"flips\": 2, \"rebuilds\": 40},\n"
        " \"states\": [{\"label\": \"jam at pressure\", \"index\": 0, \"pressure_applied\": 0.001,\n"
        "   \"pressure_measured\": 0.0010003, \"phi\": 0.61, \"z\": 4.6, \"z_all\": 4.3,\n"
        "   \"rattler_fraction\": 0.05, \"n_rattlers\": 25, \"f_slide\": 0.1, \"contacts\": 1075,\n"
        "   \"pressure_tensor\": [0.001, 0.001, 0.001, 1e-7, -2e-7, 0],\n"
        "   \"cell_lengths\": [9.4, 9.4, 9.4], \"cell_angles\": [90, 90.001, 89.999],\n"
        "   \"kinetic_energy\": 1e-9, \"t_jam\": 1500, \"time\": 3200, \"steps\": 160000,\n"
        "   \"force_ratio_histogram\": {\"bin_edges\": [0, 0.5, 1], \"probability\": [0.75, 0.25]}}]}";
    size_t n = strlen(fmt) + strlen(job_json) + 64;
    char *t = malloc(n);
    snprintf(t, n, fmt, status, error, job_json);
    return t;
}

static void test_result_with_echoed_job_validates(void **state)
{
    (void)state;
    skip_without_jsonschema();
    gp_job job;
    char err[512], ok_path[256], bad_path[256], fail_path[256], files[1200];
    assert_int_equal(gp_job_parse(FULL_JOB, "full.json", &job, err, sizeof err), 0);
    cJSON *echo = gp_job_to_json(&job);
    char *job_text = cJSON_PrintUnformatted(echo);
    char *ok = result_text(job_text, "ok", "null");
    /* status ok must carry a valid job: the $ref to job.schema.json is followed */
    char *bad = result_text("{\"n_particles\": 1}", "ok", "null");
    char *failed = result_text("null", "error", "\"job.json: $.seed: missing required key\"");
    snprintf(ok_path, sizeof ok_path, "%s/result-ok.json", g.dir);
    snprintf(bad_path, sizeof bad_path, "%s/result-bad-job.json", g.dir);
    snprintf(fail_path, sizeof fail_path, "%s/result-error.json", g.dir);
    write_file(ok_path, ok);
    write_file(bad_path, bad);
    write_file(fail_path, failed);
    char *out = NULL;
    snprintf(files, sizeof files, "'%s' '%s'", ok_path, fail_path);
    int rc = run_validator("schemas/result.schema.json", files, &out);
    if (rc != 0)
        print_message("validator (exit %d):\n%s", rc, out);
    assert_int_equal(rc, 0);
    free(out);
    snprintf(files, sizeof files, "'%s'", bad_path);
    rc = run_validator("schemas/result.schema.json", files, &out);
    assert_int_equal(rc, 1);
    assert_non_null(validator_line(out, bad_path));
    assert_non_null(strstr(out, "$.job"));
    free(out);
    free(ok);
    free(bad);
    free(failed);
    free(job_text);
    cJSON_Delete(echo);
    gp_job_free(&job);
}

int main(void)
{
    static char names[NCASES][128];
    static struct CMUnitTest tests[NCASES + 2];
    for (size_t i = 0; i < NCASES; i++) {
        snprintf(names[i], sizeof names[i], "test_%s_%s", CASES[i].name,
                 CASES[i].who == BOTH_REJECT ? "rejected_by_c_and_schema" : "rejected_by_c_only");
        tests[i] = (struct CMUnitTest){names[i], test_case_rejected_by_c_and_by_schema_as_promised, NULL, NULL,
                                       (void *)&CASES[i]};
    }
    tests[NCASES] = (struct CMUnitTest)cmocka_unit_test(test_valid_full_job_and_its_echo_validate);
    tests[NCASES + 1] = (struct CMUnitTest)cmocka_unit_test(test_result_with_echoed_job_validates);
    return _cmocka_run_group_tests("job_schema", tests, NCASES + 2, group_setup, group_teardown);
}
