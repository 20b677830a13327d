/* run/slurm_rest.c: the Slurm client of slurmrestd (see slurm.h), REST API
 * v0.0.38 as Slurm 22.05 serves it, over libcurl:
 *
 *   POST   /slurm/v0.0.38/job/submit   {"script": "...", "job": {...}} -> {"job_id": N}
 *   GET    /slurm/v0.0.38/jobs         {"jobs": [{"array_job_id", "array_task_id",
 *                                       "array_task_string", "job_state", "name", ...}]}
 *   DELETE /slurm/v0.0.38/job/A_I
 *   GET    /slurm/v0.0.38/partitions   {"partitions": [{"name", "flags": ["default"...],
 *                                       "max_time_limit": minutes, -1 for none}]}
 *
 * authenticated by the headers X-SLURM-USER-NAME (the calling user) and
 * X-SLURM-USER-TOKEN (a JWT).  Every answer carries "errors": a non-empty
 * list is a failure, whatever the HTTP status.  A pending array comes back
 * as one record whose array_task_string ("3-11%2") lists its pending tasks;
 * gp_slurm_list expands it, as squeue --array does. */
#include "slurm_client.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <curl/curl.h>
#include <limits.h>
#include <math.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define GP_REST_API "/slurm/v0.0.38"
/* A round's budget below this is spent: libcurl's timer has a resolution
 * of milliseconds, so a request it stopped at the budget may leave a few. */
#define GP_REST_SPENT_SECONDS 0.01
#define GP_REST_REPLY_MAX (1L << 30) /* bytes of an answer (all of a user's jobs, ~4 kB each) */
#define GP_REST_LISTED_MAX (16L * GP_SLURM_MAX_TASKS) /* array tasks one listing may expand to */

extern char **environ;

typedef struct {
    gp_slurm base;
    char user[256];
    char *token;
} rest;

typedef struct {
    char *data;
    size_t len;
} reply;

static size_t on_data(char *p, size_t size, size_t n, void *arg)
{
    reply *r = arg;
    size_t add = size * n;
    if (add > GP_REST_REPLY_MAX - r->len)
        return 0; /* curl fails the transfer: an answer that never ends is no answer */
    char *bigger = realloc(r->data, r->len + add + 1);
    if (!bigger)
        return 0;
    memcpy(bigger + r->len, p, add);
    r->data = bigger;
    r->len += add;
    r->data[r->len] = '\0';
    return add;
}

/* The first entry of a reply's "errors" as one line into err; 0 when none. */
static int reply_error(const cJSON *doc, char *err, size_t errlen)
{
    const cJSON *errors = cJSON_GetObjectItemCaseSensitive(doc, "errors");
    const cJSON *first = cJSON_IsArray(errors) ? cJSON_GetArrayItem(errors, 0) : NULL;
    if (!first)
        return 0;
    const cJSON *d = cJSON_GetObjectItemCaseSensitive(first, "description");
    const cJSON *e = cJSON_GetObjectItemCaseSensitive(first, "error");
    snprintf(err, errlen, "slurmrestd: %s%s%s", cJSON_IsString(e) ? e->valuestring : "error",
             cJSON_IsString(d) && d->valuestring[0] ? ": " : "",
             cJSON_IsString(d) ? d->valuestring : "");
    return 1;
}

/* One request, in what is left of the round (gp_slurm_round: its total
 * time, not a limit per byte); returns the parsed JSON answer (cJSON_Delete
 * it), or NULL with err set (not sent: the round is spent; transport error,
 * timeout, HTTP error, "errors" in the answer). */
