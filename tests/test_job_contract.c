/* test_job_contract.c: the job field table (solver/job_fields.c, which
 * gp_job_parse and gp_job_to_json work from) and schemas/job.schema.json say
 * the same contract, field by field: the same keys at every level (and no
 * others: additionalProperties false), types, enum names in order, bounds
 * and their exclusiveness, defaults, required keys, the protocol keys each
 * method takes or refuses (the schema's allOf of if/then per method), the
 * keys only given with another (dependentRequired) and the choices of at
 * most one (not/required).  A change on one side only fails here, with one
 * line per disagreement naming the path.  Also: the parser really fills in
 * the table's defaults.  Runs from the repository root (as make test does). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include "test_main.h"
#include <cjson/cJSON.h>

#include "gp_limits.h"
#include "job.h"
#include "job_json.h"
#include "job_fields.h"

#define SCHEMA_PATH "schemas/job.schema.json"

static int disagreements;

static void disagree(const char *path, const char *fmt, ...)
{
    char what[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    print_error("contract: %s: %s\n", path, what);
    disagreements++;
}

/* x in the shortest text that reads back as x (four at a time: for messages). */
static const char *num(double x)
{
    static char bufs[4][40];
    static int next;
    char *b = bufs[next++ % 4];
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(b, 40, "%.*g", prec, x);
        if (strtod(b, NULL) == x || isnan(x))
            break;
    }
    return b;
}

static void assert_agree(void)
{
    if (disagreements)
        fail_msg("%d disagreement(s) between " SCHEMA_PATH " and solver/job_fields.c (listed above)", disagreements);
}

static cJSON *load_schema(void)
{
    FILE *f = fopen(SCHEMA_PATH, "rb");
    assert_non_null(f);
    static char text[1 << 18];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    assert_true(n > 0 && n < sizeof text - 1);
    text[n] = '\0';
    cJSON *schema = cJSON_Parse(text);
    assert_non_null(schema);
    return schema;
}

static int setup(void **state)
{
    *state = load_schema();
    disagreements = 0;
    return 0;
}

static int teardown(void **state)
{
    cJSON_Delete(*state);
    return 0;
}

static const cJSON *get(const cJSON *o, const char *key)
{
    return cJSON_GetObjectItemCaseSensitive(o, key);
}

/* The schema of the field at `path` ("barostat.pdamp"), or NULL. */
static const cJSON *schema_of(const cJSON *schema, const char *path)
{
    char part[64];
    const cJSON *node = schema;
    while (node && *path) {
        size_t n = strcspn(path, ".");
        snprintf(part, sizeof part, "%.*s", (int)n, path);
        node = get(get(node, "properties"), part);
        path += n + (path[n] == '.');
    }
    return node;
}

/* The object row of `path` ("" for the job itself: NULL). */
static const gp_job_field *object_row(const char *path)
{
    return *path ? gp_job_field_find(path) : NULL;
}

static int in_object(const gp_job_field *parent, const gp_job_field *f)
{
    return parent ? gp_job_field_is_child(parent, f) : strchr(f->path, '.') == NULL;
}

/* One past the table's last row. */
static const gp_job_field *fields_end(void)
{
    size_t n;
    return gp_job_fields(&n) + n;
}

/* for (EACH_FIELD(f)): f is each row of the table in turn, in its order. */
#define EACH_FIELD(f) const gp_job_field *f = gp_job_fields(NULL); f < fields_end(); f++

/* Whether the array of strings `list` holds s. */
static int lists(const cJSON *list, const char *s)
{
    const cJSON *x;
    cJSON_ArrayForEach(x, list)
        if (cJSON_IsString(x) && strcmp(x->valuestring, s) == 0)
            return 1;
    return 0;
}

/* Every row is in the schema, and every schema property (nested ones too) a row. */
static void check_keys_at(const cJSON *schema_obj, const char *prefix)
{
    const cJSON *add = get(schema_obj, "additionalProperties");
    if (!cJSON_IsFalse(add))
        disagree(*prefix ? prefix : "$", "the schema allows unknown keys (additionalProperties is not false)");
    const cJSON *p;
    cJSON_ArrayForEach(p, get(schema_obj, "properties"))
    {
        char path[128];
        snprintf(path, sizeof path, "%s%s%s", prefix, *prefix ? "." : "", p->string);
        const gp_job_field *f = gp_job_field_find(path);
        if (f == NULL) {
            disagree(path, "in the schema, not in the table");
            continue;
        }
        int schema_object = cJSON_IsString(get(p, "type")) && strcmp(get(p, "type")->valuestring, "object") == 0;
        if (schema_object != (f->type == GP_FIELD_OBJECT))
            disagree(path, "an object on one side only (table %s, schema %s)",
                     f->type == GP_FIELD_OBJECT ? "object" : "not", schema_object ? "object" : "not");
        else if (schema_object)
            check_keys_at(p, path);
    }
}

