/* cost.c: the cost model of a job (cost.h; docs/guide.md, "Planning:
 * submit --dry-run").  A job is a sequence of stages, each lasting some tau
 * of simulated time; a stage's steps are split into phases (a hot gas
 * cooling, a compression, a jammed or ringing packing) of different cost per
 * particle-step.  The stage lengths are those measured in the reproduction's
 * calibration runs (docs/reproduction.md, section 3); the costs per step
 * were measured at revision bb225b7 on the 2-core AMD EPYC VM of the
 * project, one thread, N = 150 to 4000. */
#include "cost.h"

#include <math.h>
#include <string.h>

const char *const gp_cost_method_names[GP_COST_N_METHODS] = {"I", "II", "III", "IV", "V"};

/* Solver defaults (solver/job_fields.c). */
#define DEFAULT_DT 0.02
#define DEFAULT_PHI0 0.05

/* ---- Costs (microseconds), measured at bb225b7, one thread ------------- */
#define US_PER_STEP 15.0        /* per step whatever N: barostat, jamming checks, bookkeeping
                                   (N = 150 and 300 jobs take 21-38 us a step) */
#define US_PER_GAS_PSTEP 0.02   /* per particle-step of a hot dilute gas */
#define US_PER_COMP_PSTEP 0.025 /* of a compression (few contacts) */
#define US_PER_JAM_PSTEP 0.06   /* of a jammed or ringing packing (N = 4000 at 1e-2: 3.8 s for
                                   9750 compression and 11750 jammed steps) */
#define SECONDS_PER_JOB 0.05    /* start, set-up and result of one solver process */
#define SPEEDUP_MIN_N 2048      /* two threads pay from this size (gp_threads_auto's rule: gp_threads.h) */
#define SPEEDUP_PER_THREAD 0.68 /* two threads 1.68 times one at N = 4000 (README, Speed) */

/* ---- Stage lengths (tau), docs/reproduction.md section 3 --------------- */
#define MIN_STAGE 400.0      /* the shortest stage: the jamming criterion's window and ringing
                                at drag > 0 */
#define P_KIN_OVERLAP 2e-4   /* kinetic pressure once the overlaps of overlapping placement
                                are released */
#define DRAG_T_JAM 0.9       /* t_jam = 0.9 f Pdamp / P_a at drag f > 0 (measured 0.73 and
                                0.98 of f Pdamp / P_a at 1e-3 and 1e-2) */
#define DROP_T_JAM 0.63      /* a drop below P / 10 recompresses in 0.63 of method I's t_jam
                                (1300-1420 tau for 0.1 -> 1e-4, drag 0.1, Pdamp 2.25) */
#define VOLUME_STEP 500.0    /* one volume step of method V */

typedef struct {
    double tau, gas, comp, jam; /* tau in all; steps of each phase */
    double dt;
} stages;

/* A stage of tau: `gas` of it cooling, `comp` compressing, the rest jammed. */
static void stage(stages *s, double tau, double comp, double gas)
{
    gas = fmin(fmax(gas, 0), tau);
    comp = fmin(fmax(comp, 0), tau - gas);
    s->tau += tau;
    s->gas += gas / s->dt;
    s->comp += comp / s->dt;
    s->jam += (tau - gas - comp) / s->dt;
}

/* Tau the cell rings at pressure p: at drag 0 700 tau at 1e-3, 3500 at
 * 1e-2, 5e4 from 0.1 on, log-interpolated; damped within MIN_STAGE with drag. */
static double ringing(double p, double drag)
{
    static const double pt[][2] = {{1e-3, 700.0}, {1e-2, 3500.0}, {1e-1, 5e4}};
    if (drag > 0)
        return MIN_STAGE;
    if (p <= pt[0][0])
        return pt[0][1];
    for (int i = 1; i < 3; i++)
        if (p <= pt[i][0]) {
            double a = log(p / pt[i - 1][0]) / log(pt[i][0] / pt[i - 1][0]);
            return exp(log(pt[i - 1][1]) + a * log(pt[i][1] / pt[i - 1][1]));
        }
    return pt[2][1];
}

