/* barostat.c: fix nph/sphere's box dynamics (see barostat.h).  Operation
 * order and grouping mirror LAMMPS FixNH so both round alike. */
#include "barostat.h"

#include <math.h>
#include <string.h>

#include "stress.h"

void gp_barostat_init(gp_barostat *b, gp_stress_mode mode, double p_target, double pdamp, double drag,
                      double dt, int n_atoms, const gp_box *box)
{
    memset(b, 0, sizeof *b);
    b->mode = mode;
    b->triclinic = mode == GP_STRESS_TRI || mode == GP_STRESS_TRI_COUPLE;
    b->couple = mode == GP_STRESS_TRI_COUPLE || mode == GP_STRESS_ISO;
    b->iso = mode == GP_STRESS_ISO;
    /* LAMMPS turns tilt scaling on for a tilted box unless tilts are barostatted. */
    if (!b->triclinic) {
        b->scale_tilt[0] = box->yz != 0.0;
        b->scale_tilt[1] = box->xz != 0.0;
        b->scale_tilt[2] = box->xy != 0.0;
    }
    b->p_target = p_target;
    b->pdamp = pdamp;
    b->drag = drag;
    b->dt = dt;
    b->n_atoms = n_atoms;
    double p_freq = 1.0 / pdamp;
    double nkt = (n_atoms + 1) * 1.0;
    for (int a = 0; a < 6; a++)
        b->mass[a] = nkt / (p_freq * p_freq);
    b->drag_factor = 1.0 - (dt * p_freq * drag / 1.0);
    for (int a = 0; a < 3; a++)
        b->fixed_point[a] = 0.5 * (box->lo[a] + box->hi[a]);
}

void gp_barostat_set_target(gp_barostat *b, double p_target)
{
    b->p_target = p_target;
}

/* The pressure each barostatted component feels, Voigt order. */
static void measure_pressure(gp_barostat *b, const gp_particles *p, const double virial[6], const gp_box *box,
                             const double kin[6])
{
    if (b->iso) {
        double ps = gp_stress_pressure_scalar(p, virial, box);
        b->p_current[0] = b->p_current[1] = b->p_current[2] = ps;
        return;
    }
    double pt[6];
    gp_stress_pressure_tensor(kin, virial, box, pt);
    if (b->couple) {
        double ave = 1.0 / 3.0 * (pt[0] + pt[1] + pt[2]);
        b->p_current[0] = b->p_current[1] = b->p_current[2] = ave;
    } else {
        b->p_current[0] = pt[0];
        b->p_current[1] = pt[1];
        b->p_current[2] = pt[2];
    }
    b->p_current[3] = pt[5];
    b->p_current[4] = pt[4];
    b->p_current[5] = pt[3];
}

void gp_barostat_half_kick(gp_barostat *b, const gp_particles *p, const double kin[6], const double virial[6],
                           const gp_box *box)
{
    measure_pressure(b, p, virial, box, kin);
    const double dthalf = 0.5 * b->dt;
    const double volume = box->h[0] * box->h[1] * box->h[2];
    const double pdim_n = 3.0 * b->n_atoms;
    /* p_hydro as LAMMPS sums it: (P + P + P) / 3 need not round to P. */
    const double p_hydro = (b->p_target + b->p_target + b->p_target) / 3.0;

    if (b->iso) {
        double dof = gp_stress_dof(p->n);
        double t = gp_stress_kinetic_trace(p) * (1.0 / dof);
        b->mtk_term1 = dof * 1.0 * t / pdim_n;
    } else {
        b->mtk_term1 = (kin[0] + kin[1] + kin[2]) / pdim_n;
    }
    for (int a = 0; a < 3; a++) {
        double f = (b->p_current[a] - p_hydro) * volume / (b->mass[a] * 1.0) + b->mtk_term1 / b->mass[a];
        b->eps_dot[a] += f * dthalf;
        b->eps_dot[a] *= b->drag_factor;
    }
    /* mtk2 comes after the diagonal kick (a known trap). */
    b->mtk_term2 = (b->eps_dot[0] + b->eps_dot[1] + b->eps_dot[2]) / pdim_n;
    if (b->triclinic)
        for (int a = 3; a < 6; a++) {
            double f = b->p_current[a] * volume / (b->mass[a] * 1.0);
            b->eps_dot[a] += f * dthalf;
            b->eps_dot[a] *= b->drag_factor;
        }
}

void gp_barostat_velocity_scaling(const gp_barostat *b, gp_velocity_scaling *vs)
{
    const double dt4 = 0.25 * b->dt;
    const double *e = b->eps_dot;
    vs->g[0] = exp(-dt4 * (e[0] + b->mtk_term2));
    vs->g[1] = exp(-dt4 * (e[1] + b->mtk_term2));
    vs->g[2] = exp(-dt4 * (e[2] + b->mtk_term2));
    vs->dthalf = 0.5 * b->dt;
    vs->e3 = e[3];
    vs->e4 = e[4];
    vs->e5 = e[5];
    vs->triclinic = b->triclinic;
}

/* One pass over the tilts; h[1], h[2] are the lengths from before the remap. */
static void remap_tilts(const double *e, double dto, double h[6])
{
    const double dto2 = dto / 2.0, dto4 = dto / 4.0, dto8 = dto / 8.0;
    double f = exp(dto8 * e[0]);
    h[4] *= f;
    h[4] += dto4 * (e[5] * h[3] + e[4] * h[2]);
    h[4] *= f;
    f = exp(dto4 * e[1]);
    h[3] *= f;
    h[3] += dto2 * (e[3] * h[2]);
    h[3] *= f;
    f = exp(dto4 * e[0]);
    h[5] *= f;
    h[5] += dto2 * (e[5] * h[1]);
    h[5] *= f;
    f = exp(dto8 * e[0]);
    h[4] *= f;
    h[4] += dto4 * (e[5] * h[3] + e[4] * h[2]);
    h[4] *= f;
}

void gp_barostat_remap_box(const gp_barostat *b, gp_box *box, gp_box *old)
{
    const double dto = 0.5 * b->dt;
    const double *e = b->eps_dot;
    *old = *box;

    double h[6];
    memcpy(h, box->h, sizeof h);
    if (b->triclinic)
        remap_tilts(e, dto, h);
    for (int a = 0; a < 3; a++) {
        double f = exp(dto * e[a]);
        box->lo[a] = (old->lo[a] - b->fixed_point[a]) * f + b->fixed_point[a];
        box->hi[a] = (old->hi[a] - b->fixed_point[a]) * f + b->fixed_point[a];
        if (a == 1 && b->scale_tilt[2])
            h[5] *= f;
        if (a == 2 && b->scale_tilt[1])
            h[4] *= f;
        if (a == 2 && b->scale_tilt[0])
            h[3] *= f;
    }
    if (b->triclinic)
        remap_tilts(e, dto, h);
    box->yz = h[3];
    box->xz = h[4];
    box->xy = h[5];
    gp_box_update(box);
}
