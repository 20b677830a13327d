/* job_run.h: granpack-solve's job mode: one job JSON in, one result JSON
 * out (schemas/result.schema.json).  Exit codes: 0 every state jammed,
 * 1 runtime failure (result written with status "error"), 2 bad job or
 * usage (nothing written), 75 stopped by SIGTERM/SIGINT or at its deadline
 * (checkpointed: run again to continue).  With --checkpoint, a deadline
 * (--deadline S: wall seconds from the start; $GRANPACK_DEADLINE: a Unix
 * time; the earlier wins) makes the run checkpoint and stop max(2 %, 5 s)
 * of the time it was given before it (the 5 s at most a tenth of it), besides
 * the checkpoints every --checkpoint-interval.  Each checkpoint is followed
 * by CKPT.progress ("steps N", "wall_seconds W"), removed with it, by which
 * a scheduler tells a run that got further from one that did not.  Threads of the
 * time step: --threads N, else the job's "threads", else $GRANPACK_THREADS,
 * else 1; an execution setting that the result records beside its wall time
 * and that neither the job echo nor the checkpoint's job key contains. */
#ifndef GP_JOB_RUN_H
#define GP_JOB_RUN_H

/* Its exit statuses: exit_codes.h. */
int gp_job_main(int argc, char **argv);

#endif
