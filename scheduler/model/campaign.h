/* campaign.h: a parameter-sweep campaign (schemas/campaign.schema.json) and
 * its expansion into jobs.  A campaign is valid or it is not: parsing checks
 * every rule of the schema (and the few it cannot say, such as
 * p_initial > pressure) before anything is expanded, so a caller that gets 0
 * holds a complete, consistent list of points and jobs. */
#ifndef GP_CAMPAIGN_H
#define GP_CAMPAIGN_H

#include <stddef.h>
#include "axes.h"
#include "outputs.h"

/* Defaults of the scheduler's own campaign fields. */
#define GP_CAMPAIGN_DEFAULT_MAX_ATTEMPTS 3
#define GP_CAMPAIGN_DEFAULT_TIME_LIMIT (24.0 * 3600.0) /* seconds of wall time of a job, all its
                                                          tasks summed; also a task's by default */
#define GP_CAMPAIGN_DEFAULT_THREADS 1
/* threads "auto", as stored (campaigns.threads): each job's threads by its size and the
 * cores the runner has (gp_threads_auto, solver/include/gp_threads.h) */
#define GP_CAMPAIGN_THREADS_AUTO 0

/* One parameter point: the axis values (axes.h) shared by the seeds of a
 * point; its texts are the axis table's static strings. */
typedef struct {
    char key[65];         /* SHA-256 of its jobs' JSON less the seed (gp_util_json_key_without) */
    gp_axis_values v;
    size_t n_jobs;
} gp_campaign_point;

typedef struct {
    char key[65];   /* SHA-256 of job_json */
    char *job_json; /* the solver's echo of the job (gp_job_to_json, printed without
                       whitespace): every default filled in, numbers exact */
    int seed;
    size_t point;   /* index into gp_campaign.points */
} gp_campaign_job;

typedef struct {
    char *name;
    char *spec;     /* canonical text of the whole campaign */
    int seeds;
    int max_attempts;
    double time_limit;      /* seconds of wall time of the whole job: its tasks summed */
    double task_time_limit; /* of one Slurm task or one local attempt (<= time_limit; default
                               time_limit); an execution setting like threads */
    int threads;    /* solver threads per job (granpack-solve --threads), or
                       GP_CAMPAIGN_THREADS_AUTO: an execution setting, in no job's JSON,
                       key or point */
    gp_outputs output; /* the files each job writes besides its result (outputs.h): also a
                          scheduler field, in no job's JSON, key or point */
    gp_campaign_point *points;
    size_t n_points;
    gp_campaign_job *jobs;
    size_t n_jobs;
} gp_campaign;

/* What gp_campaign_parse returns when memory ran out: a fault of the
 * machine, not of the campaign (exit 1, not 2). */
#define GP_CAMPAIGN_NOMEM (-2)

/* Parses, validates and expands the campaign in `text`; `source` names it in
 * messages.  Returns 0 and fills *c (free with gp_campaign_free), or -1 with
 * one line "SOURCE: JSON.PATH: what is wrong" in err and nothing allocated,
 * or GP_CAMPAIGN_NOMEM with "SOURCE: JSON.PATH: out of memory ..." in err. */
int gp_campaign_parse(const char *text, const char *source, gp_campaign *c,
                      char *err, size_t errlen);

/* As gp_campaign_parse, reading the file at `path`. */
int gp_campaign_load(const char *path, gp_campaign *c, char *err, size_t errlen);

void gp_campaign_free(gp_campaign *c);

#endif
