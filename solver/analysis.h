/* analysis.h: measurements of a packing from its contact list (docs/physics.md
 * section 6): phi, Z with and without rattlers (iterative removal), the
 * fraction of sliding contacts and the histogram of F_s / (mu F_n).
 * Pure functions of their inputs: no solver state. */
#ifndef GP_ANALYSIS_H
#define GP_ANALYSIS_H

#include <stddef.h>

/* One touching pair (r < R_i + R_j) at the final force evaluation. */
typedef struct {
    int i, j;          /* particle indices, 0 <= i, j < n */
    double fn;         /* |F_n|, normal force magnitude including damping */
    double ft;         /* |F_t|, tangential force magnitude after the Coulomb limit */
} gp_contact_force;

typedef struct {
    double z;                /* 2 C' / N' over non-rattlers (0 if none remain) */
    double z_all;            /* 2 C / N over all particles */
    double rattler_fraction; /* rattlers / N */
    int n_rattlers;
    int n_contacts;          /* C */
    double f_slide;          /* contacts at the Coulomb limit / C (0 if C == 0) */
    int n_sliding;
} gp_contact_stats;

/* Iterative rattler removal: a particle whose number of contacts with
 * non-rattlers is below z_min is a rattler; repeat until nothing changes.
 * Writes rattler[i] = 1 / 0 (caller-provided, n entries) and returns the count,
 * or -1 when out of memory.  O(N + C) (one worklist pass). */
int gp_analysis_rattlers(int n, const gp_contact_force *c, size_t nc, int z_min, unsigned char *rattler);

/* All contact statistics.  A contact slides when ft >= mu fn (1 - slide_rtol):
 * the solver rescales F_t to exactly mu |F_n| when it slides, so the rescaled
 * value equals the limit up to roundoff.  With mu == 0 nothing slides
 * (f_slide = 0).  Returns 0, or -1 when out of memory (*out then holds only
 * n_contacts, n_sliding, f_slide and z_all). */
int gp_analysis_contacts(int n, const gp_contact_force *c, size_t nc, double mu, int z_min,
                         double slide_rtol, gp_contact_stats *out);

/* Histogram of F_s / (mu F_n) over [0, 1] in nbins equal bins [k/nbins,
 * (k+1)/nbins) (values at or above 1, from roundoff, fall in the last bin),
 * normalised to sum 1 over the contacts with mu F_n > 0; all zeros when no
 * contact has mu F_n > 0 (nc == 0 or mu == 0). */
void gp_analysis_force_histogram(const gp_contact_force *c, size_t nc, double mu, int nbins, double *prob);

/* phi = N pi d^3 / (6 V) generalised to any radii: sum (4/3) pi R^3 / V
 * (NaN unless volume > 0). */
/* The spheres' total volume, sum of 4 pi R^3 / 3. */
double gp_analysis_solid_volume(const double *radius, int n);

double gp_analysis_phi(const double *radius, int n, double volume);

#endif
