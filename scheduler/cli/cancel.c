/* cli/cancel.c: granpack cancel: marks queued and running jobs cancelled.
 * A runner notices at its next heartbeat that it no longer holds a
 * cancelled job's lease, stops the solver and discards its outcome.  Jobs
 * running in Slurm are cancelled there too (scancel, or slurmrestd's DELETE
 * for tasks submitted through it), after the database says so: a scheduler
 * that sees the task end then knows the outcome is not to be recorded. */
#include "cli.h"
#include "slurm.h"
#include "store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char usage[] =
    "usage: granpack cancel [--db FILE] (--campaign ID [--where LIST] | --all | JOB_ID...)\n\n"
    "Cancels queued and running jobs: the listed jobs, those of one campaign, or all.\n"
    "Running solvers are stopped at their runner's next heartbeat; tasks in Slurm are\n"
    "cancelled with scancel (or through the slurmrestd they were submitted to, with\n"
    "the token in SLURM_JWT).  Done and failed jobs are not touched.  granpack retry\n"
    "requeues cancelled jobs.  A job skipped gets a line saying why.\n";

static const char epilogue[] =
    "Exit status: 0, 1 when no job could be cancelled or on an error, 2 for a bad\n"
    "or unknown job id or a --where that matches no job (nothing changed).\n";

/* Cancels in Slurm the tasks v[] that went through `via`; returns how many
 * it asked for, or -1 after saying why it could not. */
static long long scancel_via(const char *via, const gp_slurm_task_row *v, size_t n)
{
    char err[1024];
    char (*ids)[48] = calloc(n, sizeof *ids);
    const char **list = calloc(n, sizeof *list);
    gp_slurm *c = ids && list ? gp_slurm_open(via, err, sizeof err) : NULL;
    size_t k = 0;
    for (size_t i = 0; c && i < n; i++) {
        if (strcmp(v[i].via, via) != 0)
            continue;
        if (v[i].array_job_id <= 0) {
            gp_cli_error("cancel", "job %lld: its array %s has no Slurm id on record (scancel "
                         "--name=%s)", v[i].job, v[i].array_name, v[i].array_name);
            continue;
        }
        snprintf(ids[k], sizeof ids[k], "%lld_%d", v[i].array_job_id, v[i].array_index);
        list[k] = ids[k];
        k++;
    }
    long long rc = (long long)k;
    if (!c)
        gp_cli_error("cancel", "%s", ids && list ? err : "out of memory");
    if (!c || gp_slurm_cancel(c, list, k, err, sizeof err) != 0) {
        if (c)
            gp_cli_error("cancel", "%s", err);
        gp_cli_error("cancel", "the jobs are cancelled here, but their Slurm tasks may run on "
                     "(cancel them by hand)");
        rc = -1;
    }
    gp_slurm_free(c);
    free(ids);
    free(list);
    return rc;
}

/* gp_store_cancel, then scancel of the Slurm tasks those jobs had in flight. */
static int cancel_jobs(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                       long long *changed)
{
    gp_slurm_task_row *v;
    size_t n;
    if (gp_store_slurm_active(s, campaign, ids, n_ids, &v, &n) != 0)
        return -1;
    if (gp_store_cancel(s, campaign, ids, n_ids, changed) != 0) {
        free(v);
        return -1;
    }
    long long asked = 0;
    for (size_t i = 0; i < n; i++) {
        size_t j = 0;
        while (j < i && strcmp(v[j].via, v[i].via) != 0)
            j++;
        long long k = j == i ? scancel_via(v[i].via, v, n) : 0; /* once per via */
        asked += k > 0 ? k : 0;
    }
    if (asked > 0)
        printf("asked Slurm to cancel %lld task%s\n", asked, asked == 1 ? "" : "s");
    free(v);
    return 0;
}

static const char *why_not_active(gp_job_state st)
{
    switch (st) {
    case GP_JOB_DONE: return "done (nothing to cancel)";
    case GP_JOB_FAILED: return "failed (nothing to cancel)";
    case GP_JOB_CANCELLED: return "already cancelled";
    default: return "in an unknown state";
    }
}

int gp_cmd_cancel(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *where = NULL;
    int all = 0, first;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "all jobs of this campaign (id or name)"),
        GP_CLI_OPT_STRING("where", &where, "LIST", GP_CLI_HELP_WHERE),
        GP_CLI_OPT_FLAG("all", &all, "all jobs of every campaign"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "cancel", .usage = usage, .options = opts, .epilogue = epilogue};
    int rc = gp_cli_parse(&c, argc, argv, &first);
    if (rc >= 0)
        return rc;
    const gp_cli_job_action a = {"cancel", "cancelled", 1, 1u << GP_JOB_QUEUED | 1u << GP_JOB_RUNNING,
                                 why_not_active, cancel_jobs};
    return gp_cli_job_command(&a, db, campaign, where, all, argv + first, (size_t)(argc - first));
}
