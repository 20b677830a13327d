/* protocol.c: protocol stages and state measurement (see protocol.h). */
#include "protocol.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gp_limits.h"
#include "jamming.h"
#include "lammps_io.h"
#include "stress.h"

typedef struct {
    gp_sim *s;
    const gp_job *job;
    gp_protocol_pos *pos;
    gp_outcome *out;
    const gp_protocol_io *io;
    double next_checkpoint;   /* monotonic clock, seconds */
    double solid;             /* the spheres' volume: phi is solid / V, every step */
    long next_coarse;         /* the stage step of the next coarse sample (coarse.h) */
} run_ctx;

/* One stage of a protocol: jam at a target pressure, or relax a dilated
 * packing at fixed volume. */
typedef enum { STAGE_PRESSURE, STAGE_VOLUME } stage_kind;
typedef struct {
    stage_kind kind;
    double p;                 /* target pressure (STAGE_PRESSURE) */
    double phi;               /* target volume fraction (STAGE_VOLUME) */
    char label[32];
    int index;
    int keep;                 /* its jammed packing is a state of the protocol */
} stage;

static void pressure_tensor(gp_sim *s, double pt[6])
{
    double k[6];
    gp_sim_kinetic_tensor(s, k);
    gp_stress_pressure_tensor(k, s->virial, &s->box, pt);
}

/* The diagonal stress criterion of jamming.h for the job's stress mode, on
 * the pressure tensor pt. */
static int stress_settled(const double pt[6], const gp_job *job, double p_target)
{
    double tol = job->jamming.stress_tol * p_target;
    int coupled = job->stress == GP_STRESS_ISO || job->stress == GP_STRESS_TRI_COUPLE;
    if (coupled)
        return fabs((pt[0] + pt[1] + pt[2]) / 3.0 - p_target) < tol;
    for (int a = 0; a < 3; a++)
        if (fabs(pt[a] - p_target) >= tol)
            return 0;
    return 1;
}

static double phi_now(const run_ctx *c)
{
    return c->solid / gp_box_volume(&c->s->box);
}

static gp_state *new_state(gp_outcome *out)
{
    if (out->n_states == out->cap) {
        int cap = out->cap ? 2 * out->cap : 8;
        gp_state *a = realloc(out->states, cap * sizeof *a);
        if (!a)
            return NULL;
        out->states = a;
        out->cap = cap;
    }
    return &out->states[out->n_states++];
}

/* Measures the state from the contacts recorded at the last force call. */
static int measure(run_ctx *c, gp_state *st)
{
    gp_sim *s = c->s;
    const gp_job *job = c->job;
    gp_contacts *cl = &s->contacts;
    gp_contacts_sync(cl);
    gp_contact_force *cf = malloc(((size_t)cl->n_pairs + 1) * sizeof *cf);
    if (!cf)
        return -1;
    size_t nc = 0;
    for (int q = 0; q < cl->n_pairs; q++)
        if (cl->touch[q])
            cf[nc++] = (gp_contact_force){cl->i[q], cl->j[q], cl->fn[q], cl->ft[q]};
    int frictional = job->friction > job->rattlers.friction_threshold;
    int z_min = frictional ? job->rattlers.z_min_frictional : job->rattlers.z_min_frictionless;
    /* The solver rescales F_t to mu |F_n| when sliding: equal up to roundoff. */
    int rc = gp_analysis_contacts(s->p.n, cf, nc, job->friction, z_min, 1e-9, &st->contacts);
    gp_analysis_force_histogram(cf, nc, job->friction, job->histogram_bins, st->histogram);
    free(cf);
    pressure_tensor(s, st->pressure_tensor);
    st->pressure_measured = (st->pressure_tensor[0] + st->pressure_tensor[1] + st->pressure_tensor[2]) / 3.0;
    st->phi = phi_now(c);
    gp_box_cell_shape(&s->box, st->cell_lengths, st->cell_angles);
    st->kinetic_energy = gp_stress_translational_ke(&s->p) / s->p.n;
    return rc;
}

static void write_series_row(run_ctx *c, double stage_time, const char *label)
{
    FILE *f = c->io->series;
    if (!f || c->s->time + 1e-9 < c->pos->next_series)
        return;
    double pt[6];
    pressure_tensor(c->s, pt);
    fprintf(f, "%.10g \"%s\" %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g\n", c->s->time, label,
            stage_time, gp_stress_translational_ke(&c->s->p) / c->s->p.n, pt[0], pt[1], pt[2],
            (pt[0] + pt[1] + pt[2]) / 3.0, phi_now(c), gp_box_volume(&c->s->box), pt[3], pt[4], pt[5]);
    c->pos->next_series = c->s->time + c->job->time_series_interval;
}

