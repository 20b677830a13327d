/* near.c: the near list (see near.h). */
#include "near.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "contacts.h"

/* The near skin, as a fraction of the contact distance: thin enough that
 * few entries do not touch, thick enough that a jammed packing rebuilds it
 * every few hundred steps. */
#define NEAR_SKIN_FRACTION 0.01

static int grow(void **ptr, size_t count, size_t size)
{
    void *q = realloc(*ptr, count * size);
    if (!q)
        return -1;
    *ptr = q;
    return 0;
}

static int reserve(gp_near *nl, int need)
{
    if (need <= nl->cap)
        return 0;
    size_t cap = (size_t)need + (size_t)need / 4 + 1024;
    int fail = grow((void **)&nl->q, cap, sizeof(int)) || grow((void **)&nl->i, cap, sizeof(int)) ||
               grow((void **)&nl->j, cap, sizeof(int)) || grow((void **)&nl->image, cap, sizeof(int)) ||
               grow((void **)&nl->sx, cap, sizeof(double)) || grow((void **)&nl->sy, cap, sizeof(double)) ||
               grow((void **)&nl->sz, cap, sizeof(double)) || grow((void **)&nl->touch, cap, sizeof(int)) ||
               grow((void **)&nl->fn, cap, sizeof(double)) || grow((void **)&nl->ft, cap, sizeof(double)) ||
               grow((void **)&nl->ccol, cap, sizeof(int)) || grow((void **)&nl->pos, cap, sizeof(int)) ||
               grow((void **)&nl->scratch, cap, sizeof(double));
    for (int k = 0; k < 6; k++)
        fail = fail || grow((void **)&nl->w[k], cap, sizeof(double));
    /* Whole cache lines, rewritten by every force evaluation: nothing to keep. */
    free(nl->f);
    nl->f = NULL;
    if (fail || posix_memalign((void **)&nl->f, 64, cap * GP_NEAR_RECORD * sizeof(double)))
        return -1;
    nl->cap = (int)cap;
    return 0;
}

static int reserve_particles(gp_near *nl, int n)
{
    if (n <= nl->n_particles && nl->ccol_start)
        return 0;
    size_t m = (size_t)n;
    if (grow((void **)&nl->ccol_start, m + 2, sizeof(int)) ||
        grow((void **)&nl->x0, m, sizeof(double)) || grow((void **)&nl->y0, m, sizeof(double)) ||
        grow((void **)&nl->z0, m, sizeof(double)))
        return -1;
    /* Each particle's packed state is two whole cache lines. */
    free(nl->state);
    nl->state = NULL;
    if (posix_memalign((void **)&nl->state, 64, m * GP_NEAR_STATE * sizeof(double)))
        return -1;
    memset(nl->state, 0, m * GP_NEAR_STATE * sizeof(double)); /* the padding stays 0 */
    free(nl->sums);
    nl->sums = NULL;
    if (posix_memalign((void **)&nl->sums, 64, m * GP_NEAR_SUMS * sizeof(double)))
        return -1;
    memset(nl->sums, 0, m * GP_NEAR_SUMS * sizeof(double));
    nl->n_particles = n;
    return 0;
}

/* Moves entry e of each array to position pos[e]. */
static void permute_ints(int *a, const int *pos, int n, int *tmp)
{
    for (int e = 0; e < n; e++)
        tmp[pos[e]] = a[e];
    memcpy(a, tmp, (size_t)n * sizeof(int));
}

static void permute_doubles(double *a, const int *pos, int n, double *tmp)
{
    for (int e = 0; e < n; e++)
        tmp[pos[e]] = a[e];
    memcpy(a, tmp, (size_t)n * sizeof(double));
}

/* Part boundaries (part_start) at whole virial blocks, where the running
 * sum of the blocks' weights w (n_blocks of them) first reaches part t's
 * share of the total, in proportion to the parts' speeds. */
