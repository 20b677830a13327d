/* job.c: the job JSON (schemas/job.schema.json) to and from gp_job.
 *
 * Parsing is strict: every key is known, every value has its type and range,
 * method-dependent protocol keys are present exactly when their method uses
 * them, and every error is one line "SOURCE: $.json.path: what is wrong".
 * Invariants: a job that gp_job_parse accepted echoes through gp_job_to_json
 * to text that parses back to an equal gp_job (numbers printed so that strtod
 * returns the same double) except for `threads`, which is not echoed, and
 * gp_job_parse allocates nothing on failure. */
#include "job.h"

#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_limits.h"

/* Defaults: docs/physics.md sections 1, 5 and 6 and the paper (dt = 0.02 tau,
 * phi0 = 0.05, Kn = Kt = 1, gamma_n = gamma_t = 0.5, delta_phi = 0.01). */
#define GP_DEFAULT_DT 0.02
#define GP_DEFAULT_PHI0 0.05
#define GP_DEFAULT_KN 1.0
#define GP_DEFAULT_KT 1.0
#define GP_DEFAULT_GAMMA_N 0.5
#define GP_DEFAULT_GAMMA_T 0.5
#define GP_DEFAULT_DPHI 0.01
#define GP_DEFAULT_P_UNJAM_FRACTION 1e-3 /* of p_initial */
/* Jamming detector (docs/physics.md section 5; thresholds chosen for this solver). */
#define GP_DEFAULT_KE_TOL 1e-4
#define GP_DEFAULT_STRESS_TOL 1e-2
#define GP_DEFAULT_SHEAR_TOL 1e-3
#define GP_DEFAULT_PHI_TOL 1e-4
#define GP_DEFAULT_CHECK_INTERVAL 10.0
#define GP_DEFAULT_WINDOW 200.0
#define GP_DEFAULT_MAX_TIME 2e5
/* Rattlers (docs/physics.md section 6): d + 1 = 4 frictionless, 2 frictional. */
#define GP_DEFAULT_Z_MIN_FRICTIONLESS 4
#define GP_DEFAULT_Z_MIN_FRICTIONAL 2
#define GP_DEFAULT_FRICTION_THRESHOLD 0.01
#define GP_DEFAULT_HISTOGRAM_BINS 20
#define GP_DEFAULT_TS_INTERVAL 10.0
/* cJSON stores numbers as doubles: larger seeds would not be read exactly. */
#define GP_SEED_MAX 9007199254740991.0 /* 2^53 - 1 */

#define GP_PATH_MAX 128

typedef struct {
    const char *source;
    char *err;
    size_t errlen;
} gp_reader;

/* Allowed range of one number; NAN for an open end.  hi_implicit: an upper
 * limit of the C type rather than of the physics, named only when exceeded. */
typedef struct {
    int integer;
    double lo;
    int lo_strict;
    double hi;
    int hi_strict;
    int hi_implicit;
} gp_bounds;

static const gp_bounds POSITIVE = {0, 0.0, 1, NAN, 0, 0};
static const gp_bounds NON_NEGATIVE = {0, 0.0, 0, NAN, 0, 0};
static const gp_bounds HALF_OPEN_FRACTION = {0, 0.0, 1, 0.5, 1, 0}; /* (0, 0.5) */
static const gp_bounds INT_NON_NEGATIVE = {1, 0.0, 0, INT_MAX, 0, 1};
static const gp_bounds INT_N_PARTICLES = {1, 2.0, 0, GP_LIMIT_PARTICLES, 0, 0};
static const gp_bounds INT_SEED = {1, 0.0, 0, GP_SEED_MAX, 0, 1};
static const gp_bounds INT_BINS = {1, 1.0, 0, GP_LIMIT_HISTOGRAM_BINS, 0, 0};
static const gp_bounds INT_CYCLES = {1, 1.0, 0, GP_LIMIT_CYCLES, 0, 0};
static const gp_bounds INT_STEPS = {1, 1.0, 0, GP_LIMIT_STEPS, 0, 0};
static const gp_bounds DPHI = {0, GP_LIMIT_DPHI_MIN, 0, 0.5, 1, 0};      /* [1e-4, 0.5) */
static const gp_bounds MAX_TIME = {0, 0.0, 1, GP_LIMIT_MAX_TIME, 0, 0}; /* (0, 1e8] */
static const gp_bounds INT_THREADS = {1, 1.0, 0, GP_JOB_MAX_THREADS, 0, 0};

