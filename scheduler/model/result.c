/* result.c: parses the solver's result file (see result.h).  Only the fields
 * the tables need are read; the whole text is stored as it came.
 *
 * A result is data from another process, possibly damaged or hostile: its
 * size and its number of values are checked before cJSON allocates for it,
 * the states are walked once (cJSON_ArrayForEach; repeated indices are found
 * by sorting, not by comparing every pair), and no double is converted to an
 * integer type unless it is a whole number within that type's range.
 *
 * A well-formed result is then checked before it is believed (issue 28:
 * a wrapper or a broken solver can write anything): every number in its
 * physical range, and, against the job sent, the protocol's states in its
 * order and the job echoed back as sent.  Such a result is refused with
 * the reason (1), and the caller keeps it for inspection, never
 * aggregated; a malformed one (-1) is not kept. */
#include "result.h"
#include "gp_limits.h"
#include "job.h"
#include "job_json.h"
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

/* What a result is checked against: the job sent (its method, its state
 * count, the solver's own gp_job_max_states, which also bounds the size of
 * the result it writes) and its canonical echo (gp_job_to_json, keys
 * sorted: defaults filled, `threads` left out). */
typedef struct {
    gp_job job;
    const char *method;
    double most;
    char *echo;
} job_bound;

/* The canonical echo of a parsed job: NULL when out of memory. */
static char *canonical_echo(const gp_job *job)
{
    cJSON *j = gp_job_to_json(job);
    char *text = j ? gp_util_json_canonical(j) : NULL;
    cJSON_Delete(j);
    return text;
}

static int read_job_bound(const char *job_json, job_bound *b, char *err, size_t errlen)
{
    char why[512];
    memset(b, 0, sizeof *b);
    if (!job_json || gp_job_parse(job_json, "job", &b->job, why, sizeof why) != 0) {
        snprintf(err, errlen, "result: its job does not parse: %s", job_json ? why : "no job");
        return -1;
    }
    b->method = gp_method_name(b->job.protocol.method);
    b->most = gp_job_max_states(&b->job);
    if (!(b->echo = canonical_echo(&b->job))) {
        gp_job_free(&b->job);
        snprintf(err, errlen, "result: out of memory");
        return -1;
    }
    return 0;
}

static void job_bound_free(job_bound *b)
{
    gp_job_free(&b->job);
    free(b->echo);
}

/* Physical ranges of a state's numbers (docs/physics.md): a volume fraction
 * of equal spheres is above 0 and, without gross overlaps, below the
 * densest packing's pi / sqrt(18) = 0.7405: 0.75 leaves the small overlaps
 * of a soft packing room.  Contacts per sphere are >= 0, fractions in
 * [0, 1], pressures > 0. */
#define GP_RESULT_PHI_MAX 0.75

/* The first number of state i outside its physical range: its key, with
 * what it must be in *must; NULL when all are in range. */
static const char *out_of_range(const gp_state_row *st, const char **must)
{
    *must = "in (0, 0.75)";
    if (!(st->phi > 0 && st->phi < GP_RESULT_PHI_MAX))
        return "phi";
    *must = ">= 0";
    if (!(st->z >= 0))
        return "z";
    if (!(st->z_all >= 0))
        return "z_all";
    *must = "in [0, 1]";
    if (!(st->rattler_fraction >= 0 && st->rattler_fraction <= 1))
        return "rattler_fraction";
    if (!(st->f_slide >= 0 && st->f_slide <= 1))
        return "f_slide";
    *must = "> 0";
    if (!(st->pressure_measured > 0))
        return "pressure_measured";
    if (!isnan(st->pressure_applied) && !(st->pressure_applied > 0))
        return "pressure_applied";
    *must = ">= 0";
    if (!isnan(st->t_jam) && !(st->t_jam >= 0))
        return "t_jam";
    return NULL;
}

static double state_value(const gp_state_row *st, const char *key)
{
    return strcmp(key, "phi") == 0 ? st->phi : strcmp(key, "z") == 0 ? st->z
         : strcmp(key, "z_all") == 0 ? st->z_all : strcmp(key, "rattler_fraction") == 0 ? st->rattler_fraction
         : strcmp(key, "f_slide") == 0 ? st->f_slide : strcmp(key, "pressure_measured") == 0 ? st->pressure_measured
         : strcmp(key, "pressure_applied") == 0 ? st->pressure_applied : st->t_jam;
}

