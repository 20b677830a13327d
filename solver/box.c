/* box.c: triclinic periodic cell (see box.h).  The formulas for h_inv and
 * for the fractional transforms follow LAMMPS's Domain so that both codes
 * round the same way, which the step-by-step comparison relies on. */
#include "box.h"

#include <math.h>

void gp_box_update(gp_box *box)
{
    double *h = box->h, *hi = box->h_inv;
    h[0] = box->hi[0] - box->lo[0];
    h[1] = box->hi[1] - box->lo[1];
    h[2] = box->hi[2] - box->lo[2];
    h[3] = box->yz;
    h[4] = box->xz;
    h[5] = box->xy;
    hi[0] = 1.0 / h[0];
    hi[1] = 1.0 / h[1];
    hi[2] = 1.0 / h[2];
    hi[3] = -h[3] / (h[1] * h[2]);
    hi[4] = (h[3] * h[5] - h[1] * h[4]) / (h[0] * h[1] * h[2]);
    hi[5] = -h[5] / (h[0] * h[1]);
}

void gp_box_set(gp_box *box, const double lo[3], const double hi[3], double xy, double xz, double yz)
{
    for (int a = 0; a < 3; a++) {
        box->lo[a] = lo[a];
        box->hi[a] = hi[a];
    }
    box->xy = xy;
    box->xz = xz;
    box->yz = yz;
    gp_box_update(box);
}

double gp_box_volume(const gp_box *box)
{
    return box->h[0] * box->h[1] * box->h[2];
}

void gp_box_lattice_shift(const gp_box *box, const int n[3], double shift[3])
{
    const double *h = box->h;
    shift[0] = n[0] * h[0] + n[1] * h[5] + n[2] * h[4];
    shift[1] = n[1] * h[1] + n[2] * h[3];
    shift[2] = n[2] * h[2];
}

void gp_box_min_image(const gp_box *box, double d[3])
{
    const double *hi = box->h_inv;
    double s[3] = {hi[0] * d[0] + hi[5] * d[1] + hi[4] * d[2], hi[1] * d[1] + hi[3] * d[2], hi[2] * d[2]};
    int n[3];
    for (int a = 0; a < 3; a++)
        n[a] = (int)-lround(s[a]);
    double shift[3];
    gp_box_lattice_shift(box, n, shift);
    for (int a = 0; a < 3; a++)
        d[a] += shift[a];
}

void gp_box_widths(const gp_box *box, double w[3])
{
    /* The width across face k is 1 / |row k of h_inv|. */
    const double *hi = box->h_inv;
    w[0] = 1.0 / sqrt(hi[0] * hi[0] + hi[5] * hi[5] + hi[4] * hi[4]);
    w[1] = 1.0 / sqrt(hi[1] * hi[1] + hi[3] * hi[3]);
    w[2] = 1.0 / fabs(hi[2]);
}

int gp_box_flip(gp_box *box)
{
    double lx = box->h[0], ly = box->h[1];
    double xmax = GP_BOX_FLIP_LIMIT * lx, ymax = GP_BOX_FLIP_LIMIT * ly;
    int flipped = 0;
    if (box->yz < -ymax) {
        box->yz += ly;
        box->xz += box->xy;
        flipped = 1;
    } else if (box->yz >= ymax) {
        box->yz -= ly;
        box->xz -= box->xy;
        flipped = 1;
    }
    if (box->xz < -xmax) {
        box->xz += lx;
        flipped = 1;
    } else if (box->xz >= xmax) {
        box->xz -= lx;
        flipped = 1;
    }
    if (box->xy < -xmax) {
        box->xy += lx;
        flipped = 1;
    } else if (box->xy >= xmax) {
        box->xy -= lx;
        flipped = 1;
    }
    if (flipped)
        gp_box_update(box);
    return flipped;
}

void gp_box_cell_shape(const gp_box *box, double lengths[3], double angles[3])
{
    const double *h = box->h;
    double a[3] = {h[0], 0.0, 0.0};
    double b[3] = {h[5], h[1], 0.0};
    double c[3] = {h[4], h[3], h[2]};
    double la = sqrt(a[0] * a[0]);
    double lb = sqrt(b[0] * b[0] + b[1] * b[1]);
    double lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    double bc = b[0] * c[0] + b[1] * c[1];
    double ac = a[0] * c[0];
    double ab = a[0] * b[0];
    const double deg = 180.0 / acos(-1.0);
    lengths[0] = la;
    lengths[1] = lb;
    lengths[2] = lc;
    /* Zero tilts give exactly 90 degrees: acos(0) * deg rounds to 90. */
    angles[0] = bc == 0.0 ? 90.0 : acos(bc / (lb * lc)) * deg;
    angles[1] = ac == 0.0 ? 90.0 : acos(ac / (la * lc)) * deg;
    angles[2] = ab == 0.0 ? 90.0 : acos(ab / (la * lb)) * deg;
}
