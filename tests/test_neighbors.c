/* test_neighbors: the cell/Verlet list against brute force, and flips. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include "test_main.h"
#include <gsl/gsl_rng.h>

#include "sim_fixture.h"

/* Distance to the nearest image by explicit search over images |n_k| <= 2,
 * independent of the solver's minimum-image code. */
static double nearest_image_distance(const gp_box *box, const gp_particles *p, int i, int j)
{
    double best = INFINITY;
    for (int a = -2; a <= 2; a++)
        for (int b = -2; b <= 2; b++)
            for (int c = -2; c <= 2; c++) {
                int n[3] = {a, b, c};
                double sh[3];
                gp_box_lattice_shift(box, n, sh);
                double dx = p->x[i] - p->x[j] - sh[0], dy = p->y[i] - p->y[j] - sh[1];
                double dz = p->z[i] - p->z[j] - sh[2];
                best = fmin(best, sqrt(dx * dx + dy * dy + dz * dz));
            }
    return best;
}

static int list_has_pair(const gp_contacts *c, int i, int j)
{
    for (int q = c->row[i]; q < c->row[i + 1]; q++)
        if (c->j[q] == j)
            return 1;
    return 0;
}

static void random_sim(gp_sim *s, gsl_rng *rng, int n, double side, const double tilt[3])
{
    gp_test_sim_init(s, n, side, 0.5, 0.5, 0.02);
    double lo[3] = {-1.0, 2.0, 0.5}, hi[3] = {side - 1.0, side + 2.0, side + 0.5};
    gp_box_set(&s->box, lo, hi, tilt[0] * side, tilt[1] * side, tilt[2] * side);
    for (int i = 0; i < n; i++) {
        /* Anywhere in a region larger than the cell: the build must wrap. */
        s->p.x[i] = (gsl_rng_uniform(rng) * 1.6 - 0.3) * side;
        s->p.y[i] = (gsl_rng_uniform(rng) * 1.6 - 0.3) * side;
        s->p.z[i] = (gsl_rng_uniform(rng) * 1.6 - 0.3) * side;
    }
}

static void test_list_matches_brute_force_in_random_triclinic_boxes(void **state)
{
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 11);
    long checked = 0;
    for (int trial = 0; trial < 20; trial++) {
        double tilt[3];
        for (int a = 0; a < 3; a++)
            tilt[a] = (2 * gsl_rng_uniform(rng) - 1) * 0.599; /* up to the flip limit */
        double side = trial % 2 ? 9.0 : 5.0; /* 5: under 3 cells per axis, the all-pairs path */
        gp_sim s;
        random_sim(&s, rng, 250, side, tilt);
        s.box.xy = tilt[0] * side; /* no flip: keep the tilts as drawn */
        assert_int_equal(gp_contacts_init(&s.contacts, s.p.n, 0.5, s.skin), 0);
        gp_sim_wrap(&s);
        assert_int_equal(gp_contacts_build(&s.contacts, &s.p, &s.box, 1), 0);
        int expected = 0;
        for (int i = 0; i < s.p.n; i++)
            for (int j = i + 1; j < s.p.n; j++) {
                int near = nearest_image_distance(&s.box, &s.p, i, j) < s.contacts.list_cut;
                expected += near;
                assert_int_equal(list_has_pair(&s.contacts, i, j), near);
                checked++;
            }
        assert_int_equal(s.contacts.n_pairs, expected);
        gp_sim_free(&s);
    }
    printf("  %ld pairs checked in 20 boxes\n", checked);
    gsl_rng_free(rng);
}

/* The rows are found in runs of particles, one per thread, and joined in
 * order: on 1, 2 and 3 threads (runs that end mid-cell, and a count that
 * does not divide N) the list is the same, pair for pair and row for row,
 * and still the brute-force one. */
static void test_list_is_the_same_on_any_thread_count(void **state)
{
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 29);
    const double tilt[3] = {0.31, -0.22, 0.17}, side = 17.0;
    const int n = 2 * GP_PARALLEL_MIN + 1; /* above the parallel size, odd */
    gp_sim s[3];
    for (int k = 0; k < 3; k++) {
        gsl_rng_set(rng, 29);
        random_sim(&s[k], rng, n, side, tilt);
        assert_int_equal(gp_contacts_init(&s[k].contacts, n, 0.5, s[k].skin), 0);
        gp_sim_wrap(&s[k]);
        assert_int_equal(gp_contacts_build(&s[k].contacts, &s[k].p, &s[k].box, k + 1), 0);
    }
    const gp_contacts *one = &s[0].contacts;
    assert_true(one->n_pairs > n); /* a dense enough list to cross the runs' ends */
    for (int k = 1; k < 3; k++) {
        const gp_contacts *c = &s[k].contacts;
        assert_int_equal(c->n_pairs, one->n_pairs);
        assert_memory_equal(c->row, one->row, ((size_t)n + 1) * sizeof(int));
        assert_memory_equal(c->i, one->i, (size_t)one->n_pairs * sizeof(int));
        assert_memory_equal(c->j, one->j, (size_t)one->n_pairs * sizeof(int));
        assert_memory_equal(c->image, one->image, (size_t)one->n_pairs);
    }
    /* Each pair's i is its row's, and a sample of rows is the brute-force one. */
    for (int i = 0; i < n; i++)
        for (int q = one->row[i]; q < one->row[i + 1]; q++)
            assert_int_equal(one->i[q], i);
    for (int i = 0; i < n; i += 97)
        for (int j = i + 1; j < n; j++)
            assert_int_equal(list_has_pair(one, i, j),
                             nearest_image_distance(&s[0].box, &s[0].p, i, j) < one->list_cut);
    for (int k = 0; k < 3; k++)
        gp_sim_free(&s[k]);
    gsl_rng_free(rng);
}

