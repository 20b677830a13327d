/* contacts.h: the half neighbour list (cell list + Verlet skin) and the
 * tangential (shear) history of every touching pair.
 *
 * Pairs are stored in CSR form by their first index i < j, rows sorted by j,
 * with the periodic image of j that is nearest i coded in one byte.  The
 * shear displacement s of a pair is the one of r_ij = x_i - x_j'; because a
 * pair always keeps the orientation i < j, histories need no sign flips and
 * survive rebuilds and box flips by matching (i, j) between the old and new
 * lists.  Invariant: every pair closer than 2 R_max is in the list as long
 * as gp_contacts_need_rebuild says no. */
#ifndef GP_CONTACTS_H
#define GP_CONTACTS_H

#include "box.h"
#include "near.h"
#include "particles.h"

enum { GP_IMAGE_CODES = 27 }; /* images n with every |n_k| <= 1 */

typedef struct gp_row_run_s gp_row_run;

typedef struct gp_contacts_s {
    int n_pairs, capacity;
    int *i, *j;
    unsigned char *image;        /* code (n0+1)*9 + (n1+1)*3 + (n2+1) */
    double *sx, *sy, *sz;        /* shear history */
    unsigned char *touch;        /* 1 while the pair overlaps */
    double *fn, *ft;             /* |F_n|, |F_t| of the last recording force call */
    int *row;                    /* n + 1 row starts */
    /* previous list, kept for the history transfer of the next build */
    int old_n_pairs, old_capacity;
    int *old_j, *old_row;
    double *old_sx, *old_sy, *old_sz;
    unsigned char *old_touch;
    /* cell list */
    int *cell_head, *cell_next, n_cells_cap;
    /* the rows of a build, a run of particles per thread, kept between
     * builds so that their memory is touched once */
    struct gp_row_run_s *runs;   /* n_runs_cap of them (contacts.c) */
    int n_runs_cap;
    double *sfrac;               /* 3 n fractional coordinates at build */
    int n;                       /* particles */
    double skin, contact_cut, list_cut;
    gp_box box_at_build;
    long builds;
    gp_near near;                /* the pairs that can touch, for the force kernel */
} gp_contacts;

/* Prepares an empty list for n particles of largest radius r_max.
 * Returns 0, or -1 if out of memory. */
int gp_contacts_init(gp_contacts *c, int n, double r_max, double skin);
void gp_contacts_free(gp_contacts *c);

/* Makes room for at least `need` pairs (a checkpoint restoring a list).
 * Returns 0, or -1 if out of memory. */
int gp_contacts_reserve(gp_contacts *c, int need);

/* Rebuilds the list for wrapped positions, carrying every history over,
 * and the near list with it.
 * The skin shrinks (for this list) when the cell is thinner than twice
 * the list cutoff.  Returns 0; -1 if out of memory; -2 if the cell is
 * thinner than twice the contact distance (no unique nearest image).
 * The rows are found on `threads` threads; the list is the same on any. */
int gp_contacts_build(gp_contacts *c, gp_particles *p, const gp_box *box, int threads);

/* Writes the near list's histories (and, after a recording evaluation,
 * |F_n| and |F_t|) back into the list.  The force evaluation leaves them in
 * the near list; call this before reading sx, sy, sz, touch, fn or ft of
 * the list (a checkpoint, a measurement, a test).  Cheap when clean. */
void gp_contacts_sync(gp_contacts *c);

/* Renumbers the particles of the list: particle k becomes new_of_old[k].
 * A pair whose indices swap order keeps its history with the sign turned
 * (the history belongs to r_ij = x_i - x_j).  Returns 0, or -1 if out of
 * memory (nothing changed). */
int gp_contacts_renumber(gp_contacts *c, const int *new_of_old);

/* The cell of the binned build that holds each particle (cell[k] for
 * particle k, in [0, *n_cells)) for wrapped positions. */
void gp_contacts_cells(const gp_contacts *c, const gp_particles *p, const gp_box *box, int *cell, int *n_cells);

/* Nonzero when some pair not in the list could now touch: the worst
 * non-affine displacement since the build and the box deformation together
 * may have used up the skin. */
int gp_contacts_need_rebuild(const gp_contacts *c, const gp_particles *p, const gp_box *box, int threads);

/* The skin test of a list built at positions x0, y0, z0 in box b0 with
 * cutoff `cut`: nonzero when a pair farther apart than cut then may now be
 * closer than contact_cut. */
int gp_contacts_displaced(const gp_box *b0, const double *x0, const double *y0, const double *z0,
                          const gp_particles *p, const gp_box *box, double cut, double contact_cut, int threads);

/* The same test in pieces, for a pass that moves the particles to take it
 * as it goes (integrate.c): the affine map from b0 to box and the bound, and
 * each particle's squared non-affine displacement; the list is stale when
 * `always` is set or the largest of those reaches `limit`. */
typedef struct {
    double a[12];
    double limit;
    int always;
} gp_skin_test;

void gp_skin_test_set(gp_skin_test *t, const gp_box *b0, const gp_box *box, double cut, double contact_cut);

static inline double gp_skin_u2(const double *restrict a, double x, double y, double z, double x0, double y0,
                                double z0)
{
    const double d0 = x0 - a[0], d1 = y0 - a[1], d2 = z0 - a[2];
    const double ax = a[3] * d0 + a[4] * d1 + a[5] * d2 + a[9];
    const double ay = a[6] * d1 + a[7] * d2 + a[10];
    const double az = a[8] * d2 + a[11];
    const double ux = x - ax, uy = y - ay, uz = z - az;
    return ux * ux + uy * uy + uz * uz;
}

/* The 27 lattice shifts h n of the image codes, for the current box. */
void gp_contacts_image_shifts(const gp_box *box, double shift[GP_IMAGE_CODES][3]);

#endif
