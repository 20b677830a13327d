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
 * parses successfully (ok = 0, no states required, nothing checked).
 *
 * A well-formed "ok" result whose numbers are outside their physical ranges
 * (phi in (0, 0.75), z and z_all >= 0, rattler_fraction and f_slide in
 * [0, 1], pressures > 0, t_jam >= 0) is not believed: 1, with the first
 * such number named in err, *r empty.  The caller keeps such a result for
 * inspection and never aggregates it; a -1 one is not worth keeping. */
int gp_result_parse(const char *text, gp_result *r, char *err, size_t errlen);

/* As gp_result_parse, checked against the job sent to the solver (the job
 * file's text, which the scheduler stored).  -1 also for a result with more
 * states than the job can produce (gp_job_max_states: I 1, II 2, III
 * cycles, IV steps + 1, V 1 + ceil(1 / dphi): each volume step lowers phi by
 * dphi from at most 1, and the solver stops before 0) or a job that does not
 * parse; 1 also when its states are not the protocol's in order (labels and
 * indices of solver/protocol.c; every state of I-IV, at least one of V), or
 * its echoed $.job, through the solver's parser and echo, is not the job
 * sent byte for byte. */
int gp_result_parse_for_job(const char *text, const char *job_json, gp_result *r, char *err,
                            size_t errlen);

void gp_result_free(gp_result *r);

#endif
