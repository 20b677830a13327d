/* checkpoint.h: the full state of a job run in one file, so that a run
 * stopped at any moment continues bit for bit as if it had not stopped.
 *
 * Saved: the simulation (box, every particle array including forces and
 * torques, positions at the last list build, barostat strain rates and
 * pressures, the neighbour list in its exact pair order with every shear
 * history), the protocol position (stage, steps into it, the jamming
 * detector's samples and its first jamming, the stage's coarse series so
 * far), the outcome so far (states measured, each with its coarse series), the wall time used and the length of the time-series file;
 * for a job that writes a trajectory, also its length, the time of its next
 * frame and the step of its last (a record that only such a job's
 * checkpoints have, after the time-series length, so that every other job's
 * checkpoint is what it was before trajectories existed, in the same format
 * version).  The random generator is used only to make the initial state,
 * so nothing of it is left to save.
 *
 * Format: a header, the body in native-endian binary fields, and an FNV-1a
 * checksum of all of it at the end.  The header says what the body's bytes
 * mean and whose they are: magic "GPCKPT", format version, a byte-order
 * mark, the sizes of the records the body stores raw, the solver revision
 * that wrote it (provenance.h), a hash of the job and the job echo itself.
 * A checkpoint of another format, byte order, build (record sizes),
 * solver revision or job is reported as such, in one line, and not read:
 * the job starts afresh, which gives the same result, since a job is
 * deterministic.  So a checkpoint is for resuming with the solver build
 * that wrote it, on a machine of the same kind, not an archive format.
 * Writes go to a temporary file that is fsync'ed and renamed over the old
 * one, so a crash leaves either the old checkpoint or the new one.
 *
 * A reader trusts nothing in the file before it has all of it: a file
 * longer than any checkpoint of the job could be is not read, and the
 * header, checksum and job echo are verified before any field is parsed;
 * then every count is checked against the bytes left and the job (its
 * particles, histogram bins, stages and states) before anything is
 * allocated from it, and the indices of the neighbour list are checked
 * before they are used. */
#ifndef GP_CHECKPOINT_H
#define GP_CHECKPOINT_H

#include <stddef.h>

#include "integrate.h"
#include "protocol.h"

typedef struct {
    int histogram_bins;    /* of every state's histogram (the job's) */
    double wall_seconds;   /* used by the runs before this one */
    long series_bytes;     /* length of the time-series file at the checkpoint */
    long trajectory_bytes; /* length of the trajectory file at the checkpoint; -1 when the job
                              writes none (output.trajectory absent) */
} gp_checkpoint_extra;

/* The first bytes of every checkpoint: the stem "GPCKPT", then the format's
 * tag (older files end their magic in two digits). */
#define GP_CHECKPOINT_MAGIC "GPCKPT\0\n"
#define GP_CHECKPOINT_MAGIC_STEM 6

/* Writes the checkpoint atomically.  `job_key` identifies the job (its
 * canonical echo).  Returns 0, or -1 with errno set. */
int gp_checkpoint_write(const char *path, const char *job_key, const gp_sim *s, const gp_protocol_pos *pos,
                        const gp_outcome *out, const gp_checkpoint_extra *extra);

/* Reads a checkpoint of `job` (`job_key`: its canonical echo) into a zeroed
 * simulation, position and outcome.  Returns 0; 1 when the file does not
 * exist; -1 when it is not a valid checkpoint of this job: unreadable, not a
 * regular file, empty, truncated, damaged anywhere, of another format, byte
 * order, build or solver revision,
 * another job's, or with contents that do not fit the job (err says which,
 * in one line naming the file).  After a failure the caller frees what was
 * read; in every case but 0 the job starts afresh. */
int gp_checkpoint_read(const char *path, const gp_job *job, const char *job_key, gp_sim *s, gp_protocol_pos *pos,
                       gp_outcome *out, gp_checkpoint_extra *extra, char *err, size_t errlen);

#endif
