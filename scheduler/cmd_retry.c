/* cmd_retry.c: granpack retry: requeues failed and cancelled jobs with a
 * fresh attempt count (their checkpoints, if any, are kept). */
#include "cli.h"
#include "store.h"

static const char help[] =
    "usage: granpack retry [--db FILE] [--campaign ID | JOB_ID...]\n\n"
    "Requeues failed and cancelled jobs (the listed ones, one campaign's, or all)\n"
    "with their failure count reset; granpack run then runs them again.\n\n"
    "  --db FILE       database (default $GRANPACK_DB, else granpack.db)\n"
    "  --campaign ID   only this campaign (id or name)\n";

int gp_cmd_retry(int argc, char **argv)
{
    return gp_cli_job_command("retry", help, 0, argc, argv, gp_store_retry, "requeued");
}
