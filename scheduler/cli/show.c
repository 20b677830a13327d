/* cli/show.c: granpack show JOB: one job's parameters, the chain of its
 * attempts (local runs and Slurm tasks), the states of its result and its
 * files, read-only; as text (a header block, a line per attempt with its
 * message and the end of its stderr, a line per state and file) or --json. */
#include "axes.h"
#include "campaign.h"
#include "cli.h"
#include "store.h"
#include "coarse_plot.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static const char usage[] =
    "usage: granpack show [--db FILE] JOB_ID\n"
    "       granpack show [--db FILE] JOB_ID --plot [-o FILE]\n"
    "       granpack show [--db FILE] --campaign NAME\n"
    "       granpack show [--db FILE] --campaign NAME --where AXIS=VALUE[,AXIS=VALUE...]\n\n"
    "Prints one job: its campaign, seed, state and key, its campaign's limits\n"
    "(time_limit: the whole job, its attempts summed; task_time_limit: one attempt or\n"
    "Slurm task) and threads, its parameters (the job JSON its solver is given), and\n"
    "the chain of its attempts in order: host of the runner and node the solver ran on,\n"
    "start and end (UTC), wall seconds, exit status or signal, outcome (done,\n"
    "continued: stopped at its time limit with a newer checkpoint and requeued,\n"
    "interrupted, failed, failed_for_good, rejected, out_of_time, abandoned: its\n"
    "runner was gone, stale and rerun: a done result requeued by retry --stale or\n"
    "--done), the checkpoint's steps at its end,\n"
    "its Slurm array job id, index and state, its message and the end of its stderr;\n"
    "then the states of its result (label, applied pressure, phi, Z, sliding fraction,\n"
    "contacts) and the files it wrote (final data, time series, trajectory) with\n"
    "whether they are still there.  --json: all of it as one JSON object.\n"
    "With --campaign NAME (or id): every submitted version of the campaign's file\n"
    "(number, time, source path, jobs it expanded to and how many were new), then\n"
    "the campaign's jobs per state.  With --where too: the one job of it whose point\n"
    "has these values, shown as JOB_ID is.\n"
    "With --plot: a figure of the job's coarse series instead (phi, measured pressure\n"
    "and kinetic energy per particle of each state's stage against the time since\n"
    "it began, on log axes, t_jam marked; result.schema.json coarse_series), as\n"
    "FILE.png and FILE.svg (and FILE.pdf where gnuplot has pdfcairo); gnuplot draws it.\n"
    "A result that fails its checksum is named, shown as stored but not plotted: exit 1.\n";

static const char epilogue[] =
    "Exit status: 0, 1 on a database error or when gnuplot fails or is missing, 2\n"
    "for a bad or unknown JOB_ID, when --where matches no job or several (their ids\n"
    "are listed), or with --plot for a job without a result or without a coarse series.\n";

static void utc(double t, char *buf, size_t len)
{
    time_t s = (time_t)t;
    struct tm tm;
    if (!(t > 0) || !gmtime_r(&s, &tm) || strftime(buf, len, "%Y-%m-%dT%H:%M:%SZ", &tm) == 0)
        snprintf(buf, len, "-");
}

/* What the walk gathers: the totals, and for --json the whole object. */
typedef struct {
    double wall;
    int n;
    char *result; /* the job's result JSON (a copy), NULL when not done */
    cJSON *json;  /* --json: the object being built; NULL for text */
    int quiet;    /* --plot: gather, print nothing */
    char campaign[256], state[32];
    int seed;
} chain_sum;

#define STDERR_LINES 3 /* lines of an attempt's stderr shown in text */