static const char *const STRESS_NAMES[] = {"tri", "tri-couple", "ortho", "iso"};
static const char *const METHOD_NAMES[] = {"I", "II", "III", "IV", "V"};
static const char *const PLACEMENT_NAMES[] = {"nonoverlapping", "overlapping"};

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

/* Shortest decimal text that strtod reads back as exactly x; integers in
 * plain notation.  x must be finite. */
static void format_double(double x, char *buf, size_t n)
{
    if (x == floor(x) && fabs(x) <= GP_SEED_MAX + 1.0) {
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
            format_double(v->valuedouble, buf, n);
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

static void describe_bounds(const gp_bounds *b, char *buf, size_t n)
{
    char lo[32], hi[32];
    const char *what = b->integer ? "an integer" : "a number";
    int has_lo = !isnan(b->lo), has_hi = !isnan(b->hi) && !b->hi_implicit;
    if (has_lo)
        format_double(b->lo, lo, sizeof lo);
    if (has_hi)
        format_double(b->hi, hi, sizeof hi);
    if (has_lo && has_hi && b->integer && !b->lo_strict && !b->hi_strict)
        snprintf(buf, n, "%s %s..%s", what, lo, hi);
    else if (has_lo && has_hi)
        snprintf(buf, n, "%s %s %s and %s %s", what, b->lo_strict ? ">" : ">=", lo, b->hi_strict ? "<" : "<=", hi);
    else if (has_lo)
        snprintf(buf, n, "%s %s %s", what, b->lo_strict ? ">" : ">=", lo);
    else if (has_hi)
        snprintf(buf, n, "%s %s %s", what, b->hi_strict ? "<" : "<=", hi);
    else
        snprintf(buf, n, "%s", what);
}

static void child_path(char *buf, const char *parent, const char *key)
{
    snprintf(buf, GP_PATH_MAX, "%s.%s", parent, key);
}

/* ---- readers ----------------------------------------------------------- */

/* obj must be an object whose keys are all in `allowed` (NULL-terminated),
 * each at most once. */
static int check_object(gp_reader *r, const cJSON *obj, const char *path, const char *const *allowed)
{
    char got[96], key[64], list[256];
    if (!cJSON_IsObject(obj)) {
        describe_value(obj, got, sizeof got);
        return fail(r, path, "must be an object, got %s", got);
    }
    for (const cJSON *c = obj->child; c; c = c->next) {
        const char *name = c->string ? c->string : "";
        int known = 0;
        for (int i = 0; allowed[i]; i++)
            known |= strcmp(name, allowed[i]) == 0;
        if (!known) {
            size_t k = 0;
            list[0] = '\0';
            for (int i = 0; allowed[i] && k < sizeof list; i++)
                k += (size_t)snprintf(list + k, sizeof list - k, "%s%s", i ? ", " : "", allowed[i]);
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

/* Reads obj.key as a number within b.  Absent: *out = dflt when not
 * required, an error when required. */
static int read_number(gp_reader *r, const cJSON *obj, const char *path, const char *key, const gp_bounds *b,
                       int required, double dflt, double *out)
{
    char p[GP_PATH_MAX], want[96], got[96];
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    child_path(p, path, key);
    describe_bounds(b, want, sizeof want);
    if (v == NULL) {
        if (required)
            return fail(r, p, "missing required key (%s)", want);
        *out = dflt;
        return 0;
    }
    describe_value(v, got, sizeof got);
    if (!cJSON_IsNumber(v))
        return fail(r, p, "must be %s, got %s", want, got);
    double x = v->valuedouble;
    if (!isfinite(x))
        return fail(r, p, "must be %s, got %s", want, got);
    if (b->integer && x != floor(x))
        return fail(r, p, "must be %s, got %s (not an integer)", want, got);
    int low = !isnan(b->lo) && (b->lo_strict ? !(x > b->lo) : !(x >= b->lo));
    int high = !isnan(b->hi) && (b->hi_strict ? !(x < b->hi) : !(x <= b->hi));
    if (low || (high && !b->hi_implicit))
        return fail(r, p, "must be %s, got %s", want, got);
    if (high) {
        char hi[32];
        format_double(b->hi, hi, sizeof hi);
        return fail(r, p, "must be %s, at most %s, got %s", want, hi, got);
    }
    *out = x;
    return 0;
}

static int read_int(gp_reader *r, const cJSON *obj, const char *path, const char *key, const gp_bounds *b,
                    int required, int dflt, int *out)
{
    double x;
    if (read_number(r, obj, path, key, b, required, dflt, &x))
        return -1;
    *out = (int)x;
    return 0;
}

/* Reads obj.key as one of names[0..count-1]; returns its index in *out. */
static int read_enum(gp_reader *r, const cJSON *obj, const char *path, const char *key, const char *what,
                     const char *const *names, int count, int required, int dflt, int *out)
{
    char p[GP_PATH_MAX], got[96], list[128];
    size_t k = 0;
    list[0] = '\0';
    for (int i = 0; i < count; i++)
        k += (size_t)snprintf(list + k, sizeof list - k, "%s%s", i ? ", " : "", names[i]);
    child_path(p, path, key);
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (v == NULL) {
        if (required)
            return fail(r, p, "missing required key (a %s: %s)", what, list);
        *out = dflt;
        return 0;
    }
    if (!cJSON_IsString(v)) {
        describe_value(v, got, sizeof got);
        return fail(r, p, "must be a string (%s), got %s", list, got);
    }
    for (int i = 0; i < count; i++)
        if (strcmp(v->valuestring, names[i]) == 0) {
            *out = i;
            return 0;
        }
    quote(v->valuestring, got, sizeof got);
    return fail(r, p, "unknown %s %s (expected %s)", what, got, list);
}

/* Characters (code points) of UTF-8 text, as JSON Schema's maxLength counts
 * them: the bytes that do not continue a character. */
static size_t utf8_chars(const char *s)
{
    size_t n = 0;
    for (; *s; s++)
        n += ((unsigned char)*s & 0xc0) != 0x80;
    return n;
}

/* Reads an optional file path: a non-empty string, or absent (*out = NULL).
 * *out points into the cJSON tree; the caller copies it. */
static int read_path(gp_reader *r, const cJSON *obj, const char *path, const char *key, const char **out)
{
    char p[GP_PATH_MAX], got[96];
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    child_path(p, path, key);
    *out = NULL;
    if (v == NULL)
        return 0;
    if (!cJSON_IsString(v) || v->valuestring[0] == '\0') {
        describe_value(v, got, sizeof got);
        return fail(r, p, "must be a non-empty string (a file path), got %s", got);
    }
    size_t chars = utf8_chars(v->valuestring);
    if (chars > GP_LIMIT_STRING_CHARS)
        return fail(r, p, "must be at most %d characters, got %zu", GP_LIMIT_STRING_CHARS, chars);
    *out = v->valuestring;
    return 0;
}

/* ---- sections ---------------------------------------------------------- */

static int parse_barostat(gp_reader *r, const cJSON *root, gp_job *job)
{
    static const char *const keys[] = {"pdamp", "drag", "stress", NULL};
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "barostat");
    int stress = GP_STRESS_TRI;
    if (o == NULL)
        return fail(r, "$.barostat", "missing required key (an object with pdamp, drag, stress)");
    if (check_object(r, o, "$.barostat", keys) ||
        read_number(r, o, "$.barostat", "pdamp", &POSITIVE, 1, 0, &job->pdamp) ||
        read_number(r, o, "$.barostat", "drag", &NON_NEGATIVE, 1, 0, &job->drag) ||
        read_enum(r, o, "$.barostat", "stress", "stress mode", STRESS_NAMES, 4, 1, 0, &stress))
        return -1;
    job->stress = (gp_stress_mode)stress;
    return 0;
}

/* Which protocol keys a method uses: docs/physics.md section 5. */
static int method_uses(gp_method m, const char *key)
{
    if (strcmp(key, "pressure") == 0)
        return m != GP_METHOD_V;
    if (strcmp(key, "p_initial") == 0)
        return m != GP_METHOD_I;
    if (strcmp(key, "cycles") == 0)
        return m == GP_METHOD_III;
    if (strcmp(key, "steps") == 0)
        return m == GP_METHOD_IV;
    if (strcmp(key, "dphi") == 0 || strcmp(key, "p_unjam") == 0)
        return m == GP_METHOD_V;
    return 1;
}

static int check_method_keys(gp_reader *r, const cJSON *o, gp_method m)
{
    static const char *const used_by[] = {"pressure", "I, II, III, IV", "p_initial", "II, III, IV, V",
                                          "cycles",   "III",            "steps",     "IV",
                                          "dphi",     "V",              "p_unjam",   "V"};
    char p[GP_PATH_MAX];
    for (int i = 0; i < 12; i += 2) {
        const char *key = used_by[i];
        if (!method_uses(m, key) && cJSON_GetObjectItemCaseSensitive(o, key)) {
            child_path(p, "$.protocol", key);
            return fail(r, p, "not allowed for method %s (only for %s)", METHOD_NAMES[m], used_by[i + 1]);
        }
    }
    return 0;
}

static int parse_protocol(gp_reader *r, const cJSON *root, gp_protocol *pr)
{
    static const char *const keys[] = {"method", "pressure", "p_initial", "cycles", "steps", "dphi", "p_unjam", NULL};
    const char *path = "$.protocol";
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "protocol");
    int method = GP_METHOD_I;
    memset(pr, 0, sizeof *pr);
    if (o == NULL)
        return fail(r, path, "missing required key (an object with method and its parameters)");
    if (check_object(r, o, path, keys) ||
        read_enum(r, o, path, "method", "method", METHOD_NAMES, 5, 1, 0, &method))
        return -1;
    gp_method m = (gp_method)method;
    pr->method = m;
    if (check_method_keys(r, o, m))
        return -1;
    if (method_uses(m, "pressure") && read_number(r, o, path, "pressure", &POSITIVE, 1, 0, &pr->pressure))
        return -1;
    if (method_uses(m, "p_initial") && read_number(r, o, path, "p_initial", &POSITIVE, 1, 0, &pr->p_initial))
        return -1;
    if (m != GP_METHOD_I && m != GP_METHOD_V && !(pr->p_initial > pr->pressure)) {
        char pi[32], pf[32];
        format_double(pr->p_initial, pi, sizeof pi);
        format_double(pr->pressure, pf, sizeof pf);
        return fail(r, "$.protocol.p_initial", "must be > pressure (%s) for method %s, got %s", pf,
                    METHOD_NAMES[m], pi);
    }
    if (method_uses(m, "cycles") && read_int(r, o, path, "cycles", &INT_CYCLES, 1, 0, &pr->cycles))
        return -1;
    if (method_uses(m, "steps") && read_int(r, o, path, "steps", &INT_STEPS, 1, 0, &pr->steps))
        return -1;
    pr->dphi = 0.0;
    if (method_uses(m, "dphi") && read_number(r, o, path, "dphi", &DPHI, 0, GP_DEFAULT_DPHI, &pr->dphi))
        return -1;
    pr->p_unjam = 0.0;
    if (method_uses(m, "p_unjam")) {
        if (read_number(r, o, path, "p_unjam", &POSITIVE, 0, GP_DEFAULT_P_UNJAM_FRACTION * pr->p_initial,
                        &pr->p_unjam))
            return -1;
        if (!(pr->p_unjam < pr->p_initial)) {
            char pu[32], pi[32];
            format_double(pr->p_unjam, pu, sizeof pu);
            format_double(pr->p_initial, pi, sizeof pi);
            return fail(r, "$.protocol.p_unjam", "must be < p_initial (%s), got %s", pi, pu);
        }
    }
    return 0;
}

static int parse_initial(gp_reader *r, const cJSON *root, gp_job *job)
{
    static const char *const keys[] = {"placement", "kinetic_energy", "kinetic_pressure", NULL};
    const char *path = "$.initial";
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "initial");
    int placement = GP_PLACE_NONOVERLAPPING;
    job->placement = GP_PLACE_NONOVERLAPPING;
    job->kinetic_kind = GP_KIN_NONE;
    job->kinetic_value = 0.0;
    if (o == NULL)
        return 0;
    if (check_object(r, o, path, keys) ||
        read_enum(r, o, path, "placement", "placement", PLACEMENT_NAMES, 2, 0, GP_PLACE_NONOVERLAPPING, &placement))
        return -1;
    job->placement = (gp_placement)placement;
    int has_e = cJSON_GetObjectItemCaseSensitive(o, "kinetic_energy") != NULL;
    int has_p = cJSON_GetObjectItemCaseSensitive(o, "kinetic_pressure") != NULL;
    if (has_e && has_p)
        return fail(r, path, "give at most one of kinetic_energy and kinetic_pressure, not both");
    if (has_e) {
        job->kinetic_kind = GP_KIN_ENERGY;
        return read_number(r, o, path, "kinetic_energy", &NON_NEGATIVE, 1, 0, &job->kinetic_value);
    }
    if (has_p) {
        job->kinetic_kind = GP_KIN_PRESSURE;
        return read_number(r, o, path, "kinetic_pressure", &NON_NEGATIVE, 1, 0, &job->kinetic_value);
    }
    return 0;
}

static int parse_jamming(gp_reader *r, const cJSON *root, gp_jamming *j)
{
    static const char *const keys[] = {"ke_tol", "stress_tol", "shear_tol", "phi_tol", "check_interval", "window", "max_time", NULL};
    const char *path = "$.jamming";
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "jamming");
    const cJSON empty = {0};
    if (o == NULL)
        o = &empty; /* every default */
    else if (check_object(r, o, path, keys))
        return -1;
    return read_number(r, o, path, "ke_tol", &POSITIVE, 0, GP_DEFAULT_KE_TOL, &j->ke_tol) ||
                   read_number(r, o, path, "stress_tol", &POSITIVE, 0, GP_DEFAULT_STRESS_TOL, &j->stress_tol) ||
                   read_number(r, o, path, "shear_tol", &POSITIVE, 0, GP_DEFAULT_SHEAR_TOL, &j->shear_tol) ||
                   read_number(r, o, path, "phi_tol", &POSITIVE, 0, GP_DEFAULT_PHI_TOL, &j->phi_tol) ||
                   read_number(r, o, path, "check_interval", &POSITIVE, 0, GP_DEFAULT_CHECK_INTERVAL,
                               &j->check_interval) ||
                   read_number(r, o, path, "window", &POSITIVE, 0, GP_DEFAULT_WINDOW, &j->window) ||
                   read_number(r, o, path, "max_time", &MAX_TIME, 0, GP_DEFAULT_MAX_TIME, &j->max_time)
               ? -1
               : 0;
}

static int parse_rattlers(gp_reader *r, const cJSON *root, gp_rattler_rule *rr)
{
    static const char *const keys[] = {"z_min_frictionless", "z_min_frictional", "friction_threshold", NULL};
    const char *path = "$.rattlers";
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "rattlers");
    const cJSON empty = {0};
    if (o == NULL)
        o = &empty;
    else if (check_object(r, o, path, keys))
        return -1;
    return read_int(r, o, path, "z_min_frictionless", &INT_NON_NEGATIVE, 0, GP_DEFAULT_Z_MIN_FRICTIONLESS,
                    &rr->z_min_frictionless) ||
                   read_int(r, o, path, "z_min_frictional", &INT_NON_NEGATIVE, 0, GP_DEFAULT_Z_MIN_FRICTIONAL,
                            &rr->z_min_frictional) ||
                   read_number(r, o, path, "friction_threshold", &NON_NEGATIVE, 0, GP_DEFAULT_FRICTION_THRESHOLD,
                               &rr->friction_threshold)
               ? -1
               : 0;
}

