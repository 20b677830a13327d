/* job.c: the job JSON (schemas/job.schema.json) to and from gp_job, driven
 * by the field table of job_fields.c: every key, type, range, default and
 * method dependence comes from its row, and only the rules that tie fields
 * together are code here (p_initial > pressure, p_unjam < p_initial, each
 * jamming hold < max_time, the derived defaults, at most one of a choice,
 * the costs of check_costs).
 *
 * Parsing is strict: every key is known, every value has its type and range,
 * method-dependent protocol keys are present exactly when their method uses
 * them, and every error is one line "SOURCE: $.json.path: what is wrong".
 * Invariants: a job that gp_job_parse accepted echoes through gp_job_to_json
 * to text that parses back to an equal gp_job (numbers printed so that strtod
 * returns the same double) except for `threads`, which is not echoed, and
 * gp_job_parse allocates nothing on failure. */
#include "job.h"
#include "job_json.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "coarse.h"
#include "gp_limits.h"
#include "input_file.h"
#include "job_fields.h"

/* protocol.p_unjam's derived default (its row's default_rule), docs/physics.md section 5. */
#define GP_DEFAULT_P_UNJAM_FRACTION 1e-3 /* of p_initial */

#define GP_PATH_MAX 128

typedef struct {
    const char *source;
    char *err;
    size_t errlen;
} gp_reader;

/* ---- messages ---------------------------------------------------------- */

static int fail(gp_reader *r, const char *path, const char *fmt, ...)
{
    if (r->err == NULL || r->errlen == 0)
        return -1;
    int n = path ? snprintf(r->err, r->errlen, "%s: %s: ", r->source, path)
                 : snprintf(r->err, r->errlen, "%s: ", r->source);
    if (n >= 0 && (size_t)n < r->errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(r->err + n, r->errlen - (size_t)n, fmt, ap);
        va_end(ap);
    }
    /* One line, whatever a key or string value contained. */
    for (char *p = r->err; *p; p++)
        if (*p == '\n' || *p == '\r')
            *p = ' ';
    return -1;
}


void gp_job_format_number(double x, char *buf, size_t n)
{
    if (x == floor(x) && fabs(x) <= GP_JOB_SEED_MAX + 1.0) {
        snprintf(buf, n, "%.0f", x);
        return;
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, n, "%.*g", prec, x);
        if (strtod(buf, NULL) == x)
            return;
    }
}

/* A string for a message: quoted, control characters and quotes escaped,
 * cut with "..." at 40 characters or where the next escape would not fit in
 * buf (n >= 6: the quotes, "..." and the NUL). */
static void quote(const char *s, char *buf, size_t n)
{
    size_t k = 0;
    buf[k++] = '"';
    for (size_t i = 0; s[i]; i++) {
        unsigned char c = (unsigned char)s[i];
        char piece[8];
        if (c == '"' || c == '\\')
            snprintf(piece, sizeof piece, "\\%c", c);
        else if (c < 0x20)
            snprintf(piece, sizeof piece, "\\u%04x", c);
        else
            piece[0] = (char)c, piece[1] = '\0';
        size_t len = strlen(piece);
        /* After this piece there must be room for the closing quote and
         * the NUL, and for "..." too unless it is the last one. */
        if (i == 40 || k + len + (s[i + 1] ? 5 : 2) > n) {
            memcpy(buf + k, "...", 3);
            k += 3;
            break;
        }
        memcpy(buf + k, piece, len);
        k += len;
    }
    buf[k++] = '"';
    buf[k] = '\0';
}

static void describe_value(const cJSON *v, char *buf, size_t n)
{
    char tmp[64];
    if (cJSON_IsNumber(v)) {
        if (isfinite(v->valuedouble))
            gp_job_format_number(v->valuedouble, buf, n);
        else
            snprintf(buf, n, "%s", v->valuedouble > 0 ? "a number too large for a double"
                                                      : "a number too large (negative) for a double");
    } else if (cJSON_IsString(v)) {
        quote(v->valuestring, tmp, sizeof tmp);
        snprintf(buf, n, "string %s", tmp);
    } else if (cJSON_IsBool(v)) {
        snprintf(buf, n, "%s", cJSON_IsTrue(v) ? "true" : "false");
    } else if (cJSON_IsNull(v)) {
        snprintf(buf, n, "null");
    } else if (cJSON_IsObject(v)) {
        snprintf(buf, n, "an object");
    } else if (cJSON_IsArray(v)) {
        snprintf(buf, n, "an array");
    } else {
        snprintf(buf, n, "an unreadable value");
    }
}


