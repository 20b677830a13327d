/* campaign.c: reads a campaign, checks it against the rules of
 * schemas/campaign.schema.json, and expands it into points and jobs.  Every
 * rule of a job field (its keys, its bounds, which protocol keys a method
 * takes and needs, the names of an enum) is the solver's field table's
 * (job_fields.h), read here, not written again; this file's own rules are
 * the scheduler's fields (seeds, max_attempts, time limits, threads) and
 * what ties a campaign together (p_initial > every pressure of its entry,
 * no point twice).
 *
 * Invariants: validation is complete before expansion starts, and expansion
 * is deterministic (protocol entries in order, then the axes of axes.c by
 * their expand_rank: friction, initial kinetic energy, pdamp, drag, stress,
 * kn, n_particles, the other job fields swept (job field table order),
 * p_initial, pressure, cycles, steps, dphi, p_unjam; then seeds 1..seeds), so the same
 * campaign text always yields the same jobs with the same keys.  A job is
 * what the solver runs: each point's job is read by the solver's own parser
 * (gp_job_parse) and stored as the solver's echo of it (gp_job_to_json:
 * every default filled in, numbers exact, -0 read as 0), so the same physics
 * is the same job however the campaign spells it.  A job's key is the
 * SHA-256 of that text; a point's key is that of the text less its seed.
 * The scheduler's own fields
 * (max_attempts, time_limit, task_time_limit, threads, output) go into no
 * job, so changing them changes no key. */
#include "campaign.h"
#include "sbatch.h"
#include "axes.h"
#include "gp_limits.h"
#include "job.h"
#include "job_json.h"
#include "job_fields.h"
#include "outputs.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PATH_LEN 256

typedef struct {
    const char *src;
    char *err;
    size_t errlen;
    int oom; /* the failure is memory, not the campaign (GP_CAMPAIGN_NOMEM) */
} vctx;

static int fail(vctx *v, const char *path, const char *fmt, ...)
{
    int n = snprintf(v->err, v->errlen, "%s: %s: ", v->src, path);
    if (n < 0 || (size_t)n >= v->errlen)
        return -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(v->err + n, v->errlen - (size_t)n, fmt, ap);
    va_end(ap);
    /* One line whatever the campaign holds: the keys and strings it quotes
     * with their control characters escaped, as gp_util_line prints them. */
    char *raw = strdup(v->err);
    if (raw) {
        gp_util_one_line(raw, v->err, v->errlen);
        free(raw);
    }
    return -1;
}

/* As fail, for an allocation that failed: no fault of the campaign's. */
#define nomem(v, path, ...) ((v)->oom = 1, fail((v), (path), __VA_ARGS__))

/* Paths longer than PATH_LEN end in "..." (a message, not an address). */
static void clip(char *out, int n)
{
    if (n < 0 || n >= PATH_LEN)
        memcpy(out + PATH_LEN - 4, "...", 4);
}

static void key_path(char *out, const char *path, const char *key)
{
    clip(out, snprintf(out, PATH_LEN, "%s.%s", path, key));
}

static void index_path(char *out, const char *path, size_t i)
{
    clip(out, snprintf(out, PATH_LEN, "%s[%zu]", path, i));
}

static const char *type_name(const cJSON *x)
{
    if (cJSON_IsNumber(x)) return "a number";
    if (cJSON_IsString(x)) return "a string";
    if (cJSON_IsBool(x)) return "a boolean";
    if (cJSON_IsNull(x)) return "null";
    if (cJSON_IsArray(x)) return "a list";
    if (cJSON_IsObject(x)) return "an object";
    return "an invalid value";
}

/* Value rules of the scheduler's own fields (a job field is checked against
 * its row of the solver's field table, check_field_value): the limits of
 * gp_limits.h (the schema's maxima). */
typedef enum { R_GE0, R_THREADS, R_SEEDS, R_ATTEMPTS, R_TIME_LIMIT } rule;

/* A whole number from lo to hi. */
static int int_range(vctx *v, const char *path, double d, long lo, long hi)
{
    if (d < lo || d > hi)
        return fail(v, path, "must be from %ld to %ld (got %.17g)", lo, hi, d);
    return 0;
}

/* A number > 0 and at most hi. */
static int positive_to(vctx *v, const char *path, double d, double hi)
{
    if (!(d > 0) || d > hi)
        return fail(v, path, "must be > 0 and at most %.17g (got %.17g)", hi, d);
    return 0;
}

/* x as a finite number into *d, and a whole one where integer is set. */
static int check_number(vctx *v, const cJSON *x, const char *path, int integer, double *d)
{
    if (!cJSON_IsNumber(x))
        return fail(v, path, "expected %s, got %s", integer ? "an integer" : "a number", type_name(x));
    *d = x->valuedouble;
    if (!isfinite(*d))
        return fail(v, path, "must be a finite number");
    if (integer && *d != floor(*d))
        return fail(v, path, "expected an integer, got %.17g", *d);
    return 0;
}

static int check_value(vctx *v, const cJSON *x, const char *path, rule r, double *out)
{
    int integer = r == R_THREADS || r == R_SEEDS || r == R_ATTEMPTS;
    double d = 0;
    if (check_number(v, x, path, integer, &d) != 0)
        return -1;
    if (integer && d > INT_MAX)
        return fail(v, path, "too large (at most %d)", INT_MAX);
    switch (r) {
    case R_GE0:
        if (d < 0) return fail(v, path, "must be >= 0 (got %.17g)", d);
        break;
    case R_THREADS:
        if (int_range(v, path, d, 1, GP_JOB_MAX_THREADS) != 0) return -1;
        break;
    case R_SEEDS:
        if (int_range(v, path, d, 1, GP_LIMIT_SEEDS) != 0) return -1;
        break;
    case R_ATTEMPTS:
        if (int_range(v, path, d, 1, GP_LIMIT_MAX_ATTEMPTS) != 0) return -1;
        break;
    case R_TIME_LIMIT: /* a Slurm --time in minutes must fit an int, and so it does */
        if (positive_to(v, path, d, GP_LIMIT_TIME_LIMIT) != 0) return -1;
        break;
    }
    *out = d;
    return 0;
}

