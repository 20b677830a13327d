/* job_fields.c: the table of job fields, the one source of truth of the job
 * contract in C.  schemas/job.schema.json says the same for users and for
 * validators; tests/test_job_contract.c fails when the two differ in a
 * key, a type, a bound, a default, required-ness or the keys of a method.
 * gp_job_parse and gp_job_to_json (job.c) work from these rows only, so a
 * field is added or changed here, in the schema, and nowhere else in the
 * solver.  Defaults: docs/physics.md sections 1, 5 and 6 and the paper
 * (dt = 0.02 tau, phi0 = 0.05, Kn = Kt = 1, gamma_n = gamma_t = 0.5,
 * delta_phi = 0.01); the jamming thresholds are this solver's. */
#include "job_fields.h"

#include <limits.h>
#include <math.h>
#include <string.h>

#include "gp_limits.h"
#include "job.h"

/* The enums of job.h are stored through an int. */
_Static_assert(sizeof(gp_method) == sizeof(int) && sizeof(gp_stress_mode) == sizeof(int) &&
                   sizeof(gp_placement) == sizeof(int),
               "job.h enums must be int-sized");

/* The enums' names (job_fields.h), NULL after the last; the rows' n_names
 * leave the NULL out. */
const char *const gp_stress_names[] = {"tri", "tri-couple", "ortho", "iso", NULL};
const char *const gp_method_names[] = {"I", "II", "III", "IV", "V", NULL};
const char *const gp_placement_names[] = {"nonoverlapping", "overlapping", NULL};
#define STRESS_NAMES gp_stress_names
#define METHOD_NAMES gp_method_names
#define PLACEMENT_NAMES gp_placement_names

#define RANGE(lo, lo_x, hi, hi_x) .min = (lo), .min_exclusive = (lo_x), .max = (hi), .max_exclusive = (hi_x)
#define NO_RANGE RANGE(NAN, 0, NAN, 0)
#define POSITIVE RANGE(0.0, 1, NAN, 0)
#define NON_NEGATIVE RANGE(0.0, 0, NAN, 0)
#define DEFAULT(x) .default_kind = GP_FIELD_DEFAULT_VALUE, .default_value = (x)
#define NO_DEFAULT(what) .default_kind = GP_FIELD_DEFAULT_NONE, .default_value = NAN, .default_rule = (what)
#define REQUIRED .required = 1, NO_DEFAULT(NULL)
#define DOUBLE_AT(member) .store = GP_STORE_DOUBLE, .offset = offsetof(gp_job, member)
#define INT_AT(member) .store = GP_STORE_INT, .offset = offsetof(gp_job, member)
#define STRING_AT(member) .store = GP_STORE_STRING, .offset = offsetof(gp_job, member)
#define NAMES(list, kind) .names = (list), .n_names = (int)(sizeof(list) / sizeof(list)[0]) - 1, .what = (kind)
#define OBJECT(p, d) .path = (p), .type = GP_FIELD_OBJECT, .units = "", .doc = (d), NO_RANGE, .store = GP_STORE_NONE
#define M(name) GP_METHOD_BIT(GP_METHOD_##name)
/* late_group of jamming.hold_time and hold_pressure_time; of output.coarse_series */
enum { GP_LATE_HOLD = 1, GP_LATE_COARSE = 2 };

