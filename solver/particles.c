/* particles.c: allocation of the particle arrays (see particles.h). */
#include "particles.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* Every per-particle double array, so allocation and release walk one list. */
static const size_t double_fields[] = {
    offsetof(gp_particles, x),  offsetof(gp_particles, y),  offsetof(gp_particles, z),
    offsetof(gp_particles, vx), offsetof(gp_particles, vy), offsetof(gp_particles, vz),
    offsetof(gp_particles, wx), offsetof(gp_particles, wy), offsetof(gp_particles, wz),
    offsetof(gp_particles, fx), offsetof(gp_particles, fy), offsetof(gp_particles, fz),
    offsetof(gp_particles, tx), offsetof(gp_particles, ty), offsetof(gp_particles, tz),
    offsetof(gp_particles, radius), offsetof(gp_particles, mass),
    offsetof(gp_particles, x0), offsetof(gp_particles, y0), offsetof(gp_particles, z0),
};
enum { N_DOUBLE_FIELDS = sizeof double_fields / sizeof double_fields[0] };

static double **field(gp_particles *p, int k)
{
    return (double **)((char *)p + double_fields[k]);
}

int gp_particles_alloc(gp_particles *p, int n)
{
    memset(p, 0, sizeof *p);
    p->n = n;
    p->id = calloc((size_t)n, sizeof *p->id);
    int ok = p->id != NULL;
    for (int k = 0; k < N_DOUBLE_FIELDS; k++) {
        *field(p, k) = calloc((size_t)n, sizeof(double));
        ok = ok && *field(p, k) != NULL;
    }
    if (!ok) {
        gp_particles_free(p);
        return -1;
    }
    return 0;
}

void gp_particles_free(gp_particles *p)
{
    for (int k = 0; k < N_DOUBLE_FIELDS; k++) {
        free(*field(p, k));
        *field(p, k) = NULL;
    }
    free(p->id);
    p->id = NULL;
    p->n = 0;
}

int gp_particles_permute(gp_particles *p, const int *order)
{
    size_t n = (size_t)p->n;
    double *tmp = malloc(n * sizeof(double));
    long *ids = malloc(n * sizeof(long));
    if (!tmp || !ids) {
        free(tmp);
        free(ids);
        return -1;
    }
    for (int k = 0; k < N_DOUBLE_FIELDS; k++) {
        double *a = *field(p, k);
        for (size_t m = 0; m < n; m++)
            tmp[m] = a[order[m]];
        memcpy(a, tmp, n * sizeof(double));
    }
    for (size_t m = 0; m < n; m++)
        ids[m] = p->id[order[m]];
    memcpy(p->id, ids, n * sizeof(long));
    free(tmp);
    free(ids);
    return 0;
}

static const long *sort_ids;

static int by_id(const void *a, const void *b)
{
    long x = sort_ids[*(const int *)a], y = sort_ids[*(const int *)b];
    return (x > y) - (x < y);
}

int gp_particles_id_order(const gp_particles *p, int **order)
{
    int *o = malloc(((size_t)p->n + 1) * sizeof(int));
    if (!o)
        return -1;
    int sorted = 1;
    for (int k = 0; k < p->n; k++) {
        o[k] = k;
        sorted = sorted && (k == 0 || p->id[k - 1] < p->id[k]);
    }
    if (!sorted) {
        sort_ids = p->id; /* ids are unique: the order is total */
        qsort(o, (size_t)p->n, sizeof(int), by_id);
    }
    *order = o;
    return 0;
}

double gp_particles_sphere_mass(double density, double radius)
{
    return density * (4.0 * M_PI / 3.0 * radius * radius * radius);
}

void gp_particles_momentum(const gp_particles *p, double mom[3])
{
    mom[0] = mom[1] = mom[2] = 0.0;
    for (int i = 0; i < p->n; i++) {
        mom[0] += p->mass[i] * p->vx[i];
        mom[1] += p->mass[i] * p->vy[i];
        mom[2] += p->mass[i] * p->vz[i];
    }
}