static void test_same_keys(void **state)
{
    const cJSON *schema = *state;
    for (EACH_FIELD(f))
        if (schema_of(schema, f->path) == NULL)
            disagree(f->path, "in the table, not in the schema");
    check_keys_at(schema, "");
    assert_agree();
}

/* The schema's type; ["integer", "string"] is "integer|string" (a count or a
 * word: the table's `word`). */
static const char *type_name(const cJSON *s)
{
    static char pair[64];
    const cJSON *t = get(s, "type");
    if (cJSON_IsArray(t) && cJSON_GetArraySize(t) == 2 && cJSON_IsString(cJSON_GetArrayItem(t, 0)) &&
        cJSON_IsString(cJSON_GetArrayItem(t, 1))) {
        snprintf(pair, sizeof pair, "%s|%s", cJSON_GetArrayItem(t, 0)->valuestring,
                 cJSON_GetArrayItem(t, 1)->valuestring);
        return pair;
    }
    return cJSON_IsString(t) ? t->valuestring : get(s, "enum") ? "(enum)" : "(none)";
}

static void test_same_types(void **state)
{
    for (EACH_FIELD(f)) {
        const cJSON *s = schema_of(*state, f->path);
        if (s == NULL || f->type == GP_FIELD_OBJECT)
            continue; /* test_same_keys */
        char want[64];
        snprintf(want, sizeof want, "%s%s", f->type == GP_FIELD_NUMBER ? "number" : f->type == GP_FIELD_INTEGER ? "integer"
                 : f->type == GP_FIELD_PATH ? "string" : f->type == GP_FIELD_BOOLEAN ? "boolean" : "(enum)",
                 f->word ? "|string" : "");
        if (strcmp(type_name(s), want) != 0)
            disagree(f->path, "type: table %s, schema %s", want, type_name(s));
        if (f->word) {
            /* The word is the only string the schema takes. */
            char pattern[64];
            snprintf(pattern, sizeof pattern, "^%s$", f->word);
            const cJSON *pat = get(s, "pattern");
            if (!cJSON_IsString(pat) || strcmp(pat->valuestring, pattern) != 0)
                disagree(f->path, "word: table %s, schema pattern %s", pattern,
                         cJSON_IsString(pat) ? pat->valuestring : "(none)");
        }
        if (f->type == GP_FIELD_ENUM) {
            const cJSON *names = get(s, "enum");
            int k = 0;
            const cJSON *x;
            cJSON_ArrayForEach(x, names)
            {
                if (k >= f->n_names || !cJSON_IsString(x) || strcmp(x->valuestring, f->names[k]) != 0)
                    disagree(f->path, "enum name %d: table %s, schema %s", k, k < f->n_names ? f->names[k] : "(none)",
                             cJSON_IsString(x) ? x->valuestring : "(not a string)");
                k++;
            }
            if (k != f->n_names)
                disagree(f->path, "enum: table %d names, schema %d", f->n_names, k);
        }
        if (f->type == GP_FIELD_PATH) {
            const cJSON *lo = get(s, "minLength"), *hi = get(s, "maxLength");
            if (!cJSON_IsNumber(lo) || lo->valuedouble != 1)
                disagree(f->path, "a path is a non-empty string: schema minLength must be 1");
            if (!cJSON_IsNumber(hi) || hi->valuedouble != GP_LIMIT_STRING_CHARS)
                disagree(f->path, "schema maxLength must be GP_LIMIT_STRING_CHARS (%d)", GP_LIMIT_STRING_CHARS);
        }
    }
    assert_agree();
}