static cJSON *request(rest *c, const char *method, const char *path, const char *body, char *err,
                      size_t errlen)
{
    /* The URL may hold a password: scheme://host, then granpack's own path. */
    char host[GP_SLURM_VIA_LEN], shown[GP_SLURM_VIA_LEN + 128];
    gp_util_redact_url(c->base.via, host, sizeof host);
    snprintf(shown, sizeof shown, "%s %s %s", host, method, path);
    if (c->base.budget < GP_REST_SPENT_SECONDS) {
        snprintf(err, errlen, "slurmrestd %s: not sent: this round of requests has taken its %g s "
                 "(GRANPACK_SLURM_REST_SECONDS); sent again in the next", shown, c->base.round_seconds);
        return NULL;
    }
    CURL *h = curl_easy_init();
    if (!h) {
        snprintf(err, errlen, "slurmrestd: cannot start libcurl");
        return NULL;
    }
    char url[GP_SLURM_VIA_LEN + 128], user[300], token[GP_SLURM_TOKEN_MAX + 32];
    snprintf(url, sizeof url, "%s%s", c->base.via, path);
    snprintf(user, sizeof user, "X-SLURM-USER-NAME: %s", c->user);
    snprintf(token, sizeof token, "X-SLURM-USER-TOKEN: %s", c->token);
    struct curl_slist *hd = NULL;
    hd = curl_slist_append(hd, user);
    hd = curl_slist_append(hd, token);
    hd = curl_slist_append(hd, "Accept: application/json");
    if (body)
        hd = curl_slist_append(hd, "Content-Type: application/json");
    reply r = {0};
    char curl_err[CURL_ERROR_SIZE] = "";
    curl_easy_setopt(h, CURLOPT_URL, url);
    curl_easy_setopt(h, CURLOPT_CUSTOMREQUEST, method);
    curl_easy_setopt(h, CURLOPT_HTTPHEADER, hd);
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, on_data);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, &r);
    curl_easy_setopt(h, CURLOPT_ERRORBUFFER, curl_err);
    curl_easy_setopt(h, CURLOPT_TIMEOUT_MS, (long)ceil(c->base.budget * 1000.0));
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);
    if (body)
        curl_easy_setopt(h, CURLOPT_POSTFIELDS, body);
    double t0 = gp_util_monotonic();
    CURLcode rc = curl_easy_perform(h);
    c->base.budget -= gp_util_monotonic() - t0;
    long status = 0;
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &status);
    curl_slist_free_all(hd);
    curl_easy_cleanup(h);
    cJSON *doc = NULL;
    if (rc != CURLE_OK) {
        snprintf(err, errlen, "slurmrestd %s: %s", shown, curl_err[0] ? curl_err : curl_easy_strerror(rc));
    } else if (!(doc = r.data ? cJSON_Parse(r.data) : NULL)) {
        snprintf(err, errlen, "slurmrestd %s: HTTP %ld, %s", shown, status,
                 r.len ? "answer is not JSON" : "empty answer");
    } else if (reply_error(doc, err, errlen)) {
        cJSON_Delete(doc);
        doc = NULL;
    } else if (status != 200) {
        snprintf(err, errlen, "slurmrestd %s: HTTP %ld", shown, status);
        cJSON_Delete(doc);
        doc = NULL;
    }
    free(r.data);
    return doc;
}

/* The job's environment: ours, as sbatch's default --export=ALL gives it,
 * less the token, which the task has no use for. */
static cJSON *environment(void)
{
    cJSON *env = cJSON_CreateObject();
    for (char **e = environ; env && e && *e; e++) {
        const char *eq = strchr(*e, '=');
        if (!eq || eq == *e)
            continue;
        char name[256];
        snprintf(name, sizeof name, "%.*s", (int)(eq - *e), *e);
        if (strcmp(name, "SLURM_JWT") != 0 && !cJSON_GetObjectItemCaseSensitive(env, name))
            cJSON_AddStringToObject(env, name, eq + 1);
    }
    return env;
}

static long long num(const cJSON *o, const char *key, long long dflt);

static int rest_submit(gp_slurm *g, const gp_slurm_array *a, long long *id, char *err,
                       size_t errlen)
{
    rest *c = (rest *)g;
    char array[64];
    /* slurmrestd reads no #SBATCH lines: options it would drop unnoticed are refused */
    if (strstr(a->script, "\n#SBATCH ")) {
        snprintf(err, errlen, "slurmrestd takes no sbatch options (a campaign's \"slurm\" block): submit "
                 "these jobs with sbatch (granpack run --backend slurm without --slurm-rest)");
        return -1;
    }
    if (a->throttle > 0)
        snprintf(array, sizeof array, "0-%d%%%d", a->n_tasks - 1, a->throttle);
    else
        snprintf(array, sizeof array, "0-%d", a->n_tasks - 1);
    cJSON *doc = cJSON_CreateObject(), *job = cJSON_AddObjectToObject(doc, "job");
    cJSON_AddStringToObject(doc, "script", a->script);
    cJSON_AddStringToObject(job, "name", a->name);
    cJSON_AddStringToObject(job, "array", array);
    cJSON_AddStringToObject(job, "current_working_directory", a->work_dir);
    cJSON_AddStringToObject(job, "standard_output", a->output);
    cJSON_AddBoolToObject(job, "requeue", 1);
    if (a->time_minutes > 0)
        cJSON_AddNumberToObject(job, "time_limit", a->time_minutes);
    if (a->partition)
        cJSON_AddStringToObject(job, "partition", a->partition);
    if (a->cpus_per_task > 0)
        cJSON_AddNumberToObject(job, "cpus_per_task", a->cpus_per_task);
    cJSON_AddItemToObject(job, "environment", environment());
    char *body = cJSON_PrintUnformatted(doc);
    cJSON_Delete(doc);
    if (!body) {
        snprintf(err, errlen, "slurmrestd: out of memory");
        return -1;
    }
    cJSON *ans = request(c, "POST", GP_REST_API "/job/submit", body, err, errlen);
    free(body);
    if (!ans)
        return -1;
    long long job_id = num(ans, "job_id", 0);
    int ok = job_id > 0;
    if (ok)
        *id = job_id;
    else
        snprintf(err, errlen, "slurmrestd: the submission's answer has no job_id");
    cJSON_Delete(ans);
    return ok ? 0 : -1;
}

