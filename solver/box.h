/* box.h: the fully periodic triclinic cell.
 *
 * The cell is stored as LAMMPS stores it: bounds lo/hi along x, y, z and
 * the tilts xy, xz, yz, giving the upper-triangular matrix
 *     h = [[Lx, xy, xz], [0, Ly, yz], [0, 0, Lz]],
 * kept in Voigt order h[6] = {Lx, Ly, Lz, yz, xz, xy} with its inverse
 * h_inv in the same layout.  Positions x map to fractional (lamda)
 * coordinates s = h_inv (x - lo).  Invariant: h and h_inv always match
 * lo, hi and the tilts (call gp_box_update after changing any of them). */
#ifndef GP_BOX_H
#define GP_BOX_H

typedef struct {
    double lo[3], hi[3];
    double xy, xz, yz;
    double h[6];      /* Lx, Ly, Lz, yz, xz, xy */
    double h_inv[6];
} gp_box;

/* Tilt beyond which a flip is made, as a fraction of the length it is
 * measured against: LAMMPS fix nh flips at 0.5 + DELTAFLIP (0.1). */
#define GP_BOX_FLIP_LIMIT 0.6

/* Recomputes h and h_inv from lo, hi and the tilts. */
void gp_box_update(gp_box *box);

/* Sets a box from bounds and tilts. */
void gp_box_set(gp_box *box, const double lo[3], const double hi[3], double xy, double xz, double yz);

double gp_box_volume(const gp_box *box);

/* x -> fractional s, with the current box (inline: the time step maps
 * every particle through it). */
static inline void gp_box_to_frac(const gp_box *box, const double x[3], double s[3])
{
    const double *hi = box->h_inv;
    double d0 = x[0] - box->lo[0], d1 = x[1] - box->lo[1], d2 = x[2] - box->lo[2];
    s[0] = hi[0] * d0 + hi[5] * d1 + hi[4] * d2;
    s[1] = hi[1] * d1 + hi[3] * d2;
    s[2] = hi[2] * d2;
}

/* fractional s -> x. */
static inline void gp_box_from_frac(const gp_box *box, const double s[3], double x[3])
{
    const double *h = box->h;
    x[0] = h[0] * s[0] + h[5] * s[1] + h[4] * s[2] + box->lo[0];
    x[1] = h[1] * s[1] + h[3] * s[2] + box->lo[1];
    x[2] = h[2] * s[2] + box->lo[2];
}

/* Lattice vector h n for integer image n. */
void gp_box_lattice_shift(const gp_box *box, const int n[3], double shift[3]);

/* Replaces d by its minimum image; valid when |d| is below half of the
 * smallest perpendicular width (the only case the solver needs). */
void gp_box_min_image(const gp_box *box, double d[3]);

/* Perpendicular widths of the cell across its three pairs of faces. */
void gp_box_widths(const gp_box *box, double w[3]);

/* Applies the LAMMPS flips (yz, then xz, then xy) where a tilt exceeds
 * GP_BOX_FLIP_LIMIT of its length.  Returns nonzero if anything flipped.
 * Only the representation changes: the lattice stays the same. */
int gp_box_flip(gp_box *box);

/* Cell lengths |a|, |b|, |c| and angles alpha, beta, gamma in degrees. */
void gp_box_cell_shape(const gp_box *box, double lengths[3], double angles[3]);

#endif
