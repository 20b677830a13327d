/* job_json.h: the job's echo as JSON, the one part of the job's API that
 * speaks cJSON (job.h, which the engine's headers include, does not).  Its
 * callers are the result writer and the checkpoint's match (job_run.c), and
 * the scheduler, which stores and keys the echo; defined in job.c. */
#ifndef GP_JOB_JSON_H
#define GP_JOB_JSON_H

#include <cjson/cJSON.h>
#include "job.h"

/* The job with every default filled in, as a new cJSON object (NULL when out
 * of memory), keys in a fixed order, without `threads`, and without the
 * jamming holds when both are 0 (a late group, job_fields.h).  Numbers are cJSON_Raw items holding the
 * shortest text that reads back as the same double (cJSON's own printer may
 * drop the last digit: 0.30000000000000004 would print as 0.3), so print the
 * object, do not read numbers back out of it with cJSON_GetNumberValue. */
cJSON *gp_job_to_json(const gp_job *job);

/* cJSON_ParseWithOpts(text, end, 1), telling why it failed: *oom is 1 when
 * it ran out of memory (cJSON says NULL for that and for bad JSON alike; its
 * allocations are watched through its hooks, installed at the first call),
 * so that a caller reports memory as the machine's fault, not the input's.
 * The reader of jobs and of campaigns; defined in input_file.c. */
cJSON *gp_input_parse_json(const char *text, const char **end, int *oom);

#endif
