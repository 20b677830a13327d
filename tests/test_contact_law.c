/* test_contact_law: the gran/hooke/history law against analytic results. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>
#include "test_main.h"

#include "sim_fixture.h"

/* Head-on collision of two unit spheres: the overlap obeys the damped
 * oscillator delta'' + gamma_n delta' + (k_n / m_eff) delta = 0, so the
 * contact lasts pi / omega_d and e = exp(-gamma_n pi / (2 omega_d)). */
static void test_head_on_restitution_and_duration_match_analytic(void **state)
{
    (void)state;
    const double gamma = 0.5, m_eff = 0.5, kn = 1.0, dt = 1e-4, v0 = 0.1;
    gp_sim s;
    gp_test_sim_init(&s, 2, 20.0, gamma, 0.3, dt);
    /* Exactly touching at t = 0, approaching along x. */
    s.p.x[0] = 9.5, s.p.y[0] = 10.0, s.p.z[0] = 10.0, s.p.vx[0] = 0.5 * v0;
    s.p.x[1] = 10.5, s.p.y[1] = 10.0, s.p.z[1] = 10.0, s.p.vx[1] = -0.5 * v0;
    assert_int_equal(gp_sim_setup(&s), GP_SIM_OK);

    double r_prev = 1.0, t_end = -1.0;
    for (int k = 0; k < 40000 && t_end < 0; k++) {
        assert_int_equal(gp_sim_step(&s), GP_SIM_OK);
        assert_true(gp_test_momentum(&s) < 1e-15);
        double r = s.p.x[1] - s.p.x[0];
        if (k > 10 && r >= 1.0 && r_prev < 1.0) /* separation: interpolate r = 1 */
            t_end = s.time - dt * (r - 1.0) / (r - r_prev);
        r_prev = r;
    }
    for (int k = 0; k < 100; k++) /* well out of contact */
        gp_sim_step(&s);
    double e = (s.p.vx[1] - s.p.vx[0]) / v0;
    double omega_d = sqrt(kn / m_eff - 0.25 * gamma * gamma);
    double t_c = M_PI / omega_d, e_exact = exp(-0.5 * gamma * t_c);
    printf("  e = %.6f (analytic %.6f), t_c = %.6f (analytic %.6f)\n", e, e_exact, t_end, t_c);
    assert_true(fabs(e / e_exact - 1.0) < 1e-3);
    assert_true(fabs(t_end / t_c - 1.0) < 1e-3);
    gp_sim_free(&s);
}

/* An oblique hit with spin: |F_t| <= mu |F_n| at every step, and equality
 * (sliding) is reached. */
static void test_tangential_force_obeys_coulomb_limit(void **state)
{
    (void)state;
    const double mu = 0.3;
    gp_sim s;
    gp_test_sim_init(&s, 2, 20.0, 0.5, mu, 0.02);
    s.p.x[0] = 9.5, s.p.y[0] = 10.0, s.p.z[0] = 10.0, s.p.vx[0] = 0.05, s.p.vy[0] = 0.08;
    s.p.x[1] = 10.45, s.p.y[1] = 10.3, s.p.z[1] = 10.0, s.p.vx[1] = -0.05, s.p.vy[1] = -0.08;
    s.p.wz[0] = 0.3;
    s.record_forces = 1;
    assert_int_equal(gp_sim_setup(&s), GP_SIM_OK);
    int contact_steps = 0, sliding_steps = 0, sticking_steps = 0;
    for (int k = 0; k < 400; k++) {
        assert_int_equal(gp_sim_step(&s), GP_SIM_OK);
        assert_true(gp_test_momentum(&s) < 1e-15);
        for (int q = 0; q < s.contacts.n_pairs; q++) {
            if (!s.contacts.touch[q])
                continue;
            double fn = s.contacts.fn[q], ft = s.contacts.ft[q];
            contact_steps++;
            assert_true(ft <= mu * fn * (1.0 + 1e-12));
            if (fabs(ft - mu * fn) <= 1e-12 * mu * fn)
                sliding_steps++;
            else
                sticking_steps++;
        }
    }
    printf("  %d contact steps: %d sliding, %d sticking\n", contact_steps, sliding_steps, sticking_steps);
    assert_true(contact_steps > 50);
    assert_true(sliding_steps > 0);
    gp_sim_free(&s);
}

/* mu = 0, gamma = 0: a conservative system; velocity Verlet keeps the
 * total (kinetic + rotational + elastic) energy to 1e-6 at dt = 1e-3. */
static void test_frictionless_elastic_pair_conserves_energy(void **state)
{
    (void)state;
    gp_sim s;
    gp_test_sim_init(&s, 2, 3.0, 0.0, 0.0, 1e-3);
    s.p.x[0] = 0.7, s.p.y[0] = 1.5, s.p.z[0] = 1.5, s.p.vx[0] = 0.3, s.p.vy[0] = 0.05, s.p.wz[0] = 0.2;
    s.p.x[1] = 2.2, s.p.y[1] = 1.6, s.p.z[1] = 1.4, s.p.vx[1] = -0.3, s.p.vy[1] = -0.05;
    assert_int_equal(gp_sim_setup(&s), GP_SIM_OK);
    double e0 = gp_test_total_energy(&s), worst = 0.0;
    long touching = 0;
    for (int k = 0; k < 10000; k++) {
        assert_int_equal(gp_sim_step(&s), GP_SIM_OK);
        worst = fmax(worst, fabs(gp_test_total_energy(&s) / e0 - 1.0));
        assert_true(gp_test_momentum(&s) < 1e-14);
        gp_contacts_sync(&s.contacts);
        for (int q = 0; q < s.contacts.n_pairs; q++)
            touching += s.contacts.touch[q];
    }
    printf("  max |E/E0 - 1| = %.2e over 1e4 steps (%ld in contact)\n", worst, touching);
    assert_true(touching > 1000); /* the pair really collided, repeatedly */
    assert_true(worst < 1e-6);
    gp_sim_free(&s);
}

GP_TEST_MAIN("contact_law", NULL, NULL,
             cmocka_unit_test(test_head_on_restitution_and_duration_match_analytic),
             cmocka_unit_test(test_tangential_force_obeys_coulomb_limit),
             cmocka_unit_test(test_frictionless_elastic_pair_conserves_energy))
