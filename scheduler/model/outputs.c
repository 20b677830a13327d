/* outputs.c: a campaign's `output` and the layout of its files (outputs.h). */
#include "outputs.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

const char *const gp_output_names[GP_N_OUTPUTS] = {"final_data", "time_series", "trajectory"};
static const char *const extensions[GP_N_OUTPUTS] = {"data", "series.txt", "lammpstrj"};
static const char *const interval_keys[GP_N_OUTPUTS] = {NULL, "time_series_interval",
                                                        "trajectory_interval"};

int gp_outputs_read(const cJSON *output, gp_outputs *o, char *key, size_t keylen, char *err,
                    size_t errlen)
{
    memset(o, 0, sizeof *o);
    snprintf(key, keylen, "%s", "");
    if (!output)
        return 0;
    if (!cJSON_IsObject(output)) {
        snprintf(err, errlen, "expected an object (final_data, time_series, trajectory)");
        return -1;
    }
    for (const cJSON *c = output->child; c; c = c->next) {
        snprintf(key, keylen, "%s", c->string);
        int k = -1;
        for (int i = 0; i < GP_N_OUTPUTS; i++)
            if (strcmp(c->string, gp_output_names[i]) == 0)
                k = i;
        if (k < 0) {
            snprintf(err, errlen, "unknown key \"%s\" (expected final_data, time_series or "
                     "trajectory)", c->string);
            return -1;
        }
        for (const cJSON *d = output->child; d != c; d = d->next)
            if (strcmp(d->string, c->string) == 0) {
                snprintf(err, errlen, "duplicate key \"%s\"", c->string);
                return -1;
            }
        if (cJSON_IsBool(c)) {
            o->want[k] = cJSON_IsTrue(c);
        } else if (k != GP_OUTPUT_FINAL_DATA && cJSON_IsNumber(c)) {
            double d = c->valuedouble;
            if (!isfinite(d) || !(d > 0)) {
                snprintf(err, errlen, "an interval in tau must be > 0 (got %.17g)", d);
                return -1;
            }
            o->want[k] = 1;
            o->interval[k] = d;
        } else {
            snprintf(err, errlen, k == GP_OUTPUT_FINAL_DATA ? "expected a boolean"
                                                            : "expected a boolean or an interval in tau");
            return -1;
        }
    }
    snprintf(key, keylen, "%s", "");
    return 0;
}

void gp_outputs_from_spec(const char *spec, gp_outputs *o)
{
    memset(o, 0, sizeof *o);
    cJSON *root = spec ? cJSON_Parse(spec) : NULL;
    char key[64], err[256];
    if (root && gp_outputs_read(cJSON_GetObjectItemCaseSensitive(root, "output"), o, key, sizeof key,
                                err, sizeof err) != 0)
        memset(o, 0, sizeof *o);
    cJSON_Delete(root);
}

int gp_outputs_any(const gp_outputs *o)
{
    for (int k = 0; k < GP_N_OUTPUTS; k++)
        if (o->want[k])
            return 1;
    return 0;
}

int gp_outputs_dir(const char *db, const char *opt, char *out, size_t len)
{
    const char *env = getenv("GRANPACK_OUTPUTS");
    int n = opt ? snprintf(out, len, "%s", opt)
            : env && *env ? snprintf(out, len, "%s", env)
                          : snprintf(out, len, "%s.outputs", db);
    if (n < 0 || (size_t)n >= len) {
        errno = ENAMETOOLONG;
        return -1;
    }
    return 0;
}

int gp_outputs_point(const char *job_json, char point[GP_OUTPUTS_POINT_CHARS + 1])
{
    char key[65];
    if (gp_util_json_key_without(job_json, "seed", key) != 0)
        return -1;
    memcpy(point, key, GP_OUTPUTS_POINT_CHARS);
    point[GP_OUTPUTS_POINT_CHARS] = '\0';
    return 0;
}

int gp_outputs_seed(const char *job_json)
{
    cJSON *job = cJSON_Parse(job_json);
    const cJSON *s = cJSON_GetObjectItemCaseSensitive(job, "seed");
    int seed = cJSON_IsNumber(s) ? s->valueint : -1;
    cJSON_Delete(job);
    return seed;
}

int gp_outputs_path(const char *dir, const char *campaign, const char *point, int seed,
                    gp_output_kind k, char *out, size_t len)
{
    int n = snprintf(out, len, "%s/%s/%s/seed-%d.%s", dir, campaign, point, seed, extensions[k]);
    if (n < 0 || (size_t)n >= len) {
        errno = ENAMETOOLONG;
        return -1;
    }
    return 0;
}

