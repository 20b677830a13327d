/* cmd_status.c: granpack status: job counts per campaign, from one grouped
 * pass over the (campaign, state) index, plus the first failed jobs. */
#include "cli.h"
#include "store.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GP_STATUS_FAILED_SHOWN 10

static const char help[] =
    "usage: granpack status [--db FILE] [--campaign ID] [--json]\n\n"
    "Prints, per campaign, how many jobs are queued, running, done, failed and\n"
    "cancelled, and the first failed jobs with their errors.\n\n"
    "  --db FILE       database (default $GRANPACK_DB, else granpack.db)\n"
    "  --campaign ID   only this campaign (id or name)\n"
    "  --json          one JSON object instead of a table\n";

static int print_failed(const gp_failed_row *f, void *arg)
{
    (void)arg;
    /* A stored error quotes the solver: one line whatever it holds. */
    gp_util_line(stdout, "  failed: job %lld (%s seed %d, %d attempt%s): %s", f->id, f->campaign_name,
                 f->seed, f->failures, f->failures == 1 ? "" : "s", f->error);
    return 0;
}

static int add_failed(const gp_failed_row *f, void *arg)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "job", (double)f->id);
    cJSON_AddStringToObject(o, "campaign", f->campaign_name);
    cJSON_AddNumberToObject(o, "seed", f->seed);
    cJSON_AddNumberToObject(o, "attempts", f->failures);
    cJSON_AddStringToObject(o, "error", f->error);
    cJSON_AddStringToObject(o, "stderr_tail", f->stderr_tail);
    cJSON_AddItemToArray(arg, o);
    return 0;
}

static void print_json(gp_store *s, long long campaign, const gp_campaign_counts *v, size_t n)
{
    cJSON *root = cJSON_CreateObject(), *arr = cJSON_AddArrayToObject(root, "campaigns");
    long long tot[GP_JOB_NSTATES] = {0}, all = 0;
    for (size_t i = 0; i < n; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "id", (double)v[i].id);
        cJSON_AddStringToObject(o, "name", v[i].name);
        cJSON_AddNumberToObject(o, "jobs", (double)v[i].total);
        for (int k = 0; k < GP_JOB_NSTATES; k++) {
            cJSON_AddNumberToObject(o, gp_store_state_name(k), (double)v[i].n[k]);
            tot[k] += v[i].n[k];
        }
        all += v[i].total;
        cJSON_AddItemToArray(arr, o);
    }
    cJSON *t = cJSON_AddObjectToObject(root, "total");
    cJSON_AddNumberToObject(t, "jobs", (double)all);
    for (int k = 0; k < GP_JOB_NSTATES; k++)
        cJSON_AddNumberToObject(t, gp_store_state_name(k), (double)tot[k]);
    gp_store_each_failed(s, campaign, GP_STATUS_FAILED_SHOWN, add_failed,
                         cJSON_AddArrayToObject(root, "failed"));
    char *text = cJSON_Print(root);
    if (text)
        puts(text);
    free(text);
    cJSON_Delete(root);
}

static void print_table(gp_store *s, long long campaign, const gp_campaign_counts *v, size_t n)
{
    printf("%4s  %-24s %8s %8s %8s %8s %8s %9s\n", "id", "campaign", "jobs", "queued", "running",
           "done", "failed", "cancelled");
    long long tot[GP_JOB_NSTATES] = {0}, all = 0;
    for (size_t i = 0; i < n; i++) {
        printf("%4lld  %-24s %8lld %8lld %8lld %8lld %8lld %9lld\n", v[i].id, v[i].name,
               v[i].total, v[i].n[GP_JOB_QUEUED], v[i].n[GP_JOB_RUNNING], v[i].n[GP_JOB_DONE],
               v[i].n[GP_JOB_FAILED], v[i].n[GP_JOB_CANCELLED]);
        for (int k = 0; k < GP_JOB_NSTATES; k++)
            tot[k] += v[i].n[k];
        all += v[i].total;
    }
    if (n > 1)
        printf("%4s  %-24s %8lld %8lld %8lld %8lld %8lld %9lld\n", "", "(all)", all,
               tot[GP_JOB_QUEUED], tot[GP_JOB_RUNNING], tot[GP_JOB_DONE], tot[GP_JOB_FAILED],
               tot[GP_JOB_CANCELLED]);
    if (n == 0)
        printf("(no campaigns: granpack submit CAMPAIGN.json)\n");
    gp_store_each_failed(s, campaign, GP_STATUS_FAILED_SHOWN, print_failed, NULL);
}

int gp_cmd_status(int argc, char **argv)
{
    static const struct option opts[] = {
        {"db", required_argument, NULL, 'd'},
        {"campaign", required_argument, NULL, 'c'},
        {"json", no_argument, NULL, 'J'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *db = NULL, *campaign = NULL;
    int json = 0, c;
    optind = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'd': db = optarg; break;
        case 'c': campaign = optarg; break;
        case 'J': json = 1; break;
        case 'h': fputs(help, stdout); return GP_EXIT_OK;
        default: return gp_cli_usage("status", "bad option %s", argv[optind - 1]);
        }
    }
    if (optind != argc)
        return gp_cli_usage("status", "unexpected argument \"%s\"", argv[optind]);
    gp_store *s;
    long long id;
    int rc = gp_cli_open_campaign("status", gp_cli_db_path(db), GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    gp_campaign_counts *v;
    size_t n;
    if (gp_store_counts(s, id, &v, &n) != 0) {
        gp_cli_error("status", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    } else {
        if (json)
            print_json(s, id, v, n);
        else
            print_table(s, id, v, n);
        free(v);
    }
    gp_store_close(s);
    return rc;
}
