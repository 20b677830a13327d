/* fuzz_campaign.c: the campaign parser, gp_campaign_parse
 * (scheduler/model/campaign.c), with its expansion into points and jobs.  What it
 * accepts must be consistent (every job in a point, the points' job counts
 * adding up) and every job it makes must be a job the solver accepts
 * (gp_job_parse: the first job of each point, at most 64, to keep each run
 * fast). */
#include "fuzz_util.h"

#include "campaign.h"
#include "job.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = fuzz_text(data, size), err[1024];
    gp_campaign c;
    if (gp_campaign_parse(text, "fuzz.json", &c, err, sizeof err) != 0) {
        fuzz_check_error("gp_campaign_parse", err);
        free(text);
        return 0;
    }
    fuzz_say("gp_campaign_parse", "accepted");
    FUZZ_REQUIRE(c.n_jobs > 0 && c.n_points > 0, "%zu jobs in %zu points", c.n_jobs, c.n_points);
    size_t in_points = 0;
    for (size_t p = 0; p < c.n_points; p++)
        in_points += c.points[p].n_jobs;
    FUZZ_REQUIRE(in_points == c.n_jobs, "the points hold %zu jobs of %zu", in_points, c.n_jobs);
    size_t checked = 0, last_point = (size_t)-1;
    for (size_t k = 0; k < c.n_jobs; k++) {
        const gp_campaign_job *j = &c.jobs[k];
        FUZZ_REQUIRE(j->point < c.n_points, "job %zu in point %zu of %zu", k, j->point, c.n_points);
        FUZZ_REQUIRE(j->job_json && strlen(j->key) == 64, "job %zu without its JSON or key", k);
        if (j->point == last_point || checked >= 64)
            continue;
        last_point = j->point;
        checked++;
        gp_job job;
        int rc = gp_job_parse(j->job_json, "campaign job", &job, err, sizeof err);
        FUZZ_REQUIRE(rc == 0, "job %zu of an accepted campaign is refused by the solver: %s\njob: %s", k, err,
                     j->job_json);
        gp_job_free(&job);
    }
    gp_campaign_free(&c);
    free(text);
    return 0;
}
