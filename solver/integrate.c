/* integrate.c: the time step (see integrate.h).  gp_sim_step is meant to
 * be read against PHYSICS.md section 2; each phase is a named call. */
#include "integrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "stress.h"

const char *gp_sim_status_text(gp_sim_status st)
{
    switch (st) {
    case GP_SIM_OK: return "ok";
    case GP_SIM_NOMEM: return "out of memory";
    case GP_SIM_BOX_TOO_SMALL: return "periodic cell thinner than twice the neighbour cutoff";
    case GP_SIM_NOT_FINITE: return "state became NaN or infinite";
    }
    return "unknown status";
}

/* v += (dt/2) F/m, w += (dt/2) tau/I. */
static void kick_velocities(gp_sim *s)
{
    gp_particles *p = &s->p;
    const double dtf = 0.5 * s->law.dt;
    const double dtfrotate = dtf / GP_INERTIA_FACTOR;
    for (int i = 0; i < p->n; i++) {
        const double dtfm = dtf / p->mass[i];
        p->vx[i] += dtfm * p->fx[i];
        p->vy[i] += dtfm * p->fy[i];
        p->vz[i] += dtfm * p->fz[i];
        const double dtirotate = dtfrotate / (p->radius[i] * p->radius[i] * p->mass[i]);
        p->wx[i] += dtirotate * p->tx[i];
        p->wy[i] += dtirotate * p->ty[i];
        p->wz[i] += dtirotate * p->tz[i];
    }
}

/* x += dt v. */
static void drift_positions(gp_sim *s)
{
    gp_particles *p = &s->p;
    const double dtv = s->law.dt;
    for (int i = 0; i < p->n; i++) {
        p->x[i] += dtv * p->vx[i];
        p->y[i] += dtv * p->vy[i];
        p->z[i] += dtv * p->vz[i];
    }
}

void gp_sim_wrap(gp_sim *s)
{
    gp_particles *p = &s->p;
    for (int i = 0; i < p->n; i++) {
        double x[3] = {p->x[i], p->y[i], p->z[i]}, f[3];
        gp_box_to_frac(&s->box, x, f);
        for (int a = 0; a < 3; a++) {
            /* LAMMPS Domain::pbc in lamda coordinates, repeated if needed. */
            while (f[a] < 0.0)
                f[a] += 1.0;
            while (f[a] >= 1.0) {
                f[a] -= 1.0;
                if (f[a] < 0.0)
                    f[a] = 0.0;
            }
        }
        gp_box_from_frac(&s->box, f, x);
        p->x[i] = x[0];
        p->y[i] = x[1];
        p->z[i] = x[2];
    }
}

static int box_is_finite(const gp_box *b)
{
    for (int a = 0; a < 6; a++)
        if (!isfinite(b->h[a]))
            return 0;
    return isfinite(b->lo[0]) && isfinite(b->lo[1]) && isfinite(b->lo[2]);
}

gp_sim_status gp_sim_rebuild(gp_sim *s)
{
    if (!box_is_finite(&s->box))
        return GP_SIM_NOT_FINITE;
    if (gp_box_flip(&s->box))
        s->flips++;
    gp_sim_wrap(s);
    int rc = gp_contacts_build(&s->contacts, &s->p, &s->box);
    if (rc == -1)
        return GP_SIM_NOMEM;
    if (rc == -2)
        return GP_SIM_BOX_TOO_SMALL;
    s->rebuilds++;
    return GP_SIM_OK;
}

/* A flip is due when a tilt passed its limit: only the representation
 * changes, but the list's image codes must be rebuilt with it. */
static int flip_due(const gp_box *b)
{
    double xmax = GP_BOX_FLIP_LIMIT * b->h[0], ymax = GP_BOX_FLIP_LIMIT * b->h[1];
    return b->yz < -ymax || b->yz >= ymax || b->xz < -xmax || b->xz >= xmax || b->xy < -xmax ||
           b->xy >= xmax;
}

static gp_sim_status rebuild_if_needed(gp_sim *s)
{
    if (!flip_due(&s->box) && !gp_contacts_need_rebuild(&s->contacts, &s->p, &s->box))
        return GP_SIM_OK;
    return gp_sim_rebuild(s);
}

static void compute_forces(gp_sim *s, gp_force_mode mode)
{
    gp_force_compute(&s->law, &s->p, &s->contacts, &s->box, mode, s->record_forces, s->virial);
}

gp_sim_status gp_sim_setup(gp_sim *s)
{
    double r_max = 0.0;
    for (int i = 0; i < s->p.n; i++)
        r_max = fmax(r_max, s->p.radius[i]);
    if (gp_contacts_init(&s->contacts, s->p.n, r_max, s->skin))
        return GP_SIM_NOMEM;
    gp_sim_status st = gp_sim_rebuild(s);
    if (st != GP_SIM_OK)
        return st;
    compute_forces(s, GP_FORCE_SETUP);
    return GP_SIM_OK;
}

gp_sim_status gp_sim_dilate(gp_sim *s, double factor)
{
    gp_box *b = &s->box;
    gp_box old = *b;
    double lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        double centre = 0.5 * (b->lo[a] + b->hi[a]);
        lo[a] = centre + factor * (b->lo[a] - centre);
        hi[a] = centre + factor * (b->hi[a] - centre);
    }
    gp_box_set(b, lo, hi, factor * b->xy, factor * b->xz, factor * b->yz);
    gp_particles *p = &s->p;
    for (int i = 0; i < p->n; i++) {
        double x[3] = {p->x[i], p->y[i], p->z[i]}, f[3];
        gp_box_to_frac(&old, x, f);
        gp_box_from_frac(b, f, x);
        p->x[i] = x[0], p->y[i] = x[1], p->z[i] = x[2];
    }
    return gp_sim_resetup(s);
}

gp_sim_status gp_sim_resetup(gp_sim *s)
{
    gp_sim_status st = gp_sim_rebuild(s);
    if (st == GP_SIM_OK)
        compute_forces(s, GP_FORCE_SETUP);
    return st;
}

gp_sim_status gp_sim_step(gp_sim *s)
{
    gp_barostat *b = &s->baro;
    const int baro = s->barostat_on;

    if (baro) {
        gp_barostat_half_kick(b, &s->p, s->virial, &s->box); /* 1-2: K, P(n); box half-kick */
        gp_barostat_scale_velocities(b, &s->p);               /* 3 */
    }
    kick_velocities(s);                                       /* 4 */
    if (baro)
        gp_barostat_remap(b, &s->box, &s->p);                 /* 5 */
    drift_positions(s);                                       /* 6 */
    if (baro)
        gp_barostat_remap(b, &s->box, &s->p);                 /* 7 */
    gp_sim_status st = rebuild_if_needed(s);                  /* 8 */
    if (st != GP_SIM_OK)
        return st;
    compute_forces(s, GP_FORCE_STEP);                         /* 9 */
    kick_velocities(s);                                       /* 10 */
    if (baro) {
        gp_barostat_scale_velocities(b, &s->p);               /* 11 */
        gp_barostat_half_kick(b, &s->p, s->virial, &s->box); /* 12-13: K, P(n+1); box half-kick */
    }
    s->step++;
    s->time += s->law.dt;
    if (baro && !box_is_finite(&s->box))
        return GP_SIM_NOT_FINITE;
    return GP_SIM_OK;
}

void gp_sim_free(gp_sim *s)
{
    gp_contacts_free(&s->contacts);
    gp_particles_free(&s->p);
}
