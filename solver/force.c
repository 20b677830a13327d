/* force.c: the contact forces (see force.h).
 *
 * The contact law of every near-list entry is pair_kernel.c's; what this
 * file decides is the order in which the entries' forces are added to their
 * particles, which is what keeps the numbers the same bit for bit on any
 * thread count and instruction set: each particle's force and torque are
 * sums from +0 over its entries in ascending pair order q (its entries as
 * j, then as i), as a serial loop over the pairs scattering F to i and -F
 * to j adds them; and the virial is summed per block of the neighbour list
 * in pair order, then over the blocks in order.  Pairs that do not touch add
 * exact zeros to sums that start at +0, which never changes them, so the
 * near list's content does not matter either.
 *
 * The virial is a sum over blocks of GP_VIRIAL_ROWS rows (near.h), in block
 * order, of each block's pairs' terms summed from +0 in q order.
 *
 * One thread: that serial loop itself (the kernel scatters each stage of
 * entries in order), and each block's virial summed as the kernel goes.
 * T threads: the particles are T parts (near.h), one per thread, each whole
 * virial blocks.  A part's internal entries touch only its own particles, so
 * its thread scatters them in q order as one thread would; the cross entries
 * (j in a later part) are computed first, into records and their virial
 * terms into nl->w, and each particle takes them at their place in its
 * order: as j before everything else (their i is in an earlier part, so
 * their q is smaller), as i after its own row's internal entries (their j is
 * larger), which nothing comes after.  Each block's virial chain is its
 * internal entries' terms as the kernel goes, with its cross entries' terms
 * taken from nl->w at their place in q. */
#include "force.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "pair_kernel.h"

gp_pair_kernel gp_pair_kernel_for(gp_isa isa)
{
    switch (isa) {
    case GP_ISA_AVX512: return gp_pair_kernel_avx512;
    case GP_ISA_AVX2: return gp_pair_kernel_avx2;
    default: return gp_pair_kernel_scalar;
    }
}

/* The evaluation adds each particle's force and torque in its line of
 * nl->sums (near.h), from +0, and copies them out to the particles' arrays
 * when they are complete. */
static void zero_sums(gp_near *nl, int k0, int k1)
{
    memset(nl->sums + GP_NEAR_SUMS * (size_t)k0, 0, (size_t)(k1 - k0) * GP_NEAR_SUMS * sizeof(double));
}

static void copy_out_sums(const gp_near *nl, gp_particles *p, int k0, int k1)
{
    const double *restrict sums = nl->sums;
    double *restrict fx = p->fx, *restrict fy = p->fy, *restrict fz = p->fz;
    double *restrict tx = p->tx, *restrict ty = p->ty, *restrict tz = p->tz;
    for (int k = k0; k < k1; k++) {
        const double *s = sums + GP_NEAR_SUMS * (size_t)k;
        fx[k] = s[0], fy[k] = s[1], fz[k] = s[2], tx[k] = s[3], ty[k] = s[4], tz[k] = s[5];
    }
}

/* Part t's particles' forces: the cross entries where they are j, their
 * internal entries (scattered by the kernel, block by block, each block's
 * virial summed as it goes), then the cross entries where they are i; see
 * the top of the file. */
static void part_forces(gp_near *nl, gp_particles *p, const gp_pair_args *scatter, gp_pair_kernel kernel,
                        int t)
{
    const int k0 = nl->part_start[t], k1 = nl->part_start[t + 1];
    const double *restrict f = nl->f;
    double *restrict sums = nl->sums;
    zero_sums(nl, k0, k1);
    for (int k = k0; k < k1; k++) {
        const double rk = p->radius[k];
        double *s = sums + GP_NEAR_SUMS * (size_t)k;
        for (int m = nl->ccol_start[k]; m < nl->ccol_start[k + 1]; m++) {
            const double *fe = f + GP_NEAR_RECORD * nl->ccol[m];
            s[0] -= fe[0];
            s[1] -= fe[1];
            s[2] -= fe[2];
            s[3] -= rk * fe[3];
            s[4] -= rk * fe[4];
            s[5] -= rk * fe[5];
        }
    }
    const int b0 = k0 / GP_VIRIAL_ROWS, b1 = (k1 + GP_VIRIAL_ROWS - 1) / GP_VIRIAL_ROWS;
    kernel(scatter, nl->block[b0], nl->block[b1], b0, b1, (double(*)[6])nl->partial);
    for (int x = nl->cross_begin[t]; x < nl->cross_end[t]; x++) {
        const int i = nl->i[x];
        const double *fe = f + GP_NEAR_RECORD * x, ri = p->radius[i];
        double *s = sums + GP_NEAR_SUMS * (size_t)i;
        s[0] += fe[0];
        s[1] += fe[1];
        s[2] += fe[2];
        s[3] -= ri * fe[3];
        s[4] -= ri * fe[4];
        s[5] -= ri * fe[5];
    }
    copy_out_sums(nl, p, k0, k1);
}

/* Cross entries per share of their pass: one stage of the kernel, so that
 * the few of a small system are shared out too. */
enum { CROSS_CHUNK = 128 };

/* Evaluations between two looks at the parts' balance, and the imbalance
 * (slowest part's time over the mean) that lays the parts out anew. */
enum { BALANCE_EVALS = 100 };
#define BALANCE_TOLERANCE 1.08

