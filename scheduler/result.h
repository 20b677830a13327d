/* result.h: reading a solver's result JSON (the contract of granpack-solve:
 * solver_version, status, error, job, steps, wall_seconds, states[]) into
 * the per-state rows the store keeps. */
#ifndef GP_RESULT_H
#define GP_RESULT_H

#include <stddef.h>
#include "store.h"

typedef struct {
    int ok;               /* status == "ok" */
    char error[512];      /* the solver's error message when not ok */
    gp_state_row *states; /* labels point into `labels` storage */
    size_t n_states;
    char **labels;
} gp_result;

/* Parses the result text.  Returns 0 with *r filled (free with
 * gp_result_free), or -1 with one line in err saying what is missing.
 * A result with status "error" parses successfully (ok = 0, no states
 * required). */
int gp_result_parse(const char *text, gp_result *r, char *err, size_t errlen);
void gp_result_free(gp_result *r);

#endif
