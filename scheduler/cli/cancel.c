/* cli/cancel.c: granpack cancel: marks queued and running jobs cancelled.
 * A runner notices at its next heartbeat that it no longer holds a
 * cancelled job's lease, stops the solver and discards its outcome.  Jobs
 * running in Slurm are cancelled there too (scancel, or slurmrestd's DELETE
 * for tasks submitted through it), after the database says so: a scheduler
 * that sees the task end then knows the outcome is not to be recorded. */
#include "cli/cli.h"
#include "run/slurm.h"
#include "queue/store.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char help[] =
    "usage: granpack cancel [--db FILE] (--campaign ID | --all | JOB_ID...)\n\n"
    "Cancels queued and running jobs: the listed jobs, those of one campaign, or all.\n"
    "Running solvers are stopped at their runner's next heartbeat; tasks in Slurm are\n"
    "cancelled with scancel (or through the slurmrestd they were submitted to, with\n"
    "the token in SLURM_JWT).  Done and failed jobs are not touched.  granpack retry\n"
    "requeues cancelled jobs.\n\n"
    "  --db FILE       database (default $GRANPACK_DB, else granpack.db)\n"
    "  --campaign ID   all jobs of this campaign (id or name)\n"
    "  --all           all jobs of every campaign\n";

int gp_cli_job_command(const char *cmd, const char *usage_text, int need_selection, int argc,
                       char **argv,
                       int (*act)(gp_store *, long long, const long long *, size_t, long long *),
                       const char *verb)
{
    static const struct option opts[] = {
        {"db", required_argument, NULL, 'd'},
        {"campaign", required_argument, NULL, 'c'},
        {"all", no_argument, NULL, 'a'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *db = NULL, *campaign = NULL;
    int all = 0, c;
    optind = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'd': db = optarg; break;
        case 'c': campaign = optarg; break;
        case 'a': all = 1; break;
        case 'h': fputs(usage_text, stdout); return GP_EXIT_OK;
        default: return gp_cli_usage(cmd, "bad option %s", argv[optind - 1]);
        }
    }
    size_t n_ids = (size_t)(argc - optind);
    if (need_selection && !all && !campaign && n_ids == 0)
        return gp_cli_usage(cmd, "say which jobs: --campaign ID, --all, or job ids");
    long long *ids = calloc(n_ids ? n_ids : 1, sizeof *ids);
    if (!ids)
        return GP_EXIT_FAIL;
    for (size_t i = 0; i < n_ids; i++) {
        char *end;
        ids[i] = strtoll(argv[optind + (int)i], &end, 10);
        if (*end || ids[i] <= 0) {
            free(ids);
            return gp_cli_usage(cmd, "\"%s\" is not a job id", argv[optind + (int)i]);
        }
    }
    gp_store *s;
    long long id = 0, changed = 0;
    int rc = gp_cli_open_campaign(cmd, gp_cli_db_path(db), 0, campaign, &s, &id);
    if (rc == 0) {
        if (act(s, id, ids, n_ids, &changed) != 0) {
            gp_cli_error(cmd, "%s", gp_store_errmsg(s));
            rc = GP_EXIT_FAIL;
        } else {
            printf("%s %lld job%s\n", verb, changed, changed == 1 ? "" : "s");
        }
        gp_store_close(s);
    }
    free(ids);
    return rc;
}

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

int gp_cmd_cancel(int argc, char **argv)
{
    return gp_cli_job_command("cancel", help, 1, argc, argv, cancel_jobs, "cancelled");
}
