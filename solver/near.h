/* near.h: the near list, the pairs of the neighbour list that can touch
 * before its next build (closer than near_cut = contact distance + a thin
 * near skin when it was built), with what the force kernel needs of each
 * laid out contiguously.
 *
 * It is a pure optimisation: the pairs it leaves out cannot touch, and a
 * pair that does not touch contributes nothing, so the forces, the virial
 * and every history are the same bit for bit whichever pairs it holds and
 * whenever it is rebuilt (force.c sums in an order fixed by the neighbour
 * list alone).  So it is never checkpointed: a resumed run builds it anew.
 *
 * Entries are in neighbour-list order (ascending pair index q), so the
 * entries of particle k as the first index i are contiguous (row), and a
 * transposed index lists the entries where k is the second index j (col),
 * ascending: together, every entry of k in ascending q. */
#ifndef GP_NEAR_H
#define GP_NEAR_H

#include "box.h"
#include "particles.h"

/* Pairs per block of the virial sum: the blocks are ranges of the
 * neighbour list, not of the near list, so that the sum does not depend on
 * which pairs the near list holds (see force.c). */
enum { GP_VIRIAL_BLOCK = 16384 };

enum { GP_NEAR_RECORD = 8 };

/* Offsets in a particle's packed state. */
enum { GP_ST_X, GP_ST_Y, GP_ST_Z, GP_ST_R, GP_ST_M, GP_ST_VX = 8, GP_ST_VY, GP_ST_VZ, GP_ST_WX, GP_ST_WY,
       GP_ST_WZ, GP_NEAR_STATE = 16 };

typedef struct {
    int valid;                 /* 0: build before the next force evaluation */
    int dirty;                 /* the entries' histories are newer than the list's */
    int recorded;              /* the last evaluation recorded |F_n|, |F_t| (fn, ft) */
    int n, cap;                /* entries */
    int *q, *i, *j, *image;    /* pair index in the neighbour list, particles, image code */
    double *sx, *sy, *sz;      /* shear history, updated by the kernel */
    int *touch;                /* 1 while overlapping at the last evaluation */
    double *f;                 /* GP_NEAR_RECORD doubles per entry, one cache line: F on i
                                  (x, y, z), the torque factor n x F_t (x, y, z), 2 unused */
    double *w[6];              /* virial terms xx, yy, zz, xy, xz, yz */
    double *fn, *ft;           /* |F_n|, |F_t| when the evaluation records */
    int n_particles;
    int *row;                  /* n_particles + 1: entries with i == k */
    int *col_start, *col;      /* n_particles + 1 starts; entries with j == k */
    int n_blocks, blocks_cap;
    int *block;                /* n_blocks + 1: first entry of each virial block */
    double *partial;           /* 6 per block: the blocks' virial sums */
    double *x0, *y0, *z0;      /* positions at the build */
    double *state;             /* GP_NEAR_STATE doubles per particle: what the kernel reads of
                                  it, packed so that one particle is two cache lines */
    gp_box box_at_build;
    double cut;
    double meff;               /* m_eff of every pair when all masses are equal, else 0 */
    long builds;
} gp_near;

struct gp_contacts_s;

/* Builds the near list from the neighbour list c for the current positions;
 * pairs left out get their history ended (they do not touch now, and would
 * at this evaluation).  Returns 0, or -1 if out of memory. */
int gp_near_build(gp_near *nl, struct gp_contacts_s *c, const gp_particles *p, const gp_box *box);

/* Nonzero when a pair left out could now touch (or the list is not valid). */
int gp_near_stale(const gp_near *nl, const gp_particles *p, const gp_box *box, double contact_cut,
                  int threads);

void gp_near_free(gp_near *nl);

#endif