/* The configuration now as a trajectory frame, timestep = the step count. */
static int write_frame(run_ctx *c)
{
    if (gp_lammps_write_dump_frame(c->io->trajectory, c->s->step, &c->s->box, &c->s->p, c->s->threads)) {
        if (!c->out->error[0]) /* a failed stage's own message comes first */
            snprintf(c->out->error, sizeof c->out->error, "out of memory writing a trajectory frame at step %ld",
                     c->s->step);
        return 1;
    }
    c->pos->last_frame_step = c->s->step;
    return 0;
}

/* A frame when trajectory_interval has passed since the last, by the time
 * series' rule (write_series_row).  0, or 1 failed. */
static int write_due_frame(run_ctx *c)
{
    if (!c->io->trajectory || c->s->time + 1e-9 < c->pos->next_frame)
        return 0;
    c->pos->next_frame = c->s->time + c->job->trajectory_interval;
    return write_frame(c);
}

/* A coarse sample (coarse.h) after the stage's step pos->k when it is one
 * of the schedule's; pm the measured pressure after it.  0, or 1 out of
 * memory. */
static int coarse_sample(run_ctx *c, double pm)
{
    if (!c->job->coarse_series || c->pos->k != c->next_coarse)
        return 0;
    c->next_coarse = gp_coarse_next_step(c->pos->k);
    double v[GP_COARSE_VALUES];
    v[GP_COARSE_T] = c->pos->k * c->job->dt;
    v[GP_COARSE_PHI] = phi_now(c);
    v[GP_COARSE_P] = pm;
    v[GP_COARSE_KE] = gp_stress_translational_ke(&c->s->p) / c->s->p.n;
    if (gp_coarse_add(&c->pos->coarse, v) == 0)
        return 0;
    snprintf(c->out->error, sizeof c->out->error, "out of memory keeping the coarse series at step %ld",
             c->s->step);
    return 1;
}

/* The stage's series completed for its state st (measured at its last
 * step): that step and t_jam.  0, or -1 out of memory. */
static int coarse_finish(run_ctx *c, const gp_state *st)
{
    gp_coarse *co = &c->pos->coarse;
    if (!c->job->coarse_series)
        return 0;
    double t = c->pos->k * c->job->dt;
    double last[GP_COARSE_VALUES] = {t, st->phi, st->pressure_measured, st->kinetic_energy};
    if ((co->n == 0 || co->v[(size_t)(co->n - 1) * GP_COARSE_VALUES + GP_COARSE_T] != t) &&
        gp_coarse_add(co, last))
        return -1;
    return isfinite(st->t_jam) ? gp_coarse_insert_at(co, st->t_jam) : 0;
}

static int step(run_ctx *c)
{
    gp_sim_status st = gp_sim_step(c->s);
    c->out->steps++;
    double m[3];
    if (c->s->step % 1000 == 0) {
        gp_particles_momentum(&c->s->p, m);
        c->out->max_momentum = fmax(c->out->max_momentum, fmax(fabs(m[0]), fmax(fabs(m[1]), fabs(m[2]))));
    }
    if (st != GP_SIM_OK) {
        snprintf(c->out->error, sizeof c->out->error, "simulation failed at step %ld: %s", c->s->step,
                 gp_sim_status_text(st));
        c->out->deterministic = gp_sim_status_repeats(st);
        return 1;
    }
    return 0;
}

static double clock_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int save(run_ctx *c)
{
    const gp_protocol_io *io = c->io;
    if (!io->checkpoint)
        return 0;
    if (io->series)
        fflush(io->series);
    if (io->trajectory)
        fflush(io->trajectory); /* the checkpoint stores both files' lengths */
    gp_contacts_sync(&c->s->contacts); /* the histories the checkpoint stores */
    if (io->checkpoint(io->ctx, c->s, c->pos, c->out)) {
        snprintf(c->out->error, sizeof c->out->error, "cannot write the checkpoint");
        return 1;
    }
    c->next_checkpoint = clock_seconds() + io->interval;
    return 0;
}

