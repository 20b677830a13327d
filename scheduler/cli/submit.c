/* cli/submit.c: granpack submit: validates a campaign completely, then
 * inserts its new jobs in one transaction.  Nothing touches the database
 * before the campaign is known to be valid, so a bad campaign leaves it (or
 * its absence) exactly as it was; nor does a campaign whose name is known
 * with other content, unless --extend.  --dry-run plans: the jobs, what the
 * database knows of each, and an estimate of their cost. */
#include "campaign.h"
#include "cli/cli.h"
#include "queue/store.h"
#include "spec_diff.h"
#include "util.h"

#include <cjson/cJSON.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char help[] =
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
    "requeues and changes no job, and updates them for the jobs started from then on.\n\n"
    "  --db FILE   database (default $GRANPACK_DB, else granpack.db)\n"
    "  --extend    add the new jobs of a campaign whose content changed (only adds)\n"
    "  --dry-run   write nothing: list the expanded jobs (axis values, seed, and new,\n"
    "              queued, running, done, failed or cancelled in the database) and\n"
    "              estimate the core-hours and wall time of those to run (docs/guide.md)\n"
    "  --json      with --dry-run: the jobs as a JSON array of objects\n"
    "  -j N        with --dry-run: workers of the wall-time estimate (default: all cores)\n\n"
    "A bad campaign prints one line, FILE: JSON.PATH: problem, and exits 2.\n";

/* ---- The cost model (docs/guide.md, "Planning: submit --dry-run") --------
 * A job's wall time is n_particles x steps / rate.  rate: particle-steps per
 * second of the done jobs of the database, summed over them; without any,
 * DEFAULT_RATE particle-steps per second (a fixed, cautious guess: the demo's
 * 200-sphere jobs run at about 1e7 on one core, docs/guide.md).  steps: the mean steps of the done jobs of the job's method;
 * without any, a guess per method (below). */
#define DEFAULT_RATE 3.0e5
static const char *const method_name[] = {"I", "II", "III", "IV", "V"};
static const double default_steps[] = {2e5, 3e5, 1e6, 1e6, 1e6};
#define N_METHODS 5

typedef struct {
    double steps[N_METHODS];
    long long n[N_METHODS];
} method_steps;

static int method_index(const char *m)
{
    for (int i = 0; m && i < N_METHODS; i++)
        if (strcmp(m, method_name[i]) == 0)
            return i;
    return -1;
}

static int got_method(const char *method, long long n, double mean, void *arg)
{
    method_steps *ms = arg;
    int i = method_index(method);
    if (i >= 0 && mean > 0) {
        ms->steps[i] = mean;
        ms->n[i] = n;
    }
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
    method_steps ms;
    gp_cost_sample sample;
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
    for (int i = 0; i < N_METHODS; i++)
        p->ms.steps[i] = default_steps[i];
    struct stat sb;
    if (stat(path, &sb) != 0)
        return 0; /* no database: every job is new */
    gp_store *s;
    int rc = gp_cli_open("submit", path, GP_STORE_READONLY, &s);
    if (rc != 0)
        return rc;
    long long id;
    rc = gp_store_cost_sample(s, &p->sample) != 0 || gp_store_each_method_steps(s, got_method, &p->ms) != 0;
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

/* The job's estimated wall seconds and its method's index (-1: unknown). */
static double job_seconds(const gp_campaign_job *j, const plan_db *p, double rate, int *method)
{
    cJSON *job = cJSON_Parse(j->job_json);
    double n = cJSON_GetNumberValue(cJSON_GetObjectItem(job, "n_particles"));
    *method = method_index(cJSON_GetStringValue(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "protocol"),
                                                                      "method")));
    cJSON_Delete(job);
    double steps = *method >= 0 ? p->ms.steps[*method] : default_steps[0];
    return isnan(n) ? 0 : n * steps / rate;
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

