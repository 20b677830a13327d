/* slurm_client.c: helpers of the two Slurm clients (slurm_client.h), and
 * Slurm's time format (gp_slurm_parse_time, slurm.h), which the command-line
 * client reads from scontrol. */
#include "slurm_client.h"

#include <stdlib.h>
#include <string.h>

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