/* The two paths are returned pointing into the tree; copied once all else passed. */
static int parse_output(gp_reader *r, const cJSON *root, gp_job *job, const char **ts, const char **fd)
{
    static const char *const keys[] = {"time_series", "time_series_interval", "final_data", NULL};
    const char *path = "$.output";
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "output");
    *ts = *fd = NULL;
    job->time_series_interval = GP_DEFAULT_TS_INTERVAL;
    if (o == NULL)
        return 0;
    if (check_object(r, o, path, keys) || read_path(r, o, path, "time_series", ts) ||
        read_number(r, o, path, "time_series_interval", &POSITIVE, 0, GP_DEFAULT_TS_INTERVAL,
                    &job->time_series_interval) ||
        read_path(r, o, path, "final_data", fd))
        return -1;
    /* Without a time series the interval would be silently lost on echo. */
    if (*ts == NULL && cJSON_GetObjectItemCaseSensitive(o, "time_series_interval"))
        return fail(r, "$.output.time_series_interval", "given without $.output.time_series");
    return 0;
}

static int parse_root(gp_reader *r, const cJSON *root, gp_job *job, const char **ts, const char **fd)
{
    static const char *const keys[] = {"n_particles", "seed",    "friction", "barostat", "protocol",
                                       "dt",          "phi0",    "kn",       "kt",       "gamma_n",
                                       "gamma_t",     "initial", "jamming",  "rattlers", "histogram_bins",
                                       "output",      "threads", NULL};
    double seed;
    if (check_object(r, root, "$", keys) ||
        read_int(r, root, "$", "n_particles", &INT_N_PARTICLES, 1, 0, &job->n_particles) ||
        read_number(r, root, "$", "seed", &INT_SEED, 1, 0, &seed) ||
        read_number(r, root, "$", "friction", &NON_NEGATIVE, 1, 0, &job->friction) ||
        parse_barostat(r, root, job) || parse_protocol(r, root, &job->protocol) ||
        read_number(r, root, "$", "dt", &POSITIVE, 0, GP_DEFAULT_DT, &job->dt) ||
        read_number(r, root, "$", "phi0", &HALF_OPEN_FRACTION, 0, GP_DEFAULT_PHI0, &job->phi0) ||
        read_number(r, root, "$", "kn", &POSITIVE, 0, GP_DEFAULT_KN, &job->kn) ||
        read_number(r, root, "$", "kt", &POSITIVE, 0, GP_DEFAULT_KT, &job->kt) ||
        read_number(r, root, "$", "gamma_n", &POSITIVE, 0, GP_DEFAULT_GAMMA_N, &job->gamma_n) ||
        read_number(r, root, "$", "gamma_t", &POSITIVE, 0, GP_DEFAULT_GAMMA_T, &job->gamma_t) ||
        parse_initial(r, root, job) || parse_jamming(r, root, &job->jamming) ||
        parse_rattlers(r, root, &job->rattlers) ||
        read_int(r, root, "$", "histogram_bins", &INT_BINS, 0, GP_DEFAULT_HISTOGRAM_BINS, &job->histogram_bins) ||
        parse_output(r, root, job, ts, fd) ||
        read_int(r, root, "$", "threads", &INT_THREADS, 0, 0, &job->threads))
        return -1;
    job->seed = (unsigned long)seed;
    return 0;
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

/* ---- what a job costs --------------------------------------------------- */

double gp_job_stage_steps(const gp_job *job)
{
    return ceil(job->jamming.max_time / job->dt);
}

double gp_job_steps_per_check(const gp_job *job)
{
    return fmax(1.0, round(job->jamming.check_interval / job->dt));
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
 * bytes today, with the comma after it), 26 numbers and a label of at most
 * 31 characters (gp_state.label). */
#define STATE_FIXED_BYTES (512 + 26 * NUMBER_BYTES + 31)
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
    return RESULT_FIXED_BYTES + echo + gp_job_max_states(job) * state;
}

