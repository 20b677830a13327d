/* cli/submit.c: granpack submit: validates a campaign completely, then
 * inserts its new jobs in one transaction.  Nothing touches the database
 * before the campaign is known to be valid, so a bad campaign leaves it (or
 * its absence) exactly as it was; nor does a campaign whose name is known
 * with other content, unless --extend.  --dry-run plans: the jobs, what the
 * database knows of each, and an estimate of their cost (cost.h). */
#include "campaign.h"
#include "cli.h"
#include "cost.h"
#include "provenance.h"
#include "store.h"
#include "solver_info.h"
#include "spec_diff.h"
#include "util.h"

#include <cjson/cJSON.h>

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char usage[] =
    "usage: granpack submit [--db FILE] [--extend] [--dry-run [--json] [-j N]] CAMPAIGN.json\n\n"
    "Validates CAMPAIGN.json against schemas/campaign.schema.json, expands it (the\n"
    "Cartesian product of its axes per protocol entry, times seeds 1..seeds) and\n"
    "queues the jobs the database does not hold yet.  Each job is keyed by the\n"
    "SHA-256 of its canonical job JSON, so submitting the same file again adds nothing.\n"
    "A campaign name the database holds with other content (other axis values,\n"
    "seeds, fixed fields...) is refused, exit 2, with what changed, and the database\n"
    "untouched; --extend adds its new jobs instead (none is removed or changed): a\n"
    "file that leaves out jobs the campaign has (fewer points or seeds, a fixed field\n"
    "changed) is refused the same way, with --extend too.  The campaign's stored\n"
    "text is the newest file accepted.\n"
    "Every submitted version of the file is kept: granpack show --campaign NAME.\n"
    "The scheduler fields max_attempts, time_limit (a job's, its attempts summed),\n"
    "task_time_limit (one attempt's or Slurm task's, default time_limit) and threads\n"
    "(solver threads per job, default 1, or \"auto\" by each job's size: granpack-solve\n"
    "--threads, a local runner's cores, a Slurm task's --cpus-per-task) are the\n"
    "campaign's, in no job JSON or key:\n"
    "submitting again with only them changed is allowed without --extend, adds,\n"
    "requeues and changes no job, and updates them for the jobs started from then on.\n";

static const char epilogue[] =
    "A bad campaign prints one line, FILE: JSON.PATH: problem, and exits 2.\n";

/* The done jobs of the database correct the cost model (cost.h): the
 * speed from those of this build on this host, the steps from all. */
typedef struct {
    gp_cost_fit fit;
    char revision[128], host[256];
} cost_sample;

static int got_cost_job(const gp_cost_row *r, void *arg)
{
    cost_sample *c = arg;
    cJSON *job = cJSON_Parse(r->job_json);
    if (job)
        gp_cost_fit_add(&c->fit, job, r->steps, r->wall_seconds, r->threads,
                        strcmp(r->revision, c->revision) == 0 && strcmp(r->host, c->host) == 0);
    cJSON_Delete(job);
    return 0;
}

/* The database's jobs of this campaign, by key (sorted). */
typedef struct {
    char (*key)[65];
    gp_job_state *state;
    size_t n, cap;
} known_jobs;

static int got_key(const char *key, const char *state, void *arg)
{
    known_jobs *k = arg;
    if (k->n == k->cap) {
        size_t cap = k->cap ? 2 * k->cap : 256;
        char (*kk)[65] = realloc(k->key, cap * sizeof *kk);
        if (kk)
            k->key = kk;
        gp_job_state *ss = realloc(k->state, cap * sizeof *ss);
        if (ss)
            k->state = ss;
        if (!kk || !ss)
            return -1;
        k->cap = cap;
    }
    snprintf(k->key[k->n], 65, "%s", key);
    k->state[k->n] = GP_JOB_QUEUED;
    for (int s = 0; s < GP_JOB_NSTATES; s++)
        if (strcmp(state, gp_store_state_name((gp_job_state)s)) == 0)
            k->state[k->n] = (gp_job_state)s;
    k->n++;
    return 0;
}

