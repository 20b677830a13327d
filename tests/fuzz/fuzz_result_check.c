/* fuzz_result_check.c: the scheduler's checks of a result against the job
 * it was sent for, gp_result_parse_for_job (scheduler/model/result.c): physical
 * ranges, the protocol's states in order, the echoed job.  The job sent is
 * the input's own echo ($.job) when it has one, so that mutations of a real
 * result reach the states; for one input in four it is a fixed method III
 * job instead, so that the echo comparison is exercised too. */
#include "fuzz_util.h"

#include <math.h>

#include <cjson/cJSON.h>

#include "job.h"
#include "result.h"

static const char fixed_job[] =
    "{\"n_particles\": 20, \"seed\": 1, \"friction\": 0.2, \"barostat\": {\"pdamp\": 2.25, \"drag\": 0,"
    " \"stress\": \"tri\"}, \"protocol\": {\"method\": \"III\", \"p_initial\": 0.1, \"pressure\": 0.001,"
    " \"cycles\": 3}}";

/* The job sent: the input's echo, or the fixed job (a new string). */
static char *job_sent(const char *text, size_t size)
{
    cJSON *root = size % 4 == 0 ? NULL : cJSON_Parse(text);
    const cJSON *echo = cJSON_GetObjectItemCaseSensitive(root, "job");
    char *job = cJSON_IsObject(echo) ? cJSON_PrintUnformatted(echo) : strdup(fixed_job);
    cJSON_Delete(root);
    if (!job)
        abort();
    return job;
}

/* The label and index of state i of the job's method (solver/protocol.c),
 * written again here so that the harness does not trust the checker. */
static int expected(const gp_job *job, size_t i, char *label, size_t len)
{
    static const char *const first[] = {"final", "initial"};
    switch (job->protocol.method) {
    case GP_METHOD_I: snprintf(label, len, "final"); return 0;
    case GP_METHOD_II: snprintf(label, len, "%s", first[i == 0]); return (int)i;
    case GP_METHOD_III: snprintf(label, len, "cycle %zu", i + 1); return (int)i + 1;
    default: snprintf(label, len, "step %zu", i); return (int)i;
    }
}

static void check_believed(const gp_result *r, const char *job_text)
{
    gp_job job;
    char err[512];
    FUZZ_REQUIRE(gp_job_parse(job_text, "job", &job, err, sizeof err) == 0, "believed for a job that does not parse");
    double most = gp_job_max_states(&job);
    FUZZ_REQUIRE(r->n_states >= 1 && (double)r->n_states <= most, "%zu states, at most %g", r->n_states, most);
    if (job.protocol.method != GP_METHOD_V)
        FUZZ_REQUIRE((double)r->n_states == most, "%zu states of %g", r->n_states, most);
    for (size_t i = 0; i < r->n_states; i++) {
        const gp_state_row *s = &r->states[i];
        char label[64];
        int idx = expected(&job, i, label, sizeof label);
        FUZZ_REQUIRE(s->idx == idx && strcmp(s->label, label) == 0, "state %zu is \"%s\" %d", i, s->label, s->idx);
        FUZZ_REQUIRE(s->phi > 0 && s->phi < 0.75, "phi %g", s->phi);
        FUZZ_REQUIRE(s->z >= 0 && s->z_all >= 0, "z %g, z_all %g", s->z, s->z_all);
        FUZZ_REQUIRE(s->rattler_fraction >= 0 && s->rattler_fraction <= 1, "rattler_fraction %g", s->rattler_fraction);
        FUZZ_REQUIRE(s->f_slide >= 0 && s->f_slide <= 1, "f_slide %g", s->f_slide);
        FUZZ_REQUIRE(s->pressure_measured > 0, "pressure_measured %g", s->pressure_measured);
        FUZZ_REQUIRE(isnan(s->pressure_applied) || s->pressure_applied > 0, "pressure_applied %g", s->pressure_applied);
    }
    gp_job_free(&job);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size), err[1024];
    char *job = job_sent(text, size);
    gp_result r;
    int rc = gp_result_parse_for_job(text, job, &r, err, sizeof err);
    FUZZ_REQUIRE(rc >= -1 && rc <= 1, "returned %d", rc);
    if (rc != 0) {
        fuzz_check_error("gp_result_parse_for_job", err);
        FUZZ_REQUIRE(r.n_states == 0 && !r.states && !r.labels, "a refused result left states");
    } else {
        fuzz_say("gp_result_parse_for_job", "believed");
        if (r.ok)
            check_believed(&r, job);
        gp_result_free(&r);
    }
    free(job);
    free(text);
    return 0;
}
