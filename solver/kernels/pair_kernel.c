/* pair_kernel.c: the gran/hooke/history contact law per near-list entry
 * (see pair_kernel.h and docs/physics.md section 1).  The arithmetic
 * follows LAMMPS pair gran/hooke/history operation by operation, so that the
 * two codes agree to roundoff; written without branches (every quantity is
 * computed and the law's cases are selected), so that the compiler can
 * vectorise the loop.  The same source is compiled for each path; with
 * contraction off (Makefile: -ffp-contract=off) and without reassociation,
 * each lane does exactly the scalar operations, so every path gives the
 * same bits.  (-fno-trapping-math only lets the compiler compute both sides
 * of a select; it changes no value.) */
#include "pair_kernel.h"

#include <math.h>
#include <string.h>

#ifdef __AVX512F__
#include <immintrin.h>
#endif

/* Entries per staging round (see stage_avx512), and the staged rows: the
 * state of i at its offsets, that of j at GP_NEAR_STATE + its offsets. */
enum { STAGE = 128, STAGE_ROWS = 2 * GP_NEAR_STATE };

/* An entry's force and torque factor go into rows of the stage, from which
 * they are written into the records or scattered (see GP_PAIR_KERNEL). */
#define FOUT(k, v) (so[k][t - t0] = (v))

/* A particle field of i and of j: staged (contiguous) or gathered. */
#define PI(field) (staged ? sg[(field)][t - t0] : st[GP_NEAR_STATE * i + (field)])
#define PJ(field) (staged ? sg[GP_NEAR_STATE + (field)][t - t0] : st[GP_NEAR_STATE * j + (field)])