/* A value of a job field checked against its solver row (type and bounds). */
static int check_field_value(vctx *v, const cJSON *x, const char *path, const gp_job_field *f, double *out)
{
    int integer = f->type == GP_FIELD_INTEGER;
    double d = 0;
    if (check_number(v, x, path, integer, &d) != 0)
        return -1;
    if (!isnan(f->min) && (f->min_exclusive ? !(d > f->min) : d < f->min))
        return fail(v, path, "must be %s %.17g (got %.17g)", f->min_exclusive ? ">" : ">=", f->min, d);
    if (!isnan(f->max) && (f->max_exclusive ? !(d < f->max) : d > f->max))
        return fail(v, path, "must be %s %.17g (got %.17g)", f->max_exclusive ? "<" : "<=", f->max, d);
    *out = d;
    return 0;
}

static int in_list(const char *s, const char *const *list)
{
    for (; *list; list++)
        if (strcmp(s, *list) == 0)
            return 1;
    return 0;
}

/* ---- the solver's field table (job_fields.h): the one contract ---- */

#define MAX_KEYS 64

/* The keys of the solver's object `object` ("jamming"), in table order, into
 * keys[MAX_KEYS] with a NULL after them. */
static void object_keys(const char *object, const char *keys[MAX_KEYS])
{
    size_t nf, n = 0;
    const gp_job_field *fields = gp_job_fields(&nf), *parent = gp_job_field_find(object);
    for (size_t i = 0; parent && i < nf && n + 1 < MAX_KEYS; i++)
        if (gp_job_field_is_child(parent, &fields[i]))
            keys[n++] = gp_job_field_key(&fields[i]);
    keys[n] = NULL;
}

/* Whether a top-level row of the table is a field a campaign gives as it
 * is, to be copied into every job: all but those the expansion makes
 * (n_particles, seed, barostat, protocol: from axes and seeds), the
 * execution settings (threads) and output, which in a campaign is the
 * scheduler's own field of that name (outputs.h). */
static int copied_field(const gp_job_field *f)
{
    static const char *const made[] = {"n_particles", "seed", "barostat", "protocol", "output", NULL};
    return !strchr(f->path, '.') && !f->execution_only && !in_list(f->path, made);
}

/* The names of an enum row as "a, b or c", into buf[n]. */
static void names_text(const gp_job_field *f, char *buf, size_t n)
{
    size_t k = 0;
    buf[0] = '\0';
    for (int i = 0; i < f->n_names && k < n; i++)
        k += (size_t)snprintf(buf + k, n - k, "%s%s", i == 0 ? "" : i + 1 == f->n_names ? " or " : ", ",
                              f->names[i]);
}

/* Unknown and duplicate keys; `what` names the object in the message. */
static int check_keys(vctx *v, const cJSON *obj, const char *path, const char *const *allowed,
                      const char *what)
{
    char p[PATH_LEN];
    for (const cJSON *c = obj->child; c; c = c->next) {
        key_path(p, path, c->string);
        for (const cJSON *d = obj->child; d != c; d = d->next)
            if (strcmp(d->string, c->string) == 0)
                return fail(v, p, "duplicate key \"%s\"", c->string);
        if (!in_list(c->string, allowed))
            return fail(v, p, "unknown key \"%s\" %s", c->string, what);
    }
    return 0;
}

static const cJSON *get(const cJSON *obj, const char *key)
{
    return cJSON_GetObjectItemCaseSensitive(obj, key);
}

static int need(vctx *v, const cJSON *obj, const char *key, const char *path)
{
    if (!get(obj, key))
        return fail(v, path, "missing required key \"%s\"", key);
    return 0;
}

static int need_object(vctx *v, const cJSON *x, const char *path)
{
    if (!cJSON_IsObject(x))
        return fail(v, path, "expected an object, got %s", type_name(x));
    return 0;
}

/* A scalar field: absent is fine (returns 0, *present = 0). */
static int get_scalar(vctx *v, const cJSON *obj, const char *key, const char *path, rule r,
                      double *out, int *present)
{
    const cJSON *x = get(obj, key);
    *present = x != NULL;
    if (!x)
        return 0;
    char p[PATH_LEN];
    key_path(p, path, key);
    return check_value(v, x, p, r, out);
}

/* An axis: a non-empty list of distinct values, numbers in v or text in s
 * (pointing to the axis table's choices).  Absent gives n = 0. */
typedef struct {
    double *v;
    const char **s;
    size_t n;
} axis;

/* The list of an axis at obj[key] (its path in p): 1 with *list and *n set
 * and *values a new zeroed array of *n elements of `size` bytes, 0 when
 * absent, -1 after an error.  a is cleared first. */
static int axis_list(vctx *v, const cJSON *obj, const char *key, const char *path, char p[PATH_LEN],
                     const cJSON **list, size_t *n, axis *a, size_t size, void **values)
{
    a->v = NULL;
    a->s = NULL;
    a->n = 0;
    const cJSON *x = get(obj, key);
    if (!x)
        return 0;
    key_path(p, path, key);
    if (!cJSON_IsArray(x))
        return fail(v, p, "expected a list of values (an axis), got %s", type_name(x));
    *n = (size_t)cJSON_GetArraySize(x);
    if (*n == 0)
        return fail(v, p, "empty axis: give at least one value");
    *list = x;
    if (!(*values = calloc(*n, size)))
        return nomem(v, p, "out of memory");
    return 1;
}

