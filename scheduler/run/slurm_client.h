/* slurm_client.h: what the two Slurm clients (run/slurm_cli.c,
 * run/slurm_rest.c) share, and the facade (run/slurm.c) dispatches through:
 * the operations table that each client fills and the handle it embeds.
 * Included by those three files only; the rest of the scheduler sees
 * gp_slurm through slurm.h.  Nothing here calls back into the facade. */
#ifndef GP_SLURM_CLIENT_H
#define GP_SLURM_CLIENT_H

#include <stddef.h>
#include "slurm.h"

/* The operations behind slurm.h's calls. */
typedef struct {
    int (*submit)(gp_slurm *c, const gp_slurm_array *a, long long *id, char *err, size_t errlen);
    int (*list)(gp_slurm *c, gp_slurm_task_state **out, size_t *n, char *err, size_t errlen);
    int (*cancel)(gp_slurm *c, const char *const *tasks, size_t n, char *err, size_t errlen);
    int (*max_time)(gp_slurm *c, const char *partition, double *seconds, char *err, size_t errlen);
    void (*destroy)(gp_slurm *c);
} gp_slurm_ops;

/* A client's handle starts with this (its `base`). */
struct gp_slurm {
    const gp_slurm_ops *ops;
    char via[GP_SLURM_VIA_LEN];
    double round_seconds; /* what a round of requests may take (gp_slurm_round) */
    double budget;        /* seconds the requests of this round may still take */
};

/* Appends a task to *v (growing it by doubling).  Returns 0, or -1 when out
 * of memory. */
int gp_slurm_push_task(gp_slurm_task_state **v, size_t *n, size_t *cap,
                       const gp_slurm_task_state *t);

#endif