static inline __attribute__((always_inline)) void
entries(const gp_pair_args *a, int t0, int t1, const int shear_update, const int record, const int uniform,
        const int kt_pow2, const int staged, const double (*restrict sg)[STAGE], double (*restrict so)[STAGE],
        double (*restrict sw)[STAGE])
{
    gp_near *nl = a->nl;
    const double *restrict st = nl->state;
    (void)sg, (void)st;
    const int *restrict ei = nl->i, *restrict ej = nl->j, *restrict eimage = nl->image;
    const double *restrict shift = &a->shift[0][0];
    double *restrict shx = nl->sx, *restrict shy = nl->sy, *restrict shz = nl->sz;
    int *restrict touch = nl->touch;
    double *restrict rec_fn = nl->fn, *restrict rec_ft = nl->ft;
    const double kn = a->law->kn, kt = a->law->kt, gamman = a->law->gamma_n, gammat = a->law->gamma_t;
    const double xmu = a->law->mu, dt = a->law->dt, meff_all = a->meff, inv_kt = 1.0 / kt;
    (void)inv_kt;

    /* Entries write only their own slots: no dependence between them. */
#pragma omp simd
    for (int t = t0; t < t1; t++) {
        const int i = staged ? 0 : ei[t], j = staged ? 0 : ej[t], code = eimage[t];
        (void)i, (void)j;
        const double delx = PI(GP_ST_X) - (PJ(GP_ST_X) + shift[3 * code]);
        const double dely = PI(GP_ST_Y) - (PJ(GP_ST_Y) + shift[3 * code + 1]);
        const double delz = PI(GP_ST_Z) - (PJ(GP_ST_Z) + shift[3 * code + 2]);
        const double rsq = delx * delx + dely * dely + delz * delz;
        const double radi = PI(GP_ST_R), radj = PJ(GP_ST_R);
        const double radsum = radi + radj;
        /* Not touching: the history ends, and the entry contributes zeros. */
        const int touching = rsq < radsum * radsum;

        const double r = sqrt(rsq);
        const double rinv = 1.0 / r;
        const double rsqinv = 1.0 / rsq;

        const double vr1 = PI(GP_ST_VX) - PJ(GP_ST_VX);
        const double vr2 = PI(GP_ST_VY) - PJ(GP_ST_VY);
        const double vr3 = PI(GP_ST_VZ) - PJ(GP_ST_VZ);
        const double vnnr = vr1 * delx + vr2 * dely + vr3 * delz;
        const double vt1 = vr1 - delx * vnnr * rsqinv;
        const double vt2 = vr2 - dely * vnnr * rsqinv;
        const double vt3 = vr3 - delz * vnnr * rsqinv;

        /* Rotation enters with the radii, not r/2. */
        const double wr1 = (radi * PI(GP_ST_WX) + radj * PJ(GP_ST_WX)) * rinv;
        const double wr2 = (radi * PI(GP_ST_WY) + radj * PJ(GP_ST_WY)) * rinv;
        const double wr3 = (radi * PI(GP_ST_WZ) + radj * PJ(GP_ST_WZ)) * rinv;

        double meff = meff_all;
        if (!uniform) {
            const double mi = PI(GP_ST_M), mj = PJ(GP_ST_M);
            meff = mi * mj / (mi + mj);
        }

        const double damp = meff * gamman * vnnr * rsqinv;
        const double ccel = kn * (radsum - r) * rinv - damp;

        const double vtr1 = vt1 - (delz * wr2 - dely * wr3);
        const double vtr2 = vt2 - (delx * wr3 - delz * wr1);
        const double vtr3 = vt3 - (dely * wr1 - delx * wr2);

        double sh1 = shx[t], sh2 = shy[t], sh3 = shz[t];
        if (shear_update) {
            sh1 += vtr1 * dt;
            sh2 += vtr2 * dt;
            sh3 += vtr3 * dt;
        }
        /* LAMMPS tests sqrt(|s|^2) != 0; |s|^2 != 0 decides identically. */
        const double shrmag2 = sh1 * sh1 + sh2 * sh2 + sh3 * sh3;

        /* Projection onto the tangent plane, not a rotation: |s| shrinks. */
        const double rsht = (sh1 * delx + sh2 * dely + sh3 * delz) * rsqinv;
        if (shear_update) {
            sh1 -= rsht * delx;
            sh2 -= rsht * dely;
            sh3 -= rsht * delz;
        }

        const double mgt = meff * gammat;
        double fs1 = -(kt * sh1 + mgt * vtr1);
        double fs2 = -(kt * sh2 + mgt * vtr2);
        double fs3 = -(kt * sh3 + mgt * vtr3);

        /* Coulomb limit on |F_n| including the damping part: where it is
         * exceeded, the spring is cut back so that |F_t| = mu |F_n|. */
        const double fs = sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3);
        const double fn = xmu * fabs(ccel * r);
        const int slide = fs > fn, rescale = slide & (shrmag2 != 0.0);
        const double ratio = fn / fs;
        /* x / kt; when kt is a power of two, x * (1 / kt) is the same number
         * and far cheaper. */
        const double c1 = kt_pow2 ? mgt * vtr1 * inv_kt : mgt * vtr1 / kt;
        const double c2 = kt_pow2 ? mgt * vtr2 * inv_kt : mgt * vtr2 / kt;
        const double c3 = kt_pow2 ? mgt * vtr3 * inv_kt : mgt * vtr3 / kt;
        const double cut1 = ratio * (sh1 + c1) - c1;
        const double cut2 = ratio * (sh2 + c2) - c2;
        const double cut3 = ratio * (sh3 + c3) - c3;
        sh1 = rescale ? cut1 : sh1;
        sh2 = rescale ? cut2 : sh2;
        sh3 = rescale ? cut3 : sh3;
        const double z1 = slide ? 0.0 : fs1, z2 = slide ? 0.0 : fs2, z3 = slide ? 0.0 : fs3;
        fs1 = rescale ? fs1 * ratio : z1;
        fs2 = rescale ? fs2 * ratio : z2;
        fs3 = rescale ? fs3 * ratio : z3;

        const double fx = delx * ccel + fs1;
        const double fy = dely * ccel + fs2;
        const double fz = delz * ccel + fs3;
        /* Both torques have the same sign: tau = -R (n x F_t). */
        const double tor1 = rinv * (dely * fs3 - delz * fs2);
        const double tor2 = rinv * (delz * fs1 - delx * fs3);
        const double tor3 = rinv * (delx * fs2 - dely * fs1);

        touch[t] = touching;
        shx[t] = touching ? sh1 : 0.0;
        shy[t] = touching ? sh2 : 0.0;
        shz[t] = touching ? sh3 : 0.0;
        FOUT(0, touching ? fx : 0.0);
        FOUT(1, touching ? fy : 0.0);
        FOUT(2, touching ? fz : 0.0);
        FOUT(3, touching ? tor1 : 0.0);
        FOUT(4, touching ? tor2 : 0.0);
        FOUT(5, touching ? tor3 : 0.0);
        /* Upper triangle of the asymmetric pair virial, summed per stage. */
        sw[0][t - t0] = touching ? delx * fx : 0.0;
        sw[1][t - t0] = touching ? dely * fy : 0.0;
        sw[2][t - t0] = touching ? delz * fz : 0.0;
        sw[3][t - t0] = touching ? delx * fy : 0.0;
        sw[4][t - t0] = touching ? delx * fz : 0.0;
        sw[5][t - t0] = touching ? dely * fz : 0.0;
        if (record) {
            rec_fn[t] = touching ? fabs(ccel * r) : 0.0;
            rec_ft[t] = touching ? sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3) : 0.0;
        }
    }
}

