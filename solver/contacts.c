/* contacts.c: neighbour list build and history transfer (see contacts.h). */
#include "contacts.h"

#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The rows of a run of particles, as a build finds them: the j and image
 * code of each pair, row after row (the run's first row at 0). */
struct gp_row_run_s {
    int *j;
    unsigned char *image;
    int n, cap;
};

static int grow(void **ptr, size_t count, size_t size)
{
    if (size && count > SIZE_MAX / size)
        return -1;
    void *q = realloc(*ptr, count * size);
    if (!q)
        return -1;
    *ptr = q;
    return 0;
}

int gp_contacts_reserve(gp_contacts *c, int need)
{
    if (need <= c->capacity)
        return 0;
    /* More pairs than an int capacity can double to count as out of
     * memory; below that the doubled capacity (< 2 need) fits an int. */
    if (need > INT_MAX / 2)
        return -1;
    size_t n = c->capacity ? (size_t)c->capacity : 1024;
    while (n < (size_t)need)
        n *= 2;
    if (grow((void **)&c->i, n, sizeof(int)) || grow((void **)&c->j, n, sizeof(int)) ||
        grow((void **)&c->image, n, 1) || grow((void **)&c->sx, n, sizeof(double)) ||
        grow((void **)&c->sy, n, sizeof(double)) || grow((void **)&c->sz, n, sizeof(double)) ||
        grow((void **)&c->touch, n, 1) || grow((void **)&c->fn, n, sizeof(double)) ||
        grow((void **)&c->ft, n, sizeof(double)))
        return -1;
    c->capacity = (int)n;
    return 0;
}

static int reserve_old(gp_contacts *c, int need)
{
    if (need <= c->old_capacity)
        return 0;
    size_t n = (size_t)(need > 1024 ? need : 1024);
    if (grow((void **)&c->old_j, n, sizeof(int)) || grow((void **)&c->old_sx, n, sizeof(double)) ||
        grow((void **)&c->old_sy, n, sizeof(double)) || grow((void **)&c->old_sz, n, sizeof(double)) ||
        grow((void **)&c->old_touch, n, 1))
        return -1;
    c->old_capacity = (int)n;
    return 0;
}

int gp_contacts_init(gp_contacts *c, int n, double r_max, double skin)
{
    memset(c, 0, sizeof *c);
    c->n = n;
    c->skin = skin;
    c->contact_cut = 2.0 * r_max;
    c->list_cut = 2.0 * r_max + skin;
    c->row = calloc((size_t)n + 1, sizeof(int));
    c->old_row = calloc((size_t)n + 1, sizeof(int));
    c->cell_next = calloc((size_t)n, sizeof(int));
    c->sfrac = calloc(3 * (size_t)n, sizeof(double));
    if (!c->row || !c->old_row || !c->cell_next || !c->sfrac || gp_contacts_reserve(c, 1024) ||
        reserve_old(c, 1024)) {
        gp_contacts_free(c);
        return -1;
    }
    return 0;
}

void gp_contacts_free(gp_contacts *c)
{
    void *all[] = {c->i, c->j, c->image, c->sx, c->sy, c->sz, c->touch, c->fn, c->ft,
                   c->row, c->old_j, c->old_row, c->old_sx, c->old_sy, c->old_sz,
                   c->old_touch, c->cell_head, c->cell_next, c->sfrac};
    for (size_t k = 0; k < sizeof all / sizeof all[0]; k++)
        free(all[k]);
    for (int t = 0; t < c->n_runs_cap; t++) {
        free(c->runs[t].j);
        free(c->runs[t].image);
    }
    free(c->runs);
    gp_near_free(&c->near);
    memset(c, 0, sizeof *c);
}

void gp_contacts_image_shifts(const gp_box *box, double shift[GP_IMAGE_CODES][3])
{
    /* The same sums LAMMPS uses for the positions of ghost atoms. */
    const double *h = box->h;
    for (int code = 0; code < GP_IMAGE_CODES; code++) {
        int n0 = code / 9 - 1, n1 = (code / 3) % 3 - 1, n2 = code % 3 - 1;
        shift[code][0] = n0 * h[0] + n1 * h[5] + n2 * h[4];
        shift[code][1] = n1 * h[1] + n2 * h[3];
        shift[code][2] = n2 * h[2];
    }
}

/* Image code of j nearest i, from fractional coordinates (both wrapped). */
static int image_code(const double *si, const double *sj)
{
    int code = 0;
    for (int a = 0; a < 3; a++) {
        double ds = si[a] - sj[a];
        int n = ds > 0.5 ? 1 : (ds < -0.5 ? -1 : 0); /* j + n is nearest i */
        code = code * 3 + (n + 1);
    }
    return code;
}

/* Appends pair (i, j) to the run when j's nearest image is within the list
 * cutoff.  Returns 0, or -1 if out of memory. */
static int consider_pair(const gp_contacts *c, const gp_particles *p, double shift[GP_IMAGE_CODES][3],
                         gp_row_run *run, int i, int j)
{
    int code = image_code(&c->sfrac[3 * i], &c->sfrac[3 * j]);
    double dx = p->x[i] - (p->x[j] + shift[code][0]);
    double dy = p->y[i] - (p->y[j] + shift[code][1]);
    double dz = p->z[i] - (p->z[j] + shift[code][2]);
    double cut = c->list_cut;
    if (dx * dx + dy * dy + dz * dz >= cut * cut)
        return 0;
    if (run->n == run->cap) {
        /* As gp_contacts_reserve: a run's pairs fit an int. */
        if (run->cap > INT_MAX / 2)
            return -1;
        const int cap = run->cap ? 2 * run->cap : 1024;
        if (grow((void **)&run->j, (size_t)cap, sizeof(int)) || grow((void **)&run->image, (size_t)cap, 1))
            return -1;
        run->cap = cap;
    }
    run->j[run->n] = j;
    run->image[run->n] = (unsigned char)code;
    run->n++;
    return 0;
}

static void sort_row(gp_row_run *run, int start, int end)
{
    for (int a = start + 1; a < end; a++) {
        int j = run->j[a];
        unsigned char im = run->image[a];
        int b = a - 1;
        while (b >= start && run->j[b] > j) {
            run->j[b + 1] = run->j[b];
            run->image[b + 1] = run->image[b];
            b--;
        }
        run->j[b + 1] = j;
        run->image[b + 1] = im;
    }
}

/* Bins of the grid per particle at most: a cell far larger than its
 * particles (a dilute data file; phi0 below 1e-3) would otherwise take up to
 * 1024^3 bins, 4 GB, and their time at every rebuild.  A job's cell of
 * phi >= 1e-3 has fewer (0.24 / phi per sphere of d = 1, skin 0.3), so its
 * grid, and the order its particles are sorted in, are what they were. */
#define GRID_BINS_PER_PARTICLE 256.0

/* Bins along each fractional axis, each at least one list cutoff wide. */
static void cell_grid(const gp_contacts *c, const gp_box *box, int nb[3])
{
    double w[3];
    gp_box_widths(box, w);
    for (int a = 0; a < 3; a++) {
        /* At most 1024, decided before the conversion to int: a cell
         * 10^10 cutoffs wide (or not finite) is no int. */
        double m = floor(w[a] / c->list_cut);
        nb[a] = m < 1024.0 ? (int)m : 1024;
    }
    /* Fewer (wider) bins along the axis with most, until under the cap:
     * at most 3 * 1024 steps. */
    double cap = GRID_BINS_PER_PARTICLE * (c->n > 1 ? c->n : 1);
    while ((double)nb[0] * nb[1] * nb[2] > cap) {
        int a = nb[1] > nb[0] ? 1 : 0;
        a = nb[2] > nb[a] ? 2 : a;
        nb[a]--;
    }
}

static int cell_of(const double *s, const int nb[3])
{
    int k[3];
    for (int a = 0; a < 3; a++) {
        /* Clamped before the conversion: a position that is not finite (a
         * simulation blown up by its input) goes to bin 0, not to an int
         * the conversion cannot make. */
        double t = s[a] * nb[a];
        k[a] = t > 0.0 ? (t < nb[a] ? (int)t : nb[a] - 1) : 0;
    }
    return (k[2] * nb[1] + k[1]) * nb[0] + k[0];
}

/* The rows of particles i0 .. i1 - 1 into run, each row sorted by j, and
 * row[i] each one's start in the run. */
static int rows_binned(const gp_contacts *c, const gp_particles *p, double shift[GP_IMAGE_CODES][3],
                       const int nb[3], gp_row_run *run, int i0, int i1)
{
    run->n = 0;
    for (int i = i0; i < i1; i++) {
        c->row[i] = run->n;
        int k = cell_of(&c->sfrac[3 * i], nb);
        int kx = k % nb[0], ky = (k / nb[0]) % nb[1], kz = k / (nb[0] * nb[1]);
        for (int dz = -1; dz <= 1; dz++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int cx = (kx + dx + nb[0]) % nb[0], cy = (ky + dy + nb[1]) % nb[1];
                    int cz = (kz + dz + nb[2]) % nb[2];
                    for (int j = c->cell_head[(cz * nb[1] + cy) * nb[0] + cx]; j >= 0; j = c->cell_next[j])
                        if (j > i && consider_pair(c, p, shift, run, i, j))
                            return -1;
                }
        sort_row(run, c->row[i], run->n);
    }
    return 0;
}

static int rows_all_pairs(const gp_contacts *c, const gp_particles *p, double shift[GP_IMAGE_CODES][3],
                          gp_row_run *run)
{
    run->n = 0;
    for (int i = 0; i < c->n; i++) {
        c->row[i] = run->n;
        for (int j = i + 1; j < c->n; j++)
            if (consider_pair(c, p, shift, run, i, j))
                return -1;
    }
    return 0;
}

/* Particle i0 of run t of `runs` even runs of the n particles. */
static int run_start(int n, int runs, int t)
{
    return (int)((long long)n * t / runs);
}

/* The list from the runs' rows, in particle order: each run's pairs go
 * after the earlier runs', so the list is the one a single run gives (each
 * pair's i follows, in transfer_histories).  Returns 0, or -1 if out of
 * memory. */
static int concatenate_runs(gp_contacts *c, int runs)
{
    int off[GP_NEAR_MAX_PARTS + 1];
    off[0] = 0;
    for (int t = 0; t < runs; t++) {
        if (c->runs[t].n > INT_MAX - 1 - off[t])
            return -1;
        off[t + 1] = off[t] + c->runs[t].n;
    }
    if (gp_contacts_reserve(c, off[runs] + 1))
        return -1;
#pragma omp parallel for num_threads(runs) schedule(static, 1) if (runs > 1)
    for (int t = 0; t < runs; t++) {
        const gp_row_run *run = &c->runs[t];
        const int i0 = run_start(c->n, runs, t), i1 = run_start(c->n, runs, t + 1);
        if (run->n > 0) { /* a run that found no pair may have no arrays yet */
            memcpy(c->j + off[t], run->j, (size_t)run->n * sizeof(int));
            memcpy(c->image + off[t], run->image, (size_t)run->n);
        }
        for (int i = i0; i < i1; i++)
            c->row[i] += off[t];
    }
    c->n_pairs = off[runs];
    c->row[c->n] = c->n_pairs;
    return 0;
}

/* The rows of every particle, on up to `threads` threads (one run of
 * particles each) when the grid has bins enough, else all pairs on one. */
static int build_rows(gp_contacts *c, const gp_particles *p, double shift[GP_IMAGE_CODES][3], const int nb[3],
                      int threads)
{
    const int binned = nb[0] >= 3 && nb[1] >= 3 && nb[2] >= 3;
    int runs = binned && threads > 1 && c->n >= GP_PARALLEL_MIN ? threads : 1;
    if (runs > GP_NEAR_MAX_PARTS)
        runs = GP_NEAR_MAX_PARTS;
    if (runs > c->n_runs_cap) {
        if (grow((void **)&c->runs, (size_t)runs, sizeof *c->runs))
            return -1;
        memset(c->runs + c->n_runs_cap, 0, (size_t)(runs - c->n_runs_cap) * sizeof *c->runs);
        c->n_runs_cap = runs;
    }
    if (!binned) {
        if (rows_all_pairs(c, p, shift, &c->runs[0]))
            return -1;
        return concatenate_runs(c, 1);
    }
    int ncell = nb[0] * nb[1] * nb[2];
    if (ncell > c->n_cells_cap) {
        if (grow((void **)&c->cell_head, (size_t)ncell, sizeof(int)))
            return -1;
        c->n_cells_cap = ncell;
    }
    for (int k = 0; k < ncell; k++)
        c->cell_head[k] = -1;
    /* Push in reverse so each cell lists its particles in index order. */
    for (int i = c->n - 1; i >= 0; i--) {
        int k = cell_of(&c->sfrac[3 * i], nb);
        c->cell_next[i] = c->cell_head[k];
        c->cell_head[k] = i;
    }
    int failed = 0;
#pragma omp parallel for num_threads(runs) schedule(static, 1) reduction(| : failed) if (runs > 1)
    for (int t = 0; t < runs; t++)
        failed |= rows_binned(c, p, shift, nb, &c->runs[t], run_start(c->n, runs, t),
                              run_start(c->n, runs, t + 1)) != 0;
    return failed ? -1 : concatenate_runs(c, runs);
}

void gp_contacts_sync(gp_contacts *c)
{
    gp_near *nl = &c->near;
    if (!nl->valid || !nl->dirty)
        return;
    for (int e = 0; e < nl->n; e++) {
        const int q = nl->q[e];
        c->sx[q] = nl->sx[e];
        c->sy[q] = nl->sy[e];
        c->sz[q] = nl->sz[e];
        c->touch[q] = (unsigned char)nl->touch[e];
        if (nl->recorded) {
            c->fn[q] = nl->fn[e];
            c->ft[q] = nl->ft[e];
        }
    }
    nl->dirty = 0;
}

int gp_contacts_renumber(gp_contacts *c, const int *new_of_old)
{
    gp_contacts_sync(c);
    const int n = c->n, np = c->n_pairs;
    if (n < 0 || np < 0) /* never (the list's invariant); says so to the compiler's size checks */
        return -1;
    int *row = calloc((size_t)n + 1, sizeof(int)), *ni = malloc(((size_t)np + 1) * sizeof(int));
    int *nj = malloc(((size_t)np + 1) * sizeof(int)), *dst = malloc(((size_t)np + 1) * sizeof(int));
    double *tmp = malloc(((size_t)np + 1) * sizeof(double));
    unsigned char *btmp = malloc((size_t)np + 1);
    int rc = -1;
    if (!row || !ni || !nj || !dst || !tmp || !btmp)
        goto out;
    /* Counting sort by the new first index, then rows by the second. */
    for (int q = 0; q < np; q++) {
        int a = new_of_old[c->i[q]], b = new_of_old[c->j[q]];
        ni[q] = a < b ? a : b;
        nj[q] = a < b ? b : a;
        row[ni[q] + 1]++;
    }
    for (int k = 0; k < n; k++)
        row[k + 1] += row[k];
    int *fill = malloc(((size_t)n + 1) * sizeof(int));
    if (!fill)
        goto out;
    memcpy(fill, row, ((size_t)n + 1) * sizeof(int));
    for (int q = 0; q < np; q++)
        dst[q] = fill[ni[q]]++;
    free(fill);
    /* Insertion sort of each row's destinations by j (rows are short). */
    int *at = malloc(((size_t)np + 1) * sizeof(int));
    if (!at)
        goto out;
    for (int q = 0; q < np; q++)
        at[dst[q]] = q;
    for (int k = 0; k < n; k++)
        for (int a = row[k] + 1; a < row[k + 1]; a++) {
            int q = at[a], b = a - 1;
            while (b >= row[k] && nj[at[b]] > nj[q]) {
                at[b + 1] = at[b];
                b--;
            }
            at[b + 1] = q;
        }
    /* at[new slot] = old pair: gather every per-pair array through it. */
    for (int a = 0; a < np; a++) {
        int q = at[a];
        int swapped = new_of_old[c->i[q]] > new_of_old[c->j[q]];
        dst[a] = swapped;
    }
    double *const hist[3] = {c->sx, c->sy, c->sz};
    for (int h = 0; h < 3; h++) {
        for (int a = 0; a < np; a++)
            tmp[a] = dst[a] ? -hist[h][at[a]] : hist[h][at[a]];
        memcpy(hist[h], tmp, (size_t)np * sizeof(double));
    }
    double *const mags[2] = {c->fn, c->ft};
    for (int h = 0; h < 2; h++) {
        for (int a = 0; a < np; a++)
            tmp[a] = mags[h][at[a]];
        memcpy(mags[h], tmp, (size_t)np * sizeof(double));
    }
    for (int a = 0; a < np; a++)
        btmp[a] = c->touch[at[a]];
    memcpy(c->touch, btmp, (size_t)np);
    for (int a = 0; a < np; a++)
        btmp[a] = (unsigned char)(dst[a] ? GP_IMAGE_CODES - 1 - c->image[at[a]] : c->image[at[a]]);
    memcpy(c->image, btmp, (size_t)np);
    for (int a = 0; a < np; a++) {
        c->i[a] = ni[at[a]];
        dst[a] = nj[at[a]];
    }
    memcpy(c->j, dst, (size_t)np * sizeof(int));
    memcpy(c->row, row, ((size_t)n + 1) * sizeof(int));
    c->near.valid = 0;
    free(at);
    rc = 0;
out:
    free(row);
    free(ni);
    free(nj);
    free(dst);
    free(tmp);
    free(btmp);
    return rc;
}

void gp_contacts_cells(const gp_contacts *c, const gp_particles *p, const gp_box *box, int *cell, int *n_cells)
{
    int nb[3];
    cell_grid(c, box, nb);
    for (int a = 0; a < 3; a++)
        nb[a] = nb[a] < 1 ? 1 : nb[a];
    for (int k = 0; k < p->n; k++) {
        double x[3] = {p->x[k], p->y[k], p->z[k]}, f[3];
        gp_box_to_frac(box, x, f);
        cell[k] = cell_of(f, nb);
    }
    *n_cells = nb[0] * nb[1] * nb[2];
}

/* Moves the current list into the old slots, keeping only its histories. */
static int save_old_list(gp_contacts *c)
{
    if (reserve_old(c, c->n_pairs))
        return -1;
    c->old_n_pairs = c->n_pairs;
    memcpy(c->old_row, c->row, ((size_t)c->n + 1) * sizeof(int));
    memcpy(c->old_j, c->j, (size_t)c->n_pairs * sizeof(int));
    memcpy(c->old_sx, c->sx, (size_t)c->n_pairs * sizeof(double));
    memcpy(c->old_sy, c->sy, (size_t)c->n_pairs * sizeof(double));
    memcpy(c->old_sz, c->sz, (size_t)c->n_pairs * sizeof(double));
    memcpy(c->old_touch, c->touch, (size_t)c->n_pairs);
    return 0;
}

/* Merges each new row with the old one (both sorted by j), on `threads`
 * threads: rows are independent. */
static void transfer_histories(gp_contacts *c, int threads)
{
    if (threads < 1 || c->n < GP_PARALLEL_MIN)
        threads = 1;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
    for (int i = 0; i < c->n; i++) {
        int a = c->old_row[i], a_end = c->old_row[i + 1];
        for (int q = c->row[i]; q < c->row[i + 1]; q++) {
            c->i[q] = i;
            while (a < a_end && c->old_j[a] < c->j[q])
                a++;
            if (a < a_end && c->old_j[a] == c->j[q]) {
                c->sx[q] = c->old_sx[a];
                c->sy[q] = c->old_sy[a];
                c->sz[q] = c->old_sz[a];
                c->touch[q] = c->old_touch[a];
            } else {
                c->sx[q] = c->sy[q] = c->sz[q] = 0.0;
                c->touch[q] = 0;
            }
        }
    }
}

int gp_contacts_build(gp_contacts *c, gp_particles *p, const gp_box *box, int threads)
{
    double w[3];
    gp_box_widths(box, w);
    double half_width = 0.5 * fmin(w[0], fmin(w[1], w[2]));
    /* A small cell: shrink the skin so that every pair within the list
     * cutoff still has one nearest image (more rebuilds, same physics). */
    c->list_cut = c->contact_cut + c->skin;
    if (half_width <= c->list_cut)
        c->list_cut = c->contact_cut + 0.9 * (half_width - c->contact_cut);
    if (half_width <= c->contact_cut || c->list_cut <= c->contact_cut * (1.0 + 1e-6))
        return -2;
    if (c->builds == 0)
        c->n_pairs = 0, memset(c->row, 0, ((size_t)c->n + 1) * sizeof(int));
    gp_contacts_sync(c);
    c->near.valid = 0;
    if (save_old_list(c))
        return -1;
    for (int i = 0; i < c->n; i++) {
        double x[3] = {p->x[i], p->y[i], p->z[i]};
        gp_box_to_frac(box, x, &c->sfrac[3 * i]);
        p->x0[i] = p->x[i];
        p->y0[i] = p->y[i];
        p->z0[i] = p->z[i];
    }
    double shift[GP_IMAGE_CODES][3];
    gp_contacts_image_shifts(box, shift);
    int nb[3];
    cell_grid(c, box, nb);
    c->n_pairs = 0;
    if (build_rows(c, p, shift, nb, threads))
        return -1;
    transfer_histories(c, threads);
    c->box_at_build = *box;
    c->builds++;
    return gp_near_build(&c->near, c, p, box, threads);
}

/* M = h_now h_build^-1 (upper triangular), as a full 3x3 row-major matrix. */
static void deformation(const gp_box *now, const gp_box *then, double m[3][3])
{
    const double *h = now->h, *g = then->h_inv;
    double hn[3][3] = {{h[0], h[5], h[4]}, {0, h[1], h[3]}, {0, 0, h[2]}};
    double gi[3][3] = {{g[0], g[5], g[4]}, {0, g[1], g[3]}, {0, 0, g[2]}};
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) {
            m[r][k] = 0.0;
            for (int q = 0; q < 3; q++)
                m[r][k] += hn[r][q] * gi[q][k];
        }
}

