/* slurm.c: the facade over the two Slurm clients (see slurm.h): dispatch,
 * the choice of client from a recorded `via`, and Slurm's job states.  What
 * the clients themselves share is in run/slurm_client.c. */
#include "slurm.h"
#include "slurm_client.h"
#include "util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

gp_slurm *gp_slurm_open(const char *via, char *err, size_t errlen)
{
    if (strcmp(via, GP_SLURM_VIA_SBATCH) == 0) {
        gp_slurm *c = gp_slurm_cli_new();
        if (!c)
            snprintf(err, errlen, "out of memory");
        return c;
    }
    const char *token = getenv("SLURM_JWT");
    if (!token || !*token) {
        char url[GP_SLURM_VIA_LEN];
        gp_util_redact_url(via, url, sizeof url);
        snprintf(err, errlen, "slurmrestd %s needs a token in SLURM_JWT (scontrol token)", url);
        return NULL;
    }
    return gp_slurm_rest_new(via, token, err, errlen);
}

const char *gp_slurm_via(const gp_slurm *c)
{
    return c->via;
}

int gp_slurm_submit(gp_slurm *c, const gp_slurm_array *a, long long *array_job_id, char *err,
                    size_t errlen)
{
    return c->ops->submit(c, a, array_job_id, err, errlen);
}

int gp_slurm_list(gp_slurm *c, gp_slurm_task_state **out, size_t *n, char *err, size_t errlen)
{
    return c->ops->list(c, out, n, err, errlen);
}

int gp_slurm_cancel(gp_slurm *c, const char *const *tasks, size_t n, char *err, size_t errlen)
{
    return c->ops->cancel(c, tasks, n, err, errlen);
}

int gp_slurm_max_time(gp_slurm *c, const char *partition, double *seconds, char *err, size_t errlen)
{
    *seconds = 0;
    return c->ops->max_time(c, partition, seconds, err, errlen);
}

void gp_slurm_round(gp_slurm *c)
{
    c->budget = c->round_seconds;
}

void gp_slurm_free(gp_slurm *c)
{
    if (c)
        c->ops->destroy(c);
}

int gp_slurm_state_final(const char *state)
{
    /* Slurm's base job states after which a job runs no more (slurm.h,
     * job_state_string); the others (PENDING, RUNNING, SUSPENDED,
     * COMPLETING, CONFIGURING, REQUEUED, RESIZING, SIGNALING, STAGE_OUT,
     * STOPPED...) may still run or run again. */
    static const char *const final[] = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT",
                                        "NODE_FAIL", "PREEMPTED", "BOOT_FAIL", "DEADLINE",
                                        "OUT_OF_MEMORY", "REVOKED", "SPECIAL_EXIT"};
    for (size_t i = 0; i < sizeof final / sizeof final[0]; i++)
        if (strcmp(state, final[i]) == 0)
            return 1;
    return 0;
}
