/* gp_limits.h: every limit on what a user or a file may hand granpack, in one
 * place.  The solver's readers (job, LAMMPS data file, checkpoint) and the
 * scheduler's (campaign, result, store) check sizes and counts against these
 * before they allocate or loop, and a value past a limit is a one-line error
 * with exit code 2.  docs/guide.md ("Limits") lists them for users; keep the two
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
#define GP_LIMIT_RESULT_VALUES (4L << 20)    /* JSON values in a result: cJSON takes ~80 bytes a value */
#define GP_LIMIT_CHECKPOINT_BYTES (4L << 30) /* a checkpoint (and at most what the job's own can take) */
/* Only regular files are read: a directory, a FIFO or a device is refused. */
#define GP_LIMIT_LINE_CHARS 1024 /* a line of a data file, its title line included (an atom line has ~250) */

/* Strings. */
#define GP_LIMIT_NAME_CHARS 100   /* a campaign's name: printable, no control characters */
#define GP_LIMIT_STRING_CHARS 4096 /* any other string (description, paths, URLs) */

#include <stddef.h>

/* The characters of UTF-8 text as these limits (and JSON Schema's maxLength)
 * count them: code points, the bytes that do not continue a character. */
static inline size_t gp_limit_utf8_chars(const char *s)
{
    size_t n = 0;
    for (; *s; s++)
        n += ((unsigned char)*s & 0xc0) != 0x80;
    return n;
}

/* Jobs. */
#define GP_LIMIT_PARTICLES 1000000 /* n_particles, and atoms in a data file */
#define GP_LIMIT_CYCLES 10000      /* method III cycles */
#define GP_LIMIT_STEPS 10000       /* method IV pressure steps */
#define GP_LIMIT_DPHI_MIN 1e-4     /* method V's dphi at least: 10^4 volume steps from phi 1 to 0 */
#define GP_LIMIT_VOLUME_STEPS 10000 /* method V volume steps: ceil(1 / dphi) at most (job.h) */
#define GP_LIMIT_HISTOGRAM_BINS 10000
/* jamming.max_time, tau of one stage.  1e8 (10 times the 1e7 of the paper's
 * campaigns; 1e9 before it was enforced): the jamming detector keeps 88 bytes
 * per check, and at the default check every 10 tau 1e8 tau is 10^7 checks,
 * GP_LIMIT_STAGE_CHECKS (880 MB). */
#define GP_LIMIT_MAX_TIME 1e8
/* Limits that tie job fields together (JSON Schema cannot say them; only
 * granpack-solve checks them). */
#define GP_LIMIT_STAGE_STEPS 1e12  /* time steps of one stage, max_time / dt: long and exact */
#define GP_LIMIT_STAGE_CHECKS 1e7  /* jamming checks of one stage, max_time / check_interval */
/* And the result: its worst-case size (gp_job_max_result_bytes: states times
 * two histograms of histogram_bins numbers) is at most GP_LIMIT_RESULT_BYTES.
 * The paper's studies (10^3 cycles of 20 bins) take ~2 MB. */

/* LAMMPS data files (the cell and where atoms may be). */
#define GP_LIMIT_TILT 1.0  /* |xy|, |xz| at most this times the x length, |yz| the y length (LAMMPS: 0.5) */
#define GP_LIMIT_IMAGE 512 /* an atom at most this many periods outside the cell (LAMMPS's image flags
                              are 10-bit, -512..511) */

/* Campaigns. */
#define GP_LIMIT_SEEDS 10000          /* seeds per point */
#define GP_LIMIT_CAMPAIGN_JOBS 100000 /* jobs one campaign expands to */
#define GP_LIMIT_MAX_ATTEMPTS 100
#define GP_LIMIT_TIME_LIMIT (366.0 * 24 * 3600) /* seconds of wall time per attempt: one year */

#endif