/* The largest squared non-affine displacement of particles i0 .. i1 - 1
 * since positions x0, y0, z0 under the map a: restrict parameters and the
 * map's coefficients in locals, so that it vectorises. */
static double max_displacement(const double *restrict x, const double *restrict y, const double *restrict z,
                               const double *restrict x0, const double *restrict y0, const double *restrict z0,
                               const double *a_map, int i0, int i1)
{
    double a[12];
    memcpy(a, a_map, sizeof a);
    double umax2 = 0.0;
#pragma omp simd reduction(max : umax2)
    for (int i = i0; i < i1; i++) {
        const double u2 = gp_skin_u2(a, x[i], y[i], z[i], x0[i], y0[i], z0[i]);
        umax2 = u2 > umax2 ? u2 : umax2;
    }
    return umax2;
}

void gp_skin_test_set(gp_skin_test *t, const gp_box *b0, const gp_box *box, double cut, double contact_cut)
{
    double m[3][3], dev = 0.0;
    deformation(box, b0, m);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) {
            double d = m[r][k] - (r == k);
            dev += d * d;
        }
    /* A pair at distance >= cut at the build is now at least
     * (1 - |M - I|) cut - 2 u_max apart, u the non-affine displacement. */
    double reach = (1.0 - sqrt(dev)) * cut - contact_cut;
    const double a[12] = {b0->lo[0], b0->lo[1], b0->lo[2], m[0][0], m[0][1], m[0][2],
                          m[1][1],   m[1][2],   m[2][2],   box->lo[0], box->lo[1], box->lo[2]};
    memcpy(t->a, a, sizeof a);
    t->always = !(reach > 0.0);
    t->limit = 0.25 * reach * reach;
}

