/* run/preflight.h: what every job needs from its environment, checked by
 * the runner before it starts a job and again after an attempt fails, so
 * that a fault of the machine (a full or read-only filesystem, a file where
 * a directory should be, too few file descriptors) stops the run instead of
 * using up every queued job's attempts.  The rule, for docs/guide.md: an
 * attempt is charged to its job unless this check fails after it, or one of
 * the scheduler's own files (the job file, the result file) fails with an
 * errno gp_preflight_environment_errno names. */
#ifndef GP_RUN_PREFLIGHT_H
#define GP_RUN_PREFLIGHT_H

#include <stddef.h>

/* Free space a job needs at least on the work and outputs filesystems, in
 * MB (10^6 bytes), unless $GRANPACK_MIN_FREE_MB says otherwise: a result and
 * a checkpoint of a large job are tens of MB. */
#define GP_PREFLIGHT_MIN_FREE_MB 64.0

/* File descriptors a job needs free at least: the solver's stderr pipe and
 * its files, the result and job files the runner reads and writes, and
 * SQLite's journal, with room to spare. */
#define GP_PREFLIGHT_FDS_PER_JOB 16

/* Checks that `work` (DB.d) is a directory a file can be created in, that
 * `outputs` (DB.outputs) is one too or does not exist yet, that both have
 * the free space above, and that this process has GP_PREFLIGHT_FDS_PER_JOB
 * file descriptors to spare.  Returns 0, or -1 with one line in err naming
 * the path and what is wrong. */
int gp_preflight_check(const char *work, const char *outputs, char *err, size_t len);

/* Whether errno value e, from one of the scheduler's own files, is the
 * environment's fault, not the job's: ENOSPC, EDQUOT, EROFS, EACCES, EPERM,
 * EMFILE, ENFILE, ENOTDIR, EFBIG (a `ulimit -f`: SIGXFSZ is ignored). */
int gp_preflight_environment_errno(int e);

#endif
