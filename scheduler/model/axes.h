/* axes.h: the parameters a campaign may sweep (its axes), described once.
 *
 * Contract: gp_axes[GP_N_AXES] (axes.c) has one row per axis, and every
 * place that knows about parameter points loops over it: campaign parsing and
 * expansion (campaign.c), the store's point JSON (queue/), `granpack table`,
 * the CSVs of `export` and `report`, and the report's figure dimensions
 * (report/report.h: GP_DIM_x is the axis GP_AXIS_x).  Adding an axis is
 * adding a row here (and its enum name); nothing else changes, and no
 * database migration is needed (the store keeps a point's values as JSON
 * keyed by the axis name).
 *
 * The enum order is the order of the report's dimensions (titles and legends
 * name them in it); expansion and column orders are the rows' own ranks. */
#ifndef GP_AXES_H
#define GP_AXES_H

#include <stddef.h>

typedef enum {
    GP_AXIS_METHOD, GP_AXIS_P_INITIAL, GP_AXIS_PRESSURE, GP_AXIS_CYCLES, GP_AXIS_STEPS,
    GP_AXIS_DPHI, GP_AXIS_FRICTION, GP_AXIS_KE, GP_AXIS_PDAMP, GP_AXIS_DRAG, GP_AXIS_STRESS,
    GP_AXIS_KN,
    /* The other fields of the job (solver/job_fields.c) a campaign may sweep,
     * in the job field table's order (tests/test_sched_axes.c checks that
     * every NUMBER, INTEGER and ENUM field but seed, threads and output.* is
     * an axis). */
    GP_AXIS_N_PARTICLES, GP_AXIS_P_UNJAM, GP_AXIS_DT, GP_AXIS_PHI0, GP_AXIS_KT, GP_AXIS_GAMMA_N,
    GP_AXIS_GAMMA_T, GP_AXIS_PLACEMENT, GP_AXIS_KP, GP_AXIS_KE_TOL, GP_AXIS_STRESS_TOL,
    GP_AXIS_SHEAR_TOL, GP_AXIS_PHI_TOL, GP_AXIS_CHECK_INTERVAL, GP_AXIS_WINDOW, GP_AXIS_MAX_TIME,
    GP_AXIS_HOLD_TIME, GP_AXIS_HOLD_PRESSURE_TIME,
    GP_AXIS_Z_MIN_FRICTIONLESS, GP_AXIS_Z_MIN_FRICTIONAL, GP_AXIS_FRICTION_THRESHOLD,
    GP_AXIS_HISTOGRAM_BINS,
    GP_N_AXES
} gp_axis_id;

typedef enum { GP_AXIS_NUMBER, GP_AXIS_INTEGER, GP_AXIS_TEXT } gp_axis_kind;

/* Where the campaign gives it: top level, in "barostat", in each protocol
 * entry, or in the top-level objects "initial", "jamming", "rattlers". */
typedef enum { GP_AXIS_AT_TOP, GP_AXIS_AT_BAROSTAT, GP_AXIS_AT_ENTRY, GP_AXIS_AT_INITIAL,
               GP_AXIS_AT_JAMMING, GP_AXIS_AT_RATTLERS } gp_axis_at;

/* The values an axis accepts (schemas/campaign.schema.json $defs). */
typedef enum {
    GP_RANGE_CHOICE,                               /* text: one of `choices` */
    GP_RANGE_JOB_FIELD                             /* the bounds (or names) of the solver's row of
                                                      job_path (solver/job_fields.c) */
} gp_axis_range;

typedef struct {
    const char *name;        /* its column in the points table, table and CSV, and its key in a
                                point's JSON (queue/); also its key in the campaign unless `key`
                                says otherwise.  Rule: the job path, less "protocol." and
                                "barostat.", with '.' made '_' ("jamming_ke_tol") */
    const char *key;         /* its key in the campaign object `at` when not `name` ("ke_tol") */
    gp_axis_at at;
    int single;              /* given as one value, not a list (method: one per entry) */
    int fixed_scalar;        /* a single value is also allowed: a fixed job field, copied into
                                every job as is (not an axis, no column) */
    const char *job_path;    /* where its value goes in the job JSON, dotted */
    gp_axis_kind kind;
    gp_axis_range range;
    const char *const *choices;  /* GP_RANGE_CHOICE: the values, NULL-terminated */
    const char *choices_text;    /* their list in a message ("tri, ortho or iso") */
    const char *doc;             /* meaning and units */
    int expand_rank;         /* Cartesian product order within a protocol entry (the entries are
                                the outermost loop), outermost first; distinct, with gaps so
                                that a new axis can go anywhere */
    int column_rank;         /* table and CSV column order; distinct, with gaps */
    int csv_when_set;        /* CSV column only when some exported point sets it (axes added
                                later, so that older campaigns' CSVs keep their bytes) */
    int table_group;         /* 0: a table column always; g > 0: the columns of group g are
                                shown when some point sets one of them */
    const char *table_head;  /* its table column header */
    int table_width, table_digits; /* column width; significant digits of a number */
    const char *dim_title;   /* report: printf format of its legend/title part (gnuplot markup) */
    const char *dim_tag;     /* report: file-name prefix of its value ("mu-") */
    int legacy_column;       /* a column of the points table of schema versions 1-5, still
                                written for readers that query it directly */
} gp_axis;

extern const gp_axis gp_axes[GP_N_AXES];
_Static_assert(GP_N_AXES < 64, "sets of axes are 64-bit masks (report dimensions, run event lines)");

/* Bytes of the longest text value (a choice), NUL included. */
#define GP_AXIS_TEXT_MAX 32

/* Axis ids in expansion order (by expand_rank) or in column order (by
 * column_rank): out[0..GP_N_AXES). */
void gp_axes_by_expansion(int out[GP_N_AXES]);
void gp_axes_by_column(int out[GP_N_AXES]);

/* The axis whose campaign key is `key` in the object `at`, or -1. */
int gp_axis_find(gp_axis_at at, const char *key);

/* Its key in the campaign. */
const char *gp_axis_key(int a);

/* The axis whose column is `name`, or -1. */
int gp_axis_by_name(const char *name);

/* A point's values, indexed by axis: num[] NaN and text[] NULL where the
 * point has none.  Text values point to static strings (the choices) or to
 * storage the holder owns. */
typedef struct {
    double num[GP_N_AXES];
    const char *text[GP_N_AXES];
} gp_axis_values;

/* All absent. */
void gp_axis_values_clear(gp_axis_values *v);

/* Whether axis a has a value. */
int gp_axis_values_has(const gp_axis_values *v, int a);

#endif
