/* cli/status.c: granpack status: job counts per campaign, from one grouped
 * pass over the (campaign, state) index, plus the first failed jobs. */
#include "cli.h"
#include "solver_info.h"
#include "store.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GP_STATUS_FAILED_SHOWN 10

static const char usage[] =
    "usage: granpack status [--db FILE] [--campaign ID] [--solver PATH] [--json]\n\n"
    "Prints, per campaign, how many jobs are queued, running, done, failed and\n"
    "cancelled, how many done jobs were made by another solver revision than the\n"
    "solver `granpack run` would run now (stale: granpack retry --stale reruns them),\n"
    "and the first failed jobs with their errors.  A running job whose runner is gone\n"
    "(killed, or on a host that stopped renewing its lease: the lease expired) is\n"
    "shown as lost, not running, until a granpack run reclaims it for the queue.\n";

/* The current solver's revision, and each campaign's stale done jobs. */
typedef struct {
    const char *revision; /* NULL when it could not be learnt */
    char why[512];        /* why not */
    long long *stale;     /* per campaign of the counts */
} staleness;

static int count_stale(gp_store *s, const gp_campaign_counts *v, size_t n, staleness *st)
{
    st->stale = calloc(n ? n : 1, sizeof *st->stale);
    if (!st->stale) {
        gp_cli_error("status", "out of memory");
        return -1;
    }
    for (size_t i = 0; st->revision && i < n; i++)
        if (gp_store_count_stale(s, v[i].id, st->revision, &st->stale[i]) != 0) {
            gp_cli_error("status", "%s", gp_store_errmsg(s));
            return -1;
        }
    return 0;
}

#define GP_STATUS_LOST_SHOWN 10

/* The running jobs whose runner is gone: per campaign of the counts, and the
 * first few with why. */
typedef struct {
    const gp_campaign_counts *v;
    size_t n;
    long long *per;  /* per campaign of v */
    long long total;
    struct {
        long long job;
        const char *campaign, *why;
    } shown[GP_STATUS_LOST_SHOWN];
} lost_jobs;

static int add_lost(long long job, long long campaign, const char *why, void *arg)
{
    lost_jobs *l = arg;
    for (size_t i = 0; i < l->n; i++)
        if (l->v[i].id == campaign) {
            l->per[i]++;
            if (l->total < GP_STATUS_LOST_SHOWN) {
                l->shown[l->total].job = job;
                l->shown[l->total].campaign = l->v[i].name;
                l->shown[l->total].why = why; /* a static string of gp_store_owner_gone */
            }
            l->total++;
        }
    return 0;
}

static int count_lost(gp_store *s, long long campaign, const gp_campaign_counts *v, size_t n, lost_jobs *l)
{
    memset(l, 0, sizeof *l);
    l->v = v;
    l->n = n;
    l->per = calloc(n ? n : 1, sizeof *l->per);
    gp_owner self;
    gp_store_owner_self(&self);
    if (!l->per) {
        gp_cli_error("status", "out of memory");
        return -1;
    }
    if (gp_store_each_lost(s, campaign, &self, gp_util_now(), add_lost, l) != 0) {
        gp_cli_error("status", "%s", gp_store_errmsg(s));
        return -1;
    }
    return 0;
}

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

static void print_json(gp_store *s, long long campaign, const gp_campaign_counts *v, size_t n,
                       const staleness *st, const lost_jobs *lost)
{
    cJSON *root = cJSON_CreateObject();
    if (st->revision)
        cJSON_AddStringToObject(root, "solver_revision", st->revision);
    else
        cJSON_AddNullToObject(root, "solver_revision");
    cJSON *arr = cJSON_AddArrayToObject(root, "campaigns");
    long long tot[GP_JOB_NSTATES] = {0}, all = 0;
    for (size_t i = 0; i < n; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "id", (double)v[i].id);
        cJSON_AddStringToObject(o, "name", v[i].name);
        cJSON_AddNumberToObject(o, "jobs", (double)v[i].total);
        for (int k = 0; k < GP_JOB_NSTATES; k++) {
            /* A lost job is not running, though its row still says so. */
            long long c = v[i].n[k] - (k == GP_JOB_RUNNING ? lost->per[i] : 0);
            cJSON_AddNumberToObject(o, gp_store_state_name(k), (double)c);
            tot[k] += c;
        }
        cJSON_AddNumberToObject(o, "lost", (double)lost->per[i]);
        if (st->revision)
            cJSON_AddNumberToObject(o, "stale", (double)st->stale[i]);
        else
            cJSON_AddNullToObject(o, "stale");
        all += v[i].total;
        cJSON_AddItemToArray(arr, o);
    }
    cJSON *t = cJSON_AddObjectToObject(root, "total");
    cJSON_AddNumberToObject(t, "jobs", (double)all);
    for (int k = 0; k < GP_JOB_NSTATES; k++)
        cJSON_AddNumberToObject(t, gp_store_state_name(k), (double)tot[k]);
    cJSON_AddNumberToObject(t, "lost", (double)lost->total);
    cJSON *la = cJSON_AddArrayToObject(root, "lost");
    for (long long i = 0; i < lost->total && i < GP_STATUS_LOST_SHOWN; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "job", (double)lost->shown[i].job);
        cJSON_AddStringToObject(o, "campaign", lost->shown[i].campaign);
        cJSON_AddStringToObject(o, "why", lost->shown[i].why);
        cJSON_AddItemToArray(la, o);
    }
    gp_store_each_failed(s, campaign, GP_STATUS_FAILED_SHOWN, add_failed,
                         cJSON_AddArrayToObject(root, "failed"));
    char *text = cJSON_Print(root);
    if (text)
        puts(text);
    free(text);
    cJSON_Delete(root);
}