static int show_job(const gp_job_row *j, void *arg)
{
    chain_sum *sum = arg;
    sum->result = j->result ? strdup(j->result) : NULL;
    snprintf(sum->campaign, sizeof sum->campaign, "%s", j->campaign_name);
    snprintf(sum->state, sizeof sum->state, "%s", j->state);
    sum->seed = j->seed;
    if (sum->quiet)
        return 0;
    if (sum->json) {
        cJSON *o = cJSON_AddObjectToObject(sum->json, "job");
        cJSON_AddNumberToObject(o, "id", (double)j->id);
        cJSON_AddStringToObject(o, "campaign", j->campaign_name);
        cJSON_AddNumberToObject(o, "campaign_id", (double)j->campaign);
        cJSON_AddNumberToObject(o, "seed", j->seed);
        cJSON_AddStringToObject(o, "state", j->state);
        cJSON_AddNumberToObject(o, "failures", j->failures);
        cJSON_AddNumberToObject(o, "max_attempts", j->max_attempts);
        cJSON_AddStringToObject(o, "key", j->key);
        cJSON_AddNumberToObject(o, "time_limit", j->time_limit);
        cJSON_AddNumberToObject(o, "task_time_limit", j->task_time_limit);
        if (j->threads == GP_CAMPAIGN_THREADS_AUTO)
            cJSON_AddStringToObject(o, "threads", "auto");
        else
            cJSON_AddNumberToObject(o, "threads", j->threads);
        if (j->error)
            cJSON_AddStringToObject(o, "error", j->error);
        cJSON *params = cJSON_Parse(j->job_json);
        cJSON_AddItemToObject(sum->json, "parameters", params ? params : cJSON_CreateNull());
        cJSON_AddArrayToObject(sum->json, "attempts");
        return 0;
    }
    gp_util_line(stdout, "job %lld: campaign %s (%lld), seed %d, %s, %d failed attempt%s (max_attempts %d)",
                 j->id, j->campaign_name, j->campaign, j->seed, j->state, j->failures,
                 j->failures == 1 ? "" : "s", j->max_attempts);
    printf("key %s\n", j->key);
    char threads[16] = "auto";
    if (j->threads != GP_CAMPAIGN_THREADS_AUTO)
        snprintf(threads, sizeof threads, "%d", j->threads);
    printf("limits: time_limit %g s (the job), task_time_limit %g s (one attempt or task), threads %s\n",
           j->time_limit, j->task_time_limit, threads);
    if (j->error)
        gp_util_line(stdout, "last message: %s", j->error);
    gp_util_line(stdout, "parameters: %s", j->job_json);
    printf("%-4s %-12s %-20s %-20s %9s %6s %-16s %-16s %10s %s\n", "#", "outcome", "started (UTC)",
           "ended (UTC)", "wall (s)", "exit", "host", "node", "steps", "slurm");
    return 0;
}

/* The last `lines` lines of an stderr tail, each indented. */
static void print_tail(const char *tail, int lines)
{
    size_t n = strlen(tail);
    while (n > 0 && (tail[n - 1] == '\n' || tail[n - 1] == ' '))
        n--;
    size_t b = n;
    for (int k = 0; b > 0 && k < lines; k++) {
        b--;
        while (b > 0 && tail[b - 1] != '\n')
            b--;
    }
    for (size_t at = b; at < n;) {
        size_t e = at;
        while (e < n && tail[e] != '\n')
            e++;
        gp_util_line(stdout, "     stderr: %.*s", (int)(e - at), tail + at);
        at = e + 1;
    }
}