#ifdef __AVX512F__
/* Transposes the 8 x 8 block whose rows are r[0..7]: r[k] becomes column k. */
static inline void transpose8(__m512d r[8])
{
    const __m512i lo128 = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
    const __m512i hi128 = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
    const __m512i lo256 = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0);
    const __m512i hi256 = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
    __m512d t[8], u[8];
    for (int k = 0; k < 4; k++) {
        t[2 * k] = _mm512_unpacklo_pd(r[2 * k], r[2 * k + 1]);
        t[2 * k + 1] = _mm512_unpackhi_pd(r[2 * k], r[2 * k + 1]);
    }
    for (int k = 0; k < 2; k++) {
        u[4 * k + 0] = _mm512_permutex2var_pd(t[4 * k + 0], lo128, t[4 * k + 2]);
        u[4 * k + 1] = _mm512_permutex2var_pd(t[4 * k + 0], hi128, t[4 * k + 2]);
        u[4 * k + 2] = _mm512_permutex2var_pd(t[4 * k + 1], lo128, t[4 * k + 3]);
        u[4 * k + 3] = _mm512_permutex2var_pd(t[4 * k + 1], hi128, t[4 * k + 3]);
    }
    r[0] = _mm512_permutex2var_pd(u[0], lo256, u[4]);
    r[4] = _mm512_permutex2var_pd(u[0], hi256, u[4]);
    r[1] = _mm512_permutex2var_pd(u[2], lo256, u[6]);
    r[5] = _mm512_permutex2var_pd(u[2], hi256, u[6]);
    r[2] = _mm512_permutex2var_pd(u[1], lo256, u[5]);
    r[6] = _mm512_permutex2var_pd(u[1], hi256, u[5]);
    r[3] = _mm512_permutex2var_pd(u[3], lo256, u[7]);
    r[7] = _mm512_permutex2var_pd(u[3], hi256, u[7]);
}

/* Copies the state of the i and j of entries t0 .. t0 + n - 1 into rows of
 * sg: whole cache lines loaded and transposed, which costs far fewer
 * operations than a gather per field.  Only data moves, so the kernel sees
 * the very same numbers. */
static void stage_avx512(const gp_near *nl, int t0, int n, double (*restrict sg)[STAGE])
{
    const double *st = nl->state;
    int u = 0;
    for (; u + 8 <= n; u += 8)
        for (int side = 0; side < 2; side++) {
            const int *idx = (side ? nl->j : nl->i) + t0 + u;
            __m512d a[8], b[8];
            for (int l = 0; l < 8; l++) {
                a[l] = _mm512_load_pd(st + GP_NEAR_STATE * idx[l]);
                b[l] = _mm512_load_pd(st + GP_NEAR_STATE * idx[l] + 8);
            }
            transpose8(a);
            transpose8(b);
            double(*row)[STAGE] = sg + side * GP_NEAR_STATE;
            for (int f = GP_ST_X; f <= GP_ST_M; f++)
                _mm512_store_pd(&row[f][u], a[f]);
            for (int f = GP_ST_VX; f <= GP_ST_WZ; f++)
                _mm512_store_pd(&row[f][u], b[f - GP_ST_VX]);
        }
    for (; u < n; u++)
        for (int f = 0; f < GP_NEAR_STATE; f++) {
            sg[f][u] = st[GP_NEAR_STATE * nl->i[t0 + u] + f];
            sg[GP_NEAR_STATE + f][u] = st[GP_NEAR_STATE * nl->j[t0 + u] + f];
        }
}

