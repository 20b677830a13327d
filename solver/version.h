/* version.h: the solver version, recorded in every result file. */
#ifndef GP_VERSION_H
#define GP_VERSION_H

#define GP_SOLVER_VERSION "granpack-solve 0.1.0"

#endif