static int show_attempt(const gp_attempt_row *a, void *arg)
{
    chain_sum *sum = arg;
    sum->n++;
    sum->wall += a->wall_seconds;
    if (sum->quiet)
        return 0;
    if (sum->json) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddItemToArray(cJSON_GetObjectItemCaseSensitive(sum->json, "attempts"), o);
        cJSON_AddStringToObject(o, "outcome", a->outcome);
        cJSON_AddStringToObject(o, "host", a->host);
        cJSON_AddStringToObject(o, "node", a->node);
        cJSON_AddNumberToObject(o, "started", a->started);
        cJSON_AddNumberToObject(o, "finished", a->finished);
        cJSON_AddNumberToObject(o, "wall_seconds", a->wall_seconds);
        cJSON_AddNumberToObject(o, "exit_code", a->exit_code);
        cJSON_AddNumberToObject(o, "signal", a->signal);
        cJSON_AddNumberToObject(o, "checkpoint_steps", (double)a->checkpoint_steps);
        if (a->slurm_job_id > 0) {
            cJSON_AddNumberToObject(o, "slurm_job_id", (double)a->slurm_job_id);
            cJSON_AddNumberToObject(o, "slurm_array_index", a->slurm_array_index);
            cJSON_AddStringToObject(o, "slurm_state", a->slurm_state);
        }
        cJSON_AddStringToObject(o, "error", a->error);
        cJSON_AddStringToObject(o, "stderr_tail", a->stderr_tail);
        return 0;
    }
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
    gp_util_line(stdout, "%-4d %-12s %-20s %-20s %9.1f %6s %-16s %-16s %10s %s", sum->n, a->outcome, start,
                 end, a->wall_seconds, exit_text, a->host[0] ? a->host : "-", a->node[0] ? a->node : "-",
                 steps, slurm);
    if (a->error[0])
        gp_util_line(stdout, "     %s", a->error);
    print_tail(a->stderr_tail, STDERR_LINES);
    return 0;
}

static double number_or_nan(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* The states and the files of the job's result (a done job's). */
static void show_result(chain_sum *sum)
{
    cJSON *r = sum->result ? cJSON_Parse(sum->result) : NULL;
    const cJSON *states = cJSON_GetObjectItemCaseSensitive(r, "states");
    const cJSON *output = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(r, "job"), "output");
    static const char *const kinds[] = {"final_data", "time_series", "trajectory"};
    if (sum->json) {
        cJSON_AddItemToObject(sum->json, "states",
                              cJSON_IsArray(states) ? cJSON_Duplicate(states, 1) : cJSON_CreateArray());
        cJSON *files = cJSON_AddArrayToObject(sum->json, "files");
        for (int k = 0; k < 3; k++) {
            const cJSON *path = cJSON_GetObjectItemCaseSensitive(output, kinds[k]);
            if (!cJSON_IsString(path))
                continue;
            cJSON *f = cJSON_CreateObject();
            cJSON_AddStringToObject(f, "kind", kinds[k]);
            cJSON_AddStringToObject(f, "path", path->valuestring);
            cJSON_AddBoolToObject(f, "exists", access(path->valuestring, F_OK) == 0);
            cJSON_AddItemToArray(files, f);
        }
        cJSON_Delete(r);
        return;
    }
    if (cJSON_IsArray(states)) {
        printf("%-16s %12s %12s %10s %10s %10s\n", "state", "P_applied", "phi", "Z", "f_slide", "contacts");
        const cJSON *st;
        cJSON_ArrayForEach(st, states) {
            const cJSON *label = cJSON_GetObjectItemCaseSensitive(st, "label");
            gp_util_line(stdout, "%-16s %12.6g %12.6g %10.6g %10.6g %10.0f",
                         cJSON_IsString(label) ? label->valuestring : "?", number_or_nan(st, "pressure_applied"),
                         number_or_nan(st, "phi"), number_or_nan(st, "z"), number_or_nan(st, "f_slide"),
                         number_or_nan(st, "contacts"));
        }
    }
    for (int k = 0; k < 3; k++) {
        const cJSON *path = cJSON_GetObjectItemCaseSensitive(output, kinds[k]);
        if (cJSON_IsString(path))
            gp_util_line(stdout, "file %-11s %s%s", kinds[k], path->valuestring,
                         access(path->valuestring, F_OK) == 0 ? "" : " (gone)");
    }
    cJSON_Delete(r);
}

/* --plot: the figure of the result's coarse series into `out` (its .png or
 * .svg ending dropped) or job-ID-series.  An exit status. */