/* Stage entries u .. u + 7's six force rows as one vector each: r[l] is
 * entry u + l's F (x, y, z), n x F_t (x, y, z), 0, 0. */
static inline void entry_vectors(const double (*restrict so)[STAGE], int u, __m512d r[8])
{
    for (int k = 0; k < 6; k++)
        r[k] = _mm512_load_pd(&so[k][u]);
    r[6] = r[7] = _mm512_setzero_pd();
    transpose8(r);
}

/* The staged force rows of entries t0 .. t0 + n - 1 into their records. */
static void unstage_avx512(double (*restrict so)[STAGE], double *restrict fr, int t0, int n)
{
    int u = 0;
    for (; u + 8 <= n; u += 8) {
        __m512d r[8];
        entry_vectors((const double(*)[STAGE])so, u, r);
        for (int l = 0; l < 8; l++)
            _mm512_store_pd(fr + GP_NEAR_RECORD * (t0 + u + l), r[l]);
    }
    for (; u < n; u++)
        for (int k = 0; k < 6; k++)
            fr[GP_NEAR_RECORD * (t0 + u) + k] = so[k][u];
}
#endif

#ifndef __AVX512F__
/* The stage's force rows into the records of entries t0 .. t0 + n - 1,
 * without the transposes. */
static void unstage_plain(double (*restrict so)[STAGE], double *restrict fr, int t0, int n)
{
    for (int u = 0; u < n; u++)
        for (int k = 0; k < 6; k++)
            fr[GP_NEAR_RECORD * (t0 + u) + k] = so[k][u];
}
#endif

/* The stage's forces and torques added to its particles' sums (nl->sums),
 * entry by entry in entry order: F to i and -F to j, tau = -R (n x F_t) to
 * both, the operations and order force.c's sums are defined by.  Threads
 * may scatter at once only entries of disjoint particles (force.c's parts).
 * A particle's sums are one cache line, so an entry writes two lines where
 * the particles' six arrays took twelve.  Stage rows u0 .. n - 1, one at a
 * time. */
static void scatter_entries(const gp_near *nl, const double *restrict radius, const double (*restrict so)[STAGE],
                            int t0, int u0, int n)
{
    const int *ei = nl->i + t0, *ej = nl->j + t0;
    double *restrict sums = nl->sums;
    for (int u = u0; u < n; u++) {
        const int i = ei[u], j = ej[u];
        double *si = sums + GP_NEAR_SUMS * (size_t)i, *sj = sums + GP_NEAR_SUMS * (size_t)j;
        const double f0 = so[0][u], f1 = so[1][u], f2 = so[2][u];
        const double c0 = so[3][u], c1 = so[4][u], c2 = so[5][u];
        const double ri = radius[i], rj = radius[j];
        si[0] += f0, si[1] += f1, si[2] += f2;
        si[3] -= ri * c0, si[4] -= ri * c1, si[5] -= ri * c2;
        sj[0] -= f0, sj[1] -= f1, sj[2] -= f2;
        sj[3] -= rj * c0, sj[4] -= rj * c1, sj[5] -= rj * c2;
    }
}

/* All n stage rows.  On the AVX-512 path eight at a time: an entry's six
 * terms as one vector, from the stage's rows by the transposes, added to
 * each particle's line at once: i's line minus (-1, -1, -1, R_i, R_i, R_i)
 * times (F, n x F_t), j's minus (1, 1, 1, R_j, R_j, R_j) times them.
 * a - (-1 f) is a + f exactly, and 1 f is f, so each lane does the very
 * operations of scatter_entries. */
