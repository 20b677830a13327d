/* coarse.c: the coarse series' schedule and storage (see coarse.h). */
#include "coarse.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The j-th step of the schedule: round(10^(j / 20)). */
static long scheduled_step(long j)
{
    return lround(pow(10.0, (double)j / GP_COARSE_PER_DECADE));
}

long gp_coarse_next_step(long k)
{
    if (k < 1)
        return 1;
    /* Start a little below k's own j: log10 may round either way. */
    long j = (long)floor(GP_COARSE_PER_DECADE * log10((double)k)) - 2;
    if (j < 0)
        j = 0;
    long s;
    while ((s = scheduled_step(j)) <= k)
        j++;
    return s;
}

int gp_coarse_max_samples(double steps)
{
    int n = 0;
    for (long k = gp_coarse_next_step(0); (double)k <= steps; k = gp_coarse_next_step(k))
        n++;
    return n + 2; /* the last step, t_jam */
}

static int grow(gp_coarse *c)
{
    if (c->n < c->cap)
        return 0;
    int cap = c->cap ? 2 * c->cap : 64;
    double *v = realloc(c->v, (size_t)cap * GP_COARSE_VALUES * sizeof *v);
    if (!v)
        return -1;
    c->v = v;
    c->cap = cap;
    return 0;
}

int gp_coarse_add(gp_coarse *c, const double sample[GP_COARSE_VALUES])
{
    if (grow(c))
        return -1;
    memcpy(c->v + (size_t)c->n * GP_COARSE_VALUES, sample, GP_COARSE_VALUES * sizeof *sample);
    c->n++;
    return 0;
}

int gp_coarse_insert_at(gp_coarse *c, double t)
{
    int i = 0;
    while (i < c->n && c->v[(size_t)i * GP_COARSE_VALUES + GP_COARSE_T] < t)
        i++;
    if (!(t > 0) || i == 0 || i == c->n || c->v[(size_t)i * GP_COARSE_VALUES + GP_COARSE_T] == t)
        return 0;
    if (grow(c))
        return -1;
    double *a = c->v + (size_t)(i - 1) * GP_COARSE_VALUES, *b = a + GP_COARSE_VALUES;
    double s[GP_COARSE_VALUES];
    double w = log(t / a[GP_COARSE_T]) / log(b[GP_COARSE_T] / a[GP_COARSE_T]);
    for (int q = 0; q < GP_COARSE_VALUES; q++)
        s[q] = a[q] + w * (b[q] - a[q]);
    s[GP_COARSE_T] = t;
    memmove(b + GP_COARSE_VALUES, b, (size_t)(c->n - i) * GP_COARSE_VALUES * sizeof *b);
    memcpy(b, s, sizeof s);
    c->n++;
    return 0;
}

void gp_coarse_free(gp_coarse *c)
{
    free(c->v);
    memset(c, 0, sizeof *c);
}
