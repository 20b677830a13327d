/* test_analysis.c: rattler removal, contact statistics, the force-ratio
 * histogram and phi on hand-built configurations whose answers are known. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include "test_main.h"

#include "analysis.h"

#define MU 0.2
#define RTOL 1e-9

/* cmocka 1.1 compares only floats: |a - b| <= tol in double precision. */
#define assert_close(a, b, tol) assert_close_at((a), (b), (tol), #a, __FILE__, __LINE__)
static void assert_close_at(double a, double b, double tol, const char *what, const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_message("%s:%d: %s = %.17g, want %.17g within %g\n", file, line, what, a, b, tol);
        fail();
    }
}

/* Appends the 10 contacts of a complete graph on particles base..base+4:
 * every particle has 4 contacts, the frictionless minimum d + 1. */
static size_t add_k5(gp_contact_force *c, size_t nc, int base)
{
    for (int a = 0; a < 5; a++)
        for (int b = a + 1; b < 5; b++)
            c[nc++] = (gp_contact_force){base + a, base + b, 1e-3, 0.0};
    return nc;
}

/* None of the K5 cluster's particles 0..4 is a rattler. */
static void assert_k5_kept(const unsigned char *r)
{
    for (int i = 0; i < 5; i++)
        assert_int_equal(r[i], 0);
}

static void test_well_connected_cluster_has_no_rattlers(void **state)
{
    (void)state;
    gp_contact_force c[16];
    unsigned char r[5];
    size_t nc = add_k5(c, 0, 0);
    assert_int_equal(gp_analysis_rattlers(5, c, nc, 4, r), 0);
    assert_k5_kept(r);
}

/* K5 and a sixth particle with `contacts` (0 or 1) contacts to it: with
 * z_min above that, the sixth is the one rattler. */
static void assert_sixth_is_the_rattler(int contacts, int z_min)
{
    gp_contact_force c[16];
    unsigned char r[6];
    size_t nc = add_k5(c, 0, 0);
    if (contacts)
        c[nc++] = (gp_contact_force){5, 0, 1e-3, 0.0};
    assert_int_equal(gp_analysis_rattlers(6, c, nc, z_min, r), 1);
    assert_int_equal(r[5], 1);
    assert_k5_kept(r);
}

static void test_single_contact_particle_is_rattler(void **state)
{
    (void)state;
    assert_sixth_is_the_rattler(1, 2);
}

static void test_particle_without_contacts_is_rattler(void **state)
{
    (void)state;
    assert_sixth_is_the_rattler(0, 1);
}

static void test_z_min_zero_finds_no_rattlers(void **state)
{
    (void)state;
    gp_contact_force c[1] = {{0, 1, 1.0, 0.0}};
    unsigned char r[3];
    assert_int_equal(gp_analysis_rattlers(3, c, 1, 0, r), 0);
    assert_int_equal(r[0] + r[1] + r[2], 0);
}

/* K5 on 0..4, then the chain 0 - 5 - 6 - 7.  With z_min = 2 only 7 starts
 * below the minimum; removing it leaves 6 with one contact, and removing 6
 * leaves 5 with one.  The cluster keeps 4 live contacts each. */
static size_t cluster_with_chain(gp_contact_force *c)
{
    size_t nc = add_k5(c, 0, 0);
    c[nc++] = (gp_contact_force){0, 5, 1e-3, 0.0};
    c[nc++] = (gp_contact_force){5, 6, 1e-3, 0.0};
    c[nc++] = (gp_contact_force){6, 7, 1e-3, 0.0};
    return nc;
}

static void test_rattler_removal_cascades(void **state)
{
    (void)state;
    gp_contact_force c[16];
    unsigned char r[8];
    size_t nc = cluster_with_chain(c);
    assert_int_equal(gp_analysis_rattlers(8, c, nc, 2, r), 3);
    const unsigned char want[8] = {0, 0, 0, 0, 0, 1, 1, 1};
    assert_memory_equal(r, want, 8);
}

static void test_cascade_does_not_depend_on_contact_order(void **state)
{
    (void)state;
    gp_contact_force c[16], rev[16];
    unsigned char r[8];
    size_t nc = cluster_with_chain(c);
    for (size_t k = 0; k < nc; k++) {
        /* reversed list, and each pair written j, i */
        rev[k] = c[nc - 1 - k];
        int t = rev[k].i;
        rev[k].i = rev[k].j;
        rev[k].j = t;
    }
    assert_int_equal(gp_analysis_rattlers(8, rev, nc, 2, r), 3);
    const unsigned char want[8] = {0, 0, 0, 0, 0, 1, 1, 1};
    assert_memory_equal(r, want, 8);
}