typedef struct {
    double v;
    size_t at;
} value_at;

static int by_value(const void *a, const void *b)
{
    const value_at *x = a, *y = b;
    if (x->v != y->v)
        return x->v < y->v ? -1 : 1;
    return (x->at > y->at) - (x->at < y->at);
}

/* The first value (in list order) equal to an earlier one: 1 with its index
 * in *i and the earlier one's in *j, 0 when all differ, -1 when out of
 * memory.  By sorting, as an axis may hold 10^5 values (comparing every pair
 * took minutes). */
static int first_duplicate(const double *v, size_t n, size_t *i, size_t *j)
{
    value_at *s = malloc((n ? n : 1) * sizeof *s);
    if (!s)
        return -1;
    for (size_t k = 0; k < n; k++)
        s[k] = (value_at){v[k], k};
    qsort(s, n, sizeof *s, by_value);
    int found = 0;
    for (size_t k = 1, run = 0; k < n; k++) {
        if (s[k].v != s[k - 1].v) {
            run = k;
            continue;
        }
        if (k == run + 1 && (!found || s[k].at < *i)) { /* the second of a run of equal values */
            *i = s[k].at;
            *j = s[run].at;
            found = 1;
        }
    }
    free(s);
    return found;
}

/* The static string of `allowed` equal to s (s is one of them). */
static const char *choice(const char *const *allowed, const char *s)
{
    for (; *allowed; allowed++)
        if (strcmp(*allowed, s) == 0)
            return *allowed;
    return NULL;
}

/* Text value i of an axis, c (at path q), one of `allowed` and not an
 * earlier one, into a->s[i]. */
static int text_value(vctx *v, const cJSON *c, const char *q, const gp_axis *ax, axis *a, size_t i)
{
    if (!cJSON_IsString(c))
        return fail(v, q, "expected a string, got %s", type_name(c));
    if (!in_list(c->valuestring, ax->choices))
        return fail(v, q, "unknown value \"%s\" (expected %s)", c->valuestring, ax->choices_text);
    a->s[i] = choice(ax->choices, c->valuestring);
    for (size_t j = 0; j < i; j++)
        if (a->s[j] == a->s[i])
            return fail(v, q, "duplicate value \"%s\" (also at index %zu)", a->s[i], j);
    return 0;
}

/* The axis ax of obj (at path) at obj[key]: a list of distinct values, texts among its
 * choices or numbers checked against f, the solver's row (NULL: >= 0). */
static int get_axis(vctx *v, const cJSON *obj, const char *key, const char *path, const gp_axis *ax,
                    const gp_job_field *f, axis *a)
{
    char p[PATH_LEN], q[PATH_LEN];
    const cJSON *x = NULL;
    size_t n = 0, i = 0, j = 0;
    void *mem = NULL;
    int text = ax->kind == GP_AXIS_TEXT;
    int found = axis_list(v, obj, key, path, p, &x, &n, a, text ? sizeof *a->s : sizeof *a->v, &mem);
    if (found <= 0)
        return found;
    if (text)
        a->s = mem;
    else
        a->v = mem;
    for (const cJSON *c = x->child; c; c = c->next, i++) {
        index_path(q, p, i);
        int rc = text ? text_value(v, c, q, ax, a, i)
                      : f ? check_field_value(v, c, q, f, &a->v[i]) : check_value(v, c, q, R_GE0, &a->v[i]);
        if (rc != 0)
            goto bad;
    }
    int sorted = text ? 0 : first_duplicate(a->v, n, &i, &j);
    if (sorted < 0) {
        nomem(v, p, "out of memory");
        goto bad;
    }
    if (sorted > 0) {
        index_path(q, p, i);
        fail(v, q, "duplicate value %.17g (also at index %zu)", a->v[i], j);
        goto bad;
    }
    a->n = n;
    return 0;
bad:
    free(mem);
    a->v = NULL;
    a->s = NULL;
    return -1;
}

/* Whether obj[key] is not an axis but a fixed job field, checked and copied
 * as the other job fields are: an axis that may also be one value. */
static int fixed_field(const cJSON *obj, int a)
{
    const cJSON *x = get(obj, gp_axis_key(a));
    return gp_axes[a].fixed_scalar && x && !cJSON_IsArray(x);
}

/* The list axes of the object at `at` (obj, at path), in expansion order,
 * into ax[axis id]. */
static int get_axes(vctx *v, const cJSON *obj, const char *path, gp_axis_at at, axis ax[GP_N_AXES])
{
    int order[GP_N_AXES];
    gp_axes_by_expansion(order);
    for (int k = 0; k < GP_N_AXES; k++) {
        const gp_axis *a = &gp_axes[order[k]];
        if (a->at != at || a->single || fixed_field(obj, order[k]))
            continue;
        /* A number's bounds are the solver's (job_fields.c): written once. */
        const gp_job_field *f = a->range == GP_RANGE_JOB_FIELD ? gp_job_field_find(a->job_path) : NULL;
        int rc = get_axis(v, obj, gp_axis_key(order[k]), path, a, f, &ax[order[k]]);
        if (rc != 0)
            return -1;
    }
    return 0;
}

/* ---- the parsed (validated) campaign ---- */

/* A protocol entry: its axes (those at GP_AXIS_AT_ENTRY; the method is a
 * one-value axis). */
typedef struct {
    axis ax[GP_N_AXES];
    const cJSON *src; /* the entry (its fixed fields: p_unjam) */
} proto;

typedef struct {
    const char *name;
    int n_particles, seeds, max_attempts, threads;
    double time_limit, task_time_limit;
    gp_outputs output;
    axis ax[GP_N_AXES]; /* the campaign-wide axes (top level and barostat) */
    proto *protos;
    size_t n_protos;
    const cJSON *root;
} spec;

