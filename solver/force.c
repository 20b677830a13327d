/* force.c: the contact forces (see force.h), in three passes that each
 * parallelise without changing a bit:
 *   1. the contact law of every near-list entry (pair_kernel.c), each
 *      entry into its own slots;
 *   2. a gather per particle: its entries as j, then as i, in ascending
 *      pair order, which is the order in which a serial loop over the pairs
 *      scattering F to i and -F to j would add them;
 *   3. the virial, summed per block of the neighbour list in pair order and
 *      then over the blocks in order.
 * None of these orders depends on the thread count or on the instruction
 * set, and pairs that do not touch add exact zeros to sums that start at
 * +0 (which never changes them), so neither does the near list's content. */
#include "force.h"

#include <math.h>
#include <string.h>

#include "pair_kernel.h"

/* Particles per chunk of every pass.  Any split gives the same bits; this
 * one gives each thread the same particles in every pass (static schedules
 * over the same chunks), and the kernel the pairs of its particles, so that
 * a thread mostly reads what it wrote itself: sharing cache lines between
 * cores costs more than the work at these sizes. */
enum { CHUNK = 1024 };

gp_pair_kernel gp_pair_kernel_for(gp_isa isa)
{
    switch (isa) {
    case GP_ISA_AVX512: return gp_pair_kernel_avx512;
    case GP_ISA_AVX2: return gp_pair_kernel_avx2;
    default: return gp_pair_kernel_scalar;
    }
}

/* F = sum of +F_e over entries as i, -F_e as j; tau = -R sum of the torque
 * factors; in ascending pair order (cols precede the row: their i < k). */
static void gather(const gp_near *nl, gp_particles *p, int k)
{
    const double *restrict f = nl->f;
    const double rk = p->radius[k];
    double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    for (int m = nl->col_start[k]; m < nl->col_start[k + 1]; m++) {
        const double *fe = f + GP_NEAR_RECORD * nl->col[m];
        fx -= fe[0];
        fy -= fe[1];
        fz -= fe[2];
        tx -= rk * fe[3];
        ty -= rk * fe[4];
        tz -= rk * fe[5];
    }
    for (int e = nl->row[k]; e < nl->row[k + 1]; e++) {
        const double *fe = f + GP_NEAR_RECORD * e;
        fx += fe[0];
        fy += fe[1];
        fz += fe[2];
        tx -= rk * fe[3];
        ty -= rk * fe[4];
        tz -= rk * fe[5];
    }
    p->fx[k] = fx;
    p->fy[k] = fy;
    p->fz[k] = fz;
    p->tx[k] = tx;
    p->ty[k] = ty;
    p->tz[k] = tz;
}

static void pack_state(const gp_particles *p, double *restrict st, int k)
{
    double *s = st + GP_NEAR_STATE * k;
    s[GP_ST_X] = p->x[k];
    s[GP_ST_Y] = p->y[k];
    s[GP_ST_Z] = p->z[k];
    s[GP_ST_R] = p->radius[k];
    s[GP_ST_M] = p->mass[k];
    s[GP_ST_VX] = p->vx[k];
    s[GP_ST_VY] = p->vy[k];
    s[GP_ST_VZ] = p->vz[k];
    s[GP_ST_WX] = p->wx[k];
    s[GP_ST_WY] = p->wy[k];
    s[GP_ST_WZ] = p->wz[k];
}

/* One chain per component, in entry order (so that entries that add exact
 * zeros cannot change it); the six chains run side by side. */
static void virial_block(const gp_near *nl, int b, double out[6])
{
    const double *restrict w0 = nl->w[0], *restrict w1 = nl->w[1], *restrict w2 = nl->w[2];
    const double *restrict w3 = nl->w[3], *restrict w4 = nl->w[4], *restrict w5 = nl->w[5];
    double v0 = 0.0, v1 = 0.0, v2 = 0.0, v3 = 0.0, v4 = 0.0, v5 = 0.0;
    for (int e = nl->block[b]; e < nl->block[b + 1]; e++) {
        v0 += w0[e];
        v1 += w1[e];
        v2 += w2[e];
        v3 += w3[e];
        v4 += w4[e];
        v5 += w5[e];
    }
    out[0] = v0, out[1] = v1, out[2] = v2, out[3] = v3, out[4] = v4, out[5] = v5;
}

/* The passes of one evaluation; called inside a parallel region, whose
 * threads share out the chunks, or on its own (its worksharing loops then
 * run whole on the calling thread). */
static void passes(gp_near *nl, gp_particles *p, const gp_pair_args *args, gp_pair_kernel kernel)
{
    const int n = p->n, n_chunks = (n + CHUNK - 1) / CHUNK;
    double(*partial)[6] = (double(*)[6])nl->partial;
#pragma omp for schedule(static)
    for (int ch = 0; ch < n_chunks; ch++)
        for (int k = ch * CHUNK; k < n && k < (ch + 1) * CHUNK; k++)
            pack_state(p, nl->state, k);
#pragma omp for schedule(static)
    for (int ch = 0; ch < n_chunks; ch++) {
        const int k1 = (ch + 1) * CHUNK < n ? (ch + 1) * CHUNK : n;
        kernel(args, nl->row[ch * CHUNK], nl->row[k1]);
    }
#pragma omp for schedule(static) nowait
    for (int ch = 0; ch < n_chunks; ch++)
        for (int k = ch * CHUNK; k < n && k < (ch + 1) * CHUNK; k++)
            gather(nl, p, k);
#pragma omp for schedule(static)
    for (int b = 0; b < nl->n_blocks; b++)
        virial_block(nl, b, partial[b]);
}

int gp_force_compute(const gp_contact_law *law, gp_particles *p, gp_contacts *c, const gp_box *box,
                     gp_force_mode mode, int record, int threads, double virial[6])
{
    gp_near *nl = &c->near;
    if (gp_near_stale(nl, p, box, c->contact_cut, threads) && gp_near_build(nl, c, p, box))
        return -1;
    double shift[GP_IMAGE_CODES][3];
    gp_contacts_image_shifts(box, shift);
    /* A setup evaluation (no shear increment) always records, as LAMMPS's
     * setup leaves every pair's force known. */
    const int rec = record || mode == GP_FORCE_SETUP;
    const gp_pair_args args = {law, nl, (const double(*)[3])shift, nl->meff, mode == GP_FORCE_STEP,
                               rec};
    const gp_pair_kernel kernel = gp_pair_kernel_for(gp_isa_active());
    if (rec) {
        /* Pairs outside the near list do not touch. */
        memset(c->fn, 0, (size_t)c->n_pairs * sizeof(double));
        memset(c->ft, 0, (size_t)c->n_pairs * sizeof(double));
    }
    nl->recorded = rec;
    if (threads > 1 && p->n + nl->n >= GP_PARALLEL_MIN) {
#pragma omp parallel num_threads(threads)
        passes(nl, p, &args, kernel);
    } else {
        passes(nl, p, &args, kernel); /* no OpenMP region: its cost, at small sizes */
    }
    /* The histories go back into the list only when something reads them
     * (gp_contacts_sync); a recording evaluation's readers come at once. */
    nl->dirty = 1;
    if (rec)
        gp_contacts_sync(c);
    double(*partial)[6] = (double(*)[6])nl->partial;
    double v[6] = {0, 0, 0, 0, 0, 0};
    for (int b = 0; b < nl->n_blocks; b++)
        for (int a = 0; a < 6; a++)
            v[a] += partial[b][a];
    memcpy(virial, v, sizeof v);
    return 0;
}