static void cut_parts(gp_near *nl, int n, const int *w)
{
    const int parts = nl->parts > 1 ? nl->parts : 1;
    long long total = 0;
    for (int b = 0; b < nl->n_blocks; b++)
        total += w[b];
    double speeds = 0.0;
    for (int t = 0; t < parts; t++)
        speeds += nl->part_speed[t];
    nl->part_start[0] = 0;
    long long sum = 0;
    double before = 0.0;
    for (int t = 1, b = 0; t < parts; t++) {
        before += nl->part_speed[t - 1];
        const double target = (double)total * before / speeds;
        while (b < nl->n_blocks && (double)sum + w[b] / 2 < target)
            sum += w[b++];
        nl->part_start[t] = b * GP_VIRIAL_ROWS < n ? b * GP_VIRIAL_ROWS : n;
    }
    nl->part_start[parts] = n;
}

/* The parts' speeds for the next layout: their internal entries per second
 * of the last layout, normalised to mean 1, averaged with the old. */
static void measure_speeds(gp_near *nl, int parts)
{
    double rate[GP_NEAR_MAX_PARTS], mean = 0.0;
    int timed = nl->evals > 0 && nl->layout_parts == parts;
    for (int t = 0; t < parts && timed; t++) {
        rate[t] = (nl->int_end[t] - nl->int_begin[t]) / nl->part_busy[t];
        timed = nl->part_busy[t] > 0.0 && rate[t] > 0.0 && isfinite(rate[t]);
        mean += rate[t] / parts;
    }
    for (int t = 0; t < parts; t++) {
        if (nl->layout_parts != parts || !(nl->part_speed[t] > 0.0))
            nl->part_speed[t] = 1.0;
        if (timed)
            nl->part_speed[t] = 0.5 * (nl->part_speed[t] + rate[t] / mean);
        nl->part_busy[t] = 0.0;
    }
    nl->evals = 0;
    nl->layout_parts = parts;
}

/* The parts: whole virial blocks with as many internal entries each as the
 * blocks allow, since those are what each thread computes alone (the cross
 * entries are shared out evenly).  Which entries are internal depends on the
 * cut, so the blocks are first cut by all their entries, then by their
 * internal entries under that cut.  (block[] is still in q order.) */
static void choose_parts(gp_near *nl, int n, int *w)
{
    const int nb = nl->n_blocks;
    for (int b = 0; b < nb; b++)
        w[b] = nl->block[b + 1] - nl->block[b];
    cut_parts(nl, n, w);
    memset(w, 0, (size_t)nb * sizeof(int));
    for (int e = 0, part = 0; e < nl->n; e++) {
        while (nl->i[e] >= nl->part_start[part + 1])
            part++;
        w[nl->i[e] / GP_VIRIAL_ROWS] += nl->j[e] < nl->part_start[part + 1];
    }
    cut_parts(nl, n, w);
}

/* Lays the entries (in q order) out for nl->parts parts (near.h), and sets
 * each virial block's first internal and first cross entry. */