/* Between two steps: 0 go on, 1 failed, 2 stopped (after a last checkpoint). */
static int between_steps(run_ctx *c)
{
    if (*c->io->stop)
        return save(c) ? 1 : 2;
    if (c->io->checkpoint && c->io->interval > 0 && c->pos->k % 256 == 0 && clock_seconds() >= c->next_checkpoint)
        return save(c);
    return 0;
}

/* Feeds the detector after each step of the stage; returns the measured
 * pressure. */
static double observe(run_ctx *c, const stage *sd)
{
    double pt[6];
    pressure_tensor(c->s, pt);
    double pm = (pt[0] + pt[1] + pt[2]) / 3.0;
    int stress_ok = sd->kind == STAGE_PRESSURE && stress_settled(pt, c->job, sd->p);
    int tri = c->job->stress == GP_STRESS_TRI || c->job->stress == GP_STRESS_TRI_COUPLE;
    double shear[3] = {0.0, 0.0, 0.0};
    if (tri && sd->kind == STAGE_PRESSURE)
        shear[0] = pt[3], shear[1] = pt[4], shear[2] = pt[5];
    gp_jam_observe(&c->pos->det, phi_now(c), pm, stress_ok, shear);
    return pm;
}

/* The stage's set-up: its target pressure, or the affine dilation to its
 * volume fraction with the barostat off. */
static int begin_stage(run_ctx *c, const stage *sd)
{
    gp_sim *s = c->s;
    const gp_job *job = c->job;
    if (sd->kind == STAGE_PRESSURE && c->pos->stage == 0) {
        s->barostat_on = 1;
        gp_barostat_set_target(&s->baro, sd->p);
    } else if (sd->kind == STAGE_PRESSURE) {
        /* A new target as LAMMPS applies one: a new fix nph (strain rates
         * zero) and a new run (its setup force call).  Carrying the strain
         * rates over instead keeps the cell's shear oscillation of the last
         * stage alive against a target up to 10^3 times smaller. */
        s->barostat_on = 1;
        gp_barostat_init(&s->baro, job->stress, sd->p, job->pdamp, job->drag, job->dt, s->p.n, &s->box);
        gp_sim_status st = gp_sim_resetup(s);
        if (st != GP_SIM_OK) {
            snprintf(c->out->error, sizeof c->out->error, "setup of stage '%s' failed: %s", sd->label,
                     gp_sim_status_text(st));
            c->out->deterministic = gp_sim_status_repeats(st);
            return 1;
        }
    } else {
        s->barostat_on = 0;
        gp_sim_status st = gp_sim_dilate(s, cbrt(phi_now(c) / sd->phi));
        if (st != GP_SIM_OK) {
            snprintf(c->out->error, sizeof c->out->error, "dilation to phi %g failed: %s", sd->phi,
                     gp_sim_status_text(st));
            c->out->deterministic = gp_sim_status_repeats(st);
            return 1;
        }
    }
    gp_jam_init(&c->pos->det, &c->job->jamming, c->job->pdamp, sd->kind == STAGE_VOLUME);
    gp_coarse_free(&c->pos->coarse);
    c->pos->k = 0;
    c->pos->started = 1;
    observe(c, sd);
    return 0;
}

/* One check of the detector at stage time t, pm the measured pressure now:
 * 1 jammed. */
static int check(run_ctx *c, const stage *sd, double t, double pm)
{
    gp_sim *s = c->s;
    double ke = gp_stress_translational_ke(&s->p) / s->p.n;
    gp_jam_detector *det = &c->pos->det;
    if (sd->kind == STAGE_PRESSURE)
        return gp_jam_sample(det, t, ke, sd->p);
    if (t > c->job->pdamp && pm < c->job->protocol.p_unjam) {
        snprintf(c->out->end, sizeof c->out->end,
                 "unjammed at volume step %d (phi %.4f): measured pressure %.3g fell below p_unjam %.3g",
                 sd->index, sd->phi, pm, c->job->protocol.p_unjam);
        c->out->ended = 1;
        return 0;
    }
    return gp_jam_sample(det, t, ke, pm);
}

/* Measures the jammed packing (its last step recorded the contact forces)
 * and appends it as a state when the stage keeps one.  0 or 1. */