static const gp_job_field FIELDS[] = {
    {.path = "n_particles", .type = GP_FIELD_INTEGER, .units = "1", .doc = "number of spheres N",
     RANGE(2.0, 0, GP_LIMIT_PARTICLES, 0), REQUIRED, INT_AT(n_particles)},
    {.path = "seed", .type = GP_FIELD_INTEGER, .units = "1", .doc = "seed of the random initial state",
     RANGE(0.0, 0, GP_JOB_SEED_MAX, 0), .max_implicit = 1, REQUIRED, .store = GP_STORE_ULONG,
     .offset = offsetof(gp_job, seed)},
    {.path = "friction", .type = GP_FIELD_NUMBER, .units = "1", .doc = "sliding friction coefficient mu",
     NON_NEGATIVE, REQUIRED, DOUBLE_AT(friction)},

    {OBJECT("barostat", "an object with pdamp, drag, stress"), .required = 1, NO_DEFAULT(NULL)},
    {.path = "barostat.pdamp", .type = GP_FIELD_NUMBER, .units = "tau", .doc = "barostat damping time Pdamp",
     POSITIVE, REQUIRED, DOUBLE_AT(pdamp)},
    {.path = "barostat.drag", .type = GP_FIELD_NUMBER, .units = "1", .doc = "cell drag f_drag",
     NON_NEGATIVE, REQUIRED, DOUBLE_AT(drag)},
    {.path = "barostat.stress", .type = GP_FIELD_ENUM, .units = "", .doc = "which applied stress is controlled",
     NO_RANGE, NAMES(STRESS_NAMES, "stress mode"), REQUIRED, INT_AT(stress)},

    {OBJECT("protocol", "an object with method and its parameters"), .required = 1, NO_DEFAULT(NULL)},
    {.path = "protocol.method", .type = GP_FIELD_ENUM, .units = "", .doc = "packing method, I to V",
     NO_RANGE, NAMES(METHOD_NAMES, "method"), REQUIRED, INT_AT(protocol.method)},
    {.path = "protocol.pressure", .type = GP_FIELD_NUMBER, .units = "kn / d",
     .doc = "final applied pressure P_a,f", .methods = M(I) | M(II) | M(III) | M(IV),
     POSITIVE, REQUIRED, DOUBLE_AT(protocol.pressure)},
    {.path = "protocol.p_initial", .type = GP_FIELD_NUMBER, .units = "kn / d",
     .doc = "initial applied pressure P_a,0 (> pressure for II-IV)",
     .methods = M(II) | M(III) | M(IV) | M(V), POSITIVE, REQUIRED,
     DOUBLE_AT(protocol.p_initial)},
    {.path = "protocol.cycles", .type = GP_FIELD_INTEGER, .units = "1",
     .doc = "number of (p_initial, pressure) cycles", .methods = M(III), RANGE(1.0, 0, GP_LIMIT_CYCLES, 0),
     REQUIRED, INT_AT(protocol.cycles)},
    {.path = "protocol.steps", .type = GP_FIELD_INTEGER, .units = "1",
     .doc = "pressure steps from p_initial down to pressure", .methods = M(IV),
     RANGE(1.0, 0, GP_LIMIT_STEPS, 0), REQUIRED, INT_AT(protocol.steps)},
    {.path = "protocol.dphi", .type = GP_FIELD_NUMBER, .units = "1",
     .doc = "volume-fraction decrement per dilation step", .methods = M(V),
     RANGE(GP_LIMIT_DPHI_MIN, 0, 0.5, 1), DEFAULT(0.01), DOUBLE_AT(protocol.dphi)},
    {.path = "protocol.p_unjam", .type = GP_FIELD_NUMBER, .units = "kn / d",
     .doc = "measured pressure below which the packing has unjammed (< p_initial)", .methods = M(V),
     POSITIVE, .default_kind = GP_FIELD_DEFAULT_DERIVED, .default_value = NAN,
     .default_rule = "1e-3 protocol.p_initial", DOUBLE_AT(protocol.p_unjam)},

    {.path = "dt", .type = GP_FIELD_NUMBER, .units = "tau", .doc = "time step", POSITIVE, DEFAULT(0.02),
     DOUBLE_AT(dt)},
    {.path = "phi0", .type = GP_FIELD_NUMBER, .units = "1", .doc = "volume fraction of the initial dilute state",
     RANGE(0.0, 1, 0.5, 1), DEFAULT(0.05), DOUBLE_AT(phi0)},
    {.path = "kn", .type = GP_FIELD_NUMBER, .units = "kn", .doc = "normal spring constant", POSITIVE,
     DEFAULT(1.0), DOUBLE_AT(kn)},
    {.path = "kt", .type = GP_FIELD_NUMBER, .units = "kn", .doc = "tangential spring constant", POSITIVE,
     DEFAULT(1.0), DOUBLE_AT(kt)},
    {.path = "gamma_n", .type = GP_FIELD_NUMBER, .units = "1 / tau", .doc = "normal damping", POSITIVE,
     DEFAULT(0.5), DOUBLE_AT(gamma_n)},
    {.path = "gamma_t", .type = GP_FIELD_NUMBER, .units = "1 / tau", .doc = "tangential damping", POSITIVE,
     DEFAULT(0.5), DOUBLE_AT(gamma_t)},

    {OBJECT("initial", "an object with placement and at most one of kinetic_energy, kinetic_pressure"),
     NO_DEFAULT("every field its default")},
    {.path = "initial.placement", .type = GP_FIELD_ENUM, .units = "", .doc = "initial positions",
     NO_RANGE, NAMES(PLACEMENT_NAMES, "placement"), DEFAULT(GP_PLACE_NONOVERLAPPING), INT_AT(placement)},
    {.path = "initial.kinetic_energy", .type = GP_FIELD_NUMBER, .units = "kn d^2",
     .doc = "initial kinetic energy per particle", NON_NEGATIVE, NO_DEFAULT("zero initial velocities"),
     .choice = GP_KIN_ENERGY, DOUBLE_AT(kinetic_value)},
    {.path = "initial.kinetic_pressure", .type = GP_FIELD_NUMBER, .units = "kn / d",
     .doc = "initial kinetic pressure 2 KE / (3 V)", NON_NEGATIVE, NO_DEFAULT("zero initial velocities"),
     .choice = GP_KIN_PRESSURE, DOUBLE_AT(kinetic_value)},

    {OBJECT("jamming", "an object of jamming thresholds"), NO_DEFAULT("every field its default")},
    {.path = "jamming.ke_tol", .type = GP_FIELD_NUMBER, .units = "d^3",
     .doc = "kinetic energy per particle below ke_tol P", POSITIVE, DEFAULT(1e-4), DOUBLE_AT(jamming.ke_tol)},
    {.path = "jamming.stress_tol", .type = GP_FIELD_NUMBER, .units = "1",
     .doc = "|P_aa - P| / P below this on every barostatted diagonal", POSITIVE, DEFAULT(1e-2),
     DOUBLE_AT(jamming.stress_tol)},
    {.path = "jamming.shear_tol", .type = GP_FIELD_NUMBER, .units = "1",
     .doc = "|<P_ab>| / P below this on barostatted off-diagonals", POSITIVE, DEFAULT(1e-3),
     DOUBLE_AT(jamming.shear_tol)},
    {.path = "jamming.phi_tol", .type = GP_FIELD_NUMBER, .units = "1", .doc = "range of phi over the window",
     POSITIVE, DEFAULT(1e-4), DOUBLE_AT(jamming.phi_tol)},
    {.path = "jamming.check_interval", .type = GP_FIELD_NUMBER, .units = "tau",
     .doc = "time between jamming checks", POSITIVE, DEFAULT(10.0), DOUBLE_AT(jamming.check_interval)},
    {.path = "jamming.window", .type = GP_FIELD_NUMBER, .units = "tau", .doc = "time over which phi must settle",
     POSITIVE, DEFAULT(200.0), DOUBLE_AT(jamming.window)},
    {.path = "jamming.max_time", .type = GP_FIELD_NUMBER, .units = "tau", .doc = "time limit of one stage",
     RANGE(0.0, 1, GP_LIMIT_MAX_TIME, 0), DEFAULT(2e5), DOUBLE_AT(jamming.max_time)},
    /* After max_time: job.c checks each hold against it (< max_time). */
    {.path = "jamming.hold_time", .type = GP_FIELD_NUMBER, .units = "tau",
     .doc = "least time of a stage, held at its target once jammed", NON_NEGATIVE, DEFAULT(0.0),
     .late_group = GP_LATE_HOLD, DOUBLE_AT(jamming.hold_time)},
    {.path = "jamming.hold_pressure_time", .type = GP_FIELD_NUMBER, .units = "tau kn / d",
     .doc = "least time of a pressure stage times its target pressure", NON_NEGATIVE, DEFAULT(0.0),
     .late_group = GP_LATE_HOLD, DOUBLE_AT(jamming.hold_pressure_time)},

    {OBJECT("rattlers", "an object of the rattler rule"), NO_DEFAULT("every field its default")},
    {.path = "rattlers.z_min_frictionless", .type = GP_FIELD_INTEGER, .units = "1",
     .doc = "contacts of a non-rattler at friction <= friction_threshold (d + 1)", RANGE(0.0, 0, INT_MAX, 0),
     .max_implicit = 1, DEFAULT(4), INT_AT(rattlers.z_min_frictionless)},
    {.path = "rattlers.z_min_frictional", .type = GP_FIELD_INTEGER, .units = "1",
     .doc = "contacts of a non-rattler at friction > friction_threshold", RANGE(0.0, 0, INT_MAX, 0),
     .max_implicit = 1, DEFAULT(2), INT_AT(rattlers.z_min_frictional)},
    {.path = "rattlers.friction_threshold", .type = GP_FIELD_NUMBER, .units = "1",
     .doc = "friction above which the frictional minimum applies", NON_NEGATIVE, DEFAULT(0.01),
     DOUBLE_AT(rattlers.friction_threshold)},

    {.path = "histogram_bins", .type = GP_FIELD_INTEGER, .units = "1", .doc = "bins of P(F_s / mu F_n) on [0, 1]",
     RANGE(1.0, 0, GP_LIMIT_HISTOGRAM_BINS, 0), DEFAULT(20), INT_AT(histogram_bins)},

    {OBJECT("output", "an object of output paths"), NO_DEFAULT("no output files besides the result")},
    {.path = "output.time_series", .type = GP_FIELD_PATH, .units = "", .doc = "path of a time-series file",
     NO_RANGE, NO_DEFAULT("no time series"), STRING_AT(time_series_path)},
    {.path = "output.time_series_interval", .type = GP_FIELD_NUMBER, .units = "tau",
     .doc = "time between time-series rows", POSITIVE, DEFAULT(10.0), .requires = "output.time_series",
     DOUBLE_AT(time_series_interval)},
    {.path = "output.final_data", .type = GP_FIELD_PATH, .units = "",
     .doc = "path of a LAMMPS data file of each final packing", NO_RANGE, NO_DEFAULT("no data file"),
     STRING_AT(final_data_path)},
    {.path = "output.trajectory", .type = GP_FIELD_PATH, .units = "",
     .doc = "path of a LAMMPS dump custom trajectory", NO_RANGE, NO_DEFAULT("no trajectory"),
     STRING_AT(trajectory_path)},
    {.path = "output.trajectory_interval", .type = GP_FIELD_NUMBER, .units = "tau",
     .doc = "time between trajectory frames", POSITIVE, DEFAULT(10.0), .requires = "output.trajectory",
     DOUBLE_AT(trajectory_interval)},
    /* Derived: where the series could take the result past its limit (a
     * protocol of thousands of long stages), it is off unless asked for. */
    {.path = "output.coarse_series", .type = GP_FIELD_BOOLEAN, .units = "",
     .doc = "each state carries a coarse, log-spaced series of phi, P and KE of its stage", NO_RANGE,
     .default_kind = GP_FIELD_DEFAULT_DERIVED, .default_value = 1,
     .default_rule = "true, unless the series could take the result past GP_LIMIT_RESULT_BYTES (then false)",
     .late_group = GP_LATE_COARSE, INT_AT(coarse_series)},

    {.path = "threads", .type = GP_FIELD_INTEGER, .units = "1",
     .doc = "threads of the time step, or \"auto\": as many as the job's size can use on the cores it has",
     RANGE(1.0, 0, GP_JOB_MAX_THREADS, 0), .default_kind = GP_FIELD_DEFAULT_DERIVED, .default_value = 1,
     .default_rule = "granpack-solve --threads, else $GRANPACK_THREADS, else 1; gp_job.threads is 0 when "
                     "the job does not say",
     .word = "auto", .word_value = GP_JOB_THREADS_AUTO, .execution_only = 1, INT_AT(threads)},
};

#define N_FIELDS (sizeof FIELDS / sizeof FIELDS[0])

const gp_job_field *gp_job_fields(size_t *n)
{
    if (n)
        *n = N_FIELDS;
    return FIELDS;
}

const gp_job_field *gp_job_field_find(const char *path)
{
    for (size_t i = 0; path && i < N_FIELDS; i++)
        if (strcmp(FIELDS[i].path, path) == 0)
            return &FIELDS[i];
    return NULL;
}

const char *gp_job_field_key(const gp_job_field *f)
{
    const char *dot = strrchr(f->path, '.');
    return dot ? dot + 1 : f->path;
}

int gp_job_field_is_child(const gp_job_field *parent, const gp_job_field *f)
{
    size_t n = strlen(parent->path);
    return parent->type == GP_FIELD_OBJECT && strncmp(f->path, parent->path, n) == 0 && f->path[n] == '.';
}

const char *gp_stress_mode_name(gp_stress_mode mode)
{
    return (unsigned)mode < 4 ? STRESS_NAMES[mode] : "unknown";
}

const char *gp_method_name(gp_method method)
{
    return (unsigned)method < 5 ? METHOD_NAMES[method] : "unknown";
}