static void split(gp_near *nl, int n)
{
    const int parts = nl->parts > 1 ? nl->parts : 1, m = nl->n, nb = nl->n_blocks;
    if (parts == 1) {
        nl->part_start[0] = 0, nl->part_start[1] = n;
        nl->int_begin[0] = 0, nl->int_end[0] = m, nl->cross_begin[0] = nl->cross_end[0] = m;
        for (int b = 0; b <= nb; b++)
            nl->cblock[b] = m;
        return;
    }
    /* The part of each entry's i and j, walking both in ascending order;
     * cblock[b + 1] counts block b's cross entries for now. */
    int n_int[GP_NEAR_MAX_PARTS] = {0}, n_cross[GP_NEAR_MAX_PARTS] = {0};
    measure_speeds(nl, parts);
    choose_parts(nl, n, nl->cblock);
    int *pos = nl->pos;
    memset(nl->cblock, 0, ((size_t)nb + 1) * sizeof(int));
    for (int e = 0, part = 0; e < m; e++) {
        while (nl->i[e] >= nl->part_start[part + 1])
            part++;
        if (nl->j[e] < nl->part_start[part + 1]) {
            pos[e] = n_int[part]++;
        } else {
            pos[e] = -1 - n_cross[part]++;
            nl->cblock[nl->i[e] / GP_VIRIAL_ROWS + 1]++;
        }
    }
    int at = 0;
    for (int t = 0; t < parts; t++)
        nl->int_begin[t] = at, at += n_int[t], nl->int_end[t] = at;
    for (int t = 0; t < parts; t++)
        nl->cross_begin[t] = at, at += n_cross[t], nl->cross_end[t] = at;
    /* The parts are runs of whole blocks, so the internal and the cross
     * entries are each laid out block after block. */
    nl->cblock[0] = nl->cross_begin[0];
    for (int b = 0, q_start = nl->block[0]; b < nb; b++) {
        const int n_block_cross = nl->cblock[b + 1], q_next = nl->block[b + 1];
        nl->cblock[b + 1] = nl->cblock[b] + n_block_cross;
        nl->block[b + 1] = nl->block[b] + (q_next - q_start) - n_block_cross;
        q_start = q_next;
    }
    for (int e = 0, part = 0; e < m; e++) {
        while (nl->i[e] >= nl->part_start[part + 1])
            part++;
        pos[e] = pos[e] >= 0 ? nl->int_begin[part] + pos[e] : nl->cross_begin[part] - 1 - pos[e];
    }
    int *itmp = (int *)nl->scratch;
    permute_ints(nl->q, pos, m, itmp);
    permute_ints(nl->i, pos, m, itmp);
    permute_ints(nl->j, pos, m, itmp);
    permute_ints(nl->image, pos, m, itmp);
    permute_ints(nl->touch, pos, m, itmp);
    permute_doubles(nl->sx, pos, m, nl->scratch);
    permute_doubles(nl->sy, pos, m, nl->scratch);
    permute_doubles(nl->sz, pos, m, nl->scratch);
    /* Counting sort of the cross entries by j, stable: ascending q. */
    memset(nl->ccol_start, 0, ((size_t)n + 2) * sizeof(int));
    const int c0 = nl->cross_begin[0];
    for (int x = c0; x < m; x++)
        nl->ccol_start[nl->j[x] + 2]++;
    for (int k = 0; k < n; k++)
        nl->ccol_start[k + 2] += nl->ccol_start[k + 1];
    for (int x = c0; x < m; x++)
        nl->ccol[nl->ccol_start[nl->j[x] + 1]++] = x;
}