static int finish_stage(run_ctx *c, const stage *sd)
{
    gp_state st;
    memset(&st, 0, sizeof st);
    st.histogram = calloc((size_t)c->job->histogram_bins, sizeof(double));
    if (!st.histogram || measure(c, &st)) {
        free(st.histogram);
        snprintf(c->out->error, sizeof c->out->error, "out of memory measuring the %s state", sd->label);
        return 1;
    }
    snprintf(st.label, sizeof st.label, "%s", sd->label);
    st.index = sd->index;
    st.pressure_applied = sd->kind == STAGE_PRESSURE ? sd->p : NAN;
    st.t_jam = c->pos->det.t_jam;
    st.time = c->pos->k * c->job->dt;
    st.steps = c->pos->k;
    st.time_jammed = c->pos->det.t_jammed;
    st.phi_jammed = c->pos->det.phi_jammed;
    if (!sd->keep) {
        free(st.histogram);
        return 0;
    }
    gp_state *slot = coarse_finish(c, &st) ? NULL : new_state(c->out);
    if (!slot) {
        free(st.histogram);
        snprintf(c->out->error, sizeof c->out->error, "out of memory storing the %s state", sd->label);
        return 1;
    }
    st.coarse = c->pos->coarse; /* the state owns the series now */
    memset(&c->pos->coarse, 0, sizeof c->pos->coarse);
    *slot = st;
    return 0;
}

/* Runs (or continues) one stage until jammed at or after its hold.  0
 * jammed (or, method V, unjammed: out->ended), 1 failed, 2 stopped. */
static int run_stage(run_ctx *c, const stage *sd)
{
    gp_protocol_pos *pos = c->pos;
    const gp_job *job = c->job;
    if (!pos->started && begin_stage(c, sd))
        return 1;
    c->next_coarse = gp_coarse_next_step(pos->k); /* from the step alone: a resumed stage as a fresh one */
    /* Jammed before its hold, the stage goes on at its target; after it,
     * it ends at the first check that finds it jammed (again): its final
     * state is a jammed one, as without a hold. */
    double hold = gp_job_stage_hold(job, sd->kind == STAGE_PRESSURE ? sd->p : NAN);
    /* gp_job_parse holds both to GP_LIMIT_STAGE_STEPS; they are clamped
     * before the conversion to long all the same.  A check interval longer
     * than the stage checks never, as max_steps + 1 does. */
    double ms = gp_job_stage_steps(job), spc = gp_job_steps_per_check(job);
    long max_steps = ms <= GP_LIMIT_STAGE_STEPS ? (long)ms : (long)GP_LIMIT_STAGE_STEPS;
    long steps_per_check = spc <= (double)max_steps ? (long)spc : max_steps + 1;
    int rc = 0, jammed = 0;
    while (!jammed && !c->out->ended && pos->k < max_steps) {
        if ((rc = between_steps(c)))
            return rc;
        /* A check's step records the contact forces: if it finds the
         * stage jammed, that step is the state measured. */
        c->s->record_forces = (pos->k + 1) % steps_per_check == 0;
        int failed = step(c);
        c->s->record_forces = 0;
        if (failed)
            return 1;
        pos->k++;
        double t = pos->k * job->dt;
        write_series_row(c, t, sd->label);
        if (write_due_frame(c))
            return 1;
        double pm = observe(c, sd);
        if (coarse_sample(c, pm))
            return 1;
        if (pos->k % steps_per_check == 0)
            jammed = check(c, sd, t, pm) && t >= hold;
    }
    if (!jammed && !c->out->ended) {
        /* Jammed during its hold but not once after it. */
        char held[96] = "";
        if (!isnan(pos->det.t_jammed))
            snprintf(held, sizeof held, " again after its hold of %g tau (it jammed at %g tau)", hold,
                     pos->det.t_jammed);
        if (sd->kind == STAGE_VOLUME) {
            snprintf(c->out->end, sizeof c->out->end,
                     "unjammed at volume step %d (phi %.4f): did not relax%s within max_time %g tau", sd->index,
                     sd->phi, held, job->jamming.max_time);
            c->out->ended = 1;
        } else {
            snprintf(c->out->error, sizeof c->out->error,
                     "stage '%s' (P = %g) did not jam%s within max_time %g tau (%ld steps)", sd->label, sd->p,
                     held, job->jamming.max_time, pos->k);
            c->out->deterministic = 1; /* the same steps again would end the same */
            return 1;
        }
    }
    rc = c->out->ended ? 0 : finish_stage(c, sd);
    gp_jam_free(&pos->det);
    gp_coarse_free(&pos->coarse);
    pos->started = 0;
    pos->k = 0;
    if (rc == 0)
        pos->stage++;
    return rc;
}

