/* result.h: reading a solver's result JSON (the contract of granpack-solve:
 * solver_version, status, error, job, steps, wall_seconds, states[]) into
 * the per-state rows the store keeps. */
#ifndef GP_RESULT_H
#define GP_RESULT_H

#include <stddef.h>

/* One measured state of a result, as the store keeps it (queue/store.h:
 * the table `states`). */
typedef struct {
    int idx;
    const char *label;
    double pressure_applied; /* NaN for null */
    double pressure_measured, phi, z, z_all, rattler_fraction, f_slide, t_jam;
    long long contacts;
} gp_state_row;

typedef struct {
    int ok;               /* status == "ok" */
    char error[512];      /* the solver's error message when not ok */
    char revision[256];   /* provenance.revision: the solver's source revision, "" when absent */
    gp_state_row *states; /* labels point into `labels` storage */
    size_t n_states;
    char **labels;
} gp_result;

/* Parses the result text, in time and memory linear in its length: a text
 * of more than GP_LIMIT_RESULT_BYTES, or of more than GP_LIMIT_RESULT_VALUES
 * JSON values, is refused before it is parsed.  Every number must be finite,
 * and index and contacts whole numbers that fit (index an int, contacts at
 * most 2^53).  Returns 0 with *r filled (free with gp_result_free), or -1
 * with one line in err saying what is wrong.  A result with status "error"
 * parses successfully (ok = 0, no states required). */
int gp_result_parse(const char *text, gp_result *r, char *err, size_t errlen);

/* As gp_result_parse, and refuses a result with more states than its job
 * (the job JSON the scheduler stored and gave the solver) can produce,
 * gp_job_max_states: I 1, II 2, III cycles, IV steps + 1, V 1 + ceil(1 /
 * dphi) (each volume step lowers phi by dphi from at most 1, and the solver
 * stops before 0). */
int gp_result_parse_for_job(const char *text, const char *job_json, gp_result *r, char *err,
                            size_t errlen);

void gp_result_free(gp_result *r);

#endif