/* One end of a range: `inclusive` and `exclusive` are the schema keywords. */
static void check_end(const gp_job_field *f, const cJSON *s, const char *inclusive, const char *exclusive,
                      double value, int is_exclusive)
{
    const cJSON *in = get(s, inclusive), *ex = get(s, exclusive);
    const char *want = is_exclusive ? exclusive : inclusive, *other = is_exclusive ? inclusive : exclusive;
    const cJSON *given = is_exclusive ? ex : in, *wrong = is_exclusive ? in : ex;
    if (isnan(value)) {
        if (in || ex)
            disagree(f->path, "%s: table none, schema %s", in ? inclusive : exclusive, num((in ? in : ex)->valuedouble));
        return;
    }
    if (wrong)
        disagree(f->path, "table has %s %s, schema has %s %s", want, num(value), other, num(wrong->valuedouble));
    else if (!cJSON_IsNumber(given))
        disagree(f->path, "%s: table %s, schema none", want, num(value));
    else if (given->valuedouble != value)
        disagree(f->path, "%s: table %s, schema %s", want, num(value), num(given->valuedouble));
}

static void test_same_bounds(void **state)
{
    for (EACH_FIELD(f)) {
        const cJSON *s = schema_of(*state, f->path);
        if (s == NULL || f->type == GP_FIELD_OBJECT)
            continue;
        check_end(f, s, "minimum", "exclusiveMinimum", f->min, f->min_exclusive);
        check_end(f, s, "maximum", "exclusiveMaximum", f->max, f->max_exclusive);
    }
    assert_agree();
}

static void test_same_defaults(void **state)
{
    for (EACH_FIELD(f)) {
        const cJSON *s = schema_of(*state, f->path);
        if (s == NULL)
            continue;
        const cJSON *d = get(s, "default");
        int table_has = f->default_kind == GP_FIELD_DEFAULT_VALUE ||
                        (f->default_kind == GP_FIELD_DEFAULT_DERIVED && !isnan(f->default_value));
        if (f->default_kind == GP_FIELD_DEFAULT_DERIVED && (f->default_rule == NULL || !*f->default_rule))
            disagree(f->path, "a derived default needs its rule (default_rule)");
        if (!table_has) {
            if (d)
                disagree(f->path, "default: table none, schema has one");
            continue;
        }
        if (d == NULL) {
            disagree(f->path, "default: table %s, schema none", num(f->default_value));
        } else if (f->type == GP_FIELD_ENUM) {
            int k = (int)f->default_value;
            const char *name = k >= 0 && k < f->n_names ? f->names[k] : "(out of range)";
            if (!cJSON_IsString(d) || strcmp(d->valuestring, name) != 0)
                disagree(f->path, "default: table %s, schema %s", name,
                         cJSON_IsString(d) ? d->valuestring : "(not a string)");
        } else if (f->type == GP_FIELD_BOOLEAN) {
            if (!cJSON_IsBool(d) || cJSON_IsTrue(d) != (f->default_value != 0))
                disagree(f->path, "default: table %s, schema %s", f->default_value != 0 ? "true" : "false",
                         cJSON_IsBool(d) ? (cJSON_IsTrue(d) ? "true" : "false") : "(not a boolean)");
        } else if (!cJSON_IsNumber(d) || d->valuedouble != f->default_value) {
            disagree(f->path, "default: table %s, schema %s", num(f->default_value),
                     cJSON_IsNumber(d) ? num(d->valuedouble) : "(not a number)");
        }
        if (f->required)
            disagree(f->path, "required and with a default");
    }
    assert_agree();
}

/* The required keys of one object ("" the job itself), methods aside. */
static void check_required_of(const cJSON *schema, const char *path)
{
    const gp_job_field *parent = object_row(path);
    const cJSON *s = *path ? schema_of(schema, path) : schema, *req = get(s, "required");
    const char *where = *path ? path : "$";
    for (EACH_FIELD(f)) {
        if (!in_object(parent, f))
            continue;
        int table = f->required && !f->methods, in_schema = lists(req, gp_job_field_key(f));
        if (table != in_schema)
            disagree(f->path, "required: table %s, schema %s", table ? "yes" : "no", in_schema ? "yes" : "no");
    }
    const cJSON *x;
    cJSON_ArrayForEach(x, req)
    {
        char p[128];
        snprintf(p, sizeof p, "%s%s%s", path, *path ? "." : "", cJSON_IsString(x) ? x->valuestring : "?");
        const gp_job_field *f = gp_job_field_find(p);
        if (f == NULL || !in_object(parent, f))
            disagree(where, "the schema requires %s, which the table does not have", p);
    }
}

static void test_same_required(void **state)
{
    check_required_of(*state, "");
    for (EACH_FIELD(f))
        if (f->type == GP_FIELD_OBJECT)
            check_required_of(*state, f->path);
    assert_agree();
}

