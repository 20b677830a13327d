/* stress.c: kinetic and pressure tensors (see stress.h), summed in the
 * order LAMMPS's compute temp/sphere and compute pressure use. */
#include "stress.h"

void gp_stress_kinetic_tensor(const gp_particles *p, double k[6])
{
    double t[6] = {0, 0, 0, 0, 0, 0};
    for (int i = 0; i < p->n; i++) {
        double m = p->mass[i];
        double vx = p->vx[i], vy = p->vy[i], vz = p->vz[i];
        t[0] += m * vx * vx;
        t[1] += m * vy * vy;
        t[2] += m * vz * vz;
        t[3] += m * vx * vy;
        t[4] += m * vx * vz;
        t[5] += m * vy * vz;
        double in = GP_INERTIA_FACTOR * m * p->radius[i] * p->radius[i];
        double wx = p->wx[i], wy = p->wy[i], wz = p->wz[i];
        t[0] += in * wx * wx;
        t[1] += in * wy * wy;
        t[2] += in * wz * wz;
        t[3] += in * wx * wy;
        t[4] += in * wx * wz;
        t[5] += in * wy * wz;
    }
    for (int a = 0; a < 6; a++)
        k[a] = t[a];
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
