/* sbatch.h: a campaign's `slurm` block, the sbatch options its Slurm tasks
 * are submitted with: {"account": "proj", "qos": "normal", "mem": "4G",
 * "constraint": "skylake"}, each optional.  Like threads and output it is a
 * scheduler field, in no job's JSON, key or point; the runner reads it from
 * the campaign's stored text when it starts a job, and the Slurm backend
 * writes it into the job's array script as #SBATCH lines (after those of
 * run --sbatch-option), one array per campaign's options. */
#ifndef GP_SBATCH_H
#define GP_SBATCH_H

#include <cjson/cJSON.h>
#include <stddef.h>

#define GP_SBATCH_TEXT_MAX 1100 /* the four options, 255 characters each, and their names */

/* Reads a campaign's `slurm` object (NULL: none) into out[len] as sbatch
 * options, one a line ("--account=proj\n--mem=4G\n"; "" for none), in the
 * order account, qos, mem, constraint.  Returns 0, or -1 with "KEY: what is
 * wrong" (KEY relative to the object, "" for the object itself) in err. */
int gp_sbatch_read(const cJSON *slurm, char *out, size_t len, char *key, size_t keylen, char *err,
                   size_t errlen);

/* As gp_sbatch_read, from a campaign's (validated) canonical text; an
 * unreadable text asks for nothing. */
void gp_sbatch_from_spec(const char *spec, char *out, size_t len);

#endif
