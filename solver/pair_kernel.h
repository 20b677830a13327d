/* pair_kernel.h: the contact law of one near-list entry, over a range of
 * entries, in one function per instruction-set path (isa.h).  Used by
 * force.c only: it writes each entry's force, torque factor and new history
 * into the entry's own slots, so that entries can be computed in any order,
 * in any lanes, on any thread; or adds the forces to the particles as it
 * goes, entry by entry in entry order (force.c says when that is safe).
 * The entries' virial terms W_ab = r_a F_b are summed per virial block of
 * force.c, from +0 in q order with the terms of the block's cross entries,
 * into partial[b] (the range is then the internal entries of blocks b0 ..
 * b1 - 1), or, with partial NULL, written to their slots of nl->w. */
#ifndef GP_PAIR_KERNEL_H
#define GP_PAIR_KERNEL_H

#include "contacts.h"
#include "force.h"
#include "isa.h"
#include "particles.h"

typedef struct {
    const gp_contact_law *law;
    gp_near *nl;
    const double (*shift)[3];  /* GP_IMAGE_CODES lattice shifts */
    double meff;               /* m_eff of every pair when all masses are equal, else 0 */
    int shear_update, record;
    gp_particles *scatter;     /* add F and tau to nl->sums (zeroed before), with these
                                  particles' radii; else NULL: into the entries' records,
                                  for the gather */
} gp_pair_args;

typedef void (*gp_pair_kernel)(const gp_pair_args *a, int t0, int t1, int b0, int b1, double (*partial)[6]);

/* The kernel of each path (solver/kernels/pair_kernel.c, compiled once per
 * path), and the one for a path. */
void gp_pair_kernel_scalar(const gp_pair_args *a, int t0, int t1, int b0, int b1, double (*partial)[6]);
void gp_pair_kernel_avx2(const gp_pair_args *a, int t0, int t1, int b0, int b1, double (*partial)[6]);
void gp_pair_kernel_avx512(const gp_pair_args *a, int t0, int t1, int b0, int b1, double (*partial)[6]);
gp_pair_kernel gp_pair_kernel_for(gp_isa isa);

#endif
