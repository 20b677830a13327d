/* slurm.h: talking to a Slurm cluster, either through its commands (sbatch,
 * squeue, scancel and scontrol, exec'd with an argv: no shell; run/slurm_cli.c)
 * or through slurmrestd's REST API v0.0.38 with a JWT (libcurl;
 * run/slurm_rest.c).  One interface, so that the Slurm backend
 * (run/backend_slurm.c) and granpack cancel do not care which.
 *
 * Every call is one request to the cluster: gp_slurm_list in particular is
 * one squeue (or one GET /jobs) for all of this user's tasks, never one per
 * job.  Errors come back as one line in err.
 *
 * Layers, each using only the ones below it: this facade (run/slurm.c:
 * dispatch, choosing a client) over the two clients, over what they share
 * (run/slurm_client.h: the operations table, Slurm's time format). */
#ifndef GP_SLURM_H
#define GP_SLURM_H

#include <limits.h>
#include <stddef.h>
#include "gp_limits.h"
#include "store.h" /* GP_STORE_VIA_LEN */

#define GP_SLURM_VIA_SBATCH "sbatch" /* the `via` of the command-line client */
#define GP_SLURM_DEFAULT_MAX_ARRAY 1001 /* Slurm's default MaxArraySize */
#define GP_SLURM_VIA_LEN GP_STORE_VIA_LEN /* "sbatch" or a slurmrestd URL, and NUL (queue/store.h) */
#define GP_SLURM_TOKEN_MAX 8000 /* bytes of a SLURM_JWT token: one HTTP header line */
#define GP_SLURM_MAX_TASKS 100000 /* tasks in flight at most (the runner claims this many) */
/* A batch script (run/backend_slurm.c writes it, granpack slurm-task reads it):
 * two header lines and one line per task, each at most a path long. */
#define GP_SLURM_SCRIPT_BYTES ((size_t)(GP_SLURM_MAX_TASKS + 4) * (PATH_MAX + 16))

/* One array task as the cluster reports it. */
typedef struct {
    long long array_job_id;
    int array_index;
    long long job_id; /* the task's own job id (the array's while pending) */
    char state[32];   /* PENDING, RUNNING, COMPLETED, FAILED, ... */
    char name[64];    /* the array's --job-name */
} gp_slurm_task_state;

/* A job array to submit: tasks 0..n_tasks-1 of one batch script. */
typedef struct {
    const char *name;     /* --job-name */
    const char *script;   /* the batch script's text */
    int n_tasks;
    int throttle;         /* at most this many running at once (%M); 0 for no limit */
    int time_minutes;     /* --time per task; 0 for none */
    int cpus_per_task;    /* --cpus-per-task: the solver's threads; 0 for Slurm's default */
    const char *partition; /* NULL for the cluster's default */
    const char *work_dir; /* --chdir */
    const char *output;   /* --output pattern (stdout and stderr) */
} gp_slurm_array;

typedef struct gp_slurm gp_slurm;

/* A client of the commands in PATH. */
gp_slurm *gp_slurm_cli_new(void);

/* A client of slurmrestd at `url` (http://host:port), authenticating as the
 * calling user with `token` (a JWT, as `scontrol token` prints). */
gp_slurm *gp_slurm_rest_new(const char *url, const char *token, char *err, size_t errlen);

/* The client that `via` names (GP_SLURM_VIA_SBATCH or a URL; the token of a
 * URL comes from $SLURM_JWT).  NULL with err set when it cannot be made. */
gp_slurm *gp_slurm_open(const char *via, char *err, size_t errlen);

/* "sbatch", or the URL: what gp_slurm_open takes back. */
const char *gp_slurm_via(const gp_slurm *c);

/* Submits the array; *array_job_id gets its Slurm job id.  Returns 0 or -1. */
int gp_slurm_submit(gp_slurm *c, const gp_slurm_array *a, long long *array_job_id, char *err,
                    size_t errlen);

/* Lists this user's array tasks, pending ones one by one, finished ones as
 * long as the cluster remembers them (MinJobAge).  *out is a new array
 * (free()).  Returns 0 or -1. */
int gp_slurm_list(gp_slurm *c, gp_slurm_task_state **out, size_t *n, char *err, size_t errlen);

/* Cancels array tasks, each "ARRAYID_INDEX".  Tasks that already ended are
 * no error.  Returns 0 or -1. */
int gp_slurm_cancel(gp_slurm *c, const char *const *tasks, size_t n, char *err, size_t errlen);

void gp_slurm_free(gp_slurm *c);

/* Begins a round of requests: from now on the requests of c (slurmrestd's;
 * sbatch and squeue are not timed) may take GRANPACK_SLURM_REST_SECONDS
 * (GP_SLURM_ROUND_SECONDS) in all, however many there are, until the next
 * round; a request begun with less left is given only what is left, and
 * one with nothing left fails at once ("not sent"), to be sent again in a
 * later round.  A new client begins with a round.  So a slurmrestd that
 * answers one byte a second holds a runner's step (its submissions and
 * its look at the cluster) or a cancel of many tasks for one round, not
 * for 120 s per request. */
void gp_slurm_round(gp_slurm *c);

#define GP_SLURM_ROUND_SECONDS 120.0

/* The MaxTime of `partition` (NULL: the cluster's default partition) in
 * seconds, 0 when it has none (UNLIMITED): scontrol show partition, or
 * slurmrestd's GET /partitions.  Returns 0, or -1 with err set (no such
 * partition, no answer). */
int gp_slurm_max_time(gp_slurm *c, const char *partition, double *seconds, char *err, size_t errlen);

/* A time in Slurm's format ("MM", "MM:SS", "HH:MM:SS", "D-HH", "D-HH:MM",
 * "D-HH:MM:SS"; "UNLIMITED" or "INFINITE" for none) in seconds: 0 for none,
 * -1 when the text is none of these (run/slurm_client.c: the clients read it). */
double gp_slurm_parse_time(const char *text);

/* The cluster's MaxArraySize (scontrol show config), or
 * GP_SLURM_DEFAULT_MAX_ARRAY when it cannot be asked. */
int gp_slurm_max_array_size(void);

/* Whether a Slurm job state is final (the task will not run again):
 * COMPLETED, FAILED, CANCELLED, TIMEOUT, NODE_FAIL, PREEMPTED, ... */
int gp_slurm_state_final(const char *state);

#endif
