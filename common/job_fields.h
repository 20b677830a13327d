/* job_fields.h: the job contract as data, one row per field of the job JSON
 * (schemas/job.schema.json).  gp_job_parse reads, checks and defaults every
 * field from its row, gp_job_to_json echoes from the rows in their order,
 * and the error messages are made from them; tests/test_job_contract.c
 * checks the rows against the schema, key by key, so that the two cannot
 * drift.  What a row cannot say is code in job.c: p_initial > pressure,
 * p_unjam < p_initial, jamming.hold_time and hold_pressure_time / (the
 * lowest target) < max_time, the costs of gp_job_max_result_bytes and the
 * derived defaults (GP_FIELD_DEFAULT_DERIVED, their rule in default_rule).
 *
 * Rows are in the order of the echo (and of the checks: the first error in
 * that order is the one reported).  An object (barostat, protocol, ...) has
 * a row of its own before its fields; objects nest one level deep.
 *
 * The table's public face, in common/ with the rest of the two programs'
 * contract: the scheduler's campaign checks and axes read the same rows.  The
 * rows themselves are in solver/job_fields.c (they name gp_job's members),
 * linked by both programs. */
#ifndef GP_JOB_FIELDS_H
#define GP_JOB_FIELDS_H

#include <stddef.h>

typedef enum {
    GP_FIELD_OBJECT,  /* a nested object; its fields are the rows "PATH.key" */
    GP_FIELD_NUMBER,  /* a finite double */
    GP_FIELD_INTEGER, /* a number without a fraction */
    GP_FIELD_ENUM,    /* one of names[0..n_names-1], stored as its index */
    GP_FIELD_PATH,    /* a file path: a non-empty string of at most GP_LIMIT_STRING_CHARS characters */
    GP_FIELD_BOOLEAN  /* true or false, stored as an int 1 or 0 */
} gp_field_type;

/* What an absent field becomes. */
typedef enum {
    GP_FIELD_DEFAULT_NONE,    /* nothing: the field is required, or its absence means "not requested" */
    GP_FIELD_DEFAULT_VALUE,   /* default_value (an enum's: the index of its name) */
    GP_FIELD_DEFAULT_DERIVED  /* computed by job.c, as default_rule says; default_value is the
                                 schema's "default" where it states one, else NAN */
} gp_field_default;

/* How the value is held in gp_job, at `offset`. */
typedef enum {
    GP_STORE_NONE,   /* objects */
    GP_STORE_DOUBLE,
    GP_STORE_INT,    /* int, and the enums of job.h (all int-sized) */
    GP_STORE_ULONG,  /* unsigned long (seed) */
    GP_STORE_STRING  /* char *, NULL when absent */
} gp_field_store;

#define GP_METHOD_BIT(m) (1u << (m)) /* m a gp_method */
/* cJSON stores numbers as doubles: larger seeds would not be read exactly. */
#define GP_JOB_SEED_MAX 9007199254740991.0 /* 2^53 - 1 */

typedef struct {
    const char *path;  /* JSON path without "$.", "barostat.pdamp"; the key is after the last '.' */
    gp_field_type type;
    const char *units; /* "tau", "kn / d", "1" for a pure number, "" where none apply */
    const char *doc;   /* one short line; for an object, what its "missing required key" says */
    int required;      /* must be given; a protocol key only when its method takes it */
    unsigned methods;  /* protocol keys: GP_METHOD_BIT of each method that takes it (any other
                          refuses it); 0: not method-dependent */
    /* Numbers and integers: the allowed range, NAN for an open end. */
    double min, max;
    int min_exclusive, max_exclusive;
    int max_implicit;  /* max is a limit of the C type or of exact reading (INT_MAX, 2^53 - 1),
                          not of the physics: messages name it only when it is exceeded */
    /* Enums. */
    const char *const *names;
    int n_names;
    const char *what; /* the kind of name in messages: "stress mode" */
    gp_field_default default_kind;
    double default_value;
    const char *default_rule; /* DERIVED: the rule; NONE: what absence means (NULL when required) */
    const char *requires;     /* given only together with this path (schema dependentRequired) */
    int choice;               /* nonzero: one of a choice in its object, at most one of which is given
                                 (schema "not": {"required": [...]}); the value given goes to offset and
                                 this number (a gp_kinetic_kind) to gp_job.kinetic_kind */
    const char *word;         /* numbers: a string the field also takes ("auto"), stored as
                                 word_value; NULL: none */
    double word_value;
    int execution_only;       /* an execution setting, not part of the job's identity: never
                                 echoed by gp_job_to_json (threads) */
    int late_group;           /* nonzero: a field added after jobs had an echo (their identity, in
                                 checkpoints and results); the rows of one group are echoed only
                                 when one of them is not its default, so that a job without them
                                 echoes as it did before they existed (jamming.hold_*); a derived
                                 default (output.coarse_series) is the job's own (job.c default_of) */
    gp_field_store store;
    size_t offset;            /* offsetof(gp_job, ...) */
} gp_job_field;

/* The names of the job's enums (barostat.stress, protocol.method,
 * initial.placement), in the order of job.h's enums, NULL after the last:
 * the rows' names, and what the scheduler's axes offer (axes.c). */
extern const char *const gp_stress_names[];
extern const char *const gp_method_names[];
extern const char *const gp_placement_names[];

/* Every row, in echo order; *n (when not NULL) gets their count. */
const gp_job_field *gp_job_fields(size_t *n);

/* The row of `path` ("protocol.dphi", "barostat"), or NULL. */
const gp_job_field *gp_job_field_find(const char *path);

/* The key of a row: its path after the last '.'. */
const char *gp_job_field_key(const gp_job_field *f);

/* 1 when a is the row of an object and b a field in it. */
int gp_job_field_is_child(const gp_job_field *parent, const gp_job_field *f);

#endif