/* The jamming time of a compression from the dilute state at pressure p,
 * and the part of it a gas hotter than p (p0) spends cooling: at drag f > 0
 * DRAG_T_JAM f Pdamp / p; at drag 0 1000 tau (1e-4 / p)^0.57 (measured 270
 * and 1009 tau at 1e-3 and 1e-4); cooling 4.1 (p0 / p)^0.3 / sqrt(p) tau
 * (a hard-sphere gas cooling at constant pressure). */
static double t_jam(double p, double drag, double pdamp, double p0, double *cool)
{
    double t = drag > 0 ? DRAG_T_JAM * drag * pdamp / p : 1000.0 * pow(1e-4 / p, 0.57);
    *cool = p0 > p ? 4.1 * pow(p0 / p, 0.3) / sqrt(p) : 0.0;
    return fmax(t, *cool);
}

typedef struct {
    double drag, pdamp, p0, hold_time, hold_pressure_time;
} job_params;

/* The stage's tau before jamming.hold_time and hold_pressure_time / p end it. */
static double held(const job_params *j, double tau, double p)
{
    return fmax(tau, fmax(j->hold_time, p > 0 ? j->hold_pressure_time / p : 0));
}

static void from_dilute(stages *s, const job_params *j, double p)
{
    double cool, tj = t_jam(p, j->drag, j->pdamp, j->p0, &cool);
    stage(s, held(j, fmax(fmax(2 * tj, ringing(p, j->drag)), MIN_STAGE), p), tj - cool, cool);
}

/* From a packing jammed at p_hi to p_lo: unjams and recompresses when the
 * drop is more than tenfold, else it only rings. */
static void drop(stages *s, const job_params *j, double p_hi, double p_lo)
{
    if (p_lo < p_hi / 10) {
        double cool, tj = DROP_T_JAM * t_jam(p_lo, j->drag, j->pdamp, 0, &cool);
        stage(s, held(j, fmax(fmax(2 * tj, ringing(p_lo, j->drag)), MIN_STAGE), p_lo), tj, 0);
    } else {
        stage(s, held(j, fmax(ringing(p_lo, j->drag), MIN_STAGE), p_lo), 0, 0);
    }
}

static double num(const cJSON *o, const char *path, double dflt)
{
    char part[64];
    while (o && *path) {
        size_t n = strcspn(path, ".");
        if (n >= sizeof part)
            return dflt;
        memcpy(part, path, n);
        part[n] = '\0';
        o = cJSON_GetObjectItemCaseSensitive(o, part);
        path += n + (path[n] == '.');
    }
    return cJSON_IsNumber(o) && isfinite(o->valuedouble) ? o->valuedouble : dflt;
}

static int method_of(const cJSON *job)
{
    const char *m = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(
        cJSON_GetObjectItemCaseSensitive(job, "protocol"), "method"));
    for (int i = 0; m && i < GP_COST_N_METHODS; i++)
        if (strcmp(m, gp_cost_method_names[i]) == 0)
            return i;
    return -1;
}