static void test_chain_alone_is_all_rattlers(void **state)
{
    (void)state;
    gp_contact_force c[3] = {{0, 1, 1, 0}, {1, 2, 1, 0}, {2, 3, 1, 0}};
    unsigned char r[4];
    gp_contact_stats s;
    assert_int_equal(gp_analysis_rattlers(4, c, 3, 2, r), 4);
    assert_int_equal(gp_analysis_contacts(4, c, 3, MU, 2, RTOL, &s), 0);
    assert_true(s.z == 0.0);
    assert_true(s.rattler_fraction == 1.0);
    assert_true(s.z_all == 1.5);
}

/* Reference: sweep until nothing changes, counting live contacts afresh. */
static int rattlers_by_sweeps(int n, const gp_contact_force *c, size_t nc, int z_min, unsigned char *r)
{
    int *live = calloc((size_t)n, sizeof *live);
    int changed = 1, count = 0;
    memset(r, 0, (size_t)n);
    while (changed) {
        changed = 0;
        memset(live, 0, (size_t)n * sizeof *live);
        for (size_t k = 0; k < nc; k++)
            if (!r[c[k].i] && !r[c[k].j]) {
                live[c[k].i]++;
                live[c[k].j]++;
            }
        for (int i = 0; i < n; i++)
            if (!r[i] && live[i] < z_min) {
                r[i] = 1;
                count++;
                changed = 1;
            }
    }
    free(live);
    return count;
}

static void test_worklist_agrees_with_repeated_sweeps(void **state)
{
    (void)state;
    enum { N = 300, C = 700 };
    static gp_contact_force c[C];
    unsigned char fast[N], slow[N];
    unsigned long x = 12345;
    for (int trial = 0; trial < 20; trial++) {
        size_t nc = 0;
        while (nc < C) {
            x = x * 6364136223846793005UL + 1442695040888963407UL;
            int i = (int)((x >> 33) % N);
            x = x * 6364136223846793005UL + 1442695040888963407UL;
            int j = (int)((x >> 33) % N);
            if (i != j)
                c[nc++] = (gp_contact_force){i, j, 1.0, 0.0};
        }
        for (int z_min = 2; z_min <= 6; z_min++) {
            int nf = gp_analysis_rattlers(N, c, nc, z_min, fast);
            int ns = rattlers_by_sweeps(N, c, nc, z_min, slow);
            assert_int_equal(nf, ns);
            assert_memory_equal(fast, slow, N);
        }
    }
}

static void test_contact_stats_exclude_rattlers_from_z(void **state)
{
    (void)state;
    gp_contact_force c[16];
    gp_contact_stats s;
    size_t nc = cluster_with_chain(c);
    assert_int_equal(gp_analysis_contacts(8, c, nc, MU, 2, RTOL, &s), 0);
    assert_int_equal(s.n_contacts, 13);
    assert_int_equal(s.n_rattlers, 3);
    assert_true(s.rattler_fraction == 3.0 / 8.0);
    assert_true(s.z == 4.0);          /* 2 * 10 / 5 */
    assert_true(s.z_all == 26.0 / 8); /* 2 * 13 / 8 */
}

static void test_f_slide_counts_exactly_contacts_at_coulomb_limit(void **state)
{
    (void)state;
    const double fn = 3.7e-3;
    gp_contact_force c[5] = {
        {0, 1, fn, MU * fn},                   /* rescaled to the limit: slides */
        {1, 2, fn, MU * fn * (1 - 1e-13)},     /* the limit up to roundoff: slides */
        {2, 3, fn, 0.999 * MU * fn},           /* just below: sticks */
        {3, 0, fn, 0.0},                       /* no tangential force: sticks */
        {0, 2, 2 * fn, nextafter(MU * 2 * fn, 1.0)}, /* one ulp above: slides */
    };
    gp_contact_stats s;
    assert_int_equal(gp_analysis_contacts(4, c, 5, MU, 2, RTOL, &s), 0);
    assert_int_equal(s.n_sliding, 3);
    assert_true(s.f_slide == 3.0 / 5.0);
}

static void test_frictionless_contacts_never_slide(void **state)
{
    (void)state;
    gp_contact_force c[2] = {{0, 1, 1e-3, 0.0}, {1, 2, 1e-3, 0.0}};
    gp_contact_stats s;
    assert_int_equal(gp_analysis_contacts(3, c, 2, 0.0, 4, RTOL, &s), 0);
    assert_int_equal(s.n_sliding, 0);
    assert_true(s.f_slide == 0.0);
}

static void test_empty_packing_has_zero_stats(void **state)
{
    (void)state;
    gp_contact_stats s;
    assert_int_equal(gp_analysis_contacts(10, NULL, 0, MU, 2, RTOL, &s), 0);
    assert_int_equal(s.n_contacts, 0);
    assert_int_equal(s.n_rattlers, 10);
    assert_true(s.z == 0.0 && s.z_all == 0.0 && s.f_slide == 0.0 && s.rattler_fraction == 1.0);
}

