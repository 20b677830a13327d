/* result.c: parses the solver's result file (see result.h).  Only the fields
 * the tables need are read; the whole text is stored as it came.
 *
 * A result is data from another process, possibly damaged or hostile: its
 * size and its number of values are checked before cJSON allocates for it,
 * the states are walked once (cJSON_ArrayForEach; repeated indices are found
 * by sorting, not by comparing every pair), and no double is converted to an
 * integer type unless it is a whole number within that type's range. */
#include "result.h"
#include "gp_limits.h"
#include "job.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GP_RESULT_MAX_CONTACTS 9007199254740992.0 /* 2^53: every integer below is a double */

static int number(const cJSON *st, const char *key, size_t i, int nullable, double *out, char *err,
                  size_t errlen)
{
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(st, key);
    if (nullable && (!x || cJSON_IsNull(x))) {
        *out = NAN;
        return 0;
    }
    if (!cJSON_IsNumber(x) || !isfinite(x->valuedouble)) {
        snprintf(err, errlen, "result: $.states[%zu].%s: %s", i, key,
                 !x ? "missing" : cJSON_IsNumber(x) ? "must be a finite number" : "expected a number");
        return -1;
    }
    *out = x->valuedouble;
    return 0;
}

/* A whole number in [0, max] at st.key. */
static int whole(const cJSON *st, const char *key, size_t i, double max, double *out, char *err,
                 size_t errlen)
{
    if (number(st, key, i, 0, out, err, errlen) != 0)
        return -1;
    if (*out < 0 || *out > max || *out != floor(*out)) {
        snprintf(err, errlen, "result: $.states[%zu].%s: expected a whole number from 0 to %.17g, "
                 "got %.17g", i, key, max, *out);
        return -1;
    }
    return 0;
}

typedef struct {
    int idx;
    size_t at;
} index_at;

static int by_index(const void *a, const void *b)
{
    const index_at *x = a, *y = b;
    if (x->idx != y->idx)
        return x->idx < y->idx ? -1 : 1;
    return (x->at > y->at) - (x->at < y->at);
}

/* The first state (in file order) whose index an earlier one has: its
 * position, or n when none repeats.  O(n log n). */
static size_t first_repeat(const gp_state_row *st, size_t n, int *ok)
{
    index_at *v = malloc((n ? n : 1) * sizeof *v);
    *ok = v != NULL;
    if (!v)
        return n;
    for (size_t i = 0; i < n; i++)
        v[i] = (index_at){st[i].idx, i};
    qsort(v, n, sizeof *v, by_index);
    size_t first = n;
    for (size_t i = 1; i < n; i++)
        if (v[i].idx == v[i - 1].idx && v[i].at < first)
            first = v[i].at; /* the second of its run: the first repeat of that index */
    free(v);
    return first;
}

/* The states a job can produce: the solver's own count (gp_job_max_states,
 * which also bounds the size of the result it writes). */
typedef struct {
    const char *method;
    double most;
} job_bound;

static int read_job_bound(const char *job_json, job_bound *b, char *err, size_t errlen)
{
    gp_job job;
    char why[512];
    if (!job_json || gp_job_parse(job_json, "job", &job, why, sizeof why) != 0) {
        snprintf(err, errlen, "result: its job does not parse: %s", job_json ? why : "no job");
        return -1;
    }
    b->method = gp_method_name(job.protocol.method);
    b->most = gp_job_max_states(&job);
    gp_job_free(&job);
    return 0;
}

