/* cli/jobs.c: granpack jobs: one line per job (its point's varying axes,
 * seed, state, attempts, wall time, steps, t_jam, cost), filtered by
 * campaign, --where and --state, sorted by id, wall time or steps; or
 * --json.  Read-only. */
#include "axes.h"
#include "cli.h"
#include "store.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char usage[] =
    "usage: granpack jobs [--db FILE] [--campaign ID [--where LIST]] [--state LIST]\n"
    "                     [--sort id|wall|steps] [--json]\n\n"
    "Lists jobs, one line each: id, the axes of its point that vary in its campaign\n"
    "(short names, as granpack run prints them; without --campaign, after the\n"
    "campaign's name), seed, state, attempts, wall time in seconds, and from the\n"
    "result of a done job: time steps, t_jam of its last state (tau) and the cost\n"
    "in microseconds per particle-step.  Attempts and wall time\n"
    "are the job's current run's (after a retry --done or --stale, the rerun's; a\n"
    "running job's wall time counts up to now).  '-' marks what a job does not have.\n";

static const char epilogue[] =
    "Exit status: 0 (also when no job matches), 1 on a database error, 2 for bad\n"
    "options or an unknown campaign.\n";

#define VARY_CACHE 64

typedef struct {
    gp_store *s;
    int with_campaign;     /* several campaigns listed: each line names its own */
    const long long *only; /* --where: the ids (ascending), else NULL */
    size_t n_only;
    cJSON *json;           /* --json: the array; else NULL */
    struct {
        long long campaign;
        unsigned long long vary;
    } cache[VARY_CACHE];   /* which axes vary, per campaign seen */
    size_t n_cache;
    /* text: the lines, printed once the label column's width is known */
    char **lines;
    char **labels;
    size_t n, cap;
    int label_width;
} listing;

static int cmp_id(const void *a, const void *b)
{
    long long x = *(const long long *)a, y = *(const long long *)b;
    return x < y ? -1 : x > y;
}

/* The job's point label (" mu 0.2 p 0.001") and its campaign's varying axes. */
static int label_of(listing *l, const gp_job_list_row *r, char *buf, size_t len, unsigned long long *vary)
{
    long long campaign = 0;
    size_t k = 0;
    while (k < l->n_cache && l->cache[k].campaign != r->campaign)
        k++;
    if (k < l->n_cache) {
        campaign = r->campaign;
        *vary = l->cache[k].vary;
    }
    if (gp_store_point_label(l->s, r->id, &campaign, vary, buf, len) != 0)
        return -1;
    if (k == l->n_cache && k < VARY_CACHE) {
        l->cache[k].campaign = r->campaign;
        l->cache[k].vary = *vary;
        l->n_cache++;
    }
    return 0;
}

static void add_number_or_null(cJSON *o, const char *key, double v)
{
    if (isnan(v))
        cJSON_AddNullToObject(o, key);
    else
        cJSON_AddNumberToObject(o, key, v);
}

static int one_job(const gp_job_list_row *r, void *arg)
{
    listing *l = arg;
    if (l->only && !bsearch(&r->id, l->only, l->n_only, sizeof *l->only, cmp_id))
        return 0;
    char label[1024];
    unsigned long long vary = 0;
    if (label_of(l, r, label, sizeof label, &vary) != 0)
        return -1;
    if (l->json) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddItemToArray(l->json, o);
        cJSON_AddNumberToObject(o, "id", (double)r->id);
        cJSON_AddStringToObject(o, "campaign", r->campaign_name);
        cJSON_AddNumberToObject(o, "point", (double)r->point);
        /* Only the axes that vary: what tells the campaign's jobs apart. */
        cJSON *axes = cJSON_AddObjectToObject(o, "axes");
        cJSON *all = cJSON_Parse(r->axes);
        const cJSON *x;
        cJSON_ArrayForEach(x, all) {
            int a = gp_axis_by_name(x->string);
            if (a >= 0 && (vary & (1ull << a)))
                cJSON_AddItemToObject(axes, x->string, cJSON_Duplicate(x, 1));
        }
        cJSON_Delete(all);
        cJSON_AddNumberToObject(o, "seed", r->seed);
        cJSON_AddStringToObject(o, "state", r->state);
        cJSON_AddNumberToObject(o, "attempts", r->attempts);
        cJSON_AddNumberToObject(o, "wall_seconds", r->wall_seconds);
        if (r->steps < 0)
            cJSON_AddNullToObject(o, "steps");
        else
            cJSON_AddNumberToObject(o, "steps", (double)r->steps);
        add_number_or_null(o, "t_jam", r->t_jam);
        add_number_or_null(o, "us_per_particle_step", r->us_per_particle_step);
        return 0;
    }
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 256;
        char **lines = realloc(l->lines, cap * sizeof *lines);
        if (lines)
            l->lines = lines;
        char **labels = lines ? realloc(l->labels, cap * sizeof *labels) : NULL;
        if (labels)
            l->labels = labels;
        if (!lines || !labels)
            return 2;
        l->cap = cap;
    }
    char steps[32] = "-", t_jam[32], cost[32], line[256];
    if (r->steps >= 0)
        snprintf(steps, sizeof steps, "%lld", r->steps);
    snprintf(line, sizeof line, "%-5d %-10s %8d %10.2f %12s %10s %10s", r->seed, r->state, r->attempts,
             r->wall_seconds, steps, gp_cli_num(t_jam, sizeof t_jam, r->t_jam, 5, "-"),
             gp_cli_num(cost, sizeof cost, r->us_per_particle_step, 4, "-"));
    const char *lb = label[0] == ' ' ? label + 1 : label;
    size_t il = strlen(lb) + strlen(r->campaign_name) + 32;
    char *id_label = malloc(il);
    if (id_label && l->with_campaign)
        snprintf(id_label, il, "%6lld  %s%s%s", r->id, r->campaign_name, lb[0] ? " " : "", lb);
    else if (id_label)
        snprintf(id_label, il, "%6lld  %s", r->id, lb[0] ? lb : "-");
    l->lines[l->n] = strdup(line);
    l->labels[l->n] = id_label;
    if (!l->lines[l->n] || !id_label) {
        free(l->lines[l->n]);
        free(id_label);
        return 2;
    }
    int w = (int)strlen(id_label);
    if (w > l->label_width)
        l->label_width = w;
    l->n++;
    return 0;
}

