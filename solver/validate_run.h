/* validate_run.h: granpack-solve's validation mode: start from a LAMMPS
 * data file, run a fixed number of steps in one stress mode, write a dump
 * and a thermo file that compare directly with `lmp`'s. */
#ifndef GP_VALIDATE_RUN_H
#define GP_VALIDATE_RUN_H

#include <stdio.h>

/* Parses the validation options in argv and runs.  Returns the exit code:
 * 0 ok, 1 runtime failure, 2 bad input or usage. */
int gp_validate_main(int argc, char **argv);

/* Prints the validation options (part of granpack-solve --help). */
void gp_validate_usage(FILE *out);

#endif