/* The job's state in the database; -1: new. */
static int known_state(const known_jobs *k, const char *key)
{
    size_t lo = 0, hi = k->n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        int c = strcmp(k->key[mid], key);
        if (c == 0)
            return (int)k->state[mid];
        if (c < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return -1;
}

typedef struct {
    known_jobs known;
    cost_sample cost;
    char *stored_spec; /* the campaign's in the database, or NULL */
    int exists;
} plan_db;

static int got_text(const gp_campaign_text *t, void *arg)
{
    plan_db *p = arg;
    p->stored_spec = strdup(t->spec);
    return 0;
}

/* Reads what the plan needs from the database at path, when there is one. */
static int read_plan_db(const char *path, const gp_campaign *camp, plan_db *p)
{
    memset(p, 0, sizeof *p);
    /* This build: the solver granpack run would run now (its revision is
     * what the done jobs' results record), else granpack's own. */
    char solver[PATH_MAX], why[512];
    gp_solver_path(NULL, solver, sizeof solver);
    if (gp_solver_revision(solver, p->cost.revision, sizeof p->cost.revision, why, sizeof why) != 0)
        snprintf(p->cost.revision, sizeof p->cost.revision, "%s", gp_provenance_revision());
    gp_provenance_host(p->cost.host, sizeof p->cost.host);
    struct stat sb;
    if (stat(path, &sb) != 0)
        return 0; /* no database: every job is new */
    gp_store *s;
    int rc = gp_cli_open("submit", path, GP_STORE_READONLY, &s);
    if (rc != 0)
        return rc;
    long long id;
    rc = gp_store_each_cost_job(s, got_cost_job, &p->cost) != 0;
    if (!rc && gp_store_find_campaign(s, camp->name, &id) == 0) {
        p->exists = 1;
        rc = gp_store_each_job_key(s, id, got_key, &p->known) != 0 ||
             gp_store_campaign_text(s, id, got_text, p) < 0;
    }
    if (rc)
        gp_cli_error("submit", "%s", gp_store_errmsg(s));
    gp_store_close(s);
    return rc ? GP_EXIT_FAIL : 0;
}

static void plan_db_free(plan_db *p)
{
    free(p->known.key);
    free(p->known.state);
    free(p->stored_spec);
}

static const char *status_name(int st)
{
    return st < 0 ? "new" : gp_store_state_name((gp_job_state)st);
}

/* The job's estimate (cost.h) on the campaign's threads. */
static void job_cost(const gp_campaign_job *j, const gp_campaign *camp, const plan_db *p, gp_cost_job *out)
{
    cJSON *job = cJSON_Parse(j->job_json);
    gp_cost_estimate(&p->cost.fit, job, camp->threads, out);
    cJSON_Delete(job);
}

static cJSON *axes_json(const gp_campaign_point *pt)
{
    cJSON *o = cJSON_CreateObject();
    for (int a = 0; o && a < GP_N_AXES; a++)
        if (gp_axis_values_has(&pt->v, a))
            cJSON_AddItemToObject(o, gp_axes[a].name, gp_axes[a].kind == GP_AXIS_TEXT
                                                          ? cJSON_CreateString(pt->v.text[a])
                                                          : cJSON_CreateNumber(pt->v.num[a]));
    return o;
}

static void print_axes(const gp_campaign_point *pt)
{
    for (int a = 0; a < GP_N_AXES; a++) {
        if (!gp_axis_values_has(&pt->v, a))
            continue;
        if (gp_axes[a].kind == GP_AXIS_TEXT)
            printf(" %s=%s", gp_axes[a].name, pt->v.text[a]);
        else
            printf(" %s=%.10g", gp_axes[a].name, pt->v.num[a]);
    }
}

/* A duration as "12.3 s", "4.5 min", "6.7 h" or "8.9 days". */
static const char *duration(char *buf, size_t len, double s)
{
    if (s < 120)
        snprintf(buf, len, "%.3g s", s);
    else if (s < 7200)
        snprintf(buf, len, "%.3g min", s / 60);
    else if (s < 3 * 86400)
        snprintf(buf, len, "%.3g h", s / 3600);
    else
        snprintf(buf, len, "%.3g days", s / 86400);
    return buf;
}

/* Where the estimate's steps and speed came from, one line each. */
static void print_model_source(const plan_db *p, const int *used)
{
    printf("  model: per job, the stages of its protocol (docs/guide.md, \"Planning\"); steps:");
    for (int m = 0, k = 0; m < GP_COST_N_METHODS; m++) {
        if (!used[m])
            continue;
        long long n;
        double f = gp_cost_steps_factor(&p->cost.fit, m, &n);
        if (n)
            printf("%s method %s x %.3g fitted to %lld done job%s", k++ ? "," : "", gp_cost_method_names[m], f, n,
                   n == 1 ? "" : "s");
        else
            printf("%s method %s built-in", k++ ? "," : "", gp_cost_method_names[m]);
    }
    long long n;
    double f = gp_cost_speed_factor(&p->cost.fit, &n);
    if (n)
        printf("\n  speed: built-in x %.3g fitted to %lld done job%s of this build (%s) on this host\n", f, n,
               n == 1 ? "" : "s", p->cost.revision);
    else
        printf("\n  speed: built-in (measured at bb225b7 on a 2-core AMD EPYC VM; no done job of this build "
               "(%s) on this host in the database)\n", p->cost.revision);
}

static int dry_run(const char *db, const gp_campaign *camp, int json, int workers)
{
    plan_db p;
    int rc = read_plan_db(gp_cli_db_path(db), camp, &p);
    if (rc != 0) {
        plan_db_free(&p);
        return rc;
    }
    long long count[GP_JOB_NSTATES + 1] = {0}; /* [GP_JOB_NSTATES]: new */
    double sum = 0, longest = 0;
    size_t n_run = 0;
    int used[GP_COST_N_METHODS] = {0};
    cJSON *arr = json ? cJSON_CreateArray() : NULL;
    if (!json) {
        gp_util_line(stdout, "campaign \"%s\": %zu jobs (%zu points x %d seeds)%s", camp->name, camp->n_jobs,
                     camp->n_points, camp->seeds, p.exists ? "" : ", none in the database");
        printf("%-6s %-5s %-10s %-10s %s\n", "#", "seed", "status", "estimate", "axes");
    }
    for (size_t i = 0; i < camp->n_jobs; i++) {
        const gp_campaign_job *j = &camp->jobs[i];
        int st = known_state(&p.known, j->key);
        count[st < 0 ? GP_JOB_NSTATES : st]++;
        gp_cost_job c;
        job_cost(j, camp, &p, &c);
        int to_run = st < 0 || st == GP_JOB_QUEUED || st == GP_JOB_RUNNING;
        if (to_run) {
            n_run++;
            sum += c.seconds;
            longest = c.seconds > longest ? c.seconds : longest;
            used[c.method >= 0 ? c.method : 0] = 1;
        }
        if (json) {
            cJSON *o = cJSON_CreateObject();
            cJSON_AddNumberToObject(o, "index", (double)(i + 1));
            cJSON_AddNumberToObject(o, "seed", j->seed);
            cJSON_AddStringToObject(o, "key", j->key);
            cJSON_AddStringToObject(o, "status", status_name(st));
            cJSON_AddItemToObject(o, "axes", axes_json(&camp->points[j->point]));
            cJSON_AddNumberToObject(o, "estimated_seconds", c.seconds);
            cJSON_AddNumberToObject(o, "estimated_steps", round(c.steps));
            cJSON_AddItemToArray(arr, o);
        } else {
            char est[32];
            printf("%-6zu %-5d %-10s %-10s", i + 1, j->seed, status_name(st),
                   to_run ? duration(est, sizeof est, c.seconds) : "-");
            print_axes(&camp->points[j->point]);
            printf("\n");
        }
    }
    if (json) {
        char *text = cJSON_PrintUnformatted(arr);
        printf("%s\n", text ? text : "[]");
        free(text);
        cJSON_Delete(arr);
        plan_db_free(&p);
        return text ? GP_EXIT_OK : GP_EXIT_FAIL;
    }
    printf("in the database: %lld new, %lld queued, %lld running, %lld done, %lld failed, %lld cancelled\n",
           count[GP_JOB_NSTATES], count[GP_JOB_QUEUED], count[GP_JOB_RUNNING], count[GP_JOB_DONE],
           count[GP_JOB_FAILED], count[GP_JOB_CANCELLED]);
    int per = camp->threads > 0 ? camp->threads : 1;
    int slots = workers / per > 0 ? workers / per : 1;
    double wall = sum / slots > longest ? sum / slots : longest;
    char wall_text[32];
    printf("estimate: %zu jobs to run (new, queued or running): %.3g core-hours, wall time %s on %d "
           "worker%s (%d job%s at a time of %d thread%s)\n",
           n_run, sum * per / 3600.0, duration(wall_text, sizeof wall_text, wall), workers, workers == 1 ? "" : "s", slots,
           slots == 1 ? "" : "s", per, per == 1 ? "" : "s");
    if (n_run)
        print_model_source(&p, used);
    if (p.stored_spec && gp_spec_same_jobs(p.stored_spec, camp->spec) == 0) {
        char *d = gp_spec_diff(p.stored_spec, camp->spec);
        printf("note: campaign \"%s\" exists with other content; submit refuses it without --extend:\n%s",
               camp->name, d ? d : "");
        free(d);
    }
    plan_db_free(&p);
    return GP_EXIT_OK;
}

int gp_cmd_submit(int argc, char **argv)
{
    const char *db = NULL;
    int dry = 0, extend = 0, json = 0, first, workers = 0, workers_given = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_FLAG("extend", &extend, "add the new jobs of a campaign whose content changed (only adds)"),
        GP_CLI_OPT_FLAG("dry-run", &dry,
                        "write nothing: list the expanded jobs (axis values, seed, and new, queued, "
                        "running, done, failed or cancelled in the database, and each one's "
                        "estimated wall time) and estimate the core-hours and wall time of those to "
                        "run, saying where the model's steps and speed came from: built in, or "
                        "fitted to the database's done jobs (docs/guide.md)"),
        GP_CLI_OPT_FLAG("json", &json, "with --dry-run: the jobs as a JSON array of objects"),
        {.name = "jobs", .short_name = 'j', .type = GP_CLI_INT, .value = &workers, .lo = 1, .hi = 4096,
         .given = &workers_given, .arg = "N",
         .help = "with --dry-run: workers of the wall-time estimate (default: all cores)"},
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "submit", .usage = usage, .options = opts, .epilogue = epilogue};
    int rc = gp_cli_parse(&c, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (first != argc - 1)
        return gp_cli_usage("submit", "give exactly one campaign file");
    if (!dry && (json || workers_given))
        return gp_cli_usage("submit", "%s goes with --dry-run", json ? "--json" : "-j");
    const char *path = argv[first];

    gp_campaign camp;
    char err[1024];
    int loaded = gp_campaign_load(path, &camp, err, sizeof err);
    if (loaded != 0) {
        gp_util_line(stderr, "%s", err);
        return loaded == GP_CAMPAIGN_NOMEM ? GP_EXIT_FAIL : GP_EXIT_USAGE; /* memory is no bad input */
    }
    if (dry) {
        if (!workers_given) {
            long n = sysconf(_SC_NPROCESSORS_ONLN);
            workers = n > 0 ? (int)n : 1;
        }
        rc = dry_run(db, &camp, json, workers);
        gp_campaign_free(&camp);
        return rc;
    }
    gp_store *s;
    rc = gp_cli_open("submit", gp_cli_db_path(db), GP_STORE_CREATE, &s);
    if (rc != 0) {
        gp_campaign_free(&camp);
        return rc;
    }
    long long id;
    size_t n_new, n_total;
    char *stored = NULL;
    int src = gp_store_submit_checked(s, &camp, path, extend, &stored, &id, &n_new, &n_total);
    if (src == GP_STORE_CHANGED) {
        char *d = stored ? gp_spec_diff(stored, camp.spec) : NULL;
        gp_util_line(stderr, "%s: campaign \"%s\" exists with other content; nothing was written "
                     "(give --extend to add its new jobs). What changed:", path, camp.name);
        fputs(d ? d : "  (the difference could not be shown)\n", stderr);
        free(d);
        rc = GP_EXIT_USAGE;
    } else if (src == GP_STORE_DROPS) {
        char *d = stored ? gp_spec_diff(stored, camp.spec) : NULL;
        gp_util_line(stderr, "%s: %s; nothing was written (a campaign of other jobs takes another name). "
                     "What changed:", path, gp_store_errmsg(s));
        fputs(d ? d : "  (the difference could not be shown)\n", stderr);
        free(d);
        rc = GP_EXIT_USAGE;
    } else if (src == GP_STORE_TOO_LARGE) { /* the campaign's fault, as the limits of one file */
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
    free(stored);
    gp_store_close(s);
    gp_campaign_free(&camp);
    return rc;
}