static int dry_run(const char *db, const gp_campaign *camp, int json, int workers)
{
    plan_db p;
    int rc = read_plan_db(gp_cli_db_path(db), camp, &p);
    if (rc != 0) {
        plan_db_free(&p);
        return rc;
    }
    int measured = p.sample.n_done > 0 && p.sample.wall_seconds > 0 && p.sample.particle_steps > 0;
    double rate = measured ? p.sample.particle_steps / p.sample.wall_seconds : DEFAULT_RATE;
    long long count[GP_JOB_NSTATES + 1] = {0}; /* [GP_JOB_NSTATES]: new */
    double sum = 0, longest = 0;
    size_t n_run = 0;
    int used[N_METHODS] = {0}, used_unknown = 0;
    cJSON *arr = json ? cJSON_CreateArray() : NULL;
    if (!json) {
        gp_util_line(stdout, "campaign \"%s\": %zu jobs (%zu points x %d seeds)%s", camp->name, camp->n_jobs,
                     camp->n_points, camp->seeds, p.exists ? "" : ", none in the database");
        printf("%-6s %-5s %-10s %s\n", "#", "seed", "status", "axes");
    }
    for (size_t i = 0; i < camp->n_jobs; i++) {
        const gp_campaign_job *j = &camp->jobs[i];
        int st = known_state(&p.known, j->key), m;
        count[st < 0 ? GP_JOB_NSTATES : st]++;
        double secs = job_seconds(j, &p, rate, &m);
        int to_run = st < 0 || st == GP_JOB_QUEUED || st == GP_JOB_RUNNING;
        if (to_run) {
            n_run++;
            sum += secs;
            longest = secs > longest ? secs : longest;
            if (m >= 0)
                used[m] = 1;
            else
                used_unknown = 1;
        }
        if (json) {
            cJSON *o = cJSON_CreateObject();
            cJSON_AddNumberToObject(o, "index", (double)(i + 1));
            cJSON_AddNumberToObject(o, "seed", j->seed);
            cJSON_AddStringToObject(o, "key", j->key);
            cJSON_AddStringToObject(o, "status", status_name(st));
            cJSON_AddItemToObject(o, "axes", axes_json(&camp->points[j->point]));
            cJSON_AddNumberToObject(o, "estimated_seconds", secs);
            cJSON_AddItemToArray(arr, o);
        } else {
            printf("%-6zu %-5d %-10s", i + 1, j->seed, status_name(st));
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
    char steps_from[1024];
    int k = 0;
    steps_from[0] = '\0';
    for (int m = 0; m < N_METHODS; m++)
        if (used[m])
            k += snprintf(steps_from + k, sizeof steps_from - (size_t)k, "%smethod %s %.0f (%s)", k ? ", " : "",
                          method_name[m], p.ms.steps[m],
                          p.ms.n[m] ? "mean of its done jobs" : "default guess");
    if (used_unknown)
        snprintf(steps_from + k, sizeof steps_from - (size_t)k, "%sother %.0f (default guess)", k ? ", " : "",
                 default_steps[0]);
    char wall_text[32];
    printf("estimate: %zu jobs to run (new, queued or running): %.3g core-hours, wall time %s on %d "
           "worker%s (%d job%s at a time of %d thread%s)\n",
           n_run, sum * per / 3600.0, duration(wall_text, sizeof wall_text, wall), workers, workers == 1 ? "" : "s", slots,
           slots == 1 ? "" : "s", per, per == 1 ? "" : "s");
    if (measured)
        printf("  (model: n_particles x steps / rate per job; steps per job: %s; rate %.3g particle-steps/s "
               "measured on %lld done jobs of this database)\n",
               n_run ? steps_from : "-", rate, p.sample.n_done);
    else
        printf("  (model: n_particles x steps / rate per job; steps per job: %s; rate %.3g particle-steps/s, "
               "the default: no done job in this database to measure it on)\n",
               n_run ? steps_from : "-", rate);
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
        {"dry-run", 0, GP_CLI_FLAG, &dry, 0, 0, NULL, NULL},
        {"extend", 0, GP_CLI_FLAG, &extend, 0, 0, NULL, NULL},
        {"json", 0, GP_CLI_FLAG, &json, 0, 0, NULL, NULL},
        {"jobs", 'j', GP_CLI_INT, &workers, 1, 4096, &workers_given, NULL},
        GP_CLI_OPT_END,
    };
    int rc = gp_cli_parse(&(gp_cli_command){"submit", help, opts, 0}, argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (first != argc - 1)
        return gp_cli_usage("submit", "give exactly one campaign file");
    if (!dry && (json || workers_given))
        return gp_cli_usage("submit", "%s goes with --dry-run", json ? "--json" : "-j");
    const char *path = argv[first];

    gp_campaign camp;
    char err[1024];
    if (gp_campaign_load(path, &camp, err, sizeof err) != 0) {
        gp_util_line(stderr, "%s", err);
        return GP_EXIT_USAGE;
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