static int make_dir(const char *path)
{
    return mkdir(path, 0755) == 0 || errno == EEXIST ? 0 : -1;
}

/* DIR/CAMPAIGN/POINT/point.json (path[0..used) is the folder) from the
 * job without its seed, unless it is there already: every seed of the
 * point would write the same text. */
static int write_point_file(char *path, size_t len, size_t used, const cJSON *job, char *err, size_t errlen)
{
    int n = snprintf(path + used, len - used, "/%s", GP_OUTPUTS_POINT_FILE);
    if (n < 0 || (size_t)n >= len - used) {
        snprintf(err, errlen, "output path too long");
        return -1;
    }
    if (access(path, F_OK) == 0)
        return 0;
    cJSON *point = cJSON_Duplicate(job, 1);
    cJSON_DeleteItemFromObjectCaseSensitive(point, "seed");
    char *body = point ? cJSON_Print(point) : NULL;
    cJSON_Delete(point);
    size_t tl = body ? strlen(body) : 0;
    char *text = body ? realloc(body, tl + 2) : NULL;
    if (!text)
        free(body);
    else
        memcpy(text + tl++, "\n", 2);
    int rc = text ? gp_util_write_atomic(path, text, tl) : -1;
    if (rc != 0)
        snprintf(err, errlen, "cannot write %s: %s", path, text ? strerror(errno) : "out of memory");
    free(text);
    return rc;
}

char *gp_outputs_job_file(const char *job_json, const gp_outputs *o, const char *dir,
                          const char *campaign, char *err, size_t errlen)
{
    char point[GP_OUTPUTS_POINT_CHARS + 1], path[4096];
    int seed = gp_outputs_seed(job_json);
    if (seed < 0 || gp_outputs_point(job_json, point) != 0) {
        snprintf(err, errlen, "the job's JSON does not parse");
        return NULL;
    }
    /* DIR, DIR/CAMPAIGN, DIR/CAMPAIGN/POINT */
    const char *parts[3] = {dir, campaign, point};
    size_t used = 0;
    path[0] = '\0';
    for (int i = 0; i < 3; i++) {
        int n = snprintf(path + used, sizeof path - used, "%s%s", i ? "/" : "", parts[i]);
        if (n < 0 || (size_t)n >= sizeof path - used) {
            snprintf(err, errlen, "output path too long under %s", dir);
            return NULL;
        }
        used += (size_t)n;
        if (make_dir(path) != 0) {
            snprintf(err, errlen, "cannot create %s: %s", path, strerror(errno));
            return NULL;
        }
    }
    cJSON *job = cJSON_Parse(job_json);
    if (!job) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    cJSON_DeleteItemFromObjectCaseSensitive(job, "output");
    if (write_point_file(path, sizeof path, used, job, err, errlen) != 0) {
        cJSON_Delete(job);
        return NULL;
    }
    cJSON *out = cJSON_AddObjectToObject(job, "output");
    for (int k = 0; out && k < GP_N_OUTPUTS; k++) {
        if (!o->want[k])
            continue;
        if (gp_outputs_path(dir, campaign, point, seed, (gp_output_kind)k, path, sizeof path) != 0) {
            snprintf(err, errlen, "output path too long under %s", dir);
            cJSON_Delete(job);
            return NULL;
        }
        cJSON_AddStringToObject(out, gp_output_names[k], path);
        if (interval_keys[k] && o->interval[k] > 0)
            cJSON_AddNumberToObject(out, interval_keys[k], o->interval[k]);
    }
    char *text = out ? gp_util_json_canonical(job) : NULL;
    cJSON_Delete(job);
    if (!text)
        snprintf(err, errlen, "out of memory");
    return text;
}

int gp_outputs_missing(const char *job_file)
{
    cJSON *job = cJSON_Parse(job_file);
    const cJSON *out = cJSON_GetObjectItemCaseSensitive(job, "output");
    int missing = 0;
    for (int k = GP_OUTPUT_TIME_SERIES; k <= GP_OUTPUT_TRAJECTORY; k++) {
        const cJSON *p = cJSON_GetObjectItemCaseSensitive(out, gp_output_names[k]);
        if (cJSON_IsString(p) && access(p->valuestring, F_OK) != 0)
            missing = 1;
    }
    cJSON_Delete(job);
    return missing;
}