int gp_near_build(gp_near *nl, gp_contacts *c, const gp_particles *p, const gp_box *box, int threads)
{
    const int n = p->n;
    gp_contacts_sync(c); /* the histories it is about to copy */
    nl->valid = 0;
    if (reserve_particles(nl, n) || reserve(nl, c->n_pairs))
        return -1;
    const int n_blocks = (n + GP_VIRIAL_ROWS - 1) / GP_VIRIAL_ROWS;
    if (n_blocks + 1 > nl->blocks_cap) {
        if (grow((void **)&nl->block, (size_t)n_blocks + 1, sizeof(int)) ||
            grow((void **)&nl->cblock, (size_t)n_blocks + 1, sizeof(int)) ||
            grow((void **)&nl->partial, 6 * ((size_t)n_blocks + 1), sizeof(double)))
            return -1;
        nl->blocks_cap = n_blocks + 1;
    }
    nl->n_blocks = n_blocks;
    nl->cut = fmin(c->contact_cut * (1.0 + NEAR_SKIN_FRACTION), c->list_cut);
    const double cut2 = nl->cut * nl->cut;
    double shift[GP_IMAGE_CODES][3];
    gp_contacts_image_shifts(box, shift);

    /* Block by block of GP_VIRIAL_ROWS rows, on the threads: which pairs
     * are near (their flags in scratch) and how many each block keeps, the
     * blocks' starts, then each block's entries from its start; the entries
     * are those of one pass in q order. */
    if (threads < 1 || n < GP_PARALLEL_MIN)
        threads = 1;
    unsigned char *near = (unsigned char *)nl->scratch;
    nl->block[0] = 0;
#pragma omp parallel num_threads(threads) if (threads > 1)
    {
#pragma omp for schedule(static)
        for (int b = 0; b < n_blocks; b++) {
            int kept = 0;
            const int k1 = (b + 1) * GP_VIRIAL_ROWS < n ? (b + 1) * GP_VIRIAL_ROWS : n;
            for (int k = b * GP_VIRIAL_ROWS; k < k1; k++)
                for (int q = c->row[k]; q < c->row[k + 1]; q++) {
                    const int j = c->j[q];
                    const double *s = shift[c->image[q]];
                    const double dx = p->x[k] - (p->x[j] + s[0]);
                    const double dy = p->y[k] - (p->y[j] + s[1]);
                    const double dz = p->z[k] - (p->z[j] + s[2]);
                    near[q] = dx * dx + dy * dy + dz * dz < cut2;
                    kept += near[q];
                    if (!near[q]) {
                        c->sx[q] = c->sy[q] = c->sz[q] = 0.0;
                        c->touch[q] = 0;
                    }
                }
            nl->block[b + 1] = kept;
        }
#pragma omp single
        for (int b = 0; b < n_blocks; b++)
            nl->block[b + 1] += nl->block[b];
#pragma omp for schedule(static)
        for (int b = 0; b < n_blocks; b++) {
            int t = nl->block[b];
            const int k1 = (b + 1) * GP_VIRIAL_ROWS < n ? (b + 1) * GP_VIRIAL_ROWS : n;
            for (int k = b * GP_VIRIAL_ROWS; k < k1; k++)
                for (int q = c->row[k]; q < c->row[k + 1]; q++) {
                    if (!near[q])
                        continue;
                    nl->q[t] = q;
                    nl->i[t] = k;
                    nl->j[t] = c->j[q];
                    nl->image[t] = c->image[q];
                    nl->sx[t] = c->sx[q];
                    nl->sy[t] = c->sy[q];
                    nl->sz[t] = c->sz[q];
                    nl->touch[t] = c->touch[q];
                    t++;
                }
        }
    }
    nl->n = nl->block[n_blocks];
    split(nl, n);

    /* m_eff of every pair when all masses are equal (the pair formula, so bit
     * for bit the same), else 0: masses never change, so once per build. */
    nl->meff = n ? p->mass[0] * p->mass[0] / (p->mass[0] + p->mass[0]) : 0.0;
    for (int k = 1; k < n; k++)
        if (p->mass[k] != p->mass[0])
            nl->meff = 0.0;
    memcpy(nl->x0, p->x, (size_t)n * sizeof(double));
    memcpy(nl->y0, p->y, (size_t)n * sizeof(double));
    memcpy(nl->z0, p->z, (size_t)n * sizeof(double));
    nl->box_at_build = *box;
    nl->builds++;
    nl->relayout = 0;
    nl->valid = 1;
    return 0;
}

int gp_near_stale(const gp_near *nl, const gp_particles *p, const gp_box *box, double contact_cut, int threads)
{
    if (!nl->valid || nl->relayout || nl->n_particles != p->n)
        return 1;
    if (nl->stale_known)
        return nl->stale_known == 2;
    return gp_contacts_displaced(&nl->box_at_build, nl->x0, nl->y0, nl->z0, p, box, nl->cut, contact_cut,
                                 threads);
}

void gp_near_free(gp_near *nl)
{
    void *all[] = {nl->q, nl->i, nl->j, nl->image, nl->sx, nl->sy, nl->sz, nl->touch, nl->fn, nl->ft,
                   nl->ccol_start, nl->ccol, nl->pos, nl->scratch, nl->block, nl->cblock, nl->partial, nl->x0, nl->y0,
                   nl->z0, nl->state, nl->sums};
    for (size_t k = 0; k < sizeof all / sizeof all[0]; k++)
        free(all[k]);
    free(nl->f);
    for (int k = 0; k < 6; k++)
        free(nl->w[k]);
    memset(nl, 0, sizeof *nl);
}
