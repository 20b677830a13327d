/* barostat.h: the MTK / Shinoda / Parrinello-Rahman barostat of LAMMPS fix
 * nph/sphere with pchain 0 and ptemp 1 (docs/physics.md section 2).
 *
 * The state is the box strain rate eps_dot in Voigt order
 * [xx, yy, zz, yz, xz, xy].  A stress mode decides which components are
 * barostatted: tri (all six, diagonals independent), tri-couple (all six,
 * diagonals driven by their mean), ortho (diagonals only) and iso (one
 * scalar pressure).  Invariant: eps_dot of an unbarostatted component is 0. */
#ifndef GP_BAROSTAT_H
#define GP_BAROSTAT_H

#include "box.h"
#include "job.h"
#include "particles.h"

typedef struct {
    gp_stress_mode mode;
    int triclinic;          /* tilts are barostatted (tri, tri-couple) */
    int couple;             /* diagonals feel the mean diagonal pressure */
    int iso;                /* scalar pressure and temperature (LAMMPS pstyle ISO) */
    int scale_tilt[3];      /* ortho/iso on a tilted box: yz, xz, xy follow Lz, Lz, Ly */
    double p_target;
    double pdamp, drag, dt;
    int n_atoms;
    double mass[6];         /* W = (N + 1) T0 Pdamp^2, T0 = ptemp = 1 */
    double drag_factor;     /* 1 - dt drag / Pdamp */
    double eps_dot[6];
    double mtk_term1, mtk_term2;
    double p_current[6];    /* Voigt order */
    double fixed_point[3];  /* centre of the initial box: dilation keeps it */
} gp_barostat;

/* Sets up the barostat for n atoms in the given box (whose centre becomes
 * the fixed point of dilation), strain rates zero. */
void gp_barostat_init(gp_barostat *b, gp_stress_mode mode, double p_target, double pdamp, double drag,
                      double dt, int n_atoms, const gp_box *box);

/* Box half-kick (dt/2): measures the pressure from the kinetic tensor of
 * the current velocities (stress.h), the given virial and the box, then
 * advances eps_dot (drag applied). */
void gp_barostat_half_kick(gp_barostat *b, const gp_particles *p, const double kin[6], const double virial[6],
                           const gp_box *box);

/* Velocity scaling by exp(-(dt/4)(eps_dot + mtk2)) around the triclinic
 * shear terms (angular velocities are not scaled): v *= g; then, for tri,
 * vx += -(dt/2)(vy e_xy + vz e_xz), vy += -(dt/2) vz e_yz; then v *= g
 * again.  The factors are computed once here; the time step applies them in
 * its fused passes over the particles (kernels/step_passes.c, SCALE). */
typedef struct {
    double g[3], dthalf, e3, e4, e5;
    int triclinic;
} gp_velocity_scaling;

void gp_barostat_velocity_scaling(const gp_barostat *b, gp_velocity_scaling *vs);

/* Box remap over dt/2: the box follows h_dot = eps_dot h; *old gets the box
 * before.  Every particle then keeps its fractional coordinates (the time
 * step maps them, kernels/step_passes.c, REMAP). */
void gp_barostat_remap_box(const gp_barostat *b, gp_box *box, gp_box *old);

/* Changes the target pressure (protocols), keeping the dynamics. */
void gp_barostat_set_target(gp_barostat *b, double p_target);

#endif