static void spec_free(spec *s)
{
    for (int a = 0; a < GP_N_AXES; a++) {
        free(s->ax[a].v);
        free(s->ax[a].s);
    }
    for (size_t i = 0; i < s->n_protos; i++)
        for (int a = 0; a < GP_N_AXES; a++) {
            free(s->protos[i].ax[a].v);
            free(s->protos[i].ax[a].s);
        }
    free(s->protos);
}

/* The keys a protocol entry of method m takes (every protocol row of the
 * solver's table whose method bits include m, and "method"), into keys[], and
 * those it must give into required[]; both end in NULL. */
static void method_keys(int m, const char *keys[MAX_KEYS], const char *required[MAX_KEYS])
{
    size_t nf, n = 0, r = 0;
    const gp_job_field *fields = gp_job_fields(&nf), *protocol = gp_job_field_find("protocol");
    for (size_t i = 0; i < nf && n + 1 < MAX_KEYS; i++) {
        const gp_job_field *f = &fields[i];
        if (!gp_job_field_is_child(protocol, f) || (f->methods && !(f->methods & GP_METHOD_BIT(m))))
            continue;
        keys[n++] = gp_job_field_key(f);
        if (f->required && f->methods)
            required[r++] = gp_job_field_key(f);
    }
    keys[n] = required[r] = NULL;
}

static int parse_protocol(vctx *v, const cJSON *x, const char *path, proto *p)
{
    char q[PATH_LEN];
    if (need_object(v, x, path) != 0 || need(v, x, "method", path) != 0)
        return -1;
    const cJSON *m = get(x, "method");
    key_path(q, path, "method");
    if (!cJSON_IsString(m))
        return fail(v, q, "expected a string, got %s", type_name(m));
    const gp_axis *method = &gp_axes[GP_AXIS_METHOD];
    const gp_job_field *row = gp_job_field_find("protocol.method");
    int mi = -1;
    for (int i = 0; i < row->n_names; i++)
        if (strcmp(row->names[i], m->valuestring) == 0)
            mi = i;
    if (mi < 0) {
        char names[64];
        names_text(row, names, sizeof names);
        return fail(v, q, "unknown method \"%s\" (expected %s)", m->valuestring, names);
    }
    const char *keys[MAX_KEYS], *required[MAX_KEYS];
    method_keys(mi, keys, required);
    char what[64];
    snprintf(what, sizeof what, "(not a parameter of method %s)", row->names[mi]);
    if (check_keys(v, x, path, keys, what) != 0)
        return -1;
    for (const char *const *r = required; *r; r++)
        if (need(v, x, *r, path) != 0)
            return -1;
    axis *pm = &p->ax[GP_AXIS_METHOD];
    if (!(pm->s = calloc(1, sizeof *pm->s)))
        return nomem(v, q, "out of memory");
    pm->s[0] = choice(method->choices, row->names[mi]);
    pm->n = 1;
    p->src = x;
    for (int a = 0; a < GP_N_AXES; a++) { /* a fixed field of the entry: its solver row's bounds */
        const cJSON *f = get(x, gp_axis_key(a));
        double d;
        if (gp_axes[a].at == GP_AXIS_AT_ENTRY && fixed_field(x, a)) {
            key_path(q, path, gp_axis_key(a));
            if (check_field_value(v, f, q, gp_job_field_find(gp_axes[a].job_path), &d) != 0)
                return -1;
        }
    }
    if (get_axes(v, x, path, GP_AXIS_AT_ENTRY, p->ax) != 0)
        return -1;
    const axis *pinit = &p->ax[GP_AXIS_P_INITIAL], *pres = &p->ax[GP_AXIS_PRESSURE];
    /* The schema cannot compare two fields: every p_initial must exceed every
     * pressure, that is the largest (found once: both axes may be long). */
    double most = -INFINITY;
    for (size_t j = 0; j < pres->n; j++)
        most = fmax(most, pres->v[j]);
    for (size_t i = 0; i < pinit->n; i++)
        for (size_t j = 0; !(pinit->v[i] > most) && j < pres->n; j++)
            if (!(pinit->v[i] > pres->v[j])) {
                char pi[PATH_LEN];
                key_path(q, path, "p_initial");
                index_path(pi, q, i);
                return fail(v, pi, "must exceed every pressure of the entry (%.17g <= pressure %.17g)",
                            pinit->v[i], pres->v[j]);
            }
    return 0;
}

/* The campaign's own top-level keys; the job fields it may give besides are
 * the copied rows of the solver's table (copied_field) and the axes. */
static const char *const campaign_keys[] = {"name", "description", "n_particles", "seeds", "barostat",
                                            "protocols", "max_attempts", "time_limit", "task_time_limit",
                                            "threads", "output", "slurm", NULL};

/* Whether obj[key] is a list that an axis of the object `at` reads (a job
 * field that may be swept): not checked as one value. */
static int is_axis_list(const cJSON *obj, gp_axis_at at, const char *key)
{
    return gp_axis_find(at, key) >= 0 && cJSON_IsArray(get(obj, key));
}

/* Checks the object root[key] ("jamming") against the solver's rows of its
 * fields: its keys, and every number that is not a list (its lists are
 * axes, read by get_axes). */
static int check_number_object(vctx *v, const cJSON *root, const char *key, gp_axis_at at)
{
    const cJSON *x = get(root, key);
    if (!x)
        return 0;
    char p[PATH_LEN], q[PATH_LEN];
    const char *keys[MAX_KEYS];
    object_keys(key, keys);
    key_path(p, "$", key);
    if (need_object(v, x, p) != 0 || check_keys(v, x, p, keys, "") != 0)
        return -1;
    for (size_t i = 0; keys[i]; i++) {
        char job_path[PATH_LEN];
        snprintf(job_path, sizeof job_path, "%s.%s", key, keys[i]);
        const gp_job_field *f = gp_job_field_find(job_path);
        const cJSON *m = get(x, keys[i]);
        double d;
        if (!m || is_axis_list(x, at, keys[i]) || (f->type != GP_FIELD_NUMBER && f->type != GP_FIELD_INTEGER))
            continue;
        key_path(q, p, keys[i]);
        if (check_field_value(v, m, q, f, &d) != 0)
            return -1;
    }
    return 0;
}

