/* job.h: one packing job (one seed, one parameter point, one protocol), as
 * read from the job JSON of schemas/job.schema.json.  gp_job_parse fills every
 * default of docs/physics.md and validates every field, both from the field
 * table of job_fields.h (which tests/test_job_contract.c holds equal to the
 * schema); gp_job_to_json echoes the job back from that table with its
 * defaults filled in (for the result file; job_json.h, so that this header,
 * which every engine header sees, knows nothing of cJSON).  The echo is
 * the job's identity (checkpoints are matched to jobs by it), so it holds
 * every field that can change a result and nothing else: `threads`, an
 * execution setting, is read but never echoed. */
#ifndef GP_JOB_H
#define GP_JOB_H

#include <stddef.h>

#define GP_JOB_MAX_THREADS 256 /* "threads" (and granpack-solve --threads) at most */
#define GP_JOB_THREADS_AUTO (-1) /* "threads": "auto" (governor.h, gp_threads_auto) */

typedef enum { GP_STRESS_TRI, GP_STRESS_TRI_COUPLE, GP_STRESS_ORTHO, GP_STRESS_ISO } gp_stress_mode;
typedef enum { GP_METHOD_I, GP_METHOD_II, GP_METHOD_III, GP_METHOD_IV, GP_METHOD_V } gp_method;
typedef enum { GP_PLACE_NONOVERLAPPING, GP_PLACE_OVERLAPPING } gp_placement;
typedef enum { GP_KIN_NONE, GP_KIN_ENERGY, GP_KIN_PRESSURE } gp_kinetic_kind;

typedef struct {
    gp_method method;
    double pressure;      /* final applied pressure P_a,f (methods I-IV); 0 for V */
    double p_initial;     /* P_a,0 (II-V); 0 for I */
    int cycles;           /* III: number of (p_initial, pressure) cycles */
    int steps;            /* IV: number of pressure steps from p_initial to pressure */
    double dphi;          /* V: volume-fraction decrement per step (default 0.01) */
    double p_unjam;       /* V: below this measured pressure the packing has unjammed
                             (default 1e-3 p_initial) */
} gp_protocol;

typedef struct {
    double ke_tol;         /* kinetic energy per particle below ke_tol * P (default 1e-4) */
    double stress_tol;     /* |P_aa - P| / P below this for every barostatted diagonal (default 1e-2) */
    double shear_tol;      /* |P_ab| / P below this for barostatted off-diagonals, tri modes (default 1e-3) */
    double phi_tol;        /* the range of phi (max - min) over the last window below this
                              (default 1e-4) */
    double check_interval; /* time (tau) between jamming checks (default 10) */
    double window;         /* time (tau) over which phi must have settled (default 200) */
    double max_time;       /* time limit (tau) of one jamming stage (default 2e5) */
    double hold_time;      /* least stage time (tau): a stage jammed sooner is held at its target
                              (default 0, no hold) */
    double hold_pressure_time; /* least time of a pressure stage times its target (tau kn / d):
                                  the paper's 10^6 tau at 1e-4 scaled as 1 / P (default 0) */
} gp_jamming;

typedef struct {
    int z_min_frictionless;    /* default 4 (d + 1) */
    int z_min_frictional;      /* default 2 */
    double friction_threshold; /* friction above this counts as frictional (default 0.01) */
} gp_rattler_rule;

typedef struct {
    int n_particles;
    unsigned long seed;        /* 0 .. 2^53 - 1 (exact as a JSON number) */
    double friction;           /* mu (xmu of gran/hooke/history) */
    double pdamp, drag;
    gp_stress_mode stress;
    gp_protocol protocol;
    double dt, phi0, kn, kt, gamma_n, gamma_t;
    gp_placement placement;
    gp_kinetic_kind kinetic_kind;
    double kinetic_value;      /* per-particle KE, or P_kin = 2 KE / (3 V) */
    gp_jamming jamming;
    gp_rattler_rule rattlers;
    int histogram_bins;        /* bins of P(F_s / mu F_n) on [0, 1] (default 20) */
    char *time_series_path;    /* NULL when not requested */
    double time_series_interval; /* tau between time-series rows (default 10) */
    char *final_data_path;     /* LAMMPS data file of each final packing, NULL when not requested */
    char *trajectory_path;     /* LAMMPS dump custom frames (job_run.c), NULL when not requested */
    double trajectory_interval; /* tau between trajectory frames (default 10) */
    int coarse_series;         /* 1: each state carries the coarse series of its stage (protocol.h) */
    int coarse_series_default; /* what coarse_series is when the job does not say (job_fields.c):
                                  the echo holds it only when it differs */
    int threads;               /* threads of the time step asked by the job, 1..GP_JOB_MAX_THREADS,
                                  or GP_JOB_THREADS_AUTO; 0 when it does not say.  Not part of the job's identity: never
                                  echoed (results do not depend on it) */
} gp_job;

/* Parses and validates the job in `text` (from file `source`, used in
 * messages).  On success returns 0 and fills *job (free with gp_job_free).
 * On failure returns -1 and writes one line "SOURCE: JSON.PATH: what is wrong"
 * (no newline) into err; nothing is allocated.  GP_JOB_NOMEM (with "SOURCE:
 * out of memory ...") when memory ran out: no fault of the job. */
#define GP_JOB_NOMEM (-2)
int gp_job_parse(const char *text, const char *source, gp_job *job, char *err, size_t errlen);

void gp_job_free(gp_job *job);

/* The shortest decimal text that strtod reads back as exactly x (finite),
 * integers up to 2^53 in plain notation, into buf[n] (n >= 32): how the
 * echo prints every number. */
void gp_job_format_number(double x, char *buf, size_t n);

/* What a job can cost, as the protocol (protocol.c) counts it; gp_job_parse
 * refuses a job past a limit of gp_limits.h on any of them.  Time steps of
 * one stage at most (jamming.max_time / dt, rounded up), time steps between
 * two jamming checks. */
double gp_job_stage_steps(const gp_job *job);
double gp_job_steps_per_check(const gp_job *job);

/* The least time (tau) of a stage at target pressure p_target (NAN for a
 * volume stage, which only jamming.hold_time holds): the larger of
 * hold_time and hold_pressure_time / p_target; 0 without a hold. */
double gp_job_stage_hold(const gp_job *job, double p_target);

/* Whether the job holds its stages (either hold not 0): only then do the
 * echo and the result's states carry the hold's fields. */
int gp_job_holds(const gp_job *job);

/* Method V's volume steps at most: ceil(1 / dphi), the dilation from a
 * packing of phi <= 1 to phi <= 0; the protocol stops there in any case. */
int gp_job_max_volume_steps(const gp_job *job);

/* States the protocol can record: I 1, II 2, III cycles, IV steps + 1, V 1 +
 * gp_job_max_volume_steps. */
double gp_job_max_states(const gp_job *job);

/* The longest result granpack-solve can write for the job (job_run.c, every
 * number at its longest with %.17g, every state with its two histogram
 * arrays); gp_job_parse refuses a job whose bound exceeds
 * GP_LIMIT_RESULT_BYTES. */
double gp_job_max_result_bytes(const gp_job *job);

/* The longest coarse_series one state of the job can carry (coarse.h),
 * counted in gp_job_max_result_bytes when the job keeps the series. */
double gp_job_max_coarse_bytes(const gp_job *job);

const char *gp_stress_mode_name(gp_stress_mode mode);
const char *gp_method_name(gp_method method);

#endif