static int plot_result(const chain_sum *sum, long long id, const char *out)
{
    if (!sum->result) {
        gp_cli_error("show", "job %lld has no result (it is %s): nothing to plot", id, sum->state);
        return GP_EXIT_USAGE;
    }
    cJSON *r = cJSON_Parse(sum->result);
    const cJSON *states = cJSON_GetObjectItemCaseSensitive(r, "states"), *st;
    int n = cJSON_GetArraySize(states), k = 0;
    gp_coarse_curve *c = calloc((size_t)n + 1, sizeof *c);
    char (*titles)[64] = calloc((size_t)n + 1, sizeof *titles);
    if (!c || !titles) {
        cJSON_Delete(r);
        free(c);
        free(titles);
        gp_cli_error("show", "out of memory");
        return GP_EXIT_FAIL;
    }
    cJSON_ArrayForEach(st, states)
    {
        if (!gp_coarse_plot_has_series(st))
            continue;
        const cJSON *label = cJSON_GetObjectItemCaseSensitive(st, "label");
        gp_plot_literal(cJSON_IsString(label) ? label->valuestring : "?", titles[k], sizeof titles[k]);
        c[k] = (gp_coarse_curve){titles[k], cJSON_GetObjectItemCaseSensitive(st, "coarse_series"),
                                 number_or_nan(st, "t_jam")};
        k++;
    }
    int rc = GP_EXIT_OK;
    if (k == 0) {
        gp_cli_error("show", "job %lld's result has no coarse series to plot (made before results kept one, or "
                     "with output.coarse_series false)", id);
        rc = GP_EXIT_USAGE;
    } else {
        char base[4096], title[512], lit[300], err[512];
        snprintf(base, sizeof base, "job-%lld-series", id);
        if (out) {
            size_t len = strlen(out);
            int cut = len > 4 && (strcmp(out + len - 4, ".png") == 0 || strcmp(out + len - 4, ".svg") == 0);
            snprintf(base, sizeof base, "%.*s", (int)(cut ? len - 4 : len), out);
        }
        snprintf(title, sizeof title, "job %lld: campaign %s, seed %d", id,
                 gp_plot_literal(sum->campaign, lit, sizeof lit), sum->seed);
        gp_plot_code pc = gp_coarse_plot(base, title,
                                         "φ, P and KE per particle of each stage against the time since it began "
                                         "(the result's coarse series, one run: no error bars)",
                                         c, (size_t)k, err, sizeof err);
        if (pc == GP_PLOT_ENOGNUPLOT) {
            gp_cli_error("show", "--plot needs gnuplot (Debian: apt-get install gnuplot-nox)");
            rc = GP_EXIT_FAIL;
        } else if (pc != GP_PLOT_OK) {
            gp_cli_error("show", "%s", err);
            rc = pc == GP_PLOT_EINVAL ? GP_EXIT_USAGE : GP_EXIT_FAIL;
        } else {
            gp_util_line(stdout, "wrote %s.png, %s.svg", base, base);
        }
    }
    cJSON_Delete(r);
    free(c);
    free(titles);
    return rc;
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

#define LISTED_MAX 20

/* --where LIST into the jobs of campaign `campaign`: 0 with *id the one job,
 * else an exit status after its message. */
static int find_where(gp_store *s, const char *campaign, const char *where, long long *id)
{
    long long cid, *ids;
    size_t found;
    if (gp_cli_campaign("show", s, campaign, &cid) != 0)
        return GP_EXIT_USAGE;
    int rc = gp_cli_where("show", s, cid, where, &ids, &found);
    if (rc != 0)
        return rc;
    if (found != 1) {
        char list[LISTED_MAX * 24] = "";
        size_t at = 0;
        for (size_t i = 0; i < found && i < LISTED_MAX; i++)
            at += (size_t)snprintf(list + at, sizeof list - at, "%s%lld", i ? " " : ": jobs ", ids[i]);
        gp_cli_error("show", "%zu jobs of campaign %s match --where %s%s%s", found, campaign, where, list,
                     found > LISTED_MAX ? " ..." : "");
        rc = GP_EXIT_USAGE;
    } else {
        *id = ids[0];
    }
    free(ids);
    return rc;
}

int gp_cmd_show(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *where = NULL, *output = NULL;
    int json = 0, plot = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_FLAG("json", &json, "one JSON object: job, parameters, attempts, states, files"),
        GP_CLI_OPT_STRING("campaign", &campaign, "NAME",
                          "the campaign (name or id): its versions, or where --where looks"),
        GP_CLI_OPT_STRING("where", &where, "LIST",
                          "the one job whose point has these values: AXIS=VALUE pairs separated by "
                          "',', AXIS a column name of `granpack export` (friction, pressure, "
                          "n_particles, jamming_ke_tol, ...) or seed; numbers are compared as numbers "
                          "(1e-3 is 0.001)"),
        GP_CLI_OPT_FLAG("plot", &plot, "draw the job's coarse series (phi(t), P(t), KE(t))"),
        {.name = "output", .short_name = 'o', .type = GP_CLI_STRING, .value = &output, .arg = "FILE",
         .help = "with --plot: where (FILE.png, FILE.svg; a .png or .svg ending is dropped; default "
                 "job-ID-series in this directory)"},
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "show", .usage = usage, .options = opts, .epilogue = epilogue};
    int first, rc = gp_cli_parse(&c, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (output && !plot)
        return gp_cli_usage("show", "-o goes with --plot");
    if (plot && json)
        return gp_cli_usage("show", "--plot or --json, not both");
    if (output && !*output)
        return gp_cli_usage("show", "-o: an empty file name");
    if (plot && campaign && !where)
        return gp_cli_usage("show", "--plot draws one job: give its id (or --campaign with --where)");
    if (campaign && !where) {
        if (first < argc)
            return gp_cli_usage("show", "--campaign shows a campaign, not job \"%s\" too", argv[first]);
        return show_campaign(gp_cli_db_path(db), campaign);
    }
    if (argc - first > 1)
        return gp_cli_usage("show", "one job id at a time, not \"%s\" too", argv[first + 1]);
    const char *arg = first < argc ? argv[first] : NULL;
    if (where && !campaign)
        return gp_cli_usage("show", "--where and --campaign go together");
    if (where && arg)
        return gp_cli_usage("show", "a job id or --where, not both");
    if (!arg && !where)
        return gp_cli_usage("show", "which job? give its id");
    long long id = 0;
    if (arg) {
        if (gp_cli_job_id("show", arg, &id) != 0)
            return GP_EXIT_USAGE;
    }
    gp_store *s;
    const char *path = gp_cli_db_path(db);
    rc = gp_cli_open("show", path, GP_STORE_READONLY, &s);
    if (rc != 0)
        return rc;
    if (where && (rc = find_where(s, campaign, where, &id)) != 0) {
        gp_store_close(s);
        return rc;
    }
    chain_sum sum = {0, 0, NULL, json ? cJSON_CreateObject() : NULL, plot, "", "", 0};
    rc = gp_store_show_job(s, id, show_job, show_attempt, &sum);
    /* A damaged result is shown as it is stored, named, and exits 1; it is
     * not plotted. */
    int damaged = rc == 0 ? gp_cli_damaged("show", path, s, 0, id) : 0;
    if (damaged < 0 || (damaged && plot)) {
        rc = GP_EXIT_FAIL;
    } else if (rc == 1) {
        gp_cli_error("show", "%s: no job %lld", path, id);
        rc = GP_EXIT_USAGE;
    } else if (rc != 0) {
        gp_cli_error("show", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    } else if (plot) {
        rc = plot_result(&sum, id, output);
    } else {
        show_result(&sum);
        /* Numbers exact (gp_util_json_exact_tree): cJSON's printer drops digits. */
        cJSON *exact = sum.json ? gp_util_json_exact_tree(sum.json) : NULL;
        char *text = exact ? cJSON_Print(exact) : NULL;
        cJSON_Delete(exact);
        if (text)
            puts(text);
        else if (!sum.json)
            printf("%d attempt%s, %.1f s of wall time in all\n", sum.n, sum.n == 1 ? "" : "s", sum.wall);
        rc = (sum.json && !text) || damaged ? GP_EXIT_FAIL : GP_EXIT_OK;
        free(text);
    }
    cJSON_Delete(sum.json);
    free(sum.result);
    gp_store_close(s);
    return rc;
}