static int check_initial(vctx *v, const cJSON *root, int has_ike_axis)
{
    const cJSON *x = get(root, "initial");
    if (!x)
        return 0;
    char p[PATH_LEN], q[PATH_LEN];
    key_path(p, "$", "initial");
    if (check_number_object(v, root, "initial", GP_AXIS_AT_INITIAL) != 0)
        return -1;
    const gp_job_field *placement = gp_job_field_find("initial.placement");
    const cJSON *pl = get(x, "placement");
    if (pl && !cJSON_IsArray(pl)) {
        key_path(q, p, "placement");
        char names[128];
        names_text(placement, names, sizeof names);
        if (!cJSON_IsString(pl))
            return fail(v, q, "expected a string, got %s", type_name(pl));
        int known = 0;
        for (int i = 0; i < placement->n_names; i++)
            known |= strcmp(pl->valuestring, placement->names[i]) == 0;
        if (!known)
            return fail(v, q, "unknown value \"%s\" (expected %s)", pl->valuestring, names);
    }
    int has_ke = get(x, "kinetic_energy") != NULL, has_kp = get(x, "kinetic_pressure") != NULL;
    if (has_ke && has_kp)
        return fail(v, p, "give at most one of kinetic_energy and kinetic_pressure");
    if (has_ike_axis && (has_ke || has_kp))
        return fail(v, p, "%s conflicts with the initial_kinetic_energy axis",
                    has_ke ? "kinetic_energy" : "kinetic_pressure");
    return 0;
}

