/* stress.h: kinetic tensor and pressure tensor (docs/physics.md section 2).
 * Tensors are in LAMMPS order xx, yy, zz, xy, xz, yz; pressure is positive
 * when compressive.  The kinetic part includes rotation (compute
 * temp/sphere), with no factor 1/2. */
#ifndef GP_STRESS_H
#define GP_STRESS_H

#include "box.h"
#include "particles.h"

/* Particles per block of the kinetic tensor's sum (particles.h). */
enum { GP_KINETIC_BLOCK = GP_ROW_BLOCK };

/* Adds w x_a x_b to t: one outer product, in the tensor's order. */
static inline void gp_stress_outer_add(double t[6], double w, double x, double y, double z)
{
    t[0] += w * x * x;
    t[1] += w * y * y;
    t[2] += w * z * z;
    t[3] += w * x * y;
    t[4] += w * x * z;
    t[5] += w * y * z;
}

/* Adds particle i's m v_a v_b + I w_a w_b to t (the order of compute
 * temp/sphere). */
static inline void gp_stress_kinetic_add(const gp_particles *p, int i, double t[6])
{
    double m = p->mass[i];
    gp_stress_outer_add(t, m, p->vx[i], p->vy[i], p->vz[i]);
    double in = GP_INERTIA_FACTOR * m * p->radius[i] * p->radius[i];
    gp_stress_outer_add(t, in, p->wx[i], p->wy[i], p->wz[i]);
}

/* K_ab = sum m v_a v_b + I w_a w_b, by blocks of GP_KINETIC_BLOCK. */
void gp_stress_kinetic_tensor(const gp_particles *p, double k[6]);

/* sum m v^2 + I w^2 in the order of compute temp/sphere's scalar. */
double gp_stress_kinetic_trace(const gp_particles *p);

/* Degrees of freedom of compute temp/sphere in 3d: 6 N - 3. */
double gp_stress_dof(int n);

/* P_ab = (K_ab + W_ab) / V. */
void gp_stress_pressure_tensor(const double k[6], const double virial[6], const gp_box *box, double pt[6]);

/* Scalar pressure as compute pressure's scalar: (dof T + tr W) / (3 V),
 * with T = trace K / dof. */
double gp_stress_pressure_scalar(const gp_particles *p, const double virial[6], const gp_box *box);

/* Translational kinetic energy sum m v^2 / 2. */
double gp_stress_translational_ke(const gp_particles *p);

#endif
