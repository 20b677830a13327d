/* protocol.c: protocol stages and state measurement (see protocol.h). */
#include "protocol.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "jamming.h"
#include "stress.h"

typedef struct {
    gp_sim *s;
    const gp_job *job;
    gp_outcome *out;
    volatile int *stop;
    FILE *series;
    double next_series;
} run_ctx;

static void pressure_tensor(const gp_sim *s, double pt[6])
{
    double k[6];
    gp_stress_kinetic_tensor(&s->p, k);
    gp_stress_pressure_tensor(k, s->virial, &s->box, pt);
}

/* The stress criterion of jamming.h for the job's stress mode. */
static int stress_settled(const gp_sim *s, const gp_job *job, double p_target)
{
    double pt[6];
    pressure_tensor(s, pt);
    double tol = job->jamming.stress_tol * p_target;
    int coupled = job->stress == GP_STRESS_ISO || job->stress == GP_STRESS_TRI_COUPLE;
    if (coupled) {
        if (fabs((pt[0] + pt[1] + pt[2]) / 3.0 - p_target) >= tol)
            return 0;
    } else {
        for (int a = 0; a < 3; a++)
            if (fabs(pt[a] - p_target) >= tol)
                return 0;
    }
    if (job->stress == GP_STRESS_TRI || job->stress == GP_STRESS_TRI_COUPLE)
        for (int a = 3; a < 6; a++)
            if (fabs(pt[a]) >= tol)
                return 0;
    return 1;
}

static double phi_now(const gp_sim *s)
{
    return gp_analysis_phi(s->p.radius, s->p.n, gp_box_volume(&s->box));
}

static gp_state *new_state(gp_outcome *out, int nbins)
{
    if (out->n_states == out->cap) {
        int cap = out->cap ? 2 * out->cap : 8;
        gp_state *a = realloc(out->states, cap * sizeof *a);
        if (!a)
            return NULL;
        out->states = a;
        out->cap = cap;
    }
    gp_state *st = &out->states[out->n_states];
    memset(st, 0, sizeof *st);
    st->histogram = calloc((size_t)nbins, sizeof(double));
    if (!st->histogram)
        return NULL;
    out->n_states++;
    return st;
}

/* Measures the state from the contacts recorded at the last force call. */
static int measure(run_ctx *c, gp_state *st)
{
    gp_sim *s = c->s;
    const gp_job *job = c->job;
    gp_contacts *cl = &s->contacts;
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
    st->phi = phi_now(s);
    gp_box_cell_shape(&s->box, st->cell_lengths, st->cell_angles);
    st->kinetic_energy = gp_stress_translational_ke(&s->p) / s->p.n;
    return rc;
}

static void write_series_row(run_ctx *c, double stage_time, const char *label)
{
    if (!c->series || c->s->time + 1e-9 < c->next_series)
        return;
    double pt[6];
    pressure_tensor(c->s, pt);
    fprintf(c->series, "%.10g %s %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g\n", c->s->time, label, stage_time,
            gp_stress_translational_ke(&c->s->p) / c->s->p.n, pt[0], pt[1], pt[2],
            (pt[0] + pt[1] + pt[2]) / 3.0, phi_now(c->s), gp_box_volume(&c->s->box));
    c->next_series = c->s->time + c->job->time_series_interval;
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
        return 1;
    }
    return 0;
}

/* Runs one stage at target pressure p until jammed; on success appends its
 * state.  Returns 0 jammed, 1 failed, 2 stopped. */
