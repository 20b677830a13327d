/* force.c: the contact force kernel (see force.h).  The arithmetic follows
 * LAMMPS pair gran/hooke/history operation by operation, so that the two
 * codes agree to roundoff; PHYSICS.md section 4 lists the traps. */
#include "force.h"

#include <math.h>
#include <string.h>

static inline void pair_force(const gp_contact_law *law, gp_particles *restrict p, gp_contacts *restrict c,
                              double shift[GP_IMAGE_CODES][3], int q, int shear_update, int record,
                              double virial[6])
{
    const int i = c->i[q], j = c->j[q];
    const double *s = shift[c->image[q]];
    const double delx = p->x[i] - (p->x[j] + s[0]);
    const double dely = p->y[i] - (p->y[j] + s[1]);
    const double delz = p->z[i] - (p->z[j] + s[2]);
    const double rsq = delx * delx + dely * dely + delz * delz;
    const double radi = p->radius[i], radj = p->radius[j];
    const double radsum = radi + radj;

    if (rsq >= radsum * radsum) {
        /* Not touching at this evaluation: the history ends. */
        c->touch[q] = 0;
        c->sx[q] = c->sy[q] = c->sz[q] = 0.0;
        if (record)
            c->fn[q] = c->ft[q] = 0.0;
        return;
    }

    const double r = sqrt(rsq);
    const double rinv = 1.0 / r;
    const double rsqinv = 1.0 / rsq;

    const double vr1 = p->vx[i] - p->vx[j];
    const double vr2 = p->vy[i] - p->vy[j];
    const double vr3 = p->vz[i] - p->vz[j];
    const double vnnr = vr1 * delx + vr2 * dely + vr3 * delz;
    const double vt1 = vr1 - delx * vnnr * rsqinv;
    const double vt2 = vr2 - dely * vnnr * rsqinv;
    const double vt3 = vr3 - delz * vnnr * rsqinv;

    /* Rotation enters with the radii, not r/2. */
    const double wr1 = (radi * p->wx[i] + radj * p->wx[j]) * rinv;
    const double wr2 = (radi * p->wy[i] + radj * p->wy[j]) * rinv;
    const double wr3 = (radi * p->wz[i] + radj * p->wz[j]) * rinv;

    const double mi = p->mass[i], mj = p->mass[j];
    const double meff = mi * mj / (mi + mj);

    const double damp = meff * law->gamma_n * vnnr * rsqinv;
    const double ccel = law->kn * (radsum - r) * rinv - damp;

    const double vtr1 = vt1 - (delz * wr2 - dely * wr3);
    const double vtr2 = vt2 - (delx * wr3 - delz * wr1);
    const double vtr3 = vt3 - (dely * wr1 - delx * wr2);

    c->touch[q] = 1;
    double sh1 = c->sx[q], sh2 = c->sy[q], sh3 = c->sz[q];
    if (shear_update) {
        sh1 += vtr1 * law->dt;
        sh2 += vtr2 * law->dt;
        sh3 += vtr3 * law->dt;
    }
    const double shrmag = sqrt(sh1 * sh1 + sh2 * sh2 + sh3 * sh3);

    /* Projection onto the tangent plane, not a rotation: |s| shrinks. */
    const double rsht = (sh1 * delx + sh2 * dely + sh3 * delz) * rsqinv;
    if (shear_update) {
        sh1 -= rsht * delx;
        sh2 -= rsht * dely;
        sh3 -= rsht * delz;
    }

    const double mgt = meff * law->gamma_t;
    double fs1 = -(law->kt * sh1 + mgt * vtr1);
    double fs2 = -(law->kt * sh2 + mgt * vtr2);
    double fs3 = -(law->kt * sh3 + mgt * vtr3);

    /* Coulomb limit on |F_n| including the damping part. */
    const double fs = sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3);
    const double fn = law->mu * fabs(ccel * r);
    if (fs > fn) {
        if (shrmag != 0.0) {
            const double ratio = fn / fs;
            sh1 = ratio * (sh1 + mgt * vtr1 / law->kt) - mgt * vtr1 / law->kt;
            sh2 = ratio * (sh2 + mgt * vtr2 / law->kt) - mgt * vtr2 / law->kt;
            sh3 = ratio * (sh3 + mgt * vtr3 / law->kt) - mgt * vtr3 / law->kt;
            fs1 *= ratio;
            fs2 *= ratio;
            fs3 *= ratio;
        } else {
            fs1 = fs2 = fs3 = 0.0;
        }
    }
    c->sx[q] = sh1;
    c->sy[q] = sh2;
    c->sz[q] = sh3;

    const double fx = delx * ccel + fs1;
    const double fy = dely * ccel + fs2;
    const double fz = delz * ccel + fs3;
    p->fx[i] += fx;
    p->fy[i] += fy;
    p->fz[i] += fz;
    p->fx[j] -= fx;
    p->fy[j] -= fy;
    p->fz[j] -= fz;

    /* Both torques have the same sign: tau = -R (n x F_t). */
    const double tor1 = rinv * (dely * fs3 - delz * fs2);
    const double tor2 = rinv * (delz * fs1 - delx * fs3);
    const double tor3 = rinv * (delx * fs2 - dely * fs1);
    p->tx[i] -= radi * tor1;
    p->ty[i] -= radi * tor2;
    p->tz[i] -= radi * tor3;
    p->tx[j] -= radj * tor1;
    p->ty[j] -= radj * tor2;
    p->tz[j] -= radj * tor3;

    /* Upper triangle of the asymmetric pair virial. */
    virial[0] += delx * fx;
    virial[1] += dely * fy;
    virial[2] += delz * fz;
    virial[3] += delx * fy;
    virial[4] += delx * fz;
    virial[5] += dely * fz;

    if (record) {
        c->fn[q] = fabs(ccel * r);
        c->ft[q] = sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3);
    }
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
    for (int k = 0; k < 6; k++)
        virial[k] = 0.0;

    double shift[GP_IMAGE_CODES][3];
    gp_contacts_image_shifts(box, shift);
    const int shear_update = mode == GP_FORCE_STEP;
    /* Two specialisations of the same kernel: the recording one is rare. */
    if (record)
        for (int q = 0; q < c->n_pairs; q++)
            pair_force(law, p, c, shift, q, shear_update, 1, virial);
    else
        for (int q = 0; q < c->n_pairs; q++)
            pair_force(law, p, c, shift, q, shear_update, 0, virial);
}
