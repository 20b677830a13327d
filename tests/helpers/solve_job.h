/* solve_job.h: run granpack-solve on a job given as text, for the tests. */
#ifndef GP_TEST_SOLVE_JOB_H
#define GP_TEST_SOLVE_JOB_H

#include <stddef.h>

#include <cjson/cJSON.h>

void gp_test_write_text(const char *path, const char *text);

/* The whole file as a NUL-terminated string (free it), or NULL. */
char *gp_test_slurp(const char *path);

/* The file at path parsed as JSON (cJSON_Delete it); fails the calling
 * test when it cannot be read or is not JSON. */
cJSON *gp_test_read_json(const char *path);

/* The steps that the checkpoint CKPT's CKPT.progress file records, or -1
 * when there is none (or it cannot be read). */
long gp_test_progress_steps(const char *ckpt);

/* Writes `job` to DIR/NAME.json and runs build/granpack-solve on it with
 * "-o DIR/NAME.result.json" and the NULL-terminated `extra` arguments (or
 * NULL).  Returns the exit status; *result is the parsed result or NULL
 * when none was written; stderr goes to err when err is not NULL. */
int gp_test_solve(const char *dir, const char *name, const char *job, const char *const *extra, cJSON **result,
                  char *err, size_t errlen);

/* Asserts that granpack-solve rejects the job: exit 2, one line naming the
 * job file and containing path_in_message, and no result written. */
void gp_test_expect_rejected(const char *dir, const char *name, const char *job, const char *path_in_message);

/* Removes what may differ between two runs of the same job: the timings and
 * the thread count (execution settings, outside the job). */
void gp_test_drop_timing(cJSON *result); /* also provenance's threads, isa and times */

/* The state k of a result, and a number of it. */
cJSON *gp_test_state(const cJSON *result, int k);
double gp_test_number(const cJSON *object, const char *key);

#endif
