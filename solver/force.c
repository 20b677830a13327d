/* force.c: the contact force kernel (see force.h).  The arithmetic follows
 * LAMMPS pair gran/hooke/history operation by operation, so that the two
 * codes agree to roundoff; PHYSICS.md section 4 lists the traps. */
#include "force.h"

#include <math.h>
#include <string.h>

/* The pair loop, always inlined into callers with constant flags so each
 * variant is compiled without the branches it does not need.  Arrays are
 * taken into restrict locals so loads of x[j] can move ahead of the force
 * stores of earlier pairs. */
static inline __attribute__((always_inline)) void
pair_loop(const gp_contact_law *law, gp_particles *p, gp_contacts *c, double shift[GP_IMAGE_CODES][3],
          const int shear_update, const int record, double meff_all, double virial[6])
{
    const double *restrict px = p->x, *restrict py = p->y, *restrict pz = p->z;
    const double *restrict vx = p->vx, *restrict vy = p->vy, *restrict vz = p->vz;
    const double *restrict wx = p->wx, *restrict wy = p->wy, *restrict wz = p->wz;
    const double *restrict radius = p->radius, *restrict mass = p->mass;
    double *restrict fxa = p->fx, *restrict fya = p->fy, *restrict fza = p->fz;
    double *restrict txa = p->tx, *restrict tya = p->ty, *restrict tza = p->tz;
    const int *restrict pi = c->i, *restrict pj = c->j;
    const unsigned char *restrict image = c->image;
    unsigned char *restrict touch = c->touch;
    double *restrict shx = c->sx, *restrict shy = c->sy, *restrict shz = c->sz;
    double *restrict rec_fn = c->fn, *restrict rec_ft = c->ft;
    const double kn = law->kn, kt = law->kt, gamman = law->gamma_n, gammat = law->gamma_t;
    const double xmu = law->mu, dt = law->dt;
    double v0 = 0.0, v1 = 0.0, v2 = 0.0, v3 = 0.0, v4 = 0.0, v5 = 0.0;
    const int n_pairs = c->n_pairs;

    for (int q = 0; q < n_pairs; q++) {
        const int i = pi[q], j = pj[q];
        const double *s = shift[image[q]];
        const double delx = px[i] - (px[j] + s[0]);
        const double dely = py[i] - (py[j] + s[1]);
        const double delz = pz[i] - (pz[j] + s[2]);
        const double rsq = delx * delx + dely * dely + delz * delz;
        const double radi = radius[i], radj = radius[j];
        const double radsum = radi + radj;

        if (rsq >= radsum * radsum) {
            /* Not touching at this evaluation: the history ends (it is already
             * zero unless the pair touched at the last evaluation). */
            if (touch[q]) {
                touch[q] = 0;
                shx[q] = shy[q] = shz[q] = 0.0;
            }
            if (record)
                rec_fn[q] = rec_ft[q] = 0.0;
            continue;
        }

        const double r = sqrt(rsq);
        const double rinv = 1.0 / r;
        const double rsqinv = 1.0 / rsq;

        const double vr1 = vx[i] - vx[j];
        const double vr2 = vy[i] - vy[j];
        const double vr3 = vz[i] - vz[j];
        const double vnnr = vr1 * delx + vr2 * dely + vr3 * delz;
        const double vt1 = vr1 - delx * vnnr * rsqinv;
        const double vt2 = vr2 - dely * vnnr * rsqinv;
        const double vt3 = vr3 - delz * vnnr * rsqinv;

        /* Rotation enters with the radii, not r/2. */
        const double wr1 = (radi * wx[i] + radj * wx[j]) * rinv;
        const double wr2 = (radi * wy[i] + radj * wy[j]) * rinv;
        const double wr3 = (radi * wz[i] + radj * wz[j]) * rinv;

        double meff = meff_all;
        if (meff_all == 0.0) {
            const double mi = mass[i], mj = mass[j];
            meff = mi * mj / (mi + mj);
        }

        const double damp = meff * gamman * vnnr * rsqinv;
        const double ccel = kn * (radsum - r) * rinv - damp;

        const double vtr1 = vt1 - (delz * wr2 - dely * wr3);
        const double vtr2 = vt2 - (delx * wr3 - delz * wr1);
        const double vtr3 = vt3 - (dely * wr1 - delx * wr2);

        touch[q] = 1;
        double sh1 = shx[q], sh2 = shy[q], sh3 = shz[q];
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

        /* Coulomb limit on |F_n| including the damping part. */
        const double fs_sq = fs1 * fs1 + fs2 * fs2 + fs3 * fs3;
        const double fn = xmu * fabs(ccel * r);
        /* Cheap prefilter; the exact LAMMPS test |F_t| > F_lim follows. */
        double fs = 0.0;
        if (fs_sq > fn * fn * (1.0 - 1e-9) && (fs = sqrt(fs_sq)) > fn) {
            if (shrmag2 != 0.0) {
                const double ratio = fn / fs;
                sh1 = ratio * (sh1 + mgt * vtr1 / kt) - mgt * vtr1 / kt;
                sh2 = ratio * (sh2 + mgt * vtr2 / kt) - mgt * vtr2 / kt;
                sh3 = ratio * (sh3 + mgt * vtr3 / kt) - mgt * vtr3 / kt;
                fs1 *= ratio;
                fs2 *= ratio;
                fs3 *= ratio;
            } else {
                fs1 = fs2 = fs3 = 0.0;
            }
        }
        shx[q] = sh1;
        shy[q] = sh2;
        shz[q] = sh3;

        const double fx = delx * ccel + fs1;
        const double fy = dely * ccel + fs2;
        const double fz = delz * ccel + fs3;
        fxa[i] += fx;
        fya[i] += fy;
        fza[i] += fz;
        fxa[j] -= fx;
        fya[j] -= fy;
        fza[j] -= fz;

        /* Both torques have the same sign: tau = -R (n x F_t). */
        const double tor1 = rinv * (dely * fs3 - delz * fs2);
        const double tor2 = rinv * (delz * fs1 - delx * fs3);
        const double tor3 = rinv * (delx * fs2 - dely * fs1);
        txa[i] -= radi * tor1;
        tya[i] -= radi * tor2;
        tza[i] -= radi * tor3;
        txa[j] -= radj * tor1;
        tya[j] -= radj * tor2;
        tza[j] -= radj * tor3;

        /* Upper triangle of the asymmetric pair virial. */
        v0 += delx * fx;
        v1 += dely * fy;
        v2 += delz * fz;
        v3 += delx * fy;
        v4 += delx * fz;
        v5 += dely * fz;

        if (record) {
            rec_fn[q] = fabs(ccel * r);
            rec_ft[q] = sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3);
        }
        (void)fs;
    }
    virial[0] = v0;
    virial[1] = v1;
    virial[2] = v2;
    virial[3] = v3;
    virial[4] = v4;
    virial[5] = v5;
}