static void set_stage(stage *sd, stage_kind kind, double p, int index, int keep, const char *fmt, int arg)
{
    sd->kind = kind;
    sd->p = p;
    sd->phi = 0.0;
    sd->index = index;
    sd->keep = keep;
    snprintf(sd->label, sizeof sd->label, fmt, arg);
}

/* Stage number n of the job's protocol; 0 when the protocol is complete. */
static int stage_at(const gp_job *job, const gp_outcome *out, int n, stage *sd)
{
    const gp_protocol *pr = &job->protocol;
    switch (pr->method) {
    case GP_METHOD_I:
        set_stage(sd, STAGE_PRESSURE, pr->pressure, 0, 1, "final", 0);
        return n == 0;
    case GP_METHOD_II:
        if (n == 0)
            set_stage(sd, STAGE_PRESSURE, pr->p_initial, 0, 1, "initial", 0);
        else
            set_stage(sd, STAGE_PRESSURE, pr->pressure, 1, 1, "final", 0);
        return n < 2;
    case GP_METHOD_III:
        /* The compressed packing of each cycle is a waypoint, not a state. */
        if (n % 2 == 0)
            set_stage(sd, STAGE_PRESSURE, pr->p_initial, n / 2 + 1, 0, "compress %d", n / 2 + 1);
        else
            set_stage(sd, STAGE_PRESSURE, pr->pressure, n / 2 + 1, 1, "cycle %d", n / 2 + 1);
        return n < 2 * pr->cycles;
    case GP_METHOD_IV: {
        double p = n == pr->steps ? pr->pressure : pr->p_initial - n * (pr->p_initial - pr->pressure) / pr->steps;
        set_stage(sd, STAGE_PRESSURE, p, n, 1, "step %d", n);
        return n <= pr->steps;
    }
    case GP_METHOD_V:
        if (n == 0) {
            set_stage(sd, STAGE_PRESSURE, pr->p_initial, 0, 1, "step 0", 0);
            return 1;
        }
        set_stage(sd, STAGE_VOLUME, 0.0, n, 1, "step %d", n);
        sd->phi = out->states[0].phi - n * pr->dphi;
        /* At most gp_job_max_volume_steps, which bounds the result: from
         * any packing of phi <= 1 the dilation reaches phi <= 0 first. */
        return !out->ended && sd->phi > 0.0 && n <= gp_job_max_volume_steps(job);
    }
    return 0;
}

int gp_protocol_run(gp_sim *s, const gp_job *job, gp_protocol_pos *pos, gp_outcome *out,
                    const gp_protocol_io *io)
{
    run_ctx c = {s, job, pos, out, io, clock_seconds() + io->interval,
                 gp_analysis_solid_volume(s->p.radius, s->p.n), 0};
    if (io->series && pos->stage == 0 && !pos->started)
        fprintf(io->series, "# time stage stage_time ke_per_particle pxx pyy pzz pressure phi volume pxy pxz pyz\n");
    int rc = 0;
    stage sd;
    while (rc == 0 && stage_at(job, out, pos->stage, &sd))
        rc = run_stage(&c, &sd);
    if (rc == 0 && job->protocol.method == GP_METHOD_V && !out->ended && sd.phi > 0.0) {
        /* Stopped by the step count, not by phi <= 0: a packing denser than 1. */
        snprintf(out->end, sizeof out->end,
                 "stopped after %d volume steps (phi %.4f): at most ceil(1 / dphi), the dilation from phi 1 to 0",
                 pos->stage - 1, sd.phi + job->protocol.dphi);
        out->ended = 1;
    }
    /* The last frame is the packing the job ends with (output.final_data's). */
    if (rc != 2 && io->trajectory && pos->last_frame_step != s->step && write_frame(&c) && rc == 0)
        rc = 1;
    if (rc == 1)
        out->failed = 1;
    out->flips = s->flips;
    out->rebuilds = s->rebuilds;
    return rc;
}

void gp_protocol_pos_free(gp_protocol_pos *pos)
{
    gp_jam_free(&pos->det);
    gp_coarse_free(&pos->coarse);
    memset(pos, 0, sizeof *pos);
}

void gp_outcome_free(gp_outcome *out)
{
    for (int k = 0; k < out->n_states; k++) {
        free(out->states[k].histogram);
        gp_coarse_free(&out->states[k].coarse);
    }
    free(out->states);
    memset(out, 0, sizeof *out);
}