static int parse_spec(vctx *v, const cJSON *root, spec *s)
{
    char p[PATH_LEN];
    memset(s, 0, sizeof *s);
    s->root = root;
    /* The top level takes its fields and every axis given there. */
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    const char *allowed[sizeof campaign_keys / sizeof campaign_keys[0] + GP_N_AXES + 64];
    size_t n_allowed = 0;
    for (; campaign_keys[n_allowed]; n_allowed++)
        allowed[n_allowed] = campaign_keys[n_allowed];
    for (size_t i = 0; i < nf && n_allowed < sizeof allowed / sizeof allowed[0] - GP_N_AXES - 1; i++)
        if (copied_field(&fields[i]))
            allowed[n_allowed++] = fields[i].path;
    for (int a = 0; a < GP_N_AXES; a++)
        if (gp_axes[a].at == GP_AXIS_AT_TOP)
            allowed[n_allowed++] = gp_axis_key(a);
    allowed[n_allowed] = NULL;
    if (need_object(v, root, "$") != 0 || check_keys(v, root, "$", allowed, "") != 0)
        return -1;
    static const char *const required[] = {"name", "n_particles", "seeds", "friction", "barostat",
                                           "protocols", NULL};
    for (size_t i = 0; required[i]; i++)
        if (need(v, root, required[i], "$") != 0)
            return -1;

    const cJSON *name = get(root, "name");
    if (!cJSON_IsString(name))
        return fail(v, "$.name", "expected a string, got %s", type_name(name));
    /* No control character passes (the name goes into paths and one-line
     * messages); a \u0000 is refused before this (gp_campaign_parse). */
    const char *n = name->valuestring;
    size_t len = strlen(n);
    if (!gp_util_name_ok(n))
        return fail(v, "$.name", "must be 1 to %d letters, digits, '_', '.' or '-', not starting "
                                 "with '.' or '-' (got \"%.*s\"%s)", GP_LIMIT_NAME_CHARS,
                    GP_LIMIT_NAME_CHARS, n, len > GP_LIMIT_NAME_CHARS ? "..." : "");
    s->name = n;
    const cJSON *desc = get(root, "description");
    if (desc && !cJSON_IsString(desc))
        return fail(v, "$.description", "expected a string, got %s", type_name(desc));
    if (desc && gp_limit_utf8_chars(desc->valuestring) > GP_LIMIT_STRING_CHARS)
        return fail(v, "$.description", "longer than %d characters", GP_LIMIT_STRING_CHARS);

    double d;
    int present;
    d = 0;
    if (!is_axis_list(root, GP_AXIS_AT_TOP, "n_particles") &&
        check_field_value(v, get(root, "n_particles"), "$.n_particles", gp_job_field_find("n_particles"),
                          &d) != 0)
        return -1;
    s->n_particles = (int)d; /* 0: an axis */
    if (get_scalar(v, root, "seeds", "$", R_SEEDS, &d, &present) != 0)
        return -1;
    s->seeds = (int)d;
    s->max_attempts = GP_CAMPAIGN_DEFAULT_MAX_ATTEMPTS;
    if (get_scalar(v, root, "max_attempts", "$", R_ATTEMPTS, &d, &present) != 0)
        return -1;
    if (present)
        s->max_attempts = (int)d;
    s->time_limit = GP_CAMPAIGN_DEFAULT_TIME_LIMIT;
    if (get_scalar(v, root, "time_limit", "$", R_TIME_LIMIT, &d, &present) != 0)
        return -1;
    if (present)
        s->time_limit = d;
    /* One task's (or local attempt's) share of the job's time_limit. */
    s->task_time_limit = s->time_limit;
    if (get_scalar(v, root, "task_time_limit", "$", R_TIME_LIMIT, &d, &present) != 0)
        return -1;
    if (present && d > s->time_limit)
        return fail(v, "$.task_time_limit", "must not exceed time_limit (%.17g > %.17g): time_limit "
                    "is the whole job's, summed over its tasks", d, s->time_limit);
    if (present)
        s->task_time_limit = d;
    s->threads = GP_CAMPAIGN_DEFAULT_THREADS;
    const cJSON *threads = get(root, "threads");
    if (cJSON_IsString(threads) && strcmp(threads->valuestring, "auto") == 0)
        s->threads = GP_CAMPAIGN_THREADS_AUTO;
    else if (cJSON_IsString(threads))
        return fail(v, "$.threads", "expected an integer or \"auto\", got the string \"%.40s\"",
                    threads->valuestring);
    else if (get_scalar(v, root, "threads", "$", R_THREADS, &d, &present) != 0)
        return -1;
    else if (present)
        s->threads = (int)d;
    /* The files each job writes besides its result (outputs.h): a
     * scheduler field like threads, in no job. */
    char okey[64], owhy[256];
    if (gp_outputs_read(get(root, "output"), &s->output, okey, sizeof okey, owhy, sizeof owhy) != 0) {
        if (okey[0])
            key_path(p, "$.output", okey);
        return fail(v, okey[0] ? p : "$.output", "%s", owhy);
    }
    /* The sbatch options of its Slurm tasks (sbatch.h): a scheduler field too. */
    char sb[GP_SBATCH_TEXT_MAX];
    if (gp_sbatch_read(get(root, "slurm"), sb, sizeof sb, okey, sizeof okey, owhy, sizeof owhy) != 0) {
        if (okey[0])
            key_path(p, "$.slurm", okey);
        return fail(v, okey[0] ? p : "$.slurm", "%s", owhy);
    }
    /* The job's own top-level numbers, each against its solver row (the
     * objects among the copied fields are checked below). */
    for (size_t i = 0; i < nf; i++) {
        const gp_job_field *f = &fields[i];
        const cJSON *x = get(root, f->path);
        if (!x || !copied_field(f) || is_axis_list(root, GP_AXIS_AT_TOP, f->path) ||
            (f->type != GP_FIELD_NUMBER && f->type != GP_FIELD_INTEGER))
            continue;
        key_path(p, "$", f->path);
        if (check_field_value(v, x, p, f, &d) != 0)
            return -1;
    }

    if (get_axes(v, root, "$", GP_AXIS_AT_TOP, s->ax) != 0)
        return -1;

    const cJSON *b = get(root, "barostat");
    const char *barostat_keys[MAX_KEYS];
    object_keys("barostat", barostat_keys);
    if (need_object(v, b, "$.barostat") != 0 ||
        check_keys(v, b, "$.barostat", barostat_keys, "") != 0)
        return -1;
    for (size_t i = 0; barostat_keys[i]; i++)
        if (need(v, b, barostat_keys[i], "$.barostat") != 0)
            return -1;
    if (get_axes(v, b, "$.barostat", GP_AXIS_AT_BAROSTAT, s->ax) != 0)
        return -1;

    if (check_initial(v, root, s->ax[GP_AXIS_KE].n > 0) != 0 ||
        check_number_object(v, root, "jamming", GP_AXIS_AT_JAMMING) != 0 ||
        check_number_object(v, root, "rattlers", GP_AXIS_AT_RATTLERS) != 0)
        return -1;
    /* The axes nested in "initial", "jamming" and "rattlers" (objects, checked above). */
    static const struct { const char *key; gp_axis_at at; } nested[] = {
        {"initial", GP_AXIS_AT_INITIAL}, {"jamming", GP_AXIS_AT_JAMMING}, {"rattlers", GP_AXIS_AT_RATTLERS}};
    for (size_t i = 0; i < sizeof nested / sizeof nested[0]; i++) {
        const cJSON *o = get(root, nested[i].key);
        key_path(p, "$", nested[i].key);
        if (o && get_axes(v, o, p, nested[i].at, s->ax) != 0)
            return -1;
    }

    const cJSON *ps = get(root, "protocols");
    if (!cJSON_IsArray(ps))
        return fail(v, "$.protocols", "expected a list of protocol entries, got %s", type_name(ps));
    size_t np = (size_t)cJSON_GetArraySize(ps);
    if (np == 0)
        return fail(v, "$.protocols", "empty list: give at least one protocol entry");
    s->protos = calloc(np, sizeof *s->protos);
    if (!s->protos)
        return nomem(v, "$.protocols", "out of memory");
    s->n_protos = np;
    size_t i = 0;
    for (const cJSON *c = ps->child; c; c = c->next, i++) {
        index_path(p, "$.protocols", i);
        if (parse_protocol(v, c, p, &s->protos[i]) != 0)
            return -1;
    }
    return 0;
}

/* ---- expansion ---- */

static size_t axis_len(size_t n)
{
    return n ? n : 1; /* an absent axis contributes one "absent" value */
}

/* The list axis a of entry p takes its values from. */
static const axis *axis_of(const spec *s, const proto *p, int a)
{
    return gp_axes[a].at == GP_AXIS_AT_ENTRY ? &p->ax[a] : &s->ax[a];
}

/* The axes in expansion order (order[]) and their lengths for entry p. */
static void axes_of(const spec *s, const proto *p, int order[GP_N_AXES], size_t len[GP_N_AXES])
{
    gp_axes_by_expansion(order);
    for (int k = 0; k < GP_N_AXES; k++)
        len[k] = axis_len(axis_of(s, p, order[k])->n);
}

static void copy_member(cJSON *job, const cJSON *root, const char *key)
{
    const cJSON *x = get(root, key);
    if (x)
        cJSON_AddItemToObject(job, key, cJSON_Duplicate(x, 1));
}

/* Sets job[dotted path] = value, creating the objects on the way and
 * replacing what is there (a copied field the axis sweeps). */
