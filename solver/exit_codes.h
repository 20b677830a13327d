/* exit_codes.h: granpack-solve's exit statuses, the contract between the
 * solver and the scheduler that runs it (scheduler/run/outcome.c decides an
 * attempt's outcome from them).  0: every state jammed; 1: runtime failure
 * (a result with status "error" is written); 2: bad job or usage, nothing
 * written; 75 (EX_TEMPFAIL): stopped by SIGTERM/SIGINT or at its deadline,
 * checkpointed, run again to continue.
 * job_run.c still returns its own literals and job_run.h's GP_EXIT_STOPPED
 * (the same 75: tests/test_sched_outcome.c checks that they agree); they are
 * to use these names. */
#ifndef GP_EXIT_CODES_H
#define GP_EXIT_CODES_H

#define GP_SOLVE_EXIT_JAMMED 0
#define GP_SOLVE_EXIT_FAILED 1
#define GP_SOLVE_EXIT_BAD_JOB 2 /* or bad usage */
#define GP_SOLVE_EXIT_STOPPED 75

#endif
