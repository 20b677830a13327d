/* stress.c: kinetic and pressure tensors (see stress.h), summed in the
 * order LAMMPS's compute temp/sphere and compute pressure use (by blocks of
 * particles for the kinetic tensor). */
#include "stress.h"

void gp_stress_kinetic_tensor(const gp_particles *p, double k[6])
{
    double sum[6] = {0, 0, 0, 0, 0, 0};
    for (int b0 = 0; b0 < p->n; b0 += GP_KINETIC_BLOCK) {
        double t[6] = {0, 0, 0, 0, 0, 0};
        int b1 = b0 + GP_KINETIC_BLOCK < p->n ? b0 + GP_KINETIC_BLOCK : p->n;
        for (int i = b0; i < b1; i++)
            gp_stress_kinetic_add(p, i, t);
        for (int a = 0; a < 6; a++)
            sum[a] += t[a];
    }
    for (int a = 0; a < 6; a++)
        k[a] = sum[a];
}

double gp_stress_kinetic_trace(const gp_particles *p)
{
    double t = 0.0;
    for (int i = 0; i < p->n; i++) {
        t += (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i]) * p->mass[i];
        t += (p->wx[i] * p->wx[i] + p->wy[i] * p->wy[i] + p->wz[i] * p->wz[i]) * GP_INERTIA_FACTOR *
             p->mass[i] * p->radius[i] * p->radius[i];
    }
    return t;
}

double gp_stress_dof(int n)
{
    return 6.0 * n - 3.0;
}

void gp_stress_pressure_tensor(const double k[6], const double virial[6], const gp_box *box, double pt[6])
{
    double inv_volume = 1.0 / (box->h[0] * box->h[1] * box->h[2]);
    for (int a = 0; a < 6; a++)
        pt[a] = (k[a] + virial[a]) * inv_volume;
}

double gp_stress_pressure_scalar(const gp_particles *p, const double virial[6], const gp_box *box)
{
    double dof = gp_stress_dof(p->n);
    double t = gp_stress_kinetic_trace(p) * (1.0 / dof);
    double inv_volume = 1.0 / (box->h[0] * box->h[1] * box->h[2]);
    return (dof * t + virial[0] + virial[1] + virial[2]) / 3.0 * inv_volume;
}

double gp_stress_translational_ke(const gp_particles *p)
{
    double e = 0.0;
    for (int i = 0; i < p->n; i++)
        e += p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i]);
    return 0.5 * e;
}
