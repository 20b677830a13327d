/* run/solver_info.h: which solver program the scheduler runs, and the source
 * revision it was built from (its --version), so that every attempt records
 * the revision it ran and `status`, `table`, `export`, `report` and
 * `retry --stale` can tell results of another solver build (solver/include/provenance.h). */
#ifndef GP_SOLVER_INFO_H
#define GP_SOLVER_INFO_H

#include <stddef.h>

/* The solver: `opt` (--solver), else $GRANPACK_SOLVE, else granpack-solve
 * beside the running program, else "granpack-solve" on the PATH. */
void gp_solver_path(const char *opt, char *out, size_t len);

/* The "revision: X" line of `solver --version`, into out[len].  Returns 0,
 * or -1 with one line in err (the solver cannot be run, does not answer in
 * a few seconds, or names no revision). */
int gp_solver_revision(const char *solver, char *out, size_t len, char *err, size_t errlen);

#endif
