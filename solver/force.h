/* force.h: the gran/hooke/history contact law (docs/physics.md section 1):
 * Hookean normal spring with velocity damping, tangential spring with
 * history and damping, Coulomb slider; forces, torques and the virial. */
#ifndef GP_FORCE_H
#define GP_FORCE_H

#include "box.h"
#include "contacts.h"
#include "particles.h"

typedef struct {
    double kn, kt;           /* normal and tangential stiffness */
    double gamma_n, gamma_t; /* damping rates (dampflag 1) */
    double mu;               /* Coulomb friction coefficient (xmu) */
    double dt;               /* time step, for the shear increment */
} gp_contact_law;

typedef enum {
    GP_FORCE_SETUP = 0,      /* no shear increment: LAMMPS's setup force call */
    GP_FORCE_STEP = 1,       /* a time step: shear history advances by v_t dt */
} gp_force_mode;

/* Recomputes forces and torques of all particles from the pair list,
 * updating shear histories as `mode` says, and writes the virial
 * W_ab = sum r_ij,a F_ij,b in order xx, yy, zz, xy, xz, yz.  With `record`
 * set (and always in GP_FORCE_SETUP), also stores |F_n| and |F_t| of every
 * pair in c->fn, c->ft.  Runs on `threads` threads (<= 1: one) over a near
 * list laid out in parts for `layout` threads (>= threads: a run whose
 * governor drops to fewer threads keeps its layout, so that a change costs
 * no rebuild); the numbers depend on neither, nor on the instruction-set
 * path (isa.h).  With `then`, then->run(then->ctx, i0, i1) is called once
 * for each run of particles [i0, i1) (whole GP_ROW_BLOCKs, the runs cover
 * 0..n) as soon as their forces and torques are final, on the thread that
 * computed them, while their data is in its cache: the time step's kick.
 * Returns 0, or -1 if out of memory. */
typedef struct {
    void (*run)(void *ctx, int i0, int i1);
    void *ctx;
} gp_force_then;

int gp_force_compute(const gp_contact_law *law, gp_particles *p, gp_contacts *c, const gp_box *box,
                     gp_force_mode mode, int record, int threads, int layout, double virial[6],
                     const gp_force_then *then);

#endif