/* The schema's "then" for method `name` (an allOf entry if method const NAME). */
static const cJSON *then_of(const cJSON *protocol, const char *name)
{
    const cJSON *rule;
    cJSON_ArrayForEach(rule, get(protocol, "allOf"))
    {
        const cJSON *c = get(get(get(get(rule, "if"), "properties"), "method"), "const");
        if (cJSON_IsString(c) && strcmp(c->valuestring, name) == 0)
            return get(rule, "then");
    }
    return NULL;
}

static void test_same_method_keys(void **state)
{
    const gp_job_field *method = gp_job_field_find("protocol.method"), *protocol = gp_job_field_find("protocol");
    assert_non_null(method);
    assert_non_null(protocol);
    const cJSON *ps = schema_of(*state, "protocol");
    for (int m = 0; m < method->n_names; m++) {
        const char *name = method->names[m];
        const cJSON *then = then_of(ps, name);
        if (then == NULL) {
            disagree("protocol", "the schema has no if/then for method %s", name);
            continue;
        }
        const cJSON *req = get(then, "required"), *props = get(then, "properties");
        for (EACH_FIELD(f)) {
            if (!gp_job_field_is_child(protocol, f))
                continue;
            const char *key = gp_job_field_key(f);
            int takes = !f->methods || (f->methods & GP_METHOD_BIT(m));
            int refused = cJSON_IsFalse(get(props, key));
            int required = f->methods && takes && f->required;
            if (takes == refused)
                disagree(f->path, "method %s: table %s it, schema %s it", name, takes ? "takes" : "refuses",
                         refused ? "refuses" : "takes");
            if (required != lists(req, key))
                disagree(f->path, "method %s: required in the %s only", name, required ? "table" : "schema");
        }
        const cJSON *x;
        cJSON_ArrayForEach(x, props)
        {
            char p[128];
            snprintf(p, sizeof p, "protocol.%s", x->string);
            if (gp_job_field_find(p) == NULL)
                disagree("protocol", "method %s: the schema names %s, which the table does not have", name, p);
        }
    }
    /* And no if/then for a method the table does not have. */
    const cJSON *rule;
    cJSON_ArrayForEach(rule, get(ps, "allOf"))
    {
        const cJSON *c = get(get(get(get(rule, "if"), "properties"), "method"), "const");
        int known = 0;
        for (int m = 0; m < method->n_names; m++)
            known |= cJSON_IsString(c) && strcmp(c->valuestring, method->names[m]) == 0;
        if (!known)
            disagree("protocol", "the schema has an if/then for method %s, which the table does not have",
                     cJSON_IsString(c) ? c->valuestring : "(not a string)");
    }
    assert_agree();
}

/* dependentRequired and "not": {"required": [...]} of every object. */
static void test_same_requires_and_choices(void **state)
{
    for (EACH_FIELD(f)) {
        if (f->type == GP_FIELD_OBJECT || strchr(f->path, '.') == NULL)
            continue;
        char parent[64];
        snprintf(parent, sizeof parent, "%.*s", (int)(strchr(f->path, '.') - f->path), f->path);
        const cJSON *ps = schema_of(*state, parent);
        const cJSON *dep = get(get(ps, "dependentRequired"), gp_job_field_key(f));
        const char *needs = f->requires ? gp_job_field_key(gp_job_field_find(f->requires)) : NULL;
        if ((needs != NULL) != (dep != NULL) || (needs && (cJSON_GetArraySize(dep) != 1 || !lists(dep, needs))))
            disagree(f->path, "given only with: table %s, schema %s", needs ? needs : "(none)",
                     dep ? (cJSON_IsString(cJSON_GetArrayItem(dep, 0)) ? cJSON_GetArrayItem(dep, 0)->valuestring
                                                                        : "(?)")
                         : "(none)");
        int in_choice = lists(get(get(ps, "not"), "required"), gp_job_field_key(f));
        if ((f->choice != 0) != in_choice)
            disagree(f->path, "one of a choice of at most one: table %s, schema %s", f->choice ? "yes" : "no",
                     in_choice ? "yes" : "no");
    }
    assert_agree();
}

