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
 * Layout.  For `parts` = 1 (one thread) the entries are in neighbour-list
 * order (ascending pair index q).  For more, the particles are split into
 * `parts` ranges of indices, one per thread, and the entries are laid out
 * part by part: first each part's internal entries (i and j both in the
 * part), then each part's cross entries (i in the part, j in a later one),
 * each run in ascending q, and a transposed index (ccol) lists each
 * particle's cross entries as j in ascending q.  The parts are whole virial
 * blocks, balanced by their entries.  force.c builds each particle's sums
 * and each block's virial from these in the order of q, whatever the parts
 * (see there). */
#ifndef GP_NEAR_H
#define GP_NEAR_H

#include "box.h"
#include "particles.h"

/* Rows (first particles) per block of the virial sum (particles.h): the
 * blocks are the pairs of ranges of particles, not ranges of the near list,
 * so that the sum depends neither on which pairs the near list holds nor on
 * the parts, which never split a block (see force.c). */
enum { GP_VIRIAL_ROWS = GP_ROW_BLOCK };

enum { GP_NEAR_RECORD = 8 };

/* Doubles per particle in the sums the evaluation adds its forces to: F
 * (x, y, z), the torque (x, y, z), 2 unused; one cache line per particle. */
enum { GP_NEAR_SUMS = 8 };

/* Parts at most (the solver's thread limit). */
enum { GP_NEAR_MAX_PARTS = 256 };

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
                                  (x, y, z), the torque factor n x F_t (x, y, z), 2 unused;
                                  written for the cross entries only */
    double *fn, *ft;           /* |F_n|, |F_t| when the evaluation records */
    double *w[6];              /* the cross entries' virial terms xx, yy, zz, xy, xz, yz */
    int *pos;                  /* the layout's scratch: new position of each entry */
    int n_particles;
    int parts;                 /* the split the layout is for (set by force.c; 1 until then) */
    int part_start[GP_NEAR_MAX_PARTS + 1];          /* particles of part t: [start[t], start[t+1]) */
    int int_begin[GP_NEAR_MAX_PARTS], int_end[GP_NEAR_MAX_PARTS];     /* internal entries */
    int cross_begin[GP_NEAR_MAX_PARTS], cross_end[GP_NEAR_MAX_PARTS]; /* cross entries */
    int *ccol_start, *ccol;    /* n_particles + 1 starts; cross entries with j == k */
    /* Load balance (parts > 1): force.c times each part's internal entries,
     * and each layout gives the parts internal entries in proportion to the
     * speed their threads showed (cores of one machine can differ, and
     * virtual ones drift).  It decides only where the work goes: no number
     * depends on it. */
    double part_busy[GP_NEAR_MAX_PARTS];  /* seconds in part t's forces since the layout */
    double part_speed[GP_NEAR_MAX_PARTS]; /* relative speed of part t's thread, mean 1 */
    int evals;                            /* evaluations timed since the layout */
    int layout_parts;                     /* the parts the speeds are for */
    int relayout;                         /* build anew at the next evaluation, to balance */
    double *scratch;           /* one double per entry, for the layout */
    int n_blocks, blocks_cap;
    int *block;                /* n_blocks + 1: first internal entry of each virial block */
    int *cblock;               /* n_blocks + 1: first cross entry of each virial block */
    double *partial;           /* 6 per block: the blocks' virial sums */
    double *x0, *y0, *z0;      /* positions at the build */
    double *state;             /* GP_NEAR_STATE doubles per particle: what the kernel reads of
                                  it, packed so that one particle is two cache lines */
    double *sums;              /* GP_NEAR_SUMS doubles per particle: its force and torque while
                                  the evaluation adds to them, in one cache line where the
                                  particles' six arrays take six (force.c copies them out) */
    int state_fresh;           /* state holds every particle as it is now (packed by the
                                  step's drift pass): the next evaluation need not pack */
    int stale_known;           /* the drift pass took the skin test: 1 fresh, 2 stale; 0 unknown
                                  (gp_near_stale takes it) */
    gp_box box_at_build;
    double cut;
    double meff;               /* m_eff of every pair when all masses are equal, else 0 */
    long builds;
} gp_near;

/* Packs one particle's fields into its state row s (force.c, and the
 * step's drift pass, which packs as it moves the particles). */
static inline void gp_near_pack_fields(double *restrict s, double x, double y, double z, double r, double m,
                                       double vx, double vy, double vz, double wx, double wy, double wz)
{
    s[GP_ST_X] = x, s[GP_ST_Y] = y, s[GP_ST_Z] = z, s[GP_ST_R] = r, s[GP_ST_M] = m;
    s[GP_ST_VX] = vx, s[GP_ST_VY] = vy, s[GP_ST_VZ] = vz, s[GP_ST_WX] = wx, s[GP_ST_WY] = wy, s[GP_ST_WZ] = wz;
}

static inline void gp_near_pack(const gp_particles *p, double *restrict state, int k)
{
    gp_near_pack_fields(state + GP_NEAR_STATE * k, p->x[k], p->y[k], p->z[k], p->radius[k], p->mass[k], p->vx[k],
                        p->vy[k], p->vz[k], p->wx[k], p->wy[k], p->wz[k]);
}

struct gp_contacts_s;

/* Builds the near list from the neighbour list c for the current positions,
 * its pairs tested on `threads` threads (the list is the same on any);
 * pairs left out get their history ended (they do not touch now, and would
 * at this evaluation).  Returns 0, or -1 if out of memory. */
int gp_near_build(gp_near *nl, struct gp_contacts_s *c, const gp_particles *p, const gp_box *box, int threads);

/* Nonzero when a pair left out could now touch (or the list is not valid). */
int gp_near_stale(const gp_near *nl, const gp_particles *p, const gp_box *box, double contact_cut,
                  int threads);

void gp_near_free(gp_near *nl);

#endif