static void describe_bounds(const gp_job_field *f, char *buf, size_t n)
{
    char lo[32], hi[32];
    int integer = f->type == GP_FIELD_INTEGER;
    const char *what = integer ? "an integer" : "a number";
    int has_lo = !isnan(f->min), has_hi = !isnan(f->max) && !f->max_implicit;
    if (has_lo)
        gp_job_format_number(f->min, lo, sizeof lo);
    if (has_hi)
        gp_job_format_number(f->max, hi, sizeof hi);
    if (has_lo && has_hi && integer && !f->min_exclusive && !f->max_exclusive)
        snprintf(buf, n, "%s %s..%s", what, lo, hi);
    else if (has_lo && has_hi)
        snprintf(buf, n, "%s %s %s and %s %s", what, f->min_exclusive ? ">" : ">=", lo,
                 f->max_exclusive ? "<" : "<=", hi);
    else if (has_lo)
        snprintf(buf, n, "%s %s %s", what, f->min_exclusive ? ">" : ">=", lo);
    else if (has_hi)
        snprintf(buf, n, "%s %s %s", what, f->max_exclusive ? "<" : "<=", hi);
    else
        snprintf(buf, n, "%s", what);
}

static void child_path(char *buf, const char *parent, const char *key)
{
    snprintf(buf, GP_PATH_MAX, "%s.%s", parent, key);
}

/* "$.barostat.pdamp" for the row of barostat.pdamp. */
static void field_path(char *buf, const gp_job_field *f)
{
    child_path(buf, "$", f->path);
}

/* Whether f is a key of the object `parent` (NULL: of the job itself). */
static int in_object(const gp_job_field *parent, const gp_job_field *f)
{
    return parent ? gp_job_field_is_child(parent, f) : strchr(f->path, '.') == NULL;
}

static const cJSON *item(const cJSON *obj, const gp_job_field *f)
{
    return cJSON_GetObjectItemCaseSensitive(obj, gp_job_field_key(f));
}

static void *member(gp_job *job, const gp_job_field *f)
{
    return (char *)job + f->offset;
}

static const void *const_member(const gp_job *job, const gp_job_field *f)
{
    return (const char *)job + f->offset;
}

static void store_number(gp_job *job, const gp_job_field *f, double x)
{
    switch (f->store) {
    case GP_STORE_DOUBLE:
        *(double *)member(job, f) = x;
        break;
    case GP_STORE_INT:
        *(int *)member(job, f) = (int)x;
        break;
    case GP_STORE_ULONG:
        *(unsigned long *)member(job, f) = (unsigned long)x;
        break;
    case GP_STORE_NONE:
    case GP_STORE_STRING:
        break;
    }
}

static double number_of(const gp_job *job, const gp_job_field *f)
{
    switch (f->store) {
    case GP_STORE_DOUBLE:
        return *(const double *)const_member(job, f);
    case GP_STORE_INT:
        return *(const int *)const_member(job, f);
    case GP_STORE_ULONG:
        return (double)*(const unsigned long *)const_member(job, f);
    case GP_STORE_NONE:
    case GP_STORE_STRING:
        break;
    }
    return 0;
}

/* ---- readers ----------------------------------------------------------- */

/* obj must be an object whose keys are all rows of `parent` (NULL: the
 * job's own keys), each at most once. */
static int check_object(gp_reader *r, const cJSON *obj, const char *path, const gp_job_field *parent)
{
    char got[96], key[64], list[256];
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    if (!cJSON_IsObject(obj)) {
        describe_value(obj, got, sizeof got);
        return fail(r, path, "must be an object, got %s", got);
    }
    for (const cJSON *c = obj->child; c; c = c->next) {
        const char *name = c->string ? c->string : "";
        int known = 0;
        for (size_t i = 0; i < nf; i++)
            known |= in_object(parent, &fields[i]) && strcmp(name, gp_job_field_key(&fields[i])) == 0;
        if (!known) {
            size_t k = 0;
            list[0] = '\0';
            for (size_t i = 0; i < nf && k < sizeof list; i++)
                if (in_object(parent, &fields[i]))
                    k += (size_t)snprintf(list + k, sizeof list - k, "%s%s", k ? ", " : "",
                                          gp_job_field_key(&fields[i]));
            quote(name, key, sizeof key);
            return fail(r, path, "unknown key %s (allowed: %s)", key, list);
        }
        for (const cJSON *d = obj->child; d != c; d = d->next)
            if (d->string && strcmp(d->string, name) == 0) {
                char p[GP_PATH_MAX];
                child_path(p, path, name);
                return fail(r, p, "duplicate key");
            }
    }
    return 0;
}

/* v (present) as a number within f's range. */
static int read_number(gp_reader *r, const cJSON *v, const gp_job_field *f, double *out)
{
    char p[GP_PATH_MAX], want[96], got[96];
    field_path(p, f);
    describe_bounds(f, want, sizeof want);
    describe_value(v, got, sizeof got);
    if (f->word && cJSON_IsString(v) && strcmp(v->valuestring, f->word) == 0) {
        *out = f->word_value;
        return 0;
    }
    if (f->word) {
        size_t k = strlen(want);
        snprintf(want + k, sizeof want - k, " or \"%s\"", f->word);
    }
    if (!cJSON_IsNumber(v))
        return fail(r, p, "must be %s, got %s", want, got);
    double x = v->valuedouble;
    if (!isfinite(x))
        return fail(r, p, "must be %s, got %s", want, got);
    if (f->type == GP_FIELD_INTEGER && x != floor(x))
        return fail(r, p, "must be %s, got %s (not an integer)", want, got);
    int low = !isnan(f->min) && (f->min_exclusive ? !(x > f->min) : !(x >= f->min));
    int high = !isnan(f->max) && (f->max_exclusive ? !(x < f->max) : !(x <= f->max));
    if (low || (high && !f->max_implicit))
        return fail(r, p, "must be %s, got %s", want, got);
    if (high) {
        char hi[32];
        gp_job_format_number(f->max, hi, sizeof hi);
        return fail(r, p, "must be %s, at most %s, got %s", want, hi, got);
    }
    *out = x == 0 ? 0.0 : x; /* -0 reads as 0: one value, one job, one echo (its identity) */
    return 0;
}