/* Limits that tie fields together, after every field is read: the time
 * steps and jamming checks of one stage (its detector keeps every check)
 * and the worst-case size of the result. */
static int check_costs(gp_reader *r, const gp_job *job)
{
    char a[32], b[32];
    double steps = gp_job_stage_steps(job);
    if (!(steps <= GP_LIMIT_STAGE_STEPS)) {
        format_double(steps, a, sizeof a);
        format_double(GP_LIMIT_STAGE_STEPS, b, sizeof b);
        return fail(r, "$.jamming.max_time", "max_time / dt is %s time steps per stage, more than %s: lower "
                    "jamming.max_time or raise dt", a, b);
    }
    double checks = floor(steps / gp_job_steps_per_check(job));
    if (!(checks <= GP_LIMIT_STAGE_CHECKS)) {
        format_double(checks, a, sizeof a);
        format_double(GP_LIMIT_STAGE_CHECKS, b, sizeof b);
        return fail(r, "$.jamming.check_interval", "max_time / check_interval is %s jamming checks per stage, "
                    "more than %s: raise jamming.check_interval or lower jamming.max_time", a, b);
    }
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
    const char *end = NULL, *ts = NULL, *fd = NULL;
    gp_job j;
    memset(&j, 0, sizeof j);
    memset(job, 0, sizeof *job);
    if (err && errlen)
        err[0] = '\0';
    if (text == NULL)
        return fail(&r, NULL, "no job text");
    cJSON *root = cJSON_ParseWithOpts(text, &end, 1);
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
    int rc = parse_root(&r, root, &j, &ts, &fd);
    if (rc == 0) {
        j.time_series_path = dup_string(ts);
        j.final_data_path = dup_string(fd);
        if ((ts && !j.time_series_path) || (fd && !j.final_data_path)) {
            gp_job_free(&j);
            rc = fail(&r, NULL, "out of memory");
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
 * above 2^31 lose digits: numbers go in as raw text from format_double. */
static void add_double(gp_echo *e, cJSON *o, const char *key, double x)
{
    char buf[40];
    format_double(x, buf, sizeof buf);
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

static void protocol_to_json(gp_echo *e, cJSON *o, const gp_protocol *pr)
{
    add_string(e, o, "method", gp_method_name(pr->method));
    if (method_uses(pr->method, "pressure"))
        add_double(e, o, "pressure", pr->pressure);
    if (method_uses(pr->method, "p_initial"))
        add_double(e, o, "p_initial", pr->p_initial);
    if (method_uses(pr->method, "cycles"))
        add_double(e, o, "cycles", pr->cycles);
    if (method_uses(pr->method, "steps"))
        add_double(e, o, "steps", pr->steps);
    if (method_uses(pr->method, "dphi"))
        add_double(e, o, "dphi", pr->dphi);
    if (method_uses(pr->method, "p_unjam"))
        add_double(e, o, "p_unjam", pr->p_unjam);
}

static void initial_to_json(gp_echo *e, cJSON *o, const gp_job *job)
{
    add_string(e, o, "placement", PLACEMENT_NAMES[job->placement == GP_PLACE_OVERLAPPING]);
    if (job->kinetic_kind == GP_KIN_ENERGY)
        add_double(e, o, "kinetic_energy", job->kinetic_value);
    else if (job->kinetic_kind == GP_KIN_PRESSURE)
        add_double(e, o, "kinetic_pressure", job->kinetic_value);
}

static void jamming_to_json(gp_echo *e, cJSON *o, const gp_jamming *j)
{
    add_double(e, o, "ke_tol", j->ke_tol);
    add_double(e, o, "stress_tol", j->stress_tol);
    add_double(e, o, "shear_tol", j->shear_tol);
    add_double(e, o, "phi_tol", j->phi_tol);
    add_double(e, o, "check_interval", j->check_interval);
    add_double(e, o, "window", j->window);
    add_double(e, o, "max_time", j->max_time);
}

static void output_to_json(gp_echo *e, cJSON *o, const gp_job *job)
{
    if (job->time_series_path) {
        add_string(e, o, "time_series", job->time_series_path);
        add_double(e, o, "time_series_interval", job->time_series_interval);
    }
    if (job->final_data_path)
        add_string(e, o, "final_data", job->final_data_path);
}

cJSON *gp_job_to_json(const gp_job *job)
{
    gp_echo e = {1};
    cJSON *root = cJSON_CreateObject();
    if (root == NULL)
        return NULL;
    add_double(&e, root, "n_particles", job->n_particles);
    add_double(&e, root, "seed", (double)job->seed);
    add_double(&e, root, "friction", job->friction);
    cJSON *b = add_object(&e, root, "barostat");
    add_double(&e, b, "pdamp", job->pdamp);
    add_double(&e, b, "drag", job->drag);
    add_string(&e, b, "stress", gp_stress_mode_name(job->stress));
    protocol_to_json(&e, add_object(&e, root, "protocol"), &job->protocol);
    add_double(&e, root, "dt", job->dt);
    add_double(&e, root, "phi0", job->phi0);
    add_double(&e, root, "kn", job->kn);
    add_double(&e, root, "kt", job->kt);
    add_double(&e, root, "gamma_n", job->gamma_n);
    add_double(&e, root, "gamma_t", job->gamma_t);
    initial_to_json(&e, add_object(&e, root, "initial"), job);
    jamming_to_json(&e, add_object(&e, root, "jamming"), &job->jamming);
    cJSON *ra = add_object(&e, root, "rattlers");
    add_double(&e, ra, "z_min_frictionless", job->rattlers.z_min_frictionless);
    add_double(&e, ra, "z_min_frictional", job->rattlers.z_min_frictional);
    add_double(&e, ra, "friction_threshold", job->rattlers.friction_threshold);
    add_double(&e, root, "histogram_bins", job->histogram_bins);
    if (job->time_series_path || job->final_data_path)
        output_to_json(&e, add_object(&e, root, "output"), job);
    /* No threads: the echo is the job's identity, and a run's numbers do not
     * depend on its thread count (a checkpoint resumes under any). */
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
    free(job->time_series_path);
    free(job->final_data_path);
    job->time_series_path = NULL;
    job->final_data_path = NULL;
}

const char *gp_stress_mode_name(gp_stress_mode mode)
{
    return (unsigned)mode < 4 ? STRESS_NAMES[mode] : "unknown";
}

const char *gp_method_name(gp_method method)
{
    return (unsigned)method < 5 ? METHOD_NAMES[method] : "unknown";
}