/* --state LIST into ",a,b," for the store, checking each name. */
static int state_list(const char *arg, char *out, size_t len)
{
    char *copy = strdup(arg);
    if (!copy)
        return GP_EXIT_FAIL;
    size_t at = (size_t)snprintf(out, len, ",");
    int rc = 0, n = 0;
    for (char *save = NULL, *name = strtok_r(copy, ",", &save); name && rc == 0;
         name = strtok_r(NULL, ",", &save)) {
        int known = 0;
        for (int k = 0; k < GP_JOB_NSTATES; k++)
            known |= strcmp(name, gp_store_state_name((gp_job_state)k)) == 0;
        if (!known)
            rc = gp_cli_usage("jobs", "--state: no state \"%s\" (queued, running, done, failed, cancelled)", name);
        else if (at < len)
            at += (size_t)snprintf(out + at, len - at, "%s,", name);
        n++;
    }
    if (rc == 0 && n == 0)
        rc = gp_cli_usage("jobs", "--state: give a state (queued, running, done, failed, cancelled)");
    free(copy);
    return rc;
}

int gp_cmd_jobs(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *where = NULL, *state = NULL, *sort = "id";
    int json = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "only this campaign's jobs (id or name)"),
        GP_CLI_OPT_STRING("where", &where, "LIST", GP_CLI_HELP_WHERE),
        GP_CLI_OPT_STRING("state", &state, "LIST",
                          "only jobs in these states, separated by ',' (queued, running, done, "
                          "failed, cancelled)"),
        GP_CLI_OPT_STRING("sort", &sort, "KEY",
                          "id (the default), wall (the slowest first) or steps (the most first)"),
        GP_CLI_OPT_FLAG("json", &json, "a JSON array of objects, one per job, in the same order"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "jobs", .usage = usage, .options = opts, .no_args = 1,
                              .epilogue = epilogue};
    int rc = gp_cli_parse(&c, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    gp_job_sort by;
    if (strcmp(sort, "id") == 0)
        by = GP_JOB_SORT_ID;
    else if (strcmp(sort, "wall") == 0)
        by = GP_JOB_SORT_WALL;
    else if (strcmp(sort, "steps") == 0)
        by = GP_JOB_SORT_STEPS;
    else
        return gp_cli_usage("jobs", "--sort takes id, wall or steps, not \"%s\"", sort);
    if (where && !campaign)
        return gp_cli_usage("jobs", "--where and --campaign go together");
    char states[128];
    if (state && (rc = state_list(state, states, sizeof states)) != 0)
        return rc;

    gp_store *s;
    long long id = 0;
    rc = gp_cli_open_campaign("jobs", gp_cli_db_path(db), GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    listing l = {.s = s, .with_campaign = id == 0};
    long long *only = NULL;
    if (where) {
        rc = gp_cli_where("jobs", s, id, where, &only, &l.n_only);
        if (rc != 0) {
            gp_store_close(s);
            return rc;
        }
        l.only = only;
    }
    l.json = json ? cJSON_CreateArray() : NULL;
    int walk = gp_store_each_job(s, id, state ? states : NULL, by, gp_util_now(), one_job, &l);
    if (walk != 0) {
        gp_cli_error("jobs", "%s", walk == 2 ? "out of memory" : gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    } else if (l.json) {
        char *text = cJSON_Print(l.json);
        rc = text ? GP_EXIT_OK : GP_EXIT_FAIL;
        if (text)
            puts(text);
        free(text);
    } else {
        int w = l.label_width > 22 ? l.label_width : 22;
        printf("%-*s %-5s %-10s %8s %10s %12s %10s %10s\n", w, id ? "    id  point" : "    id  campaign point", "seed", "state", "attempts",
               "wall (s)", "steps", "t_jam", "us/p-step");
        for (size_t i = 0; i < l.n; i++)
            gp_util_line(stdout, "%-*s %s", w, l.labels[i], l.lines[i]);
        printf("%zu job%s\n", l.n, l.n == 1 ? "" : "s");
    }
    for (size_t i = 0; i < l.n; i++)
        free(l.lines[i]), free(l.labels[i]);
    free(l.lines);
    free(l.labels);
    cJSON_Delete(l.json);
    free(only);
    gp_store_close(s);
    return rc;
}