/* "I, II, III" for names[i] of every i with bit i set in `bits` (all when bits is ~0u). */
static void list_names(const char *const *names, int count, unsigned bits, char *buf, size_t n)
{
    size_t k = 0;
    buf[0] = '\0';
    for (int i = 0; i < count && k < n; i++)
        if (bits & (1u << i))
            k += (size_t)snprintf(buf + k, n - k, "%s%s", k ? ", " : "", names[i]);
}

/* v (present) as one of f's names; *out gets its index. */
static int read_enum(gp_reader *r, const cJSON *v, const gp_job_field *f, int *out)
{
    char p[GP_PATH_MAX], got[96], list[128];
    list_names(f->names, f->n_names, ~0u, list, sizeof list);
    field_path(p, f);
    if (!cJSON_IsString(v)) {
        describe_value(v, got, sizeof got);
        return fail(r, p, "must be a string (%s), got %s", list, got);
    }
    for (int i = 0; i < f->n_names; i++)
        if (strcmp(v->valuestring, f->names[i]) == 0) {
            *out = i;
            return 0;
        }
    quote(v->valuestring, got, sizeof got);
    return fail(r, p, "unknown %s %s (expected %s)", f->what, got, list);
}

/* v (present) as true or false: *out 1 or 0. */
static int read_bool(gp_reader *r, const cJSON *v, const gp_job_field *f, int *out)
{
    char p[GP_PATH_MAX], got[96];
    field_path(p, f);
    if (!cJSON_IsBool(v)) {
        describe_value(v, got, sizeof got);
        return fail(r, p, "must be true or false, got %s", got);
    }
    *out = cJSON_IsTrue(v);
    return 0;
}

/* v (present) as a file path: a non-empty string.  *out points into the
 * cJSON tree; gp_job_parse copies it once the whole job passed. */
static int read_path(gp_reader *r, const cJSON *v, const gp_job_field *f, const char **out)
{
    char p[GP_PATH_MAX], got[96];
    field_path(p, f);
    if (!cJSON_IsString(v) || v->valuestring[0] == '\0') {
        describe_value(v, got, sizeof got);
        return fail(r, p, "must be a non-empty string (a file path), got %s", got);
    }
    size_t chars = gp_limit_utf8_chars(v->valuestring);
    if (chars > GP_LIMIT_STRING_CHARS)
        return fail(r, p, "must be at most %d characters, got %zu", GP_LIMIT_STRING_CHARS, chars);
    *out = v->valuestring;
    return 0;
}

/* The message for an absent required field. */
static int fail_missing(gp_reader *r, const gp_job_field *f)
{
    char p[GP_PATH_MAX], want[128];
    field_path(p, f);
    switch (f->type) {
    case GP_FIELD_OBJECT:
        return fail(r, p, "missing required key (%s)", f->doc);
    case GP_FIELD_ENUM:
        list_names(f->names, f->n_names, ~0u, want, sizeof want);
        return fail(r, p, "missing required key (a %s: %s)", f->what, want);
    case GP_FIELD_NUMBER:
    case GP_FIELD_INTEGER:
    case GP_FIELD_PATH:
    case GP_FIELD_BOOLEAN:
        break;
    }
    describe_bounds(f, want, sizeof want);
    return fail(r, p, "missing required key (%s)", want);
}

/* ---- rules between fields ------------------------------------------------ */

/* Defaults computed from other fields (rows GP_FIELD_DEFAULT_DERIVED), which
 * come earlier in the table. */
static void derived_default(const gp_job_field *f, gp_job *job)
{
    if (strcmp(f->path, "protocol.p_unjam") == 0)
        job->protocol.p_unjam = GP_DEFAULT_P_UNJAM_FRACTION * job->protocol.p_initial;
    else if (strcmp(f->path, "threads") == 0)
        job->threads = 0; /* not said: granpack-solve decides */
    else if (strcmp(f->path, "output.coarse_series") == 0)
        job->coarse_series = -1; /* not said: check_costs decides, from the result's size */
}

