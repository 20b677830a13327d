/* gp_limits.h: every limit on what a user or a file may hand granpack, in one
 * place.  The solver's readers (job, LAMMPS data file, checkpoint) and the
 * scheduler's (campaign, result, store) check sizes and counts against these
 * before they allocate or loop, and a value past a limit is a one-line error
 * with exit code 2.  README.md ("Limits") lists them for users; keep the two
 * in step, and the schemas' maxima (schemas/NAME.schema.json) equal to these.
 *
 * The limits are generous for the studies granpack is for (the paper's largest
 * systems have 10^4 spheres and 10^3 cycles) and small enough that no input
 * can make a reader take more than a few hundred MB or loop without end. */
#ifndef GP_LIMITS_H
#define GP_LIMITS_H

/* Input files, in bytes.  A file larger than its limit is refused before it is read. */
#define GP_LIMIT_JOB_BYTES (1L << 20)        /* a job JSON */
#define GP_LIMIT_CAMPAIGN_BYTES (1L << 20)   /* a campaign JSON */
#define GP_LIMIT_DATA_BYTES (1L << 30)       /* a LAMMPS data file (--data, initial.data) */
#define GP_LIMIT_RESULT_BYTES (64L << 20)    /* a result JSON (read by the scheduler) */
#define GP_LIMIT_CHECKPOINT_BYTES (4L << 30) /* a checkpoint (and at most what the job's own can take) */

/* Strings. */
#define GP_LIMIT_NAME_CHARS 100   /* a campaign's name: printable, no control characters */
#define GP_LIMIT_STRING_CHARS 4096 /* any other string (description, paths, URLs) */

/* Jobs. */
#define GP_LIMIT_PARTICLES 1000000 /* n_particles, and atoms in a data file */
#define GP_LIMIT_CYCLES 10000      /* method III cycles */
#define GP_LIMIT_STEPS 10000       /* method IV pressure steps */
#define GP_LIMIT_HISTOGRAM_BINS 10000
#define GP_LIMIT_MAX_TIME 1e9      /* jamming.max_time, tau of one stage */

/* Campaigns. */
#define GP_LIMIT_SEEDS 10000          /* seeds per point */
#define GP_LIMIT_CAMPAIGN_JOBS 100000 /* jobs one campaign expands to */
#define GP_LIMIT_MAX_ATTEMPTS 100
#define GP_LIMIT_TIME_LIMIT (366.0 * 24 * 3600) /* seconds of wall time per attempt: one year */

#endif
