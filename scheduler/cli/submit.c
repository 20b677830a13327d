/* cli/submit.c: granpack submit: validates a campaign completely, then
 * inserts its new jobs in one transaction.  Nothing touches the database
 * before the campaign is known to be valid, so a bad campaign leaves it (or
 * its absence) exactly as it was. */
#include "campaign.h"
#include "cli/cli.h"
#include "queue/store.h"
#include "util.h"

#include <stdio.h>
#include <string.h>

static const char help[] =
    "usage: granpack submit [--db FILE] [--dry-run] CAMPAIGN.json\n\n"
    "Validates CAMPAIGN.json against schemas/campaign.schema.json, expands it (the\n"
    "Cartesian product of its axes per protocol entry, times seeds 1..seeds) and\n"
    "queues the jobs the database does not hold yet.  Each job is keyed by the\n"
    "SHA-256 of its canonical job JSON, so submitting again adds nothing, and an\n"
    "extended campaign (same name) adds only its new jobs.\n"
    "The scheduler fields max_attempts, time_limit (a job's, its attempts summed),\n"
    "task_time_limit (one attempt's or Slurm task's, default time_limit) and threads\n"
    "(solver threads per job, default 1: granpack-solve --threads, a local runner's\n"
    "cores, a Slurm task's --cpus-per-task) are the campaign's, in no job JSON or key:\n"
    "submitting again with only them changed adds, requeues and changes no job, and\n"
    "updates them for the jobs started from then on.\n\n"
    "  --db FILE   database (default $GRANPACK_DB, else granpack.db)\n"
    "  --dry-run   validate and count, do not touch the database\n\n"
    "A bad campaign prints one line, FILE: JSON.PATH: problem, and exits 2.\n";

int gp_cmd_submit(int argc, char **argv)
{
    const char *db = NULL;
    int dry = 0, first;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        {"dry-run", 0, GP_CLI_FLAG, &dry, 0, 0, NULL, NULL},
        GP_CLI_OPT_END,
    };
    int rc = gp_cli_parse(&(gp_cli_command){"submit", help, opts, 0}, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (first != argc - 1)
        return gp_cli_usage("submit", "give exactly one campaign file");
    const char *path = argv[first];

    gp_campaign camp;
    char err[1024];
    if (gp_campaign_load(path, &camp, err, sizeof err) != 0) {
        gp_util_line(stderr, "%s", err);
        return GP_EXIT_USAGE;
    }
    if (dry) {
        printf("campaign \"%s\" is valid: %zu points x %d seeds = %zu jobs\n", camp.name,
               camp.n_points, camp.seeds, camp.n_jobs);
        gp_campaign_free(&camp);
        return GP_EXIT_OK;
    }
    gp_store *s;
    rc = gp_cli_open("submit", gp_cli_db_path(db), GP_STORE_CREATE, &s);
    if (rc != 0) {
        gp_campaign_free(&camp);
        return rc;
    }
    long long id;
    size_t n_new, n_total;
    int src = gp_store_submit(s, &camp, path, &id, &n_new, &n_total);
    if (src == GP_STORE_TOO_LARGE) { /* the campaign's fault, as the limits of one file */
        gp_util_line(stderr, "%s: $: %s", path, gp_store_errmsg(s));
        rc = GP_EXIT_USAGE;
    } else if (src != 0) {
        gp_cli_error("submit", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    } else {
        printf("campaign %lld \"%s\": %zu jobs (%zu points x %d seeds), %zu new, %zu already "
               "queued or run; %zu jobs in the campaign\n",
               id, camp.name, camp.n_jobs, camp.n_points, camp.seeds, n_new, camp.n_jobs - n_new,
               n_total);
    }
    gp_store_close(s);
    gp_campaign_free(&camp);
    return rc;
}
