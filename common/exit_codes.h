/* exit_codes.h: granpack-solve's exit statuses, the contract between the
 * solver and the scheduler that runs it (scheduler/run/outcome.c decides an
 * attempt's outcome from them).  0: every state jammed; 1: runtime failure
 * that another run may not repeat (out of memory, an output that cannot be
 * written; a result with status "error" is written); 3: a failure every run
 * of the job repeats, since a run is deterministic (a stage did not jam
 * within max_time, the state became non-finite, the cell too thin; a result
 * with status "error" is written): the scheduler does not retry it; 2: bad
 * job or usage, nothing written; 75 (EX_TEMPFAIL): stopped by SIGTERM/SIGINT
 * or at its deadline, checkpointed, run again to continue. */
#ifndef GP_EXIT_CODES_H
#define GP_EXIT_CODES_H

#define GP_SOLVE_EXIT_JAMMED 0
#define GP_SOLVE_EXIT_FAILED 1
#define GP_SOLVE_EXIT_BAD_JOB 2 /* or bad usage */
#define GP_SOLVE_EXIT_DETERMINISTIC 3
#define GP_SOLVE_EXIT_STOPPED 75

#endif
