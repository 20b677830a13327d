/* outputs.h: the files a campaign's `output` asks its jobs to write besides
 * the result (a LAMMPS data file of the final packing, a time series, a
 * trajectory), and where they land.
 *
 * `output` is a scheduler field of the campaign, like threads: it is in no
 * job's JSON, key or point (writing files changes no result), so a campaign
 * with or without it expands to the same jobs.  The runner reads it from the
 * campaign's stored text when it starts a job and adds the concrete paths to
 * the job file it writes for the solver.  The paths are derived, never
 * stored (the result echoes them as job.output):
 *
 *   DB.outputs/CAMPAIGN/POINT/seed-N.data        final_data (LAMMPS data file)
 *   DB.outputs/CAMPAIGN/POINT/seed-N.series.txt  time_series
 *   DB.outputs/CAMPAIGN/POINT/seed-N.lammpstrj   trajectory (LAMMPS dump custom)
 *   DB.outputs/CAMPAIGN/POINT/point.json         the point's parameters
 *
 * DB.outputs may be another directory (gp_outputs_dir: --outputs DIR,
 * $GRANPACK_OUTPUTS).  DB is the database's path (as the work directory is DB.d), CAMPAIGN its
 * name, POINT the first GP_OUTPUTS_POINT_CHARS hex digits of the point's key
 * (the SHA-256 of the canonical job JSON without its seed), N the seed.  They
 * depend only on the job, so a retried or resumed attempt writes the same
 * files (the solver's checkpoint resume cuts the time series and trajectory
 * back to the checkpoint), and nothing that cleans DB.d touches them. */
#ifndef GP_OUTPUTS_H
#define GP_OUTPUTS_H

#include <cjson/cJSON.h>
#include <stddef.h>

#define GP_OUTPUTS_POINT_CHARS 16

typedef enum { GP_OUTPUT_FINAL_DATA, GP_OUTPUT_TIME_SERIES, GP_OUTPUT_TRAJECTORY, GP_N_OUTPUTS } gp_output_kind;

/* "final_data", "time_series", "trajectory": the campaign's and job's keys. */
extern const char *const gp_output_names[GP_N_OUTPUTS];

/* What a campaign asks for: want[k]; interval[k] (tau) for the time series
 * and the trajectory (0: the solver's default). */
typedef struct {
    int want[GP_N_OUTPUTS];
    double interval[GP_N_OUTPUTS];
} gp_outputs;

/* Reads a campaign's `output` object (NULL: none asked for) into *o:
 * "final_data": a boolean; "time_series" and "trajectory": false, true (the
 * solver's default interval) or an interval in tau (> 0).  Returns 0, or -1
 * with "KEY: what is wrong" (KEY relative to the object, "" for the object
 * itself) in err. */
int gp_outputs_read(const cJSON *output, gp_outputs *o, char *key, size_t keylen, char *err,
                    size_t errlen);

/* As gp_outputs_read, from a campaign's (validated) canonical text.  An
 * unreadable text asks for nothing. */
void gp_outputs_from_spec(const char *spec, gp_outputs *o);

/* Whether o asks for any file. */
int gp_outputs_any(const gp_outputs *o);

/* The outputs directory: `opt` (--outputs DIR) when not NULL, else
 * $GRANPACK_OUTPUTS when set and not empty, else "DB.outputs" beside the
 * database.  Returns 0, or -1 when it does not fit. */
int gp_outputs_dir(const char *db, const char *opt, char *out, size_t len);

/* Beside the files of each point, POINT/point.json: the point's parameters
 * (the job JSON without seed and output), so that a folder named by a hash
 * says what it holds, as signac's statepoint files do. */
#define GP_OUTPUTS_POINT_FILE "point.json"

/* The point part of the layout from a job's JSON: the first digits of its
 * point's key (gp_util_json_key_without, seed removed): GP_OUTPUTS_POINT_CHARS hex
 * digits and NUL.  Returns 0, or -1 when the JSON does not parse. */
int gp_outputs_point(const char *job_json, char point[GP_OUTPUTS_POINT_CHARS + 1]);

/* The seed of a job's JSON, or -1. */
int gp_outputs_seed(const char *job_json);

/* The path of output `k`: DIR/CAMPAIGN/POINT/seed-N.EXT.  Returns 0, or -1
 * when it does not fit. */
int gp_outputs_path(const char *dir, const char *campaign, const char *point, int seed,
                    gp_output_kind k, char *out, size_t len);

/* The job text for the solver: job_json with "output" set to the paths of
 * what o asks for under dir (creating DIR/CAMPAIGN/POINT and its
 * point.json when missing).  Returns a new
 * string (free()), or NULL with the reason in err. */
char *gp_outputs_job_file(const char *job_json, const gp_outputs *o, const char *dir,
                          const char *campaign, char *err, size_t errlen);

/* Whether a job file's text (as gp_outputs_job_file makes it) names a time
 * series or trajectory that does not exist: its checkpoint, which would cut
 * them back to a length, cannot resume into them (removed by clean
 * --outputs, or asked for after the checkpoint was made). */
int gp_outputs_missing(const char *job_file);

#endif
