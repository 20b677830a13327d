/* slurm.c: what the two Slurm clients share (see slurm.h): dispatch, the
 * choice of client from a recorded `via`, and Slurm's job states. */
#include "run/slurm.h"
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

/* A whole number of at most 9 digits at *p (moved past it), or -1. */
static long time_field(const char **p)
{
    long v = 0;
    int digits = 0;
    while (**p >= '0' && **p <= '9' && digits < 9) {
        v = 10 * v + (**p - '0');
        (*p)++;
        digits++;
    }
    return digits ? v : -1;
}

double gp_slurm_parse_time(const char *text)
{
    if (strcmp(text, "UNLIMITED") == 0 || strcmp(text, "INFINITE") == 0)
        return 0;
    const char *p = text;
    long days = 0, f[3] = {0, 0, 0};
    int has_days = strchr(text, '-') != NULL, n = 0;
    if (has_days && ((days = time_field(&p)) < 0 || *p++ != '-'))
        return -1;
    while (n < 3 && (f[n] = time_field(&p)) >= 0) {
        n++;
        if (*p != ':')
            break;
        p++;
    }
    if (*p || n == 0 || p[-1] == ':')
        return -1;
    /* D-HH[:MM[:SS]] and HH:MM:SS count from hours, MM[:SS] from minutes. */
    int from_hours = has_days || n == 3;
    double h = from_hours ? (double)f[0] : 0;
    double m = from_hours ? (double)f[1] : (double)f[0];
    double sec = from_hours ? (double)f[2] : (double)f[1];
    return 86400.0 * (double)days + 3600.0 * h + 60.0 * m + sec;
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

int gp_slurm_push_task(gp_slurm_task_state **v, size_t *n, size_t *cap,
                       const gp_slurm_task_state *t)
{
    if (*n == *cap) {
        size_t c = *cap ? 2 * *cap : 64;
        gp_slurm_task_state *bigger = realloc(*v, c * sizeof **v);
        if (!bigger)
            return -1;
        *v = bigger;
        *cap = c;
    }
    (*v)[(*n)++] = *t;
    return 0;
}
