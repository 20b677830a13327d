/* cmd_cancel.c: granpack cancel: marks queued and running jobs cancelled.
 * A runner notices at its next heartbeat that it no longer holds a
 * cancelled job's lease, stops the solver and discards its outcome. */
#include "cli.h"
#include "store.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>

static const char help[] =
    "usage: granpack cancel [--db FILE] (--campaign ID | --all | JOB_ID...)\n\n"
    "Cancels queued and running jobs: the listed jobs, those of one campaign, or all.\n"
    "Running solvers are stopped at their runner's next heartbeat.  Done and failed\n"
    "jobs are not touched.  granpack retry requeues cancelled jobs.\n\n"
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
    int rc = gp_cli_open(cmd, gp_cli_db_path(db), 0, &s);
    long long id = 0, changed = 0;
    if (rc == 0 && (rc = gp_cli_campaign(cmd, s, campaign, &id)) == 0) {
        if (act(s, id, ids, n_ids, &changed) != 0) {
            gp_cli_error(cmd, "%s", gp_store_errmsg(s));
            rc = GP_EXIT_FAIL;
        } else {
            printf("%s %lld job%s\n", verb, changed, changed == 1 ? "" : "s");
        }
    }
    gp_store_close(s);
    free(ids);
    return rc;
}

int gp_cmd_cancel(int argc, char **argv)
{
    return gp_cli_job_command("cancel", help, 1, argc, argv, gp_store_cancel, "cancelled");
}
