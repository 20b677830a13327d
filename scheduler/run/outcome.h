/* outcome.h: the attempt policy: how an ended solver task becomes the
 * attempt's outcome (queue/store.h's gp_outcome) and its one-line error,
 * and how long the next task of a job may run.  Pure functions of what they
 * are given: no files, no database, no clock, so every case is a table row
 * (tests/test_sched_outcome.c).  run/runner.c gathers the inputs and records. */
#ifndef GP_RUN_OUTCOME_H
#define GP_RUN_OUTCOME_H

#include <stddef.h>
#include "store.h"
#include "backend.h"

/* A job's time budget as one task of it starts. */
typedef struct {
    double task_limit;       /* this task's time limit, seconds (gp_run_task_limit) */
    double job_limit;        /* the campaign's time_limit: the job's, its attempts summed */
    double wall_before;      /* wall seconds of the job's earlier attempts */
    int attempts_before;
    int last_task;           /* task_limit is all the job has left: stopped by it, out of time */
    long long steps_before;  /* checkpoint steps the latest earlier attempt left (0: none) */
} gp_run_budget;

/* The task's result file as the runner found it. */
typedef enum {
    GP_RUN_RESULT_NONE,    /* no result file */
    GP_RUN_RESULT_REFUSED, /* unreadable, unparsable or not this job's: `message` says why */
    GP_RUN_RESULT_OK,      /* parsed, status "ok" */
    GP_RUN_RESULT_ERROR    /* parsed, status "error" */
} gp_run_result_kind;

typedef struct {
    gp_run_result_kind kind;
    const char *message; /* REFUSED: why; OK, ERROR: the result's own error text ("" for none) */
} gp_run_result;

/* Sets *b's task_limit and last_task from the rest of *b and the campaign's
 * task_time_limit, cut to the partition's max_time (0: none) and to what is
 * left of job_limit (then the task is the job's last). */
void gp_run_task_limit(gp_run_budget *b, double task_time_limit, double max_time);

/* Whether the job is out of time before its task starts (a job retried
 * without a larger time_limit): 1 with the error in `error`, else 0. */
int gp_run_out_of_time(const gp_run_budget *b, char *error, size_t len);

/* The outcome of an ended task: `e` how it ended, `b` the budget it started
 * with, `steps` the checkpoint steps it left (CKPT.progress; 0 for none),
 * `r` its result file.  Writes the attempt's error into `error` ("" for a
 * done attempt). */
gp_outcome gp_run_outcome(const gp_task_end *e, const gp_run_budget *b, long long steps,
                          const gp_run_result *r, char *error, size_t len);

/* The last non-empty line of a stderr tail, for one-line messages. */
void gp_run_last_line(const char *tail, char *out, size_t len);

#endif