static void test_histogram_sums_to_one_and_bins_values(void **state)
{
    (void)state;
    const double fn = 2.0, lim = MU * fn;
    gp_contact_force c[7] = {
        {0, 1, fn, 0.10 * lim},                  /* bin 0 of [0, .25) */
        {0, 2, fn, 0.30 * lim},                  /* bin 1 */
        {0, 3, fn, 0.45 * lim},                  /* bin 1 */
        {1, 2, fn, 0.60 * lim},                  /* bin 2 */
        {1, 3, fn, lim},                         /* exactly 1: last bin */
        {2, 3, fn, nextafter(lim, 1.0)},         /* above 1 by roundoff: last bin */
        {2, 4, 0.0, 0.0},                        /* no normal force: no ratio, not counted */
    };
    double p[4];
    gp_analysis_force_histogram(c, 7, MU, 4, p);
    const double want[4] = {1.0 / 6, 2.0 / 6, 1.0 / 6, 2.0 / 6};
    double sum = 0;
    for (int b = 0; b < 4; b++) {
        assert_close(p[b], want[b], 1e-15);
        sum += p[b];
    }
    assert_close(sum, 1.0, 1e-15);
}

static void test_histogram_of_many_contacts_sums_to_one(void **state)
{
    (void)state;
    enum { NC = 1000, NB = 20 };
    static gp_contact_force c[NC];
    double p[NB], sum = 0;
    for (int k = 0; k < NC; k++)
        c[k] = (gp_contact_force){k % 50, (k + 1) % 50, 1.0 + k, MU * (1.0 + k) * ((k * 7919) % NC + 0.5) / NC};
    gp_analysis_force_histogram(c, NC, MU, NB, p);
    for (int b = 0; b < NB; b++) {
        assert_close(p[b], 1.0 / NB, 1e-12); /* (k * 7919) % 1000 is a permutation */
        sum += p[b];
    }
    assert_close(sum, 1.0, 1e-12);
}

static void test_histogram_is_zero_without_contacts_or_friction(void **state)
{
    (void)state;
    gp_contact_force c[1] = {{0, 1, 1.0, 0.0}};
    double p[3] = {9, 9, 9};
    gp_analysis_force_histogram(NULL, 0, MU, 3, p);
    assert_true(p[0] == 0 && p[1] == 0 && p[2] == 0);
    p[0] = p[1] = p[2] = 9;
    gp_analysis_force_histogram(c, 1, 0.0, 3, p);
    assert_true(p[0] == 0 && p[1] == 0 && p[2] == 0);
}

static void test_phi_of_eight_unit_spheres_in_volume_eight_is_pi_over_six(void **state)
{
    (void)state;
    double radius[8];
    for (int i = 0; i < 8; i++)
        radius[i] = 0.5;
    assert_close(gp_analysis_phi(radius, 8, 8.0), M_PI / 6.0, 1e-15);
}

static void test_phi_sums_volumes_of_unequal_spheres(void **state)
{
    (void)state;
    const double radius[2] = {1.0, 0.5};
    /* (4/3) pi (1 + 1/8) / 3 = pi / 2 */
    assert_close(gp_analysis_phi(radius, 2, 3.0), M_PI / 2.0, 1e-15);
    assert_true(isnan(gp_analysis_phi(radius, 2, 0.0)));
}

GP_TEST_MAIN("analysis", NULL, NULL,
             cmocka_unit_test(test_well_connected_cluster_has_no_rattlers),
             cmocka_unit_test(test_single_contact_particle_is_rattler),
             cmocka_unit_test(test_particle_without_contacts_is_rattler),
             cmocka_unit_test(test_z_min_zero_finds_no_rattlers),
             cmocka_unit_test(test_rattler_removal_cascades),
             cmocka_unit_test(test_cascade_does_not_depend_on_contact_order),
             cmocka_unit_test(test_chain_alone_is_all_rattlers),
             cmocka_unit_test(test_worklist_agrees_with_repeated_sweeps),
             cmocka_unit_test(test_contact_stats_exclude_rattlers_from_z),
             cmocka_unit_test(test_f_slide_counts_exactly_contacts_at_coulomb_limit),
             cmocka_unit_test(test_frictionless_contacts_never_slide),
             cmocka_unit_test(test_empty_packing_has_zero_stats),
             cmocka_unit_test(test_histogram_sums_to_one_and_bins_values),
             cmocka_unit_test(test_histogram_of_many_contacts_sums_to_one),
             cmocka_unit_test(test_histogram_is_zero_without_contacts_or_friction),
             cmocka_unit_test(test_phi_of_eight_unit_spheres_in_volume_eight_is_pi_over_six),
             cmocka_unit_test(test_phi_sums_volumes_of_unequal_spheres))
