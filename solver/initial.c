/* initial.c: initial placement and velocities (see initial.h). */
#include "initial.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>

#include "stress.h"

/* Tries per sphere of random sequential addition before giving up; at
 * phi0 = 0.05 nearly every first try succeeds. */
#define PLACEMENT_TRIES 100000

gsl_rng *gp_initial_rng(unsigned long seed)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (rng) {
        /* splitmix64 spreads nearby seeds; mt19937 takes 32 bits and maps 0 to
         * its default seed, so avoid 0. */
        unsigned long long z = (unsigned long long)seed + 0x9E3779B97F4A7C15ULL;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
        z ^= z >> 31;
        unsigned long s32 = (unsigned long)(z & 0xffffffffULL);
        gsl_rng_set(rng, s32 ? s32 : 1);
    }
    return rng;
}

typedef struct {
    int nb;          /* cells per axis */
    double cell;     /* cell side */
    int *head, *next;
} grid;

static int grid_cell(const grid *g, double x, double y, double z)
{
    int a = (int)(x / g->cell), b = (int)(y / g->cell), c = (int)(z / g->cell);
    a = a >= g->nb ? g->nb - 1 : a;
    b = b >= g->nb ? g->nb - 1 : b;
    c = c >= g->nb ? g->nb - 1 : c;
    return (c * g->nb + b) * g->nb + a;
}

/* 1 if a unit sphere at (x, y, z) overlaps no sphere already placed. */
static int fits(const grid *g, const gp_particles *p, double side, double x, double y, double z)
{
    int a0 = (int)(x / g->cell), b0 = (int)(y / g->cell), c0 = (int)(z / g->cell);
    for (int dc = -1; dc <= 1; dc++)
        for (int db = -1; db <= 1; db++)
            for (int da = -1; da <= 1; da++) {
                int a = (a0 + da + g->nb) % g->nb, b = (b0 + db + g->nb) % g->nb, c = (c0 + dc + g->nb) % g->nb;
                for (int j = g->head[(c * g->nb + b) * g->nb + a]; j >= 0; j = g->next[j]) {
                    double d[3] = {x - p->x[j], y - p->y[j], z - p->z[j]};
                    for (int k = 0; k < 3; k++)
                        d[k] -= side * round(d[k] / side);
                    if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < 1.0)
                        return 0;
                }
            }
    return 1;
}

static int place_nonoverlapping(gp_particles *p, double side, gsl_rng *rng, char *err, size_t errlen)
{
    grid g;
    /* Cells at least 1 wide, at most 64 per sphere (a dilute phi0 would give
     * side^3 of them): any grid of cells of width >= 1 finds the same
     * overlaps, so the placement does not depend on it.  Decided before the
     * conversion to int. */
    double nb = fmin(floor(side / 1.0), floor(cbrt(64.0 * p->n)));
    g.nb = nb >= 3.0 ? (int)nb : 1;
    g.cell = side / g.nb;
    size_t ncell = (size_t)g.nb * g.nb * g.nb;
    g.head = malloc(ncell * sizeof(int));
    g.next = malloc((size_t)p->n * sizeof(int));
    if (!g.head || !g.next) {
        free(g.head);
        free(g.next);
        snprintf(err, errlen, "out of memory placing %d spheres", p->n);
        return -1;
    }
    for (size_t k = 0; k < ncell; k++)
        g.head[k] = -1;
    int rc = 0;
    for (int i = 0; i < p->n && rc == 0; i++) {
        int tries = 0;
        double x, y, z;
        do {
            x = side * gsl_rng_uniform(rng);
            y = side * gsl_rng_uniform(rng);
            z = side * gsl_rng_uniform(rng);
        } while (!fits(&g, p, side, x, y, z) && ++tries < PLACEMENT_TRIES);
        if (tries == PLACEMENT_TRIES) {
            snprintf(err, errlen, "could not place sphere %d of %d without overlap at phi0", i + 1, p->n);
            rc = -1;
            break;
        }
        p->x[i] = x, p->y[i] = y, p->z[i] = z;
        int k = grid_cell(&g, x, y, z);
        g.next[i] = g.head[k];
        g.head[k] = i;
    }
    free(g.head);
    free(g.next);
    return rc;
}

void gp_initial_velocities(gp_particles *p, double total_ke, gsl_rng *rng)
{
    double mean[3] = {0, 0, 0};
    for (int i = 0; i < p->n; i++) {
        p->vx[i] = gsl_ran_gaussian_ziggurat(rng, 1.0);
        p->vy[i] = gsl_ran_gaussian_ziggurat(rng, 1.0);
        p->vz[i] = gsl_ran_gaussian_ziggurat(rng, 1.0);
        mean[0] += p->vx[i], mean[1] += p->vy[i], mean[2] += p->vz[i];
    }
    for (int i = 0; i < p->n; i++) {
        p->vx[i] -= mean[0] / p->n;
        p->vy[i] -= mean[1] / p->n;
        p->vz[i] -= mean[2] / p->n;
    }
    double ke = gp_stress_translational_ke(p);
    double scale = ke > 0 ? sqrt(total_ke / ke) : 0.0;
    for (int i = 0; i < p->n; i++)
        p->vx[i] *= scale, p->vy[i] *= scale, p->vz[i] *= scale;
}

int gp_initial_state(gp_sim *s, const gp_job *job, gsl_rng *rng, char *err, size_t errlen)
{
    int n = job->n_particles;
    if (gp_particles_alloc(&s->p, n)) {
        snprintf(err, errlen, "out of memory for %d particles", n);
        return -1;
    }
    gp_particles *p = &s->p;
    /* Unit spheres of density 6/pi: mass 1 up to roundoff, as in LAMMPS. */
    for (int i = 0; i < n; i++) {
        p->id[i] = i + 1;
        p->radius[i] = 0.5;
        p->mass[i] = gp_particles_sphere_mass(6.0 / M_PI, 0.5);
    }
    double side = cbrt(n * (M_PI / 6.0) / job->phi0);
    double lo[3] = {0, 0, 0}, hi[3] = {side, side, side};
    gp_box_set(&s->box, lo, hi, 0.0, 0.0, 0.0);
    if (job->placement == GP_PLACE_OVERLAPPING) {
        for (int i = 0; i < n; i++) {
            p->x[i] = side * gsl_rng_uniform(rng);
            p->y[i] = side * gsl_rng_uniform(rng);
            p->z[i] = side * gsl_rng_uniform(rng);
        }
    } else if (place_nonoverlapping(p, side, rng, err, errlen)) {
        return -1;
    }
    double volume = gp_box_volume(&s->box);
    if (job->kinetic_kind == GP_KIN_ENERGY && job->kinetic_value > 0)
        gp_initial_velocities(p, job->kinetic_value * n, rng);
    else if (job->kinetic_kind == GP_KIN_PRESSURE && job->kinetic_value > 0)
        gp_initial_velocities(p, 1.5 * job->kinetic_value * volume, rng); /* P_kin = 2 KE / (3 V) */
    return 0;
}
