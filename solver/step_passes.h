/* step_passes.h: the time step's passes over the particles (integrate.c's
 * steps 3-7 and 10-11), compiled once per instruction-set path as the pair
 * kernel is (solver/kernels/step_passes.c; the Makefile), and chosen with
 * it (isa.h).  Each pass works on a range of particles through functions
 * whose arrays are restrict parameters (which the compiler trusts; pointers
 * captured by an OpenMP region it does not), one function for each
 * combination of barostat and triclinic scaling with the flags as literals,
 * so that the loops have no branch and vectorise.  Every pass is
 * elementwise and contraction is off, so any split over threads and every
 * path give the same bits; the kinetic tensor is summed per block, in
 * particle order. */
#ifndef GP_STEP_PASSES_H
#define GP_STEP_PASSES_H

#include "isa.h"
#include "particles.h"

/* Particles the drift pass moves before it packs and tests them: a block,
 * so that each thread's range is whole runs. */
enum { GP_PACK_RUN = GP_ROW_BLOCK };

/* The scalars of a pass: barostat scaling, time step, and the boxes of a
 * remap (from `old` to `now`, in the operations of gp_box_to_frac and
 * gp_box_from_frac). */
typedef struct {
    double g0, g1, g2, dthalf, e3, e4, e5, dtv;
    double olo0, olo1, olo2, oi0, oi1, oi2, oi3, oi4, oi5;
    double nlo0, nlo1, nlo2, nh0, nh1, nh2, nh3, nh4, nh5;
    /* The drift pass packs the near list's state as it goes (NULL: not),
     * and takes the skin tests of the list and of the near list (maps a,
     * positions at the builds x0; skin NULL: not), the largest squared
     * displacement of each run of GP_PACK_RUN into skin[2 run], skin[2 run + 1]. */
    double *state;
    const double *radius, *mass;
    double *skin;
    double list_a[12], near_a[12];
    const double *lx0, *ly0, *lz0, *nx0, *ny0, *nz0;
} gp_pass_consts;

/* The arrays the passes read and write: the particles', and the kicks'
 * per-particle factors dt/(2m), dt/(2I). */
typedef struct {
    gp_particles *p;
    const double *dtfm, *dtir;
} gp_pass_arrays;

/* The passes of one kind of box; each over particles [i0, i1). */
typedef struct {
    /* Steps 3-5: barostat scaling, kick, remap. */
    void (*scale_kick_remap)(const gp_pass_arrays *a, const gp_pass_consts *pc, int i0, int i1);
    /* Steps 6-7: drift, remap, and the near list's state and skin tests. */
    void (*drift_remap)(const gp_pass_arrays *a, const gp_pass_consts *pc, int i0, int i1);
    /* Steps 10-11, and the range's kinetic tensor summed from +0 into kin. */
    void (*kick_scale_kinetic)(const gp_pass_arrays *a, const gp_pass_consts *pc, int i0, int i1, double kin[6]);
} gp_step_passes;

/* Each path's passes: [0] fixed box, [1] barostat, [2] triclinic barostat. */
extern const gp_step_passes gp_step_passes_scalar[3], gp_step_passes_avx2[3], gp_step_passes_avx512[3];

static inline const gp_step_passes *gp_step_passes_for(gp_isa isa)
{
    switch (isa) {
    case GP_ISA_AVX512: return gp_step_passes_avx512;
    case GP_ISA_AVX2: return gp_step_passes_avx2;
    default: return gp_step_passes_scalar;
    }
}

#endif