int gp_contacts_displaced(const gp_box *b0, const double *x0, const double *y0, const double *z0,
                          const gp_particles *p, const gp_box *box, double cut, double contact_cut, int threads)
{
    gp_skin_test t;
    gp_skin_test_set(&t, b0, box, cut, contact_cut);
    if (t.always)
        return 1;
    double umax2 = 0.0;
    const int n = p->n, chunk = 1024, chunks = (n + chunk - 1) / chunk;
    /* A maximum does not depend on the order: any split over threads gives it.
     * On one thread, no OpenMP region at all (entering one costs more than
     * a small system's pass). */
    if (threads > 1 && n >= GP_PARALLEL_MIN) {
#pragma omp parallel for num_threads(threads) reduction(max : umax2) schedule(static)
        for (int k = 0; k < chunks; k++) {
            double u2 = max_displacement(p->x, p->y, p->z, x0, y0, z0, t.a, k * chunk,
                                         (k + 1) * chunk < n ? (k + 1) * chunk : n);
            umax2 = u2 > umax2 ? u2 : umax2;
        }
    } else {
        umax2 = max_displacement(p->x, p->y, p->z, x0, y0, z0, t.a, 0, n);
    }
    return umax2 >= t.limit;
}

int gp_contacts_need_rebuild(const gp_contacts *c, const gp_particles *p, const gp_box *box, int threads)
{
    if (c->builds == 0)
        return 1;
    return gp_contacts_displaced(&c->box_at_build, p->x0, p->y0, p->z0, p, box, c->list_cut, c->contact_cut,
                                 threads);
}
