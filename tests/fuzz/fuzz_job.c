/* fuzz_job.c: the job parser, gp_job_parse (solver/job.c).  A job it accepts
 * must echo (gp_job_to_json) to text that it accepts again and that echoes
 * to the same text (job.c's invariant: the echo is the job's identity, the
 * key its checkpoints are matched by). */
#include "fuzz_util.h"

#include <cjson/cJSON.h>

#include "job.h"
#include "job_json.h"

static char *echo_of(const gp_job *job)
{
    cJSON *echo = gp_job_to_json(job);
    FUZZ_REQUIRE(echo != NULL, "gp_job_to_json returned NULL");
    char *text = cJSON_PrintUnformatted(echo);
    cJSON_Delete(echo);
    FUZZ_REQUIRE(text != NULL, "cannot print the echo");
    return text;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size), err[1024];
    gp_job job;
    if (gp_job_parse(text, "fuzz.json", &job, err, sizeof err) != 0) {
        fuzz_check_error("gp_job_parse", err);
        free(text);
        return 0;
    }
    fuzz_say("gp_job_parse", "accepted");
    char *echo = echo_of(&job);
    gp_job again;
    int rc = gp_job_parse(echo, "echo.json", &again, err, sizeof err);
    FUZZ_REQUIRE(rc == 0, "the echo of an accepted job is refused: %s\necho: %s", err, echo);
    char *echo2 = echo_of(&again);
    FUZZ_REQUIRE(strcmp(echo, echo2) == 0, "the echo changes when read back:\n%s\n%s", echo, echo2);
    free(echo2);
    gp_job_free(&again);
    free(echo);
    gp_job_free(&job);
    free(text);
    return 0;
}
