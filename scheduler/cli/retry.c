/* cli/retry.c: granpack retry: requeues failed and cancelled jobs with a
 * fresh attempt count (their checkpoints, if any, are kept); with --done,
 * done jobs, to run again (their old attempts and results stay in the
 * history); with --stale, the done jobs made by another solver revision
 * than the current solver's. */
#include "cli.h"
#include "solver_info.h"
#include "store.h"

#include <stdio.h>
#include <string.h>

static const char usage[] =
    "usage: granpack retry [--db FILE] [--campaign ID [--where LIST] | JOB_ID...]\n"
    "       granpack retry --done [--db FILE] (--campaign ID [--where LIST] | --all | JOB_ID...)\n"
    "       granpack retry --stale [--db FILE] [--campaign ID] [--solver PATH]\n\n"
    "Requeues failed and cancelled jobs (the listed ones, one campaign's, or all)\n"
    "with their failure count reset; granpack run then runs them again.\n"
    "--done requeues done jobs instead, to run them again: their results leave the\n"
    "tables until the rerun is done; the old attempts stay in the history, the done\n"
    "one as 'rerun' with its result (granpack show JOB lists them).\n"
    "--stale requeues instead the done jobs (of the campaign, or all) that were made\n"
    "by another solver revision than the solver granpack run would run now (their\n"
    "results leave the tables; the old attempt stays in the history as 'stale').\n"
    "A job that is not in a state to be requeued is skipped with a line saying why.\n";

static const char epilogue[] =
    "Exit status: 0, 1 when no job could be requeued (with --stale: none is stale) or\n"
    "on a database error, 2 for a bad or unknown job id or a --where that matches no\n"
    "job (nothing changed).\n";

static const char *why_not_failed(gp_job_state st)
{
    switch (st) {
    case GP_JOB_QUEUED: return "already queued";
    case GP_JOB_RUNNING: return "running";
    case GP_JOB_DONE: return "done (use retry --done)";
    default: return "in an unknown state";
    }
}

static const char *why_not_done(gp_job_state st)
{
    switch (st) {
    case GP_JOB_QUEUED: return "already queued";
    case GP_JOB_RUNNING: return "running";
    case GP_JOB_FAILED: return "failed, not done (use retry without --done)";
    case GP_JOB_CANCELLED: return "cancelled, not done (use retry without --done)";
    default: return "in an unknown state";
    }
}

/* retry --stale: the done jobs of the campaign (all: NULL) made by another
 * revision than the solver `solver_opt` (as granpack run finds it). */
static int retry_stale(const char *db, const char *campaign, const char *solver_opt)
{
    char solver[4096], revision[256], why[512];
    gp_solver_path(solver_opt, solver, sizeof solver);
    if (gp_solver_revision(solver, revision, sizeof revision, why, sizeof why) != 0) {
        gp_cli_error("retry", "%s: cannot tell which results are stale", why);
        return GP_EXIT_FAIL;
    }
    gp_store *s;
    long long id = 0, changed = 0;
    int rc = gp_cli_open_campaign("retry", gp_cli_db_path(db), 0, campaign, &s, &id);
    if (rc != 0)
        return rc;
    if (gp_store_retry_stale(s, id, revision, &changed) != 0) {
        gp_cli_error("retry", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    } else {
        printf("requeued %lld job%s made by another solver revision than %s\n", changed,
               changed == 1 ? "" : "s", revision);
        if (changed == 0) { /* as for the other forms: nothing requeued is exit 1 */
            gp_cli_error("retry", "no stale job to retry (no done job of another revision than %s)", revision);
            rc = GP_EXIT_FAIL;
        }
    }
    gp_store_close(s);
    return rc;
}

int gp_cmd_retry(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *where = NULL, *solver_opt = NULL;
    int all = 0, done = 0, stale = 0, first;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "only this campaign (id or name)"),
        GP_CLI_OPT_STRING("where", &where, "LIST", GP_CLI_HELP_WHERE),
        GP_CLI_OPT_FLAG("all", &all, "with --done: the done jobs of every campaign"),
        GP_CLI_OPT_FLAG("done", &done, "requeue done jobs (to rerun them)"),
        GP_CLI_OPT_FLAG("stale", &stale, "requeue the done jobs of another solver revision"),
        GP_CLI_OPT_STRING("solver", &solver_opt, "PATH",
                          "with --stale: the current solver (default as granpack run)"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "retry", .usage = usage, .options = opts, .epilogue = epilogue};
    int rc = gp_cli_parse(&c, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (stale) {
        const char *other = done ? "--done" : all ? "--all" : where ? "--where" : NULL;
        if (other)
            return gp_cli_usage("retry", "--stale takes no %s (it requeues a campaign's stale jobs, or "
                                "all)", other);
        if (first != argc)
            return gp_cli_usage("retry", "--stale takes no job ids (\"%s\")", argv[first]);
        return retry_stale(db, campaign, solver_opt);
    }
    if (solver_opt)
        return gp_cli_usage("retry", "--solver is for --stale");
    /* Rerunning results is never the default: --done names its jobs. */
    const gp_cli_job_action failed = {"retry", "requeued", 0, 1u << GP_JOB_FAILED | 1u << GP_JOB_CANCELLED,
                                      why_not_failed, gp_store_retry};
    const gp_cli_job_action rerun = {"retry", "requeued", 1, 1u << GP_JOB_DONE, why_not_done,
                                     gp_store_retry_done};
    return gp_cli_job_command(done ? &rerun : &failed, db, campaign, where, all, argv + first,
                              (size_t)(argc - first));
}