/* Comparisons of a field, just read or defaulted, with earlier ones. */
static int check_after(gp_reader *r, const gp_job_field *f, const gp_job *job)
{
    const gp_protocol *pr = &job->protocol;
    char a[32], b[32];
    if (strcmp(f->path, "protocol.p_initial") == 0 && pr->method != GP_METHOD_I && pr->method != GP_METHOD_V &&
        !(pr->p_initial > pr->pressure)) {
        gp_job_format_number(pr->p_initial, a, sizeof a);
        gp_job_format_number(pr->pressure, b, sizeof b);
        return fail(r, "$.protocol.p_initial", "must be > pressure (%s) for method %s, got %s", b,
                    gp_method_name(pr->method), a);
    }
    if (strcmp(f->path, "protocol.p_unjam") == 0 && !(pr->p_unjam < pr->p_initial)) {
        gp_job_format_number(pr->p_unjam, a, sizeof a);
        gp_job_format_number(pr->p_initial, b, sizeof b);
        return fail(r, "$.protocol.p_unjam", "must be < p_initial (%s), got %s", b, a);
    }
    /* At most a row or a frame a step: an interval shorter than dt (1e-300
     * was taken, and wrote a frame every step: 6.9 GB for 80 spheres). */
    const double *interval = strcmp(f->path, "output.trajectory_interval") == 0    ? &job->trajectory_interval
                             : strcmp(f->path, "output.time_series_interval") == 0 ? &job->time_series_interval
                                                                                   : NULL;
    if (interval && !(*interval >= job->dt)) {
        gp_job_format_number(*interval, a, sizeof a);
        gp_job_format_number(job->dt, b, sizeof b);
        char p[GP_PATH_MAX];
        field_path(p, f);
        return fail(r, p, "must be at least dt (%s): one %s a step at most, got %s", b,
                    interval == &job->trajectory_interval ? "frame" : "row", a);
    }
    /* A held stage ends jammed at or after its hold, within max_time: a
     * hold that long could never end.  The longest hold of hold_pressure_time
     * is at the lowest target: p_initial in method V (its only pressure
     * stage), else pressure. */
    const gp_jamming *jm = &job->jamming;
    const char *lowest = pr->method == GP_METHOD_V ? "p_initial" : "pressure";
    double p_lowest = pr->method == GP_METHOD_V ? pr->p_initial : pr->pressure;
    if (strcmp(f->path, "jamming.hold_time") == 0 && !(jm->hold_time < jm->max_time)) {
        gp_job_format_number(jm->hold_time, a, sizeof a);
        gp_job_format_number(jm->max_time, b, sizeof b);
        return fail(r, "$.jamming.hold_time", "must be < jamming.max_time (%s), got %s", b, a);
    }
    if (strcmp(f->path, "jamming.hold_pressure_time") == 0 && !(gp_job_stage_hold(job, p_lowest) < jm->max_time)) {
        char p[32], hold[32];
        gp_job_format_number(jm->hold_pressure_time, a, sizeof a);
        gp_job_format_number(jm->max_time, b, sizeof b);
        gp_job_format_number(p_lowest, p, sizeof p);
        gp_job_format_number(jm->hold_pressure_time / p_lowest, hold, sizeof hold);
        return fail(r, "$.jamming.hold_pressure_time", "holds the stage at protocol.%s %s for %s tau "
                    "(hold_pressure_time / %s), which must be < jamming.max_time (%s): got %s", lowest, p, hold,
                    lowest, b, a);
    }
    return 0;
}

/* A method-dependent key its method does not take, of object o. */
static int check_method_keys(gp_reader *r, const cJSON *o, const gp_job_field *parent, gp_method m)
{
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    const gp_job_field *method = gp_job_field_find("protocol.method");
    char p[GP_PATH_MAX], list[64];
    for (size_t i = 0; i < nf; i++) {
        const gp_job_field *f = &fields[i];
        if (in_object(parent, f) && f->methods && !(f->methods & GP_METHOD_BIT(m)) && item(o, f)) {
            field_path(p, f);
            list_names(method->names, method->n_names, f->methods, list, sizeof list);
            return fail(r, p, "not allowed for method %s (only for %s)", gp_method_name(m), list);
        }
    }
    return 0;
}

/* At most one of the choice rows of object o (with the object's path). */
static int check_choice(gp_reader *r, const cJSON *o, const char *path, const gp_job_field *parent)
{
    size_t nf, given = 0, k = 0, count = 0, seen = 0;
    const gp_job_field *fields = gp_job_fields(&nf);
    char list[128];
    for (size_t i = 0; i < nf; i++)
        if (in_object(parent, &fields[i]) && fields[i].choice)
            count++, given += item(o, &fields[i]) != NULL;
    if (given <= 1)
        return 0;
    list[0] = '\0';
    for (size_t i = 0; i < nf && k < sizeof list; i++)
        if (in_object(parent, &fields[i]) && fields[i].choice) {
            seen++;
            k += (size_t)snprintf(list + k, sizeof list - k, "%s%s", seen == 1 ? "" : seen == count ? " and " : ", ",
                                  gp_job_field_key(&fields[i]));
        }
    return fail(r, path, "give at most one of %s, not both", list);
}

/* A field given without the one it requires, in object o. */
static int check_requires(gp_reader *r, const cJSON *o, const gp_job_field *parent)
{
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    char p[GP_PATH_MAX], q[GP_PATH_MAX];
    for (size_t i = 0; i < nf; i++) {
        const gp_job_field *f = &fields[i], *needed = gp_job_field_find(f->requires);
        if (in_object(parent, f) && needed && item(o, f) && !item(o, needed)) {
            field_path(p, f);
            field_path(q, needed);
            return fail(r, p, "given without %s", q);
        }
    }
    return 0;
}