/* The stages of the job's protocol. */
static void protocol_stages(const cJSON *job, int method, stages *s)
{
    const char *placement = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(
        cJSON_GetObjectItemCaseSensitive(job, "initial"), "placement"));
    double phi0 = num(job, "phi0", DEFAULT_PHI0), v_p = M_PI / 6;
    job_params j = {num(job, "barostat.drag", 0), num(job, "barostat.pdamp", 1),
                    (placement && strcmp(placement, "overlapping") == 0 ? P_KIN_OVERLAP : 0) +
                        num(job, "initial.kinetic_pressure", 0) +
                        2.0 / 3.0 * (phi0 / v_p) * num(job, "initial.kinetic_energy", 0),
                    num(job, "jamming.hold_time", 0), num(job, "jamming.hold_pressure_time", 0)};
    double p = num(job, "protocol.pressure", 1e-3), hi = num(job, "protocol.p_initial", p);
    if (!(p > 0) || !(hi > 0))
        return;
    if (method <= 0) {
        from_dilute(s, &j, p);
        return;
    }
    from_dilute(s, &j, hi);
    if (method == 1) {
        drop(s, &j, hi, p);
    } else if (method == 2) {
        double cycles = fmin(fmax(num(job, "protocol.cycles", 1), 1), 1e4);
        for (int k = 0; k < (int)cycles; k++) {
            if (k)
                stage(s, held(&j, fmax(ringing(hi, j.drag), MIN_STAGE), hi), 0, 0); /* back up */
            drop(s, &j, hi, p);
        }
    } else if (method == 3) {
        int n = (int)fmin(fmax(num(job, "protocol.steps", 1), 1), 1e4);
        double prev = hi;
        for (int k = 1; k <= n; k++) {
            double pk = hi - (hi - p) * k / n;
            drop(s, &j, prev, pk);
            prev = pk;
        }
    } else {
        /* volume steps of dphi from about the random close packing to past it */
        double dphi = fmax(num(job, "protocol.dphi", 0.01), 1e-4);
        stage(s, (ceil((0.66 - 0.59) / dphi) + 1) * VOLUME_STEP, 0, 0);
    }
}

static double speedup(int threads, double n)
{
    return threads > 1 && n >= SPEEDUP_MIN_N ? 1 + SPEEDUP_PER_THREAD * (threads - 1) : 1;
}

void gp_cost_model(const cJSON *job, int threads, gp_cost_job *out)
{
    memset(out, 0, sizeof *out);
    out->method = method_of(job);
    double n = num(job, "n_particles", 0), dt = num(job, "dt", DEFAULT_DT);
    if (!(n > 0) || !(dt > 0))
        return;
    stages s = {0, 0, 0, 0, dt};
    protocol_stages(job, out->method, &s);
    out->tau = s.tau;
    out->steps = s.gas + s.comp + s.jam;
    double us = out->steps * US_PER_STEP +
                n * (s.gas * US_PER_GAS_PSTEP + s.comp * US_PER_COMP_PSTEP + s.jam * US_PER_JAM_PSTEP);
    out->seconds = SECONDS_PER_JOB + us * 1e-6 / speedup(threads, n);
}

void gp_cost_fit_add(gp_cost_fit *f, const cJSON *job, double steps, double wall_seconds, int threads,
                     int this_build)
{
    gp_cost_job m;
    gp_cost_model(job, threads, &m);
    if (!(steps > 0) || !(wall_seconds > 0) || !(m.steps > 0) || !(m.seconds > 0) || m.method < 0)
        return;
    f->done_steps[m.method] += steps;
    f->model_steps[m.method] += m.steps;
    f->n_steps[m.method]++;
    if (this_build) {
        /* the model's seconds for the steps the job took */
        f->done_seconds += wall_seconds;
        f->model_seconds += SECONDS_PER_JOB + (m.seconds - SECONDS_PER_JOB) * steps / m.steps;
        f->n_speed++;
    }
}

double gp_cost_steps_factor(const gp_cost_fit *f, int method, long long *n)
{
    int ok = f && method >= 0 && method < GP_COST_N_METHODS && f->n_steps[method] > 0;
    if (n)
        *n = ok ? f->n_steps[method] : 0;
    return ok ? f->done_steps[method] / f->model_steps[method] : 1.0;
}

double gp_cost_speed_factor(const gp_cost_fit *f, long long *n)
{
    int ok = f && f->n_speed > 0;
    if (n)
        *n = ok ? f->n_speed : 0;
    return ok ? f->done_seconds / f->model_seconds : 1.0;
}

void gp_cost_estimate(const gp_cost_fit *f, const cJSON *job, int threads, gp_cost_job *out)
{
    gp_cost_model(job, threads, out);
    if (!(out->steps > 0))
        return;
    double ks = gp_cost_steps_factor(f, out->method, NULL), kr = gp_cost_speed_factor(f, NULL);
    out->tau *= ks;
    out->steps *= ks;
    out->seconds = kr * (SECONDS_PER_JOB + (out->seconds - SECONDS_PER_JOB) * ks);
}