/* The table itself: what the parser and the echo rely on. */
static void test_table_is_sound(void **state)
{
    (void)state;
    assert_true(gp_job_fields(NULL) < fields_end());
    for (EACH_FIELD(f)) {
        if (gp_job_field_find(f->path) != f)
            disagree(f->path, "two rows of one path");
        if (f->doc == NULL || !*f->doc || f->units == NULL)
            disagree(f->path, "a row needs its doc and units");
        if (f->type == GP_FIELD_ENUM && (f->names == NULL || f->n_names < 1 || f->what == NULL))
            disagree(f->path, "an enum needs its names");
        const char *dot = strrchr(f->path, '.');
        if (dot) {
            char parent[64];
            snprintf(parent, sizeof parent, "%.*s", (int)(dot - f->path), f->path);
            const gp_job_field *p = gp_job_field_find(parent);
            if (p == NULL || p->type != GP_FIELD_OBJECT || p > f)
                disagree(f->path, "its object %s must be a row before it", parent);
        }
        if (f->requires && gp_job_field_find(f->requires) == NULL)
            disagree(f->path, "requires %s, which is not a row", f->requires);
        if ((f->type == GP_FIELD_OBJECT) != (f->store == GP_STORE_NONE))
            disagree(f->path, "objects, and only objects, are not stored");
        if (f->default_kind == GP_FIELD_DEFAULT_VALUE && (f->type == GP_FIELD_NUMBER || f->type == GP_FIELD_INTEGER)) {
            double x = f->default_value;
            int low = !isnan(f->min) && (f->min_exclusive ? !(x > f->min) : !(x >= f->min));
            int high = !isnan(f->max) && (f->max_exclusive ? !(x < f->max) : !(x <= f->max));
            if (low || high)
                disagree(f->path, "default %s outside its own bounds", num(x));
        }
    }
    assert_agree();
}

/* gp_job_parse fills in the table's defaults (read back through the offsets). */
static void test_parser_fills_table_defaults(void **state)
{
    (void)state;
    static const char *const jobs[] = {
        "{\"n_particles\": 10, \"seed\": 1, \"friction\": 0, \"barostat\": {\"pdamp\": 2, \"drag\": 0, "
        "\"stress\": \"tri\"}, \"protocol\": {\"method\": \"V\", \"p_initial\": 0.1}}",
        "{\"n_particles\": 10, \"seed\": 1, \"friction\": 0, \"barostat\": {\"pdamp\": 2, \"drag\": 0, "
        "\"stress\": \"tri\"}, \"protocol\": {\"method\": \"I\", \"pressure\": 0.1}}",
    };
    for (size_t k = 0; k < 2; k++) {
        gp_job job;
        char err[256];
        assert_int_equal(gp_job_parse(jobs[k], "job.json", &job, err, sizeof err), 0);
        for (EACH_FIELD(f)) {
            if (f->default_kind != GP_FIELD_DEFAULT_VALUE ||
                (f->methods && !(f->methods & GP_METHOD_BIT(job.protocol.method))))
                continue;
            const char *at = (const char *)&job + f->offset;
            double got = f->store == GP_STORE_DOUBLE ? *(const double *)at
                         : f->store == GP_STORE_INT  ? *(const int *)at
                                                     : (double)*(const unsigned long *)at;
            if (got != f->default_value)
                disagree(f->path, "parsed default %s, table %s", num(got), num(f->default_value));
        }
        if (job.protocol.method == GP_METHOD_V)
            assert_true(job.protocol.p_unjam == 1e-3 * job.protocol.p_initial); /* its default_rule */
        assert_int_equal(job.threads, 0);
        assert_int_equal(job.kinetic_kind, GP_KIN_NONE);
        assert_null(job.time_series_path);
        gp_job_free(&job);
    }
    assert_agree();
}

GP_TEST_MAIN("job_contract", NULL, NULL,
             cmocka_unit_test_setup_teardown(test_same_keys, setup, teardown),
             cmocka_unit_test_setup_teardown(test_same_types, setup, teardown),
             cmocka_unit_test_setup_teardown(test_same_bounds, setup, teardown),
             cmocka_unit_test_setup_teardown(test_same_defaults, setup, teardown),
             cmocka_unit_test_setup_teardown(test_same_required, setup, teardown),
             cmocka_unit_test_setup_teardown(test_same_method_keys, setup, teardown),
             cmocka_unit_test_setup_teardown(test_same_requires_and_choices, setup, teardown),
             cmocka_unit_test_setup_teardown(test_table_is_sound, setup, teardown),
             cmocka_unit_test_setup_teardown(test_parser_fills_table_defaults, setup, teardown))