static void print_table(gp_store *s, long long campaign, const gp_campaign_counts *v, size_t n,
                        const staleness *st, const lost_jobs *lost)
{
    printf("%4s  %-24s %8s %8s %8s %8s %8s %9s\n", "id", "campaign", "jobs", "queued", "running",
           "done", "failed", "cancelled");
    long long tot[GP_JOB_NSTATES] = {0}, all = 0;
    for (size_t i = 0; i < n; i++) {
        long long running = v[i].n[GP_JOB_RUNNING] - lost->per[i];
        printf("%4lld  %-24s %8lld %8lld %8lld %8lld %8lld %9lld\n", v[i].id, v[i].name,
               v[i].total, v[i].n[GP_JOB_QUEUED], running, v[i].n[GP_JOB_DONE],
               v[i].n[GP_JOB_FAILED], v[i].n[GP_JOB_CANCELLED]);
        for (int k = 0; k < GP_JOB_NSTATES; k++)
            tot[k] += k == GP_JOB_RUNNING ? running : v[i].n[k];
        all += v[i].total;
    }
    if (n > 1)
        printf("%4s  %-24s %8lld %8lld %8lld %8lld %8lld %9lld\n", "", "(all)", all,
               tot[GP_JOB_QUEUED], tot[GP_JOB_RUNNING], tot[GP_JOB_DONE], tot[GP_JOB_FAILED],
               tot[GP_JOB_CANCELLED]);
    if (n == 0)
        printf("(no campaigns: granpack submit CAMPAIGN.json)\n");
    for (size_t i = 0; i < n; i++)
        if (st->revision && st->stale[i])
            gp_util_line(stdout, "  stale: %lld done job%s of %s made by another solver revision than %s"
                         " (granpack retry --stale --campaign %s reruns them)", st->stale[i],
                         st->stale[i] == 1 ? "" : "s", v[i].name, st->revision, v[i].name);
    if (!st->revision && n > 0)
        gp_util_line(stdout, "  (stale results not counted: %s)", st->why);
    for (long long i = 0; i < lost->total && i < GP_STATUS_LOST_SHOWN; i++)
        gp_util_line(stdout, "  lost, will be reclaimed: job %lld (%s): its runner is gone (%s); the next"
                     " granpack run requeues it", lost->shown[i].job, lost->shown[i].campaign, lost->shown[i].why);
    if (lost->total > GP_STATUS_LOST_SHOWN)
        printf("  lost, will be reclaimed: %lld more jobs\n", lost->total - GP_STATUS_LOST_SHOWN);
    gp_store_each_failed(s, campaign, GP_STATUS_FAILED_SHOWN, print_failed, NULL);
}

int gp_cmd_status(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *solver_opt = NULL;
    int json = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "only this campaign (id or name)"),
        GP_CLI_OPT_STRING("solver", &solver_opt, "PATH",
                          "the solver whose revision is current (default as granpack run: "
                          "$GRANPACK_SOLVE, else granpack-solve next to granpack)"),
        GP_CLI_OPT_FLAG("json", &json, "one JSON object instead of a table"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "status", .usage = usage, .options = opts, .no_args = 1};
    int rc = gp_cli_parse(&c, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    gp_store *s;
    long long id;
    rc = gp_cli_open_campaign("status", gp_cli_db_path(db), GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    gp_campaign_counts *v;
    size_t n;
    char solver[4096], revision[256];
    staleness st = {NULL, "", NULL};
    gp_solver_path(solver_opt, solver, sizeof solver);
    if (gp_solver_revision(solver, revision, sizeof revision, st.why, sizeof st.why) == 0)
        st.revision = revision;
    if (gp_store_counts(s, id, &v, &n) != 0) {
        gp_cli_error("status", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    } else {
        lost_jobs lost;
        memset(&lost, 0, sizeof lost);
        if (count_stale(s, v, n, &st) != 0 || count_lost(s, id, v, n, &lost) != 0)
            rc = GP_EXIT_FAIL;
        else if (json)
            print_json(s, id, v, n, &st, &lost);
        else
            print_table(s, id, v, n, &st, &lost);
        free(lost.per);
        free(v);
    }
    free(st.stale);
    gp_store_close(s);
    return rc;
}