/* A whole number of the answer, dflt when absent or out of range (a double
 * past long long's range must not be converted). */
static long long num(const cJSON *o, const char *key, long long dflt)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v) || !(v->valuedouble >= -9007199254740992.0 && v->valuedouble <= 9007199254740992.0))
        return dflt;
    return (long long)v->valuedouble;
}

static const char *str(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(v) ? v->valuestring : "";
}

/* Adds the pending tasks of an array_task_string ("0-3,7,9-11%2").  Only
 * indices a granpack array can have are kept (an array has at most
 * GP_SLURM_MAX_TASKS tasks): "0-2000000000" would otherwise be 2e9 entries.
 * Returns 0, -1 when out of memory, -2 past GP_REST_LISTED_MAX entries. */
static int expand_pending(const char *spec, gp_slurm_task_state *t, gp_slurm_task_state **v,
                          size_t *n, size_t *cap)
{
    const char *p = spec;
    while (*p && *p != '%') {
        char *end;
        long lo = strtol(p, &end, 10), hi = lo;
        if (end == p)
            return 0;
        if (*end == '-')
            hi = strtol(end + 1, &end, 10);
        if (lo < 0)
            lo = 0;
        if (hi >= GP_SLURM_MAX_TASKS)
            hi = GP_SLURM_MAX_TASKS - 1;
        for (long i = lo; i <= hi; i++) {
            if (*n >= GP_REST_LISTED_MAX)
                return -2;
            t->array_index = (int)i;
            if (gp_slurm_push_task(v, n, cap, t) != 0)
                return -1;
        }
        p = *end == ',' ? end + 1 : end;
    }
    return 0;
}

static int rest_list(gp_slurm *g, gp_slurm_task_state **out, size_t *n, char *err, size_t errlen)
{
    rest *c = (rest *)g;
    *out = NULL;
    *n = 0;
    cJSON *ans = request(c, "GET", GP_REST_API "/jobs", NULL, err, errlen);
    if (!ans)
        return -1;
    const cJSON *jobs = cJSON_GetObjectItemCaseSensitive(ans, "jobs"), *j;
    size_t cap = 0;
    int rc = 0;
    cJSON_ArrayForEach(j, jobs) {
        gp_slurm_task_state t = {.array_job_id = num(j, "array_job_id", 0),
                                 .job_id = num(j, "job_id", 0)};
        if (t.array_job_id <= 0 || strcmp(str(j, "user_name"), c->user) != 0)
            continue;
        snprintf(t.state, sizeof t.state, "%s", str(j, "job_state"));
        snprintf(t.name, sizeof t.name, "%s", str(j, "name"));
        long long index = num(j, "array_task_id", -1);
        if (index > INT_MAX)
            continue; /* not a task of ours */
        if (index >= 0) {
            t.array_index = (int)index;
            rc = gp_slurm_push_task(out, n, &cap, &t);
        } else {
            rc = expand_pending(str(j, "array_task_string"), &t, out, n, &cap);
        }
        if (rc != 0)
            break;
    }
    cJSON_Delete(ans);
    if (rc != 0) {
        if (rc == -2)
            snprintf(err, errlen, "slurmrestd: more than %ld array tasks listed", (long)GP_REST_LISTED_MAX);
        else
            snprintf(err, errlen, "slurmrestd: out of memory");
        free(*out);
        *out = NULL;
        *n = 0;
    }
    return rc;
}

