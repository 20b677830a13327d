/* sim_fixture.c: see sim_fixture.h. */
#include "sim_fixture.h"

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "lammps_io.h"

void gp_test_read_data(const char *path, gp_box *box, gp_particles *p)
{
    char err[512];
    memset(p, 0, sizeof *p);
    int rc = gp_lammps_read_data(path, box, p, 1, err, sizeof err);
    if (rc)
        printf("  %s\n", err);
    assert_int_equal(rc, 0);
}

void gp_test_sim_init(gp_sim *s, int n, double side, double gamma, double mu, double dt)
{
    memset(s, 0, sizeof *s);
    if (gp_particles_alloc(&s->p, n))
        abort();
    for (int i = 0; i < n; i++) {
        s->p.id[i] = i + 1;
        s->p.radius[i] = 0.5;
        s->p.mass[i] = 1.0;
    }
    double lo[3] = {0, 0, 0}, hi[3] = {side, side, side};
    gp_box_set(&s->box, lo, hi, 0, 0, 0);
    s->law = (gp_contact_law){1.0, 1.0, gamma, gamma, mu, dt};
    s->skin = 0.3;
    s->keep_order = 1; /* the tests follow particles by index across rebuilds */
}

double gp_test_momentum(const gp_sim *s)
{
    double m[3];
    gp_particles_momentum(&s->p, m);
    return fmax(fabs(m[0]), fmax(fabs(m[1]), fabs(m[2])));
}

double gp_test_total_energy(const gp_sim *s)
{
    const gp_particles *p = &s->p;
    double e = 0.0;
    for (int i = 0; i < p->n; i++) {
        double in = GP_INERTIA_FACTOR * p->mass[i] * p->radius[i] * p->radius[i];
        e += 0.5 * p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i] + p->vz[i] * p->vz[i]);
        e += 0.5 * in * (p->wx[i] * p->wx[i] + p->wy[i] * p->wy[i] + p->wz[i] * p->wz[i]);
    }
    for (int i = 0; i < p->n; i++)
        for (int j = i + 1; j < p->n; j++) {
            double d[3] = {p->x[i] - p->x[j], p->y[i] - p->y[j], p->z[i] - p->z[j]};
            gp_box_min_image(&s->box, d);
            double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            double delta = p->radius[i] + p->radius[j] - r;
            if (delta > 0)
                e += 0.5 * s->law.kn * delta * delta;
        }
    return e;
}
