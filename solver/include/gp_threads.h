/* gp_threads.h: how many threads a job gets when it says "auto", the one
 * rule granpack-solve (job_run.c, validate_run.c) and the scheduler (the
 * cores it gives a job: run/runner.c, cli/run.c) both apply, so that the two
 * agree on a job's threads.  Part of the solver library's public API
 * (solver/include/); defined in governor.c, whose step-by-step thread
 * governor is the engine's own (governor.h). */
#ifndef GP_THREADS_H
#define GP_THREADS_H

/* Threads "auto": the threads a run of n_particles spheres gets on `cores`
 * cores.  One below GP_PARALLEL_MIN particles (particles.h: no parallel
 * region is opened there, as it costs more than it saves); above, one thread
 * per GP_AUTO_PARTICLES_PER_THREAD particles, at most `cores` and at most
 * GP_AUTO_MAX_THREADS (the most whose speed-up has been measured to pay:
 * docs/benchmarks.md).  The scheduler applies the same rule to the cores it
 * gives a job. */
enum { GP_AUTO_PARTICLES_PER_THREAD = 1024, GP_AUTO_MAX_THREADS = 8 };
int gp_threads_auto(long n_particles, int cores);

/* The cores this process may run on (its CPU affinity, which Slurm and
 * taskset set), at least 1. */
int gp_cores_available(void);

#endif
