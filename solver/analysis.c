/* analysis.c: measurements of a packing from its contact list (docs/physics.md
 * section 6).  Pure functions: nothing here reads or keeps solver state.
 *
 * Rattler removal runs as one worklist pass in O(N + C): every particle that
 * falls below z_min is queued once, and removing it lowers the live contact
 * count of each of its neighbours once per shared contact. */
#include "analysis.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Contacts of each particle in compressed rows: the neighbours of i are
 * nbr[start[i] .. start[i + 1]). */
typedef struct {
    int *start;
    int *nbr;
} gp_adjacency;

static void adjacency_free(gp_adjacency *a)
{
    free(a->start);
    free(a->nbr);
}

static int adjacency_build(int n, const gp_contact_force *c, size_t nc, gp_adjacency *a)
{
    int *fill = malloc((size_t)n * sizeof *fill);
    a->start = calloc((size_t)n + 1, sizeof *a->start);
    a->nbr = malloc((2 * nc + 1) * sizeof *a->nbr);
    if (fill == NULL || a->start == NULL || a->nbr == NULL) {
        free(fill);
        adjacency_free(a);
        return -1;
    }
    for (size_t k = 0; k < nc; k++) {
        assert(c[k].i >= 0 && c[k].i < n && c[k].j >= 0 && c[k].j < n);
        a->start[c[k].i + 1]++;
        a->start[c[k].j + 1]++;
    }
    for (int i = 0; i < n; i++) {
        a->start[i + 1] += a->start[i];
        fill[i] = a->start[i];
    }
    for (size_t k = 0; k < nc; k++) {
        a->nbr[fill[c[k].i]++] = c[k].j;
        a->nbr[fill[c[k].j]++] = c[k].i;
    }
    free(fill);
    return 0;
}

int gp_analysis_rattlers(int n, const gp_contact_force *c, size_t nc, int z_min, unsigned char *rattler)
{
    gp_adjacency a;
    if (n <= 0)
        return 0;
    memset(rattler, 0, (size_t)n);
    if (adjacency_build(n, c, nc, &a))
        return -1;
    /* live[i]: contacts of i with particles not (yet) found to be rattlers. */
    int *live = malloc((size_t)n * sizeof *live);
    int *queue = malloc((size_t)n * sizeof *queue);
    if (live == NULL || queue == NULL) {
        free(live);
        free(queue);
        adjacency_free(&a);
        return -1;
    }
    int head = 0, tail = 0;
    for (int i = 0; i < n; i++) {
        live[i] = a.start[i + 1] - a.start[i];
        if (live[i] < z_min) {
            rattler[i] = 1;
            queue[tail++] = i;
        }
    }
    while (head < tail) {
        int i = queue[head++];
        for (int k = a.start[i]; k < a.start[i + 1]; k++) {
            int j = a.nbr[k];
            if (!rattler[j] && --live[j] < z_min) {
                rattler[j] = 1;
                queue[tail++] = j;
            }
        }
    }
    free(live);
    free(queue);
    adjacency_free(&a);
    return tail;
}

/* At the Coulomb limit: the solver rescales F_t to exactly mu |F_n| when it
 * slides, so "equal up to roundoff" is ft >= mu fn (1 - slide_rtol).  With
 * mu == 0 there is no tangential force and nothing slides. */
static int is_sliding(const gp_contact_force *c, double mu, double slide_rtol)
{
    return mu > 0 && c->ft >= mu * c->fn * (1.0 - slide_rtol);
}

int gp_analysis_contacts(int n, const gp_contact_force *c, size_t nc, double mu, int z_min, double slide_rtol,
                         gp_contact_stats *out)
{
    memset(out, 0, sizeof *out);
    out->n_contacts = (int)nc;
    for (size_t k = 0; k < nc; k++)
        out->n_sliding += is_sliding(&c[k], mu, slide_rtol);
    if (nc > 0)
        out->f_slide = (double)out->n_sliding / (double)nc;
    if (n <= 0)
        return 0;
    out->z_all = 2.0 * (double)nc / n;
    unsigned char *rattler = malloc((size_t)n);
    if (rattler == NULL)
        return -1;
    int nr = gp_analysis_rattlers(n, c, nc, z_min, rattler);
    if (nr < 0) {
        free(rattler);
        return -1;
    }
    size_t kept = 0; /* contacts between two non-rattlers */
    for (size_t k = 0; k < nc; k++)
        kept += !rattler[c[k].i] && !rattler[c[k].j];
    free(rattler);
    out->n_rattlers = nr;
    out->rattler_fraction = (double)nr / n;
    if (nr < n)
        out->z = 2.0 * (double)kept / (double)(n - nr);
    return 0;
}

void gp_analysis_force_histogram(const gp_contact_force *c, size_t nc, double mu, int nbins, double *prob)
{
    if (nbins <= 0)
        return;
    for (int b = 0; b < nbins; b++)
        prob[b] = 0.0;
    if (!(mu > 0))
        return;
    size_t counted = 0;
    for (size_t k = 0; k < nc; k++) {
        double limit = mu * c[k].fn;
        if (!(limit > 0)) /* no defined ratio without a normal force */
            continue;
        double ratio = c[k].ft / limit;
        if (isnan(ratio))
            continue;
        /* ratio may exceed 1 by roundoff on a sliding contact: last bin. */
        int b = ratio >= 1.0 ? nbins - 1 : (int)(ratio * nbins);
        if (b < 0)
            b = 0;
        if (b >= nbins)
            b = nbins - 1;
        prob[b] += 1.0;
        counted++;
    }
    if (counted == 0)
        return;
    for (int b = 0; b < nbins; b++)
        prob[b] /= (double)counted;
}

double gp_analysis_solid_volume(const double *radius, int n)
{
    double sum_r3 = 0.0;
    for (int i = 0; i < n; i++)
        sum_r3 += radius[i] * radius[i] * radius[i];
    /* 4 pi / 3 first: for equal radii R = 0.5 this is exactly pi / 6 per sphere. */
    return (4.0 * M_PI / 3.0) * sum_r3;
}

double gp_analysis_phi(const double *radius, int n, double volume)
{
    if (!(volume > 0))
        return NAN;
    return gp_analysis_solid_volume(radius, n) / volume;
}
