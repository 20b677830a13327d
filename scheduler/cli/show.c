/* cli/show.c: granpack show JOB: one job's parameters and the chain of its
 * attempts (local runs and Slurm tasks), read-only.  Kept minimal: one
 * header block, then one line per attempt and its message. */
#include "cli/cli.h"
#include "queue/store.h"
#include "util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char help[] =
    "usage: granpack show [--db FILE] JOB_ID\n"
    "       granpack show [--db FILE] --campaign NAME\n\n"
    "Prints one job: its campaign, seed, state and key, its campaign's limits\n"
    "(time_limit: the whole job, its attempts summed; task_time_limit: one attempt or\n"
    "Slurm task) and threads, its parameters (the job JSON its solver is given), and\n"
    "the chain of its attempts in order: host of the runner and node the solver ran on,\n"
    "start and end (UTC), wall seconds, exit status or signal, outcome (done,\n"
    "continued: stopped at its time limit with a newer checkpoint and requeued,\n"
    "interrupted, failed, rejected, out_of_time), the checkpoint's steps at its end,\n"
    "its Slurm array job id, index and state, and its message.\n"
    "With --campaign NAME (or id): every submitted version of the campaign's file\n"
    "(number, time, source path, jobs it expanded to and how many were new), then\n"
    "the campaign's jobs per state.\n\n"
    "  --db FILE   database (default $GRANPACK_DB, else granpack.db)\n\n"
    "Exit status: 0, 1 on a database error, 2 for a bad or unknown JOB_ID.\n";

static void utc(double t, char *buf, size_t len)
{
    time_t s = (time_t)t;
    struct tm tm;
    if (!(t > 0) || !gmtime_r(&s, &tm) || strftime(buf, len, "%Y-%m-%dT%H:%M:%SZ", &tm) == 0)
        snprintf(buf, len, "-");
}

typedef struct {
    double wall;
    int n;
} chain_sum;

static int show_job(const gp_job_row *j, void *arg)
{
    (void)arg;
    gp_util_line(stdout, "job %lld: campaign %s (%lld), seed %d, %s, %d failed attempt%s (max_attempts %d)",
                 j->id, j->campaign_name, j->campaign, j->seed, j->state, j->failures,
                 j->failures == 1 ? "" : "s", j->max_attempts);
    printf("key %s\n", j->key);
    printf("limits: time_limit %g s (the job), task_time_limit %g s (one attempt or task), threads %d\n",
           j->time_limit, j->task_time_limit, j->threads);
    if (j->error)
        gp_util_line(stdout, "last message: %s", j->error);
    gp_util_line(stdout, "parameters: %s", j->job_json);
    printf("%-4s %-12s %-20s %-20s %9s %6s %-16s %-16s %10s %s\n", "#", "outcome", "started (UTC)",
           "ended (UTC)", "wall (s)", "exit", "host", "node", "steps", "slurm");
    return 0;
}

static int show_attempt(const gp_attempt_row *a, void *arg)
{
    chain_sum *sum = arg;
    char start[32], end[32], exit_text[16], slurm[96] = "-", steps[24] = "-";
    utc(a->started, start, sizeof start);
    utc(a->finished, end, sizeof end);
    if (a->signal > 0)
        snprintf(exit_text, sizeof exit_text, "sig %d", a->signal);
    else
        snprintf(exit_text, sizeof exit_text, "%d", a->exit_code);
    if (a->slurm_job_id > 0)
        snprintf(slurm, sizeof slurm, "%lld_%d %s", a->slurm_job_id, a->slurm_array_index,
                 a->slurm_state[0] ? a->slurm_state : "");
    if (a->checkpoint_steps > 0)
        snprintf(steps, sizeof steps, "%lld", a->checkpoint_steps);
    sum->n++;
    sum->wall += a->wall_seconds;
    gp_util_line(stdout, "%-4d %-12s %-20s %-20s %9.1f %6s %-16s %-16s %10s %s", sum->n, a->outcome, start,
                 end, a->wall_seconds, exit_text, a->host[0] ? a->host : "-", a->node[0] ? a->node : "-",
                 steps, slurm);
    if (a->error[0])
        gp_util_line(stdout, "     %s", a->error);
    return 0;
}

static int show_version(const gp_campaign_version_row *v, void *arg)
{
    (void)arg;
    char when[32];
    utc(v->submitted, when, sizeof when);
    gp_util_line(stdout, "%-7d %-20s %8lld %8lld  %s", v->version, when, v->n_jobs, v->n_new,
                 v->source[0] ? v->source : "-");
    return 0;
}

/* granpack show --campaign NAME: its versions and its counts per state. */
static int show_campaign(const char *path, const char *name)
{
    gp_store *s;
    long long id;
    int rc = gp_cli_open_campaign("show", path, GP_STORE_READONLY, name, &s, &id);
    if (rc != 0)
        return rc;
    gp_campaign_counts *c = NULL;
    size_t n = 0;
    printf("%-7s %-20s %8s %8s  %s\n", "version", "submitted (UTC)", "jobs", "new", "source");
    if (gp_store_each_version(s, id, show_version, NULL) != 0 || gp_store_counts(s, id, &c, &n) != 0) {
        gp_cli_error("show", "%s", gp_store_errmsg(s));
        gp_store_close(s);
        free(c);
        return GP_EXIT_FAIL;
    }
    for (size_t i = 0; i < n; i++) {
        gp_util_line(stdout, "campaign %lld \"%s\": %lld jobs", c[i].id, c[i].name, c[i].total);
        for (int st = 0; st < GP_JOB_NSTATES; st++)
            printf("  %-10s %lld\n", gp_store_state_name((gp_job_state)st), c[i].n[st]);
    }
    free(c);
    gp_store_close(s);
    return GP_EXIT_OK;
}

int gp_cmd_show(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL;
    const gp_cli_option opts[] = {GP_CLI_OPT_DB(&db), GP_CLI_OPT_CAMPAIGN(&campaign), GP_CLI_OPT_END};
    int first, rc = gp_cli_parse(&(gp_cli_command){"show", help, opts, 0}, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (campaign) {
        if (first < argc)
            return gp_cli_usage("show", "--campaign shows a campaign, not job \"%s\" too", argv[first]);
        return show_campaign(gp_cli_db_path(db), campaign);
    }
    if (argc - first > 1)
        return gp_cli_usage("show", "one job id at a time, not \"%s\" too", argv[first + 1]);
    const char *arg = first < argc ? argv[first] : NULL;
    if (!arg)
        return gp_cli_usage("show", "which job? give its id");
    char *end;
    long long id = strtoll(arg, &end, 10);
    if (!*arg || *end || id < 1 || arg[0] == '+' || arg[0] == ' ')
        return gp_cli_usage("show", "a job id is a whole number from 1, not \"%s\"", arg);
    gp_store *s;
    const char *path = gp_cli_db_path(db);
    rc = gp_cli_open("show", path, GP_STORE_READONLY, &s);
    if (rc != 0)
        return rc;
    chain_sum sum = {0, 0};
    rc = gp_store_show_job(s, id, show_job, show_attempt, &sum);
    if (rc == 1) {
        gp_cli_error("show", "%s: no job %lld", path, id);
        gp_store_close(s);
        return GP_EXIT_USAGE;
    }
    if (rc != 0) {
        gp_cli_error("show", "%s", gp_store_errmsg(s));
        gp_store_close(s);
        return GP_EXIT_FAIL;
    }
    printf("%d attempt%s, %.1f s of wall time in all\n", sum.n, sum.n == 1 ? "" : "s", sum.wall);
    gp_store_close(s);
    return GP_EXIT_OK;
}