/* m_eff of every pair when all masses are equal (computed with the pair
 * formula, so bit for bit the same), else 0. */
static double uniform_meff(const gp_particles *p)
{
    for (int i = 1; i < p->n; i++)
        if (p->mass[i] != p->mass[0])
            return 0.0;
    return p->n ? p->mass[0] * p->mass[0] / (p->mass[0] + p->mass[0]) : 0.0;
}

void gp_force_compute(const gp_contact_law *law, gp_particles *p, gp_contacts *c, const gp_box *box,
                      gp_force_mode mode, int record, double virial[6])
{
    size_t bytes = (size_t)p->n * sizeof(double);
    memset(p->fx, 0, bytes);
    memset(p->fy, 0, bytes);
    memset(p->fz, 0, bytes);
    memset(p->tx, 0, bytes);
    memset(p->ty, 0, bytes);
    memset(p->tz, 0, bytes);
    double shift[GP_IMAGE_CODES][3];
    gp_contacts_image_shifts(box, shift);
    const double meff = uniform_meff(p);
    /* Specialisations of one kernel: the common case is a stepping,
     * non-recording evaluation. */
    if (mode == GP_FORCE_STEP && !record)
        pair_loop(law, p, c, shift, 1, 0, meff, virial);
    else if (mode == GP_FORCE_STEP)
        pair_loop(law, p, c, shift, 1, 1, meff, virial);
    else
        pair_loop(law, p, c, shift, 0, 1, meff, virial);
}