static void set_path(cJSON *job, const char *path, cJSON *value)
{
    char head[PATH_LEN];
    const char *dot = strchr(path, '.');
    if (!dot) {
        cJSON_DeleteItemFromObjectCaseSensitive(job, path);
        cJSON_AddItemToObject(job, path, value);
        return;
    }
    snprintf(head, sizeof head, "%.*s", (int)(dot - path), path);
    cJSON *inner = cJSON_GetObjectItemCaseSensitive(job, head);
    if (!cJSON_IsObject(inner)) {
        cJSON_DeleteItemFromObjectCaseSensitive(job, head);
        inner = cJSON_AddObjectToObject(job, head);
    }
    set_path(inner, dot + 1, value);
}

/* Every point's job goes through the solver's own parser, so what the
 * solver would refuse (a limit that ties fields together, a bound on the
 * result's size, a rule the checks above do not repeat) is refused at
 * submit, in one line, and not as a failed job later; what it accepts is
 * the job the solver runs, in *job. */
static int solver_job(vctx *v, size_t entry, const cJSON *point, gp_job *job)
{
    char *text = gp_util_json_exact(point);
    if (!text)
        return nomem(v, "$", "out of memory");
    char why[512];
    int rc = gp_job_parse(text, "job", job, why, sizeof why);
    free(text);
    if (rc == 0)
        return 0;
    if (rc == GP_JOB_NOMEM)
        return nomem(v, "$", "%s", why);
    char path[64];
    snprintf(path, sizeof path, "$.protocols[%zu]", entry);
    return fail(v, path, "granpack-solve would refuse a job of this entry: %s", why);
}

/* The job's identity: the solver's echo of it (every default filled in,
 * numbers exact, keys in the field table's order), as a new string, or NULL
 * when out of memory. */
static char *job_echo(const gp_job *job)
{
    cJSON *echo = gp_job_to_json(job);
    char *text = echo ? cJSON_PrintUnformatted(echo) : NULL;
    cJSON_Delete(echo);
    return text;
}

/* The job object of a point, without its seed. */
static cJSON *point_job(const spec *s, const proto *p, const gp_campaign_point *pt)
{
    cJSON *job = cJSON_CreateObject();
    cJSON_AddNumberToObject(job, "n_particles", s->n_particles);
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    for (size_t i = 0; i < nf; i++)
        if (copied_field(&fields[i]))
            copy_member(job, s->root, fields[i].path);
    for (int a = 0; a < GP_N_AXES; a++) /* the entry's fixed fields (p_unjam) */
        if (gp_axes[a].at == GP_AXIS_AT_ENTRY && fixed_field(p->src, a))
            set_path(job, gp_axes[a].job_path, cJSON_Duplicate(get(p->src, gp_axis_key(a)), 1));
    /* The axes last: their value replaces the list a copied field holds. */
    for (int a = 0; a < GP_N_AXES; a++)
        if (gp_axis_values_has(&pt->v, a))
            set_path(job, gp_axes[a].job_path, gp_axes[a].kind == GP_AXIS_TEXT
                                                   ? cJSON_CreateString(pt->v.text[a])
                                                   : cJSON_CreateNumber(pt->v.num[a]));
    return job;
}

static int cmp_point_keys(const void *a, const void *b)
{
    const gp_campaign_point *const *x = a, *const *y = b;
    int c = strcmp((*x)->key, (*y)->key);
    return c ? c : (*x < *y ? -1 : *x > *y);
}

static int too_many_jobs(vctx *v)
{
    return fail(v, "$", "the campaign expands to more than %ld jobs (points x seeds), the limit",
                (long)GP_LIMIT_CAMPAIGN_JOBS);
}

/* The counts are checked against GP_LIMIT_CAMPAIGN_JOBS before anything is
 * allocated: 5e6 jobs took 1.8 GB and 34 s to expand. */