static void scatter(const gp_near *nl, const double *restrict radius, const double (*restrict so)[STAGE], int t0,
                    int n)
{
    int u = 0;
#ifdef __AVX512F__
    const int *ei = nl->i + t0, *ej = nl->j + t0;
    double *restrict sums = nl->sums;
    const __mmask8 torque = 0x38;
    const __m512d minus = _mm512_set_pd(0, 0, 0, 0, 0, -1.0, -1.0, -1.0);
    const __m512d plus = _mm512_set_pd(0, 0, 0, 0, 0, 1.0, 1.0, 1.0);
    for (; u + 8 <= n; u += 8) {
        __m512d r[8];
        entry_vectors(so, u, r);
        for (int l = 0; l < 8; l++) {
            const int i = ei[u + l], j = ej[u + l];
            const __m512d ci = _mm512_mask_blend_pd(torque, minus, _mm512_set1_pd(radius[i]));
            const __m512d cj = _mm512_mask_blend_pd(torque, plus, _mm512_set1_pd(radius[j]));
            double *si = sums + GP_NEAR_SUMS * (size_t)i, *sj = sums + GP_NEAR_SUMS * (size_t)j;
            _mm512_store_pd(si, _mm512_sub_pd(_mm512_load_pd(si), _mm512_mul_pd(ci, r[l])));
            _mm512_store_pd(sj, _mm512_sub_pd(_mm512_load_pd(sj), _mm512_mul_pd(cj, r[l])));
        }
    }
#endif
    scatter_entries(nl, radius, so, t0, u, n);
}

static inline __attribute__((always_inline)) void
variants(const gp_pair_args *a, int t0, int t1, const int staged, const double (*restrict sg)[STAGE],
         double (*restrict so)[STAGE], double (*restrict sw)[STAGE])
{
    const int u = a->meff != 0.0;
    int exponent;
    const int p2 = frexp(a->law->kt, &exponent) == 0.5;
    /* The common case, stepping without recording, in all four variants. */
    if (a->shear_update && !a->record && u && p2)
        entries(a, t0, t1, 1, 0, 1, 1, staged, sg, so, sw);
    else if (a->shear_update && !a->record && u)
        entries(a, t0, t1, 1, 0, 1, 0, staged, sg, so, sw);
    else if (a->shear_update && !a->record && p2)
        entries(a, t0, t1, 1, 0, 0, 1, staged, sg, so, sw);
    else if (a->shear_update && !a->record)
        entries(a, t0, t1, 1, 0, 0, 0, staged, sg, so, sw);
    else if (a->shear_update && u)
        entries(a, t0, t1, 1, 1, 1, 0, staged, sg, so, sw);
    else if (a->shear_update)
        entries(a, t0, t1, 1, 1, 0, 0, staged, sg, so, sw);
    else if (u)
        entries(a, t0, t1, 0, 1, 1, 0, staged, sg, so, sw);
    else
        entries(a, t0, t1, 0, 1, 0, 0, staged, sg, so, sw);
}

/* Stage entries u0 .. u1 - 1's virial terms, added to the sums in entry
 * order: one chain per component, as a serial loop over them would add. */
static void add_virial(const double (*restrict sw)[STAGE], int u0, int u1, double v[6])
{
    double v0 = v[0], v1 = v[1], v2 = v[2], v3 = v[3], v4 = v[4], v5 = v[5];
    for (int u = u0; u < u1; u++) {
        v0 += sw[0][u];
        v1 += sw[1][u];
        v2 += sw[2][u];
        v3 += sw[3][u];
        v4 += sw[4][u];
        v5 += sw[5][u];
    }
    v[0] = v0, v[1] = v1, v[2] = v2, v[3] = v3, v[4] = v4, v[5] = v5;
}

/* Cross entry x's virial terms (in nl->w), added to the sums. */
static void add_cross_virial(const gp_near *nl, int x, double v[6])
{
    for (int k = 0; k < 6; k++)
        v[k] += nl->w[k][x];
}

/* Stage entries u0 .. u1 - 1 (entry s0 + u is stage row u) added in q
 * order, each after the cross entries *x .. x1 - 1 whose q is smaller: a
 * block's entries in one chain.  Most runs have none of them in between. */
static void add_virial_merged(const gp_near *nl, const double (*restrict sw)[STAGE], int s0, int u0, int u1,
                              int *x, int x1, double v[6])
{
    const int *q = nl->q + s0;
    int c = *x;
    if (u0 == u1 || c == x1 || nl->q[c] > q[u1 - 1]) {
        add_virial(sw, u0, u1, v);
        return;
    }
    for (int u = u0; u < u1; u++) {
        for (; c < x1 && nl->q[c] < q[u]; c++)
            add_cross_virial(nl, c, v);
        for (int k = 0; k < 6; k++)
            v[k] += sw[k][u];
    }
    *x = c;
}

