/* input_file.h: opening a file the solver reads (a job, a LAMMPS data file).
 * Only a regular file of at most `limit` bytes (gp_limits.h) is opened, so
 * that a directory, a FIFO, a device such as /dev/zero or a file too large
 * for its kind is refused in one line before anything is read or allocated,
 * rather than read for ever or reported as "Input/output error". */
#ifndef GP_INPUT_FILE_H
#define GP_INPUT_FILE_H

#include <stddef.h>
#include <stdio.h>

/* Opens path for reading.  `what` names the kind of file in messages ("job
 * file").  Returns the stream, its size in *size; or NULL with one line
 * "PATH: what is wrong" in err. */
FILE *gp_input_open(const char *path, const char *what, long limit, long *size, char *err, size_t errlen);

/* The whole file, NUL-terminated (free it), its length in *len; NULL with
 * one line in err when gp_input_open refuses it, when it cannot be read, when
 * it grew past `limit` while being read, or when it holds a NUL byte (not a
 * text file: a sparse or binary file). */
char *gp_input_read_text(const char *path, const char *what, long limit, size_t *len, char *err, size_t errlen);

/* gp_input_parse_json, the JSON reader of every input, is declared with the
 * job's API that speaks cJSON (job_json.h). */

#endif