static int rest_cancel(gp_slurm *g, const char *const *tasks, size_t n, char *err, size_t errlen)
{
    rest *c = (rest *)g;
    int rc = 0;
    for (size_t i = 0; i < n; i++) {
        char path[128], e[512];
        snprintf(path, sizeof path, GP_REST_API "/job/%s", tasks[i]);
        cJSON *ans = request(c, "DELETE", path, NULL, e, sizeof e);
        if (!ans && c->base.budget < GP_REST_SPENT_SECONDS && i + 1 < n) { /* nor would the others be */
            snprintf(err, errlen, "%s; %zu more not sent (the round is spent)", e, n - i - 1);
            return -1;
        }
        /* A task that already ended is not an error (as scancel --quiet). */
        if (!ans && !strstr(e, "already") && !strstr(e, "Invalid job id")) {
            snprintf(err, errlen, "%s", e);
            rc = -1;
        }
        cJSON_Delete(ans);
    }
    return rc;
}

static int rest_max_time(gp_slurm *g, const char *partition, double *seconds, char *err,
                         size_t errlen)
{
    cJSON *ans = request((rest *)g, "GET", GP_REST_API "/partitions", NULL, err, errlen);
    if (!ans)
        return -1;
    const cJSON *p;
    int found = 0;
    cJSON_ArrayForEach(p, cJSON_GetObjectItemCaseSensitive(ans, "partitions")) {
        int dflt = 0;
        const cJSON *f;
        cJSON_ArrayForEach(f, cJSON_GetObjectItemCaseSensitive(p, "flags"))
            dflt |= cJSON_IsString(f) && strcmp(f->valuestring, "default") == 0;
        if (partition ? strcmp(str(p, "name"), partition) != 0 : !dflt)
            continue;
        long long minutes = num(p, "max_time_limit", -1);
        *seconds = minutes > 0 && minutes < 0xffffffffLL ? 60.0 * (double)minutes : 0; /* -1, INFINITE: none */
        found = 1;
        break;
    }
    cJSON_Delete(ans);
    if (!found)
        snprintf(err, errlen, "slurmrestd: no partition %s", partition ? partition : "is the default");
    return found ? 0 : -1;
}

static void rest_destroy(gp_slurm *g)
{
    rest *c = (rest *)g;
    free(c->token);
    free(c);
}

static const gp_slurm_ops rest_ops = {
    .submit = rest_submit,
    .list = rest_list,
    .cancel = rest_cancel,
    .max_time = rest_max_time,
    .destroy = rest_destroy,
};

gp_slurm *gp_slurm_rest_new(const char *url, const char *token, char *err, size_t errlen)
{
    static int curl_ready;
    if (!curl_ready && curl_global_init(CURL_GLOBAL_DEFAULT) != 0) {
        snprintf(err, errlen, "slurmrestd: cannot initialise libcurl");
        return NULL;
    }
    curl_ready = 1;
    if (strlen(token) > GP_SLURM_TOKEN_MAX || strlen(url) >= GP_SLURM_VIA_LEN) {
        snprintf(err, errlen, "slurmrestd: %s", strlen(url) >= GP_SLURM_VIA_LEN
                 ? "URL too long" : "the token in SLURM_JWT is too long");
        return NULL;
    }
    struct passwd *pw = getpwuid(geteuid());
    rest *c = calloc(1, sizeof *c);
    if (!c || !pw || !(c->token = strdup(token))) {
        snprintf(err, errlen, "slurmrestd: %s", pw ? "out of memory" : "who am I? (getpwuid)");
        free(c);
        return NULL;
    }
    c->base.ops = &rest_ops;
    const char *round = getenv("GRANPACK_SLURM_REST_SECONDS");
    char *end;
    double seconds = round ? strtod(round, &end) : 0;
    c->base.round_seconds = round && *round && !*end && seconds > 0 && seconds <= 86400 ? seconds
                                                                                      : GP_SLURM_ROUND_SECONDS;
    gp_slurm_round(&c->base);
    size_t len = strlen(url);
    while (len > 0 && url[len - 1] == '/')
        len--;
    snprintf(c->base.via, sizeof c->base.via, "%.*s", (int)len, url);
    snprintf(c->user, sizeof c->user, "%s", pw->pw_name);
    return &c->base;
}