static int parse(const char *text, const job_bound *job, gp_result *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    size_t len = strlen(text);
    if (len > GP_LIMIT_RESULT_BYTES) {
        snprintf(err, errlen, "result: too large: %zu bytes, more than the limit of %ld bytes", len,
                 (long)GP_LIMIT_RESULT_BYTES);
        return -1;
    }
    size_t values = gp_util_json_values(text);
    if (values > GP_LIMIT_RESULT_VALUES) {
        snprintf(err, errlen, "result: too large: %zu values or more, more than the limit of %ld",
                 values, (long)GP_LIMIT_RESULT_VALUES);
        return -1;
    }
    cJSON *root = cJSON_Parse(text);
    if (!cJSON_IsObject(root)) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: $: not a JSON object");
        return -1;
    }
    char where[256];
    if (gp_util_json_find_nul(text, root, where, sizeof where)) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: %s: a string holds \\u0000 (a NUL character)", where);
        return -1;
    }
    const cJSON *status = cJSON_GetObjectItemCaseSensitive(root, "status");
    if (!cJSON_IsString(status) ||
        (strcmp(status->valuestring, "ok") != 0 && strcmp(status->valuestring, "error") != 0)) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: $.status: expected \"ok\" or \"error\"");
        return -1;
    }
    r->ok = strcmp(status->valuestring, "ok") == 0;
    const cJSON *e = cJSON_GetObjectItemCaseSensitive(root, "error");
    if (cJSON_IsString(e))
        snprintf(r->error, sizeof r->error, "%s", e->valuestring);
    /* Optional (older solvers wrote none), but one that is there is exact. */
    const cJSON *prov = cJSON_GetObjectItemCaseSensitive(root, "provenance");
    const cJSON *rev = cJSON_GetObjectItemCaseSensitive(prov, "revision");
    if (prov && (!cJSON_IsObject(prov) || !cJSON_IsString(rev) || !rev->valuestring[0] ||
                 strlen(rev->valuestring) >= sizeof r->revision || !gp_util_printable(rev->valuestring))) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: $.provenance.revision: expected a string of 1 to %zu printable characters",
                 sizeof r->revision - 1);
        return -1;
    }
    if (rev)
        snprintf(r->revision, sizeof r->revision, "%s", rev->valuestring);
    const cJSON *states = cJSON_GetObjectItemCaseSensitive(root, "states");
    if (!r->ok) {
        cJSON_Delete(root);
        return 0;
    }
    size_t n = cJSON_IsArray(states) ? (size_t)cJSON_GetArraySize(states) : 0;
    if (n == 0) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: $.states: %s", states ? "no states" : "missing");
        return -1;
    }
    r->states = calloc(n, sizeof *r->states);
    r->labels = calloc(n, sizeof *r->labels);
    if (!r->states || !r->labels) {
        cJSON_Delete(root);
        gp_result_free(r);
        snprintf(err, errlen, "result: out of memory");
        return -1;
    }
    size_t i = 0;
    const cJSON *st;
    cJSON_ArrayForEach(st, states) {
        gp_state_row *row = &r->states[i];
        const cJSON *label = cJSON_GetObjectItemCaseSensitive(st, "label");
        const cJSON *index = cJSON_GetObjectItemCaseSensitive(st, "index");
        const cJSON *contacts = cJSON_GetObjectItemCaseSensitive(st, "contacts");
        if (!cJSON_IsString(label) || !cJSON_IsNumber(index) || !cJSON_IsNumber(contacts)) {
            snprintf(err, errlen, "result: $.states[%zu]: needs a string label, a number index "
                     "and a number contacts", i);
            goto bad;
        }
        r->labels[i] = strdup(label->valuestring);
        r->n_states = i + 1;
        if (!r->labels[i]) {
            snprintf(err, errlen, "result: out of memory");
            goto bad;
        }
        row->label = r->labels[i];
        double idx, nc;
        if (whole(st, "index", i, INT_MAX, &idx, err, errlen) != 0 ||
            whole(st, "contacts", i, GP_RESULT_MAX_CONTACTS, &nc, err, errlen) != 0)
            goto bad;
        row->idx = (int)idx;
        row->contacts = (long long)nc;
        if (number(st, "pressure_applied", i, 1, &row->pressure_applied, err, errlen) != 0 ||
            number(st, "pressure_measured", i, 0, &row->pressure_measured, err, errlen) != 0 ||
            number(st, "phi", i, 0, &row->phi, err, errlen) != 0 ||
            number(st, "z", i, 0, &row->z, err, errlen) != 0 ||
            number(st, "z_all", i, 0, &row->z_all, err, errlen) != 0 ||
            number(st, "rattler_fraction", i, 0, &row->rattler_fraction, err, errlen) != 0 ||
            number(st, "f_slide", i, 0, &row->f_slide, err, errlen) != 0 ||
            number(st, "t_jam", i, 1, &row->t_jam, err, errlen) != 0)
            goto bad;
        i++;
    }
    int sorted;
    size_t rep = first_repeat(r->states, n, &sorted);
    if (!sorted) {
        snprintf(err, errlen, "result: out of memory");
        goto bad;
    }
    if (rep < n) {
        snprintf(err, errlen, "result: $.states[%zu].index: %d repeats", rep, r->states[rep].idx);
        goto bad;
    }
    double most = job ? job->most : INFINITY;
    if ((double)n > most) {
        snprintf(err, errlen, "result: $.states: %zu states, more than a method %s job of this "
                 "protocol can produce (%.17g)", n, job->method, most);
        goto bad;
    }
    cJSON_Delete(root);
    return 0;
bad:
    cJSON_Delete(root);
    gp_result_free(r);
    return -1;
}

int gp_result_parse(const char *text, gp_result *r, char *err, size_t errlen)
{
    return parse(text, NULL, r, err, errlen);
}

int gp_result_parse_for_job(const char *text, const char *job_json, gp_result *r, char *err,
                            size_t errlen)
{
    job_bound b;
    memset(r, 0, sizeof *r);
    if (read_job_bound(job_json, &b, err, errlen) != 0)
        return -1;
    return parse(text, &b, r, err, errlen);
}

void gp_result_free(gp_result *r)
{
    if (r->labels)
        for (size_t i = 0; i < r->n_states; i++)
            free(r->labels[i]);
    free(r->labels);
    free(r->states);
    memset(r, 0, sizeof *r);
}