static int expand(vctx *v, const spec *s, gp_campaign *c)
{
    size_t n_points = 0;
    for (size_t k = 0; k < s->n_protos; k++) {
        size_t len[GP_N_AXES], prod = 1;
        int order[GP_N_AXES];
        axes_of(s, &s->protos[k], order, len);
        for (int a = 0; a < GP_N_AXES; a++) {
            if (prod > GP_LIMIT_CAMPAIGN_JOBS / len[a])
                return too_many_jobs(v);
            prod *= len[a];
        }
        n_points += prod;
        if (n_points > GP_LIMIT_CAMPAIGN_JOBS / (size_t)s->seeds)
            return too_many_jobs(v);
    }
    c->points = calloc(n_points, sizeof *c->points);
    c->jobs = calloc(n_points * (size_t)s->seeds, sizeof *c->jobs);
    if (!c->points || !c->jobs)
        return nomem(v, "$", "out of memory expanding %zu points", n_points);

    size_t ip = 0, ij = 0;
    for (size_t k = 0; k < s->n_protos; k++) {
        const proto *p = &s->protos[k];
        size_t len[GP_N_AXES], idx[GP_N_AXES] = {0};
        int order[GP_N_AXES];
        axes_of(s, p, order, len);
        for (;;) {
            gp_campaign_point *pt = &c->points[ip];
            gp_axis_values_clear(&pt->v);
            for (int k = 0; k < GP_N_AXES; k++) {
                const axis *ax = axis_of(s, p, order[k]);
                if (ax->n && ax->s)
                    pt->v.text[order[k]] = ax->s[idx[k]];
                else if (ax->n)
                    pt->v.num[order[k]] = ax->v[idx[k]];
            }
            pt->n_jobs = (size_t)s->seeds;

            cJSON *job = point_job(s, p, pt);
            cJSON_AddNumberToObject(job, "seed", 1);
            gp_job solved;
            if (solver_job(v, k, job, &solved) != 0) {
                cJSON_Delete(job);
                return -1;
            }
            cJSON_Delete(job);
            for (int seed = 1; seed <= s->seeds; seed++) {
                solved.seed = (unsigned long)seed;
                gp_campaign_job *j = &c->jobs[ij];
                j->job_json = job_echo(&solved);
                if (!j->job_json || (seed == 1 && gp_util_json_key_without(j->job_json, "seed", pt->key) != 0)) {
                    free(j->job_json); /* not yet counted in c->n_jobs, which the caller frees */
                    j->job_json = NULL;
                    gp_job_free(&solved);
                    return nomem(v, "$", "out of memory");
                }
                gp_util_sha256_hex(j->job_json, strlen(j->job_json), j->key);
                j->seed = seed;
                j->point = ip;
                ij++;
                c->n_jobs = ij;
            }
            gp_job_free(&solved);
            ip++;
            c->n_points = ip;
            int a = GP_N_AXES - 1;
            while (a >= 0 && ++idx[a] == len[a])
                idx[a--] = 0;
            if (a < 0)
                break;
        }
    }

    /* Two protocol entries may describe the same point: refuse, or its seeds would count twice. */
    gp_campaign_point **order = malloc(c->n_points * sizeof *order);
    if (!order)
        return nomem(v, "$", "out of memory");
    for (size_t i = 0; i < c->n_points; i++)
        order[i] = &c->points[i];
    qsort(order, c->n_points, sizeof *order, cmp_point_keys);
    for (size_t i = 1; i < c->n_points; i++)
        if (strcmp(order[i - 1]->key, order[i]->key) == 0) {
            gp_campaign_point *dup = order[i - 1] > order[i] ? order[i - 1] : order[i];
            free(order);
            return fail(v, "$.protocols", "the same point (method %s, friction %g, pressure %g) "
                        "is given twice", dup->v.text[GP_AXIS_METHOD], dup->v.num[GP_AXIS_FRICTION],
                        dup->v.num[GP_AXIS_PRESSURE]);
        }
    free(order);
    return 0;
}

/* Line and column of a byte offset, for JSON syntax errors. */
static void line_col(const char *text, const char *at, int *line, int *col)
{
    *line = 1;
    *col = 1;
    for (const char *p = text; p < at && *p; p++) {
        if (*p == '\n') {
            (*line)++;
            *col = 1;
        } else {
            (*col)++;
        }
    }
}

/* -0 becomes 0 everywhere in the campaign: one value, one job (a friction
 * of -0 and one of 0 are the same physics, and would print and key apart). */
static void positive_zeros(cJSON *x)
{
    if (cJSON_IsNumber(x) && x->valuedouble == 0)
        cJSON_SetNumberValue(x, 0.0);
    for (cJSON *c = x->child; c; c = c->next)
        positive_zeros(c);
}

int gp_campaign_parse(const char *text, const char *source, gp_campaign *c, char *err, size_t errlen)
{
    vctx v = {source, err, errlen, 0};
    memset(c, 0, sizeof *c);
    const char *end = NULL;
    int oom;
    cJSON *root = gp_input_parse_json(text, &end, &oom);
    if (!root && oom) {
        nomem(&v, "$", "out of memory reading the campaign");
        return GP_CAMPAIGN_NOMEM;
    }
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        int line, col;
        line_col(text, at ? at : text, &line, &col);
        return fail(&v, "$", "not valid JSON (syntax error at line %d, column %d)", line, col);
    }
    /* cJSON ends a string at an escaped NUL: "a\u0000b" would read as "a",
     * and a campaign so named would merge into campaign "a". */
    char where[PATH_LEN];
    if (gp_util_json_find_nul(text, root, where, sizeof where)) {
        cJSON_Delete(root);
        return fail(&v, where, "a string holds \\u0000 (a NUL character), which is not allowed");
    }
    positive_zeros(root);
    spec s;
    int rc = parse_spec(&v, root, &s);
    if (rc == 0)
        rc = expand(&v, &s, c);
    if (rc == 0) {
        c->name = strdup(s.name);
        c->seeds = s.seeds;
        c->max_attempts = s.max_attempts;
        c->time_limit = s.time_limit;
        c->task_time_limit = s.task_time_limit;
        c->threads = s.threads;
        c->output = s.output;
        c->spec = gp_util_json_canonical(root);
        if (!c->name || !c->spec)
            rc = nomem(&v, "$", "out of memory");
    }
    spec_free(&s);
    cJSON_Delete(root);
    if (rc != 0)
        gp_campaign_free(c);
    return rc != 0 && v.oom ? GP_CAMPAIGN_NOMEM : rc;
}

int gp_campaign_load(const char *path, gp_campaign *c, char *err, size_t errlen)
{
    memset(c, 0, sizeof *c);
    char why[256];
    size_t len;
    char *text = gp_util_read_file(path, GP_LIMIT_CAMPAIGN_BYTES, &len, why, sizeof why);
    if (!text) {
        snprintf(err, errlen, "%s: cannot read: %s", path, why);
        return -1;
    }
    if (strlen(text) != len) { /* cJSON would read up to the NUL and ignore the rest */
        snprintf(err, errlen, "%s: $: not valid JSON (a NUL byte at byte %zu)", path, strlen(text));
        free(text);
        return -1;
    }
    if (len == 0) {
        free(text);
        snprintf(err, errlen, "%s: $: not valid JSON (the file is empty)", path);
        return -1;
    }
    int rc = gp_campaign_parse(text, path, c, err, errlen);
    free(text);
    return rc;
}

void gp_campaign_free(gp_campaign *c)
{
    for (size_t i = 0; i < c->n_jobs; i++)
        free(c->jobs[i].job_json);
    free(c->jobs);
    free(c->points);
    free(c->name);
    free(c->spec);
    memset(c, 0, sizeof *c);
}
