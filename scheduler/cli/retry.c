/* cli/retry.c: granpack retry: requeues failed and cancelled jobs with a
 * fresh attempt count (their checkpoints, if any, are kept); with --stale,
 * the done jobs made by another solver revision than the current solver's. */
#include "cli/cli.h"
#include "run/solver_info.h"
#include "queue/store.h"

#include <stdio.h>
#include <string.h>

static const char help[] =
    "usage: granpack retry [--db FILE] [--campaign ID | JOB_ID...]\n"
    "       granpack retry --stale [--db FILE] [--campaign ID] [--solver PATH]\n\n"
    "Requeues failed and cancelled jobs (the listed ones, one campaign's, or all)\n"
    "with their failure count reset; granpack run then runs them again.\n"
    "--stale requeues instead the done jobs (of the campaign, or all) that were made\n"
    "by another solver revision than the solver granpack run would run now (their\n"
    "results leave the tables; the old attempt stays in the history as 'stale').\n\n"
    "  --db FILE       database (default $GRANPACK_DB, else granpack.db)\n"
    "  --campaign ID   only this campaign (id or name)\n"
    "  --solver PATH   with --stale: the current solver (default as granpack run)\n";

static int retry_stale(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *solver_opt = NULL;
    int stale = 0, first;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign),
        {"solver", 0, GP_CLI_STRING, &solver_opt, 0, 0, NULL, NULL},
        {"stale", 0, GP_CLI_FLAG, &stale, 0, 0, NULL, NULL},
        GP_CLI_OPT_END,
    };
    int rc = gp_cli_parse(&(gp_cli_command){"retry", help, opts, 0}, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (first != argc)
        return gp_cli_usage("retry", "--stale takes no job ids (\"%s\")", argv[first]);
    char solver[4096], revision[256], why[512];
    gp_solver_path(solver_opt, solver, sizeof solver);
    if (gp_solver_revision(solver, revision, sizeof revision, why, sizeof why) != 0) {
        gp_cli_error("retry", "%s: cannot tell which results are stale", why);
        return GP_EXIT_FAIL;
    }
    gp_store *s;
    long long id = 0, changed = 0;
    rc = gp_cli_open_campaign("retry", gp_cli_db_path(db), 0, campaign, &s, &id);
    if (rc != 0)
        return rc;
    if (gp_store_retry_stale(s, id, revision, &changed) != 0) {
        gp_cli_error("retry", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    } else {
        printf("requeued %lld job%s made by another solver revision than %s\n", changed,
               changed == 1 ? "" : "s", revision);
    }
    gp_store_close(s);
    return rc;
}

int gp_cmd_retry(int argc, char **argv)
{
    for (int k = 1; k < argc; k++)
        if (strcmp(argv[k], "--stale") == 0)
            return retry_stale(argc, argv);
    return gp_cli_job_command("retry", help, 0, argc, argv, gp_store_retry, "requeued");
}