/* The label and index the job's protocol gives its state i (solver/protocol.c,
 * stage_at): I "final" 0; II "initial" 0, "final" 1; III "cycle k" k (k =
 * i + 1); IV and V "step i" i. */
static int expected_state(const gp_job *job, size_t i, char *label, size_t len)
{
    switch (job->protocol.method) {
    case GP_METHOD_I: snprintf(label, len, "final"); return 0;
    case GP_METHOD_II: snprintf(label, len, "%s", i == 0 ? "initial" : "final"); return (int)i;
    case GP_METHOD_III: snprintf(label, len, "cycle %zu", i + 1); return (int)i + 1;
    case GP_METHOD_IV:
    case GP_METHOD_V: break;
    }
    snprintf(label, len, "step %zu", i);
    return (int)i;
}

/* The states a finished job has: all of I-IV's; V 1 to gp_job_max_states
 * (it ends where the packing unjams).  Returns the least count. */
static double least_states(const job_bound *b)
{
    return b->job.protocol.method == GP_METHOD_V ? 1 : b->most;
}

/* Whether the result's states are the protocol's, in order: 0, or 1 with
 * the reason in err. */
static int check_states(const gp_result *r, const job_bound *b, char *err, size_t errlen)
{
    if ((double)r->n_states < least_states(b)) {
        snprintf(err, errlen, "result: $.states: %zu states, but a method %s job of this protocol "
                 "produces %.17g", r->n_states, b->method, b->most);
        return 1;
    }
    for (size_t i = 0; i < r->n_states; i++) {
        char label[32];
        int idx = expected_state(&b->job, i, label, sizeof label);
        if (r->states[i].idx != idx || strcmp(r->states[i].label, label) != 0) {
            char got[64];
            gp_util_one_line(r->states[i].label, got, sizeof got);
            snprintf(err, errlen, "result: $.states[%zu]: \"%s\" index %d, but method %s's state %zu "
                     "is \"%s\" index %d", i, got, r->states[i].idx, b->method, i, label, idx);
            return 1;
        }
    }
    return 0;
}

/* Whether the result's echoed job is the job sent: both through the
 * solver's parser and echo, then compared byte for byte.  0, or 1 with the
 * reason in err. */
static int check_echo(const cJSON *root, const job_bound *b, char *err, size_t errlen)
{
    const cJSON *echo = cJSON_GetObjectItemCaseSensitive(root, "job");
    if (!cJSON_IsObject(echo)) {
        snprintf(err, errlen, "result: $.job: %s, not the job sent", echo ? "not an object" : "missing");
        return 1;
    }
    char *text = gp_util_json_exact(echo), why[512] = "out of memory", *canon = NULL;
    gp_job job;
    int parsed = text && gp_job_parse(text, "result", &job, why, sizeof why) == 0;
    free(text);
    if (!parsed) {
        snprintf(err, errlen, "result: $.job: not the job sent: %s", why);
        return 1;
    }
    canon = canonical_echo(&job);
    gp_job_free(&job);
    int same = canon && strcmp(canon, b->echo) == 0;
    if (!same) {
        size_t at = 0;
        while (canon && canon[at] && canon[at] == b->echo[at])
            at++;
        snprintf(err, errlen, "result: $.job: not the job sent (its canonical echo differs from "
                 "byte %zu: \"%.40s\", sent \"%.40s\")", at, canon ? canon + at : "", b->echo + at);
    }
    free(canon);
    return !same;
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
    /* Well formed: now whether it can be believed (a solver may lie). */
    int unbelievable = 0;
    for (size_t k = 0; k < n && !unbelievable; k++) {
        const char *must, *key = out_of_range(&r->states[k], &must);
        if (key) {
            snprintf(err, errlen, "result: $.states[%zu].%s: %.17g, but it must be %s", k, key,
                     state_value(&r->states[k], key), must);
            unbelievable = 1;
        }
    }
    if (!unbelievable && job)
        unbelievable = check_states(r, job, err, errlen) || check_echo(root, job, err, errlen);
    cJSON_Delete(root);
    if (unbelievable)
        gp_result_free(r);
    return unbelievable;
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
    int rc = parse(text, &b, r, err, errlen);
    job_bound_free(&b);
    return rc;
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