static int run_stage(run_ctx *c, double p, const char *label, int index)
{
    gp_sim *s = c->s;
    const gp_job *job = c->job;
    gp_barostat_set_target(&s->baro, p);
    gp_jam_detector det;
    gp_jam_init(&det, &job->jamming, job->pdamp);
    long steps_per_check = (long)llround(job->jamming.check_interval / job->dt);
    if (steps_per_check < 1)
        steps_per_check = 1;
    long max_steps = (long)ceil(job->jamming.max_time / job->dt);
    long k = 0;
    int rc = 1, jammed = 0;
    while (!jammed && k < max_steps) {
        if (*c->stop) {
            rc = 2;
            break;
        }
        if (step(c))
            break;
        k++;
        double t = k * job->dt;
        write_series_row(c, t, label);
        if (k % steps_per_check == 0)
            jammed = gp_jam_sample(&det, t, gp_stress_translational_ke(&s->p) / s->p.n, phi_now(s), p,
                                   stress_settled(s, job, p));
    }
    if (jammed) {
        /* One more step records the contact forces the state is measured on. */
        s->record_forces = 1;
        int failed = step(c);
        s->record_forces = 0;
        k++;
        gp_state *st = failed ? NULL : new_state(c->out, job->histogram_bins);
        if (st && measure(c, st) == 0) {
            snprintf(st->label, sizeof st->label, "%s", label);
            st->index = index;
            st->pressure_applied = p;
            st->t_jam = det.t_jam;
            st->time = k * job->dt;
            st->steps = k;
            rc = 0;
        } else if (!failed) {
            snprintf(c->out->error, sizeof c->out->error, "out of memory measuring the %s state", label);
        }
    } else if (rc == 1 && !c->out->error[0]) {
        snprintf(c->out->error, sizeof c->out->error,
                 "stage '%s' (P = %g) did not jam within max_time %g tau (%ld steps)", label, p,
                 job->jamming.max_time, k);
    }
    gp_jam_free(&det);
    if (rc == 1)
        c->out->failed = 1;
    return rc;
}

int gp_protocol_run(gp_sim *s, const gp_job *job, gp_outcome *out, volatile int *stop, FILE *series)
{
    memset(out, 0, sizeof *out);
    run_ctx c = {s, job, out, stop, series, 0.0};
    if (series)
        fprintf(series, "# time stage stage_time ke_per_particle pxx pyy pzz pressure phi volume\n");
    const gp_protocol *pr = &job->protocol;
    char label[32];
    int rc = 0;
    switch (pr->method) {
    case GP_METHOD_I:
        rc = run_stage(&c, pr->pressure, "final", 0);
        break;
    case GP_METHOD_II:
        rc = run_stage(&c, pr->p_initial, "initial", 0);
        if (rc == 0)
            rc = run_stage(&c, pr->pressure, "final", 0);
        break;
    case GP_METHOD_III:
        for (int k = 1; rc == 0 && k <= pr->cycles; k++) {
            snprintf(label, sizeof label, "compress %d", k);
            rc = run_stage(&c, pr->p_initial, label, k);
            /* The compressed packing is a waypoint, not a state of the protocol. */
            if (rc == 0)
                free(out->states[--out->n_states].histogram);
            snprintf(label, sizeof label, "cycle %d", k);
            if (rc == 0)
                rc = run_stage(&c, pr->pressure, label, k);
        }
        break;
    case GP_METHOD_IV:
        rc = run_stage(&c, pr->p_initial, "step 0", 0);
        for (int k = 1; rc == 0 && k <= pr->steps; k++) {
            double p = k == pr->steps ? pr->pressure
                                      : pr->p_initial - k * (pr->p_initial - pr->pressure) / pr->steps;
            snprintf(label, sizeof label, "step %d", k);
            rc = run_stage(&c, p, label, k);
        }
        break;
    case GP_METHOD_V:
        snprintf(out->error, sizeof out->error, "method V (volume steps) is not implemented yet");
        out->failed = 1;
        rc = 1;
        break;
    }
    out->flips = s->flips;
    out->rebuilds = s->rebuilds;
    return rc;
}

void gp_outcome_free(gp_outcome *out)
{
    for (int k = 0; k < out->n_states; k++)
        free(out->states[k].histogram);
    free(out->states);
    memset(out, 0, sizeof *out);
}