static double seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The evaluation on the team of a parallel region, one part per thread:
 * each thread packs its part's particles unless the step's drift pass did
 * (the same ranges: integrate.c), the cross
 * entries are shared out in equal runs of shares, the same runs at every
 * evaluation (each share is independent; a thread's records then stay in
 * its cache, which sharing them out as the threads came did not: 2-4 %),
 * and each thread's part is timed for the next layout's balance (near.h). */
static void parallel_passes(gp_near *nl, gp_particles *p, const gp_pair_args *records,
                            const gp_pair_args *scatter, gp_pair_kernel kernel, const gp_force_then *then)
{
    const int parts = nl->parts;
    if (!nl->state_fresh) {
#pragma omp for schedule(static, 1)
        for (int t = 0; t < parts; t++)
            for (int k = nl->part_start[t]; k < nl->part_start[t + 1]; k++)
                gp_near_pack(p, nl->state, k);
    }
    const int c0 = nl->cross_begin[0], c1 = nl->cross_end[parts - 1];
    const int n_cross_chunks = (c1 - c0 + CROSS_CHUNK - 1) / CROSS_CHUNK;
#pragma omp for schedule(static)
    for (int b = 0; b < n_cross_chunks; b++)
        kernel(records, c0 + b * CROSS_CHUNK, c0 + (b + 1) * CROSS_CHUNK < c1 ? c0 + (b + 1) * CROSS_CHUNK : c1,
               0, 0, NULL);
#pragma omp for schedule(static, 1)
    for (int t = 0; t < parts; t++) {
        const double start = seconds();
        part_forces(nl, p, scatter, kernel, t);
        nl->part_busy[t] += seconds() - start;
        if (then)
            then->run(then->ctx, nl->part_start[t], nl->part_start[t + 1]);
    }
}

/* Whether the parts took so unequal times since the layout that the next
 * evaluation should lay them out anew (a near-list build, which changes no
 * number). */
static int unbalanced(gp_near *nl)
{
    if (++nl->evals < BALANCE_EVALS)
        return 0;
    double slowest = 0.0, mean = 0.0;
    for (int t = 0; t < nl->parts; t++) {
        slowest = fmax(slowest, nl->part_busy[t]);
        mean += nl->part_busy[t] / nl->parts;
    }
    if (slowest > BALANCE_TOLERANCE * mean)
        return 1;
    nl->evals = BALANCE_EVALS / 2; /* balanced: look again in a while */
    return 0;
}

int gp_force_compute(const gp_contact_law *law, gp_particles *p, gp_contacts *c, const gp_box *box,
                     gp_force_mode mode, int record, int threads, int layout, double virial[6],
                     const gp_force_then *then)
{
    gp_near *nl = &c->near;
    if (layout < threads)
        layout = threads;
    const int parallel = layout > 1 && p->n + c->n_pairs >= GP_PARALLEL_MIN;
    const int parts = parallel ? (layout < GP_NEAR_MAX_PARTS ? layout : GP_NEAR_MAX_PARTS) : 1;
    const int team = threads > 1 ? threads : 1; /* a team of one walks every part */
    if (nl->parts != parts) {
        /* Another layout of the same entries: built anew, after the newest
         * histories, which are the entries', go back into the neighbour list
         * (gp_contacts_sync does nothing for an invalid list). */
        gp_contacts_sync(c);
        nl->parts = parts;
        nl->valid = 0;
    }
    const int stale = gp_near_stale(nl, p, box, c->contact_cut, threads);
    nl->stale_known = 0; /* the drift pass's answer is for this evaluation only */
    if (stale && gp_near_build(nl, c, p, box, threads))
        return -1;
    double shift[GP_IMAGE_CODES][3];
    gp_contacts_image_shifts(box, shift);
    /* A setup evaluation (no shear increment) always records, as LAMMPS's
     * setup leaves every pair's force known. */
    const int rec = record || mode == GP_FORCE_SETUP;
    const gp_pair_args records = {law, nl, (const double(*)[3])shift, nl->meff, mode == GP_FORCE_STEP, rec,
                                  NULL};
    gp_pair_args scatter = records;
    scatter.scatter = p;
    const gp_pair_kernel kernel = gp_pair_kernel_for(gp_isa_active());
    if (rec) {
        /* Pairs outside the near list do not touch. */
        memset(c->fn, 0, (size_t)c->n_pairs * sizeof(double));
        memset(c->ft, 0, (size_t)c->n_pairs * sizeof(double));
    }
    nl->recorded = rec;
    double(*partial)[6] = (double(*)[6])nl->partial;
    if (parallel) {
#pragma omp parallel num_threads(team)
        parallel_passes(nl, p, &records, &scatter, kernel, then);
        nl->relayout = unbalanced(nl);
    } else {
        /* No OpenMP region: its cost, at small sizes. */
        for (int k = 0; k < p->n && !nl->state_fresh; k++)
            gp_near_pack(p, nl->state, k);
        zero_sums(nl, 0, p->n);
        kernel(&scatter, 0, nl->n, 0, nl->n_blocks, partial);
        copy_out_sums(nl, p, 0, p->n);
        if (then)
            then->run(then->ctx, 0, p->n);
    }
    nl->state_fresh = 0;
    /* The histories go back into the list only when something reads them
     * (gp_contacts_sync); a recording evaluation's readers come at once. */
    nl->dirty = 1;
    if (rec)
        gp_contacts_sync(c);
    double v[6] = {0, 0, 0, 0, 0, 0};
    for (int b = 0; b < nl->n_blocks; b++)
        for (int a = 0; a < 6; a++)
            v[a] += partial[b][a];
    memcpy(virial, v, sizeof v);
    return 0;
}