/* ---- the job ------------------------------------------------------------- */

/* One field of o (any type but an object) into job: read, or defaulted. */
static int read_field(gp_reader *r, const cJSON *o, const gp_job_field *f, gp_job *job)
{
    const cJSON *v = item(o, f);
    if (v == NULL) {
        if (f->required)
            return fail_missing(r, f);
        if (f->default_kind == GP_FIELD_DEFAULT_VALUE)
            store_number(job, f, f->default_value);
        else if (f->default_kind == GP_FIELD_DEFAULT_DERIVED)
            derived_default(f, job);
        return check_after(r, f, job);
    }
    double x = 0;
    int index = 0;
    const char *s = NULL;
    switch (f->type) {
    case GP_FIELD_NUMBER:
    case GP_FIELD_INTEGER:
        if (read_number(r, v, f, &x))
            return -1;
        store_number(job, f, x);
        break;
    case GP_FIELD_ENUM:
        if (read_enum(r, v, f, &index))
            return -1;
        *(int *)member(job, f) = index;
        break;
    case GP_FIELD_PATH:
        if (read_path(r, v, f, &s))
            return -1;
        *(char **)member(job, f) = (char *)s; /* into the tree until gp_job_parse copies it */
        break;
    case GP_FIELD_BOOLEAN:
        if (read_bool(r, v, f, &index))
            return -1;
        *(int *)member(job, f) = index;
        break;
    case GP_FIELD_OBJECT:
        break;
    }
    if (f->choice)
        job->kinetic_kind = (gp_kinetic_kind)f->choice;
    return check_after(r, f, job);
}

/* The fields of object o (the job's own when parent is NULL), in table
 * order; o was checked by check_object. */
static int read_fields(gp_reader *r, const cJSON *o, const char *path, const gp_job_field *parent, gp_job *job)
{
    static const cJSON empty = {0}; /* an absent optional object: every field its default */
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    int methods_checked = 0, choice_checked = 0;
    for (size_t i = 0; i < nf; i++) {
        const gp_job_field *f = &fields[i];
        if (!in_object(parent, f))
            continue;
        if (f->type == GP_FIELD_OBJECT) {
            char p[GP_PATH_MAX];
            const cJSON *child = item(o, f);
            field_path(p, f);
            if (child == NULL && f->required)
                return fail_missing(r, f);
            if (child && check_object(r, child, p, f))
                return -1;
            if (read_fields(r, child ? child : &empty, p, f, job))
                return -1;
            continue;
        }
        /* The method comes first: a key it does not take is refused before any is read. */
        if (f->methods && !methods_checked++ && check_method_keys(r, o, parent, job->protocol.method))
            return -1;
        if (f->methods && !(f->methods & GP_METHOD_BIT(job->protocol.method)))
            continue; /* stays 0 */
        if (f->choice && !choice_checked++ && check_choice(r, o, path, parent))
            return -1;
        if (read_field(r, o, f, job))
            return -1;
    }
    return check_requires(r, o, parent);
}