/* The virial blocks' sums (see GP_PAIR_KERNEL), for a stage that ends a
 * block or has cross entries (out of line: inlined, it slowed the common
 * case by a few per cent): the chain v of block *b,
 * whose next cross entry is *x, continued over the stage's entries s0 ..
 * s1 - 1; each block whose internal entries end here is completed with the
 * rest of its cross entries and stored. */
static __attribute__((noinline)) void stage_virial(const gp_near *nl, const double (*restrict sw)[STAGE], int s0, int s1, int *b, int *x,
                         double v[6], double (*partial)[6])
{
    for (int t = s0;;) {
        const int end = nl->block[*b + 1] < s1 ? nl->block[*b + 1] : s1;
        add_virial_merged(nl, sw, s0, t - s0, end - s0, x, nl->cblock[*b + 1], v);
        t = end;
        if (t < nl->block[*b + 1])
            return; /* the block goes on in the next stage */
        for (; *x < nl->cblock[*b + 1]; ++*x)
            add_cross_virial(nl, *x, v);
        memcpy(partial[*b], v, 6 * sizeof(double));
        memset(v, 0, 6 * sizeof(double));
        ++*b;
        if (t == s1)
            return;
    }
}

/* The kernel of this object's path: the Makefile compiles this file once per
 * path, with GP_PAIR_KERNEL naming the function and the path's flags.  The
 * entries go in stages of STAGE.  With `partial`, the range is the internal
 * entries of virial blocks b0 .. b1 - 1 (nl->block[b0] .. nl->block[b1]),
 * whose cross entries' terms are already in nl->w: the stages' terms stay
 * in this cache-hot buffer, and each block's, with its cross entries', is
 * summed into partial[b] in q order.  Without, the range is any entries, and
 * their terms go to their slots of nl->w. */
void GP_PAIR_KERNEL(const gp_pair_args *a, int t0, int t1, int b0, int b1, double (*partial)[6])
{
    _Alignas(64) double sw[6][STAGE];
    _Alignas(64) double so[6][STAGE];
#ifdef __AVX512F__
    _Alignas(64) double sg[STAGE_ROWS][STAGE];
#endif
    const gp_near *nl = a->nl;
    double v[6] = {0, 0, 0, 0, 0, 0};
    int b = b0, x = partial && b0 < b1 ? nl->cblock[b0] : 0;
    for (int s0 = t0; s0 < t1; s0 += STAGE) {
        const int s1 = s0 + STAGE < t1 ? s0 + STAGE : t1;
#ifdef __AVX512F__
        stage_avx512(nl, s0, s1 - s0, sg);
        variants(a, s0, s1, 1, (const double(*)[STAGE])sg, so, sw);
#else
        variants(a, s0, s1, 0, NULL, so, sw);
#endif
        if (a->scatter)
            scatter(nl, a->scatter->radius, (const double(*)[STAGE])so, s0, s1 - s0);
        else
#ifdef __AVX512F__
            unstage_avx512(so, nl->f, s0, s1 - s0);
#else
            unstage_plain(so, nl->f, s0, s1 - s0);
#endif
        if (partial && s1 < nl->block[b + 1] && x == nl->cblock[b + 1])
            add_virial((const double(*)[STAGE])sw, 0, s1 - s0, v); /* inside a block, no cross entries */
        else if (partial)
            stage_virial(nl, (const double(*)[STAGE])sw, s0, s1, &b, &x, v, partial);
        else
            for (int k = 0; k < 6; k++)
                memcpy(nl->w[k] + s0, sw[k], (size_t)(s1 - s0) * sizeof(double));
    }
    /* Blocks with no internal entries left: their cross entries alone. */
    for (; partial && b < b1; b++) {
        for (x = nl->cblock[b]; x < nl->cblock[b + 1]; x++)
            add_cross_virial(nl, x, v);
        memcpy(partial[b], v, sizeof v);
        memset(v, 0, sizeof v);
    }
}