/* Under a compressing barostat, every touching pair (brute force) is in the
 * list at every step, however rarely the list is rebuilt. */
static void test_skin_criterion_never_misses_a_contact(void **state)
{
    (void)state;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 5);
    double tilt[3] = {0.3, -0.2, 0.1};
    gp_sim s;
    random_sim(&s, rng, 120, 7.0, tilt);
    for (int i = 0; i < s.p.n; i++)
        s.p.vx[i] = 0.2 * (2 * gsl_rng_uniform(rng) - 1);
    s.barostat_on = 1;
    gp_barostat_init(&s.baro, GP_STRESS_TRI, 0.05, 1.0, 0.0, 0.02, s.p.n, &s.box);
    assert_int_equal(gp_sim_setup(&s), GP_SIM_OK);
    long touching = 0;
    for (int k = 0; k < 600; k++) {
        assert_int_equal(gp_sim_step(&s), GP_SIM_OK);
        if (k % 5)
            continue;
        for (int i = 0; i < s.p.n; i++)
            for (int j = i + 1; j < s.p.n; j++)
                if (nearest_image_distance(&s.box, &s.p, i, j) < 1.0) {
                    touching++;
                    assert_true(list_has_pair(&s.contacts, i, j));
                }
    }
    printf("  %ld touching pairs checked, %ld rebuilds in 600 steps, volume %.1f -> %.1f\n", touching,
           s.rebuilds, 343.0, gp_box_volume(&s.box));
    assert_true(touching > 1000);
    assert_true(s.rebuilds < 600);
    gp_sim_free(&s);
    gsl_rng_free(rng);
}

static void copy_forces(const gp_particles *p, double *out)
{
    for (int i = 0; i < p->n; i++) {
        double v[6] = {p->fx[i], p->fy[i], p->fz[i], p->tx[i], p->ty[i], p->tz[i]};
        memcpy(&out[6 * i], v, sizeof v);
    }
}

/* Re-expressing the lattice (a flip) leaves every force and torque, and
 * every contact history, as it was. */
static void check_flip_keeps_forces(int which)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 3 + which);
    double tilt[3] = {0.55, 0.3, 0.55};
    gp_sim s;
    random_sim(&s, rng, 400, 7.0, tilt);
    for (int i = 0; i < s.p.n; i++)
        s.p.vy[i] = 0.1 * (2 * gsl_rng_uniform(rng) - 1), s.p.wz[i] = 0.2 * (2 * gsl_rng_uniform(rng) - 1);
    assert_int_equal(gp_sim_setup(&s), GP_SIM_OK);
    for (int k = 0; k < 30; k++) /* grow some shear history */
        assert_int_equal(gp_sim_step(&s), GP_SIM_OK);
    double *before = malloc(sizeof(double) * 6 * s.p.n), *after = malloc(sizeof(double) * 6 * s.p.n);
    double vir0[6], vir1[6];
    gp_force_compute(&s.law, &s.p, &s.contacts, &s.box, GP_FORCE_SETUP, 0, 1, 1, vir0, NULL);
    copy_forces(&s.p, before);
    int touching = 0;
    for (int q = 0; q < s.contacts.n_pairs; q++)
        touching += s.contacts.touch[q] && (s.contacts.sx[q] != 0.0);

    if (which == 0) { /* xy flip */
        s.box.xy -= s.box.h[0];
    } else {          /* yz flip carries xz along */
        s.box.yz -= s.box.h[1];
        s.box.xz -= s.box.xy;
    }
    gp_box_update(&s.box);
    gp_sim_wrap(&s);
    assert_int_equal(gp_contacts_build(&s.contacts, &s.p, &s.box, 1), 0);
    gp_force_compute(&s.law, &s.p, &s.contacts, &s.box, GP_FORCE_SETUP, 0, 1, 1, vir1, NULL);
    copy_forces(&s.p, after);
    int touching_after = 0;
    for (int q = 0; q < s.contacts.n_pairs; q++)
        touching_after += s.contacts.touch[q] && (s.contacts.sx[q] != 0.0);
    double worst = 0.0;
    for (int k = 0; k < 6 * s.p.n; k++)
        worst = fmax(worst, fabs(before[k] - after[k]));
    for (int k = 0; k < 6; k++)
        worst = fmax(worst, fabs(vir0[k] - vir1[k]) / s.p.n);
    printf("  flip %s: %d contacts with history kept %d, max force/torque change %.2e\n", which ? "yz" : "xy",
           touching, touching_after, worst);
    assert_true(touching > 100);
    assert_int_equal(touching_after, touching);
    assert_true(worst < 1e-12);
    free(before);
    free(after);
    gp_sim_free(&s);
    gsl_rng_free(rng);
}

static void test_xy_flip_changes_no_force(void **state)
{
    (void)state;
    check_flip_keeps_forces(0);
}

static void test_yz_flip_changes_no_force(void **state)
{
    (void)state;
    check_flip_keeps_forces(1);
}

GP_TEST_MAIN("neighbors", NULL, NULL,
             cmocka_unit_test(test_list_matches_brute_force_in_random_triclinic_boxes),
             cmocka_unit_test(test_list_is_the_same_on_any_thread_count),
             cmocka_unit_test(test_skin_criterion_never_misses_a_contact),
             cmocka_unit_test(test_xy_flip_changes_no_force),
             cmocka_unit_test(test_yz_flip_changes_no_force))