static void line_column(const char *text, const char *at, int *line, int *col)
{
    *line = *col = 1;
    for (const char *p = text; p < at && *p; p++) {
        if (*p == '\n') {
            ++*line;
            *col = 1;
        } else {
            ++*col;
        }
    }
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* End of the JSON number (RFC 8259 grammar) starting at p, or NULL when the
 * text there is not one. */
static const char *json_number_end(const char *p)
{
    if (*p == '-')
        p++;
    if (*p == '0')
        p++;
    else if (is_digit(*p))
        while (is_digit(*p))
            p++;
    else
        return NULL;
    if (*p == '.') {
        if (!is_digit(*++p))
            return NULL;
        while (is_digit(*p))
            p++;
    }
    if (*p == 'e' || *p == 'E') {
        p++;
        if (*p == '+' || *p == '-')
            p++;
        if (!is_digit(*p))
            return NULL;
        while (is_digit(*p))
            p++;
    }
    return strchr("0123456789.eE+-", *p) && *p ? NULL : p;
}

/* cJSON reads numbers with strtod and so accepts "01" and "1."; JSON (and
 * the schema validator) do not.  Called on text cJSON accepted, where every
 * digit or '-' outside a string starts a number.  Returns the first bad
 * number, or NULL. */
static const char *bad_json_number(const char *text)
{
    for (const char *p = text; *p; p++) {
        if (*p == '"') {
            for (p++; *p && *p != '"'; p++)
                if (*p == '\\' && p[1])
                    p++;
            if (!*p)
                return NULL;
        } else if (*p == '-' || is_digit(*p)) {
            const char *end = json_number_end(p);
            if (end == NULL)
                return p;
            p = end - 1;
        }
    }
    return NULL;
}

/* "not valid JSON near line L, column C" for cJSON's error position. */
static int fail_syntax(gp_reader *r, const char *text, const char *at)
{
    int line, col;
    line_column(text, at, &line, &col);
    static const char *const non_numbers[] = {"NaN", "nan", "-NaN", "-nan", "Infinity", "-Infinity",
                                              "inf", "-inf", "Inf", "-Inf", NULL};
    for (int i = 0; non_numbers[i]; i++)
        if (strncmp(at, non_numbers[i], strlen(non_numbers[i])) == 0)
            return fail(r, NULL,
                        "not valid JSON near line %d, column %d: %s is not a JSON number "
                        "(JSON has no NaN or Infinity; give a finite number)",
                        line, col, non_numbers[i]);
    if (*at == '\0')
        return fail(r, NULL, "not valid JSON near line %d, column %d: unexpected end of input", line, col);
    return fail(r, NULL, "not valid JSON near line %d, column %d", line, col);
}

static char *dup_string(const char *s)
{
    if (s == NULL)
        return NULL;
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

/* The path rows still point into the cJSON tree after reading: each is
 * copied once the whole job passed.  After a failed copy every path is
 * either a copy or NULL, so gp_job_free can free them. */
static int copy_paths(gp_job *job)
{
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    int failed = 0;
    for (size_t i = 0; i < nf; i++) {
        if (fields[i].store != GP_STORE_STRING)
            continue;
        char **slot = member(job, &fields[i]);
        if (failed)
            *slot = NULL;
        else if (*slot && !(*slot = dup_string(*slot)))
            failed = 1;
    }
    return failed ? -1 : 0;
}

/* ---- what a job costs --------------------------------------------------- */

double gp_job_stage_steps(const gp_job *job)
{
    return ceil(job->jamming.max_time / job->dt);
}

double gp_job_steps_per_check(const gp_job *job)
{
    return fmax(1.0, round(job->jamming.check_interval / job->dt));
}

int gp_job_holds(const gp_job *job)
{
    return job->jamming.hold_time > 0.0 || job->jamming.hold_pressure_time > 0.0;
}

double gp_job_stage_hold(const gp_job *job, double p_target)
{
    const gp_jamming *jm = &job->jamming;
    if (isnan(p_target) || jm->hold_pressure_time == 0.0)
        return jm->hold_time;
    return fmax(jm->hold_time, jm->hold_pressure_time / p_target);
}

int gp_job_max_volume_steps(const gp_job *job)
{
    double n = ceil(1.0 / job->protocol.dphi);
    return n < GP_LIMIT_VOLUME_STEPS ? (int)n : GP_LIMIT_VOLUME_STEPS;
}

double gp_job_max_states(const gp_job *job)
{
    const gp_protocol *pr = &job->protocol;
    switch (pr->method) {
    case GP_METHOD_I:
        return 1;
    case GP_METHOD_II:
        return 2;
    case GP_METHOD_III:
        return pr->cycles;
    case GP_METHOD_IV:
        return pr->steps + 1.0;
    case GP_METHOD_V:
        return 1.0 + gp_job_max_volume_steps(job);
    }
    return 0;
}

/* The longest text job_run.c can print for a number (%.17g or cJSON's
 * integers and %1.17g: "-1.2345678901234567e-308"), with its comma. */
#define NUMBER_BYTES 25
/* A state less its histogram's numbers: its keys and punctuation (346
 * bytes today, 375 with a hold's time_jammed and phi_jammed, with the comma
 * after it), 28 numbers and a label of at most 31 characters
 * (gp_state.label). */
#define STATE_FIXED_BYTES (512 + 28 * NUMBER_BYTES + 31)
/* A result less the job echo and the states: its keys and the version
 * (211 bytes today), 7 numbers, and "error" and "protocol_end" (at most 255
 * characters each, gp_outcome; 6 bytes for a character cJSON escapes), and
 * the newline at the end. */
#define RESULT_FIXED_BYTES (512 + 7 * NUMBER_BYTES + 2 * (6 * 255 + 2))

double gp_job_max_result_bytes(const gp_job *job)
{
    /* The echo exactly as the result prints it; if it cannot be made here,
     * what two paths of the longest strings could take. */
    double echo = 2048.0 + 2.0 * (6.0 * GP_LIMIT_STRING_CHARS + 2.0);
    cJSON *e = gp_job_to_json(job);
    char *text = e ? cJSON_PrintUnformatted(e) : NULL;
    if (text)
        echo = (double)strlen(text);
    free(text);
    cJSON_Delete(e);
    double state = STATE_FIXED_BYTES + (2.0 * job->histogram_bins + 1.0) * NUMBER_BYTES;
    if (job->coarse_series > 0)
        state += gp_job_max_coarse_bytes(job);
    return RESULT_FIXED_BYTES + echo + gp_job_max_states(job) * state;
}

/* A state's coarse_series object (job_run.c): its keys and punctuation, and
 * GP_COARSE_VALUES numbers a sample. */
#define COARSE_FIXED_BYTES 128

double gp_job_max_coarse_bytes(const gp_job *job)
{
    return COARSE_FIXED_BYTES +
           (double)gp_coarse_max_samples(gp_job_stage_steps(job)) * GP_COARSE_VALUES * NUMBER_BYTES;
}

/* output.coarse_series: its default for this job (on where the series fits
 * in the result, and off where it could take the result past its limit),
 * and a series asked for that does not fit refused.  The bound without the
 * series is taken with the field out of the echo, which it then adds at
 * most `,"coarse_series":false`. */
static int decide_coarse_series(gp_reader *r, gp_job *job)
{
    int given = job->coarse_series;
    job->coarse_series = job->coarse_series_default = 0;
    double with = gp_job_max_result_bytes(job) + 32.0 + gp_job_max_states(job) * gp_job_max_coarse_bytes(job);
    job->coarse_series_default = with <= GP_LIMIT_RESULT_BYTES;
    job->coarse_series = given < 0 ? job->coarse_series_default : given;
    if (given == 1 && !job->coarse_series_default)
        return fail(r, "$.output.coarse_series", "the series could take the result to %.0f bytes (%.0f states), "
                    "more than the %ld a result may have: set it false, or make fewer states", with,
                    gp_job_max_states(job), GP_LIMIT_RESULT_BYTES);
    return 0;
}

/* Limits that tie fields together, after every field is read: the time
 * steps and jamming checks of one stage (its detector keeps every check)
 * and the worst-case size of the result. */
static int check_costs(gp_reader *r, gp_job *job)
{
    char a[32], b[32];
    double steps = gp_job_stage_steps(job);
    if (!(steps <= GP_LIMIT_STAGE_STEPS)) {
        gp_job_format_number(steps, a, sizeof a);
        gp_job_format_number(GP_LIMIT_STAGE_STEPS, b, sizeof b);
        return fail(r, "$.jamming.max_time", "max_time / dt is %s time steps per stage, more than %s: lower "
                    "jamming.max_time or raise dt", a, b);
    }
    double checks = floor(steps / gp_job_steps_per_check(job));
    if (!(checks <= GP_LIMIT_STAGE_CHECKS)) {
        gp_job_format_number(checks, a, sizeof a);
        gp_job_format_number(GP_LIMIT_STAGE_CHECKS, b, sizeof b);
        return fail(r, "$.jamming.check_interval", "max_time / check_interval is %s jamming checks per stage, "
                    "more than %s: raise jamming.check_interval or lower jamming.max_time", a, b);
    }
    if (decide_coarse_series(r, job))
        return -1;
    double bytes = gp_job_max_result_bytes(job);
    if (bytes > GP_LIMIT_RESULT_BYTES) {
        const gp_protocol *pr = &job->protocol;
        const char *path = pr->method == GP_METHOD_III  ? "$.protocol.cycles"
                           : pr->method == GP_METHOD_IV ? "$.protocol.steps"
                           : pr->method == GP_METHOD_V  ? "$.protocol.dphi"
                                                        : "$.histogram_bins";
        const char *lower = pr->method == GP_METHOD_III  ? "lower protocol.cycles or histogram_bins"
                            : pr->method == GP_METHOD_IV ? "lower protocol.steps or histogram_bins"
                            : pr->method == GP_METHOD_V  ? "raise protocol.dphi or lower histogram_bins"
                                                         : "lower histogram_bins";
        return fail(r, path, "the result could take %.0f bytes (%.0f states of %d histogram bins), more than "
                    "the %ld a result may have: %s", bytes, gp_job_max_states(job), job->histogram_bins,
                    GP_LIMIT_RESULT_BYTES, lower);
    }
    return 0;
}

int gp_job_parse(const char *text, const char *source, gp_job *job, char *err, size_t errlen)
{
    gp_reader r = {source ? source : "job", err, errlen};
    const char *end = NULL;
    gp_job j;
    memset(&j, 0, sizeof j);
    memset(job, 0, sizeof *job);
    if (err && errlen)
        err[0] = '\0';
    if (text == NULL)
        return fail(&r, NULL, "no job text");
    int oom;
    cJSON *root = gp_input_parse_json(text, &end, &oom);
    if (root == NULL && oom) {
        fail(&r, NULL, "out of memory reading the job");
        return GP_JOB_NOMEM;
    }
    if (root == NULL)
        return fail_syntax(&r, text, end ? end : text);
    const char *bad = bad_json_number(text);
    if (bad) {
        int line, col;
        cJSON_Delete(root);
        line_column(text, bad, &line, &col);
        return fail(&r, NULL, "not valid JSON near line %d, column %d: malformed number (no leading zeros, "
                    "a digit after the point)", line, col);
    }
    int rc = check_object(&r, root, "$", NULL) || read_fields(&r, root, "$", NULL, &j) ? -1 : 0;
    if (rc == 0) {
        if (copy_paths(&j)) {
            gp_job_free(&j);
            fail(&r, NULL, "out of memory");
            rc = GP_JOB_NOMEM;
        } else if (check_costs(&r, &j)) {
            gp_job_free(&j);
            rc = -1;
        }
    }
    cJSON_Delete(root);
    if (rc == 0)
        *job = j;
    return rc;
}


/* ---- echo -------------------------------------------------------------- */

/* Echo builder: `ok` drops to 0 at the first allocation failure. */
typedef struct {
    int ok;
} gp_echo;

/* cJSON prints a double with %1.15g when that reads back within an epsilon
 * (not exactly), so 0.30000000000000004 would come back as 0.3, and seeds
 * above 2^31 lose digits: numbers go in as raw text from gp_job_format_number. */
static void add_double(gp_echo *e, cJSON *o, const char *key, double x)
{
    char buf[40];
    gp_job_format_number(x, buf, sizeof buf);
    if (o == NULL || cJSON_AddRawToObject(o, key, buf) == NULL)
        e->ok = 0;
}

static void add_string(gp_echo *e, cJSON *o, const char *key, const char *s)
{
    if (o == NULL || cJSON_AddStringToObject(o, key, s) == NULL)
        e->ok = 0;
}

static cJSON *add_object(gp_echo *e, cJSON *parent, const char *key)
{
    cJSON *o = cJSON_CreateObject();
    if (o && !cJSON_AddItemToObject(parent, key, o)) {
        cJSON_Delete(o);
        o = NULL;
    }
    if (o == NULL)
        e->ok = 0;
    return o;
}

/* A field's default for this job: its row's, or the one check_costs derived
 * (output.coarse_series). */
static double default_of(const gp_job *job, const gp_job_field *f)
{
    if (strcmp(f->path, "output.coarse_series") == 0)
        return job->coarse_series_default;
    return f->default_value;
}

/* Whether a field of late group g (job_fields.h) is not its default. */
static int late_group_used(int g, const gp_job *job)
{
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    for (size_t i = 0; i < nf; i++)
        if (fields[i].late_group == g && number_of(job, &fields[i]) != default_of(job, &fields[i]))
            return 1;
    return 0;
}

/* Whether the echo holds field f (not an object) of job: what gp_job_parse
 * would have read or defaulted, and nothing that is not part of the job. */
static int echoed(const gp_job_field *f, const gp_job *job)
{
    if (f->execution_only)
        return 0;
    if (f->late_group && !late_group_used(f->late_group, job))
        return 0;
    if (f->methods && !(f->methods & GP_METHOD_BIT(job->protocol.method)))
        return 0;
    if (f->choice && job->kinetic_kind != (gp_kinetic_kind)f->choice)
        return 0;
    if (f->store == GP_STORE_STRING && *(char *const *)const_member(job, f) == NULL)
        return 0;
    const gp_job_field *needed = gp_job_field_find(f->requires);
    return needed ? echoed(needed, job) : 1;
}

static void add_field(gp_echo *e, cJSON *o, const gp_job_field *f, const gp_job *job)
{
    const char *key = gp_job_field_key(f);
    int index;
    switch (f->type) {
    case GP_FIELD_NUMBER:
    case GP_FIELD_INTEGER:
        add_double(e, o, key, number_of(job, f));
        break;
    case GP_FIELD_ENUM:
        index = *(const int *)const_member(job, f);
        add_string(e, o, key, index >= 0 && index < f->n_names ? f->names[index] : "unknown");
        break;
    case GP_FIELD_PATH:
        add_string(e, o, key, *(char *const *)const_member(job, f));
        break;
    case GP_FIELD_BOOLEAN:
        if (o == NULL || cJSON_AddBoolToObject(o, key, *(const int *)const_member(job, f)) == NULL)
            e->ok = 0;
        break;
    case GP_FIELD_OBJECT:
        break;
    }
}

/* The fields of object `parent` (the job's own when NULL) into o, in table
 * order; an object none of whose fields is echoed is left out (output). */
static void add_fields(gp_echo *e, cJSON *o, const gp_job_field *parent, const gp_job *job)
{
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    for (size_t i = 0; i < nf; i++) {
        const gp_job_field *f = &fields[i];
        if (!in_object(parent, f))
            continue;
        if (f->type != GP_FIELD_OBJECT) {
            if (echoed(f, job))
                add_field(e, o, f, job);
            continue;
        }
        int any = 0;
        for (size_t k = 0; k < nf; k++)
            any |= gp_job_field_is_child(f, &fields[k]) && echoed(&fields[k], job);
        if (any)
            add_fields(e, add_object(e, o, gp_job_field_key(f)), f, job);
    }
}

cJSON *gp_job_to_json(const gp_job *job)
{
    gp_echo e = {1};
    cJSON *root = cJSON_CreateObject();
    if (root == NULL)
        return NULL;
    /* No threads (execution_only): the echo is the job's identity, and a run's
     * numbers do not depend on its thread count (a checkpoint resumes under any). */
    add_fields(&e, root, NULL, job);
    if (!e.ok) {
        cJSON_Delete(root);
        return NULL;
    }
    return root;
}

void gp_job_free(gp_job *job)
{
    if (job == NULL)
        return;
    size_t nf;
    const gp_job_field *fields = gp_job_fields(&nf);
    for (size_t i = 0; i < nf; i++)
        if (fields[i].store == GP_STORE_STRING) {
            char **slot = member(job, &fields[i]);
            free(*slot);
            *slot = NULL;
        }
}
