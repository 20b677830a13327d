/* test_jamming.c: the jamming detector (solver/jamming.c) on synthetic
 * stages whose answer is known: a kinetic energy with one inflection, a
 * cell ringing faster than the checks, late dips of the kinetic energy, a
 * fixed-volume stage, and an avalanche in a stage held past its jamming. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include "test_main.h"

#include "jamming.h"

#define DT 0.02
#define PDAMP 2.25
#define P_TARGET 1e-2
#define PHI0 0.64
#define T_INFLECTION 300.0
#define RING_PERIOD 20.0 /* twice the check interval: the checks see one phase */

/* A stage as functions of time. */
typedef struct {
    double (*ke)(double t);
    double (*phi)(double t);
    double (*pm)(double t);    /* measured pressure */
    double (*shear)(double t); /* P_xy (P_xz = P_yz = 0); NULL: none */
} stage_signal;

static gp_jamming defaults(void)
{
    return (gp_jamming){.ke_tol = 1e-4, .stress_tol = 1e-2, .shear_tol = 1e-3, .phi_tol = 1e-4,
                        .check_interval = 10.0, .window = 200.0, .max_time = 2e5};
}

/* ln KE falls by 10 along a logistic in ln t, steepest at T_INFLECTION, from
 * 1e-3 to 5e-8 (below ke_tol P_TARGET = 1e-6 from t ~ 450 on). */
static double ke_one_inflection(double t)
{
    return 1e-3 * exp(-10.0 / (1.0 + exp(-log(t / T_INFLECTION) / 0.3)));
}

static double phi_still(double t)
{
    (void)t;
    return PHI0;
}

static double pm_on_target(double t)
{
    (void)t;
    return P_TARGET;
}

/* Ringing of amplitude 2e-3 in phi and 5 % in pressure, decaying over 1000 tau. */
static double ring(double t)
{
    return exp(-t / 1000.0) * sin(2.0 * M_PI * t / RING_PERIOD);
}

static double phi_ringing(double t)
{
    return PHI0 + 2e-3 * ring(t);
}

static double pm_ringing(double t)
{
    return P_TARGET * (1.0 + 0.05 * ring(t));
}

/* After the main decay, the KE at every second check is a million times
 * smaller: at late times each such dip is a steep log-log slope. */
static double ke_with_dips(double t)
{
    double ke = ke_one_inflection(t);
    long check = lround(t / 10.0);
    int on_check = fabs(t - 10.0 * check) < 0.5 * DT;
    return t > 450.0 && on_check && check % 2 ? 1e-6 * ke : ke;
}

/* Pressure at fixed volume ringing by 5 %, decaying over 500 tau. */
static double pm_relaxing(double t)
{
    return 0.5 * P_TARGET * (1.0 + 0.05 * exp(-t / 500.0) * sin(2.0 * M_PI * t / RING_PERIOD));
}

/* The cell's undamped shear rocking: 2 % of P about zero, with a period the
 * checks do not divide, so each check sees another phase. */
#define ROCK_PERIOD 17.0
static double shear_rocking(double t)
{
    return 0.02 * P_TARGET * sin(2.0 * M_PI * t / ROCK_PERIOD);
}

/* A shear stress of 2 shear_tol P decaying over 1000 tau. */
static double shear_decaying(double t)
{
    return 2e-3 * P_TARGET * exp(-t / 1000.0);
}

/* Runs the stage step by step to t_end as protocol.c feeds the detector;
 * returns the stage time of the jamming check, or -1.  *t_jam: the detector's. */
static double run_stage(const stage_signal *sig, int fixed_volume, double t_end, double *t_jam)
{
    gp_jamming cfg = defaults();
    gp_jam_detector d;
    gp_jam_init(&d, &cfg, PDAMP, fixed_volume);
    long steps_per_check = lround(cfg.check_interval / DT);
    double jammed_at = -1;
    double shear[3] = {sig->shear ? sig->shear(0) : 0.0, 0.0, 0.0};
    gp_jam_observe(&d, sig->phi(0), sig->pm(0), 1, shear);
    for (long k = 1; k * DT <= t_end && jammed_at < 0; k++) {
        double t = k * DT, pm = sig->pm(t);
        int stress_ok = fabs(pm - P_TARGET) < cfg.stress_tol * P_TARGET;
        shear[0] = sig->shear ? sig->shear(t) : 0.0;
        gp_jam_observe(&d, sig->phi(t), pm, fixed_volume || stress_ok, shear);
        if (k % steps_per_check == 0 &&
            gp_jam_sample(&d, t, sig->ke(t), fixed_volume ? pm : P_TARGET))
            jammed_at = t;
    }
    *t_jam = d.t_jam;
    gp_jam_free(&d);
    return jammed_at;
}

/* The stage finds t_jam at T_INFLECTION and jams within `checks` checks of
 * 2 t_jam. */
static void assert_jams_at_twice_the_inflection(const stage_signal *sig, int checks)
{
    double t_jam, at = run_stage(sig, 0, 5000.0, &t_jam);
    assert_true(fabs(t_jam - T_INFLECTION) < 0.05 * T_INFLECTION);
    assert_true(at >= 2.0 * t_jam && at < 2.0 * t_jam + 10.0 * checks + 1e-9);
}

static void test_settled_stage_jams_at_twice_the_inflection_time(void **state)
{
    (void)state;
    stage_signal sig = {ke_one_inflection, phi_still, pm_on_target, NULL};
    assert_jams_at_twice_the_inflection(&sig, 1);
}

static void test_ringing_cell_is_jammed_only_once_the_ringing_is_below_tolerance(void **state)
{
    (void)state;
    /* At every check (every half period) phi and the pressure are exactly
     * on target: a detector looking only at checks jams at 2 t_jam. */
    assert_true(fabs(phi_ringing(600.0) - PHI0) < 1e-12 && fabs(phi_ringing(400.0) - PHI0) < 1e-12);
    stage_signal sig = {ke_one_inflection, phi_ringing, pm_ringing, NULL};
    double t_jam, at = run_stage(&sig, 0, 10000.0, &t_jam);
    /* phi ranges over 4e-3 exp(-t / 1000): below phi_tol for the whole
     * window [t - 200, t] once t > 1000 ln 40 + 200 = 3889. */
    double settled = 1000.0 * log(4e-3 / 1e-4) + 200.0;
    assert_true(at > settled - 10.0);
    assert_true(at < settled + 20.0);
}

static void test_late_kinetic_energy_dips_do_not_move_t_jam(void **state)
{
    (void)state;
    stage_signal sig = {ke_with_dips, phi_still, pm_on_target, NULL};
    assert_jams_at_twice_the_inflection(&sig, 2);
}

static void test_fixed_volume_stage_waits_for_the_pressure_to_settle(void **state)
{
    (void)state;
    stage_signal sig = {ke_one_inflection, phi_still, pm_relaxing, NULL};
    double t_jam, at = run_stage(&sig, 1, 5000.0, &t_jam);
    /* pm ranges over 10 % exp(-t / 500) of itself: below stress_tol for the
     * whole window once t > 500 ln 10 + 200 = 1351. */
    double settled = 500.0 * log(10.0) + 200.0;
    assert_true(at > settled - 10.0);
    assert_true(at < settled + 20.0);
}

static void test_stress_off_target_for_one_step_in_the_window_is_not_jammed(void **state)
{
    (void)state;
    gp_jamming cfg = defaults();
    gp_jam_detector d;
    gp_jam_init(&d, &cfg, PDAMP, 0);
    double jammed_at = -1;
    /* One step at t = 499.86, in the window of every check up to t = 690;
     * without it the stage jams at 2 t_jam ~ 600. */
    long bad_step = lround(500.0 / DT) - 7;
    for (long k = 1; k * DT <= 1300.0 && jammed_at < 0; k++) {
        double t = k * DT;
        gp_jam_observe(&d, PHI0, P_TARGET, k != bad_step, (double[3]){0.0, 0.0, 0.0});
        if (k % 500 == 0 && gp_jam_sample(&d, t, ke_one_inflection(t), P_TARGET))
            jammed_at = t;
    }
    assert_true(fabs(jammed_at - 700.0) < 1e-9);
    gp_jam_free(&d);
}

static void test_shear_rocking_about_zero_is_jammed_by_its_mean(void **state)
{
    (void)state;
    stage_signal sig = {ke_one_inflection, phi_still, pm_on_target, shear_rocking};
    double t_jam, at = run_stage(&sig, 0, 5000.0, &t_jam);
    /* Its window mean is at most 0.02 P 17 / (pi 200) = 5e-4 P, below
     * shear_tol P, while each step's is up to 2e-2 P: jammed at 2 t_jam. */
    assert_true(at >= 2.0 * t_jam && at < 2.0 * t_jam + 10.0 + 1e-9);
}

static void test_mean_shear_above_tolerance_is_not_jammed(void **state)
{
    (void)state;
    stage_signal sig = {ke_one_inflection, phi_still, pm_on_target, shear_decaying};
    double t_jam, at = run_stage(&sig, 0, 5000.0, &t_jam);
    /* The window's mean falls below shear_tol P (1e-3 of P) once
     * 2 exp(-t / 1000) averaged over [t - 200, t] is below 1: t ~ 795. */
    double mean_ok = 1000.0 * log(2.0 * 1000.0 / 200.0 * (exp(200.0 / 1000.0) - 1.0));
    assert_true(mean_ok > 2.0 * T_INFLECTION); /* so the mean decides */
    assert_true(at > mean_ok - 10.0 && at < mean_ok + 20.0);
}

/* An avalanche in a packing held past its first jamming: at t = 1500 the
 * KE bursts to 1e-4 (100 ke_tol P) and decays over 50 tau, far more steeply
 * in ln t than the compression did, while phi gains 5e-4. */
#define AVALANCHE 1500.0
static double ke_avalanche(double t)
{
    return ke_one_inflection(t) + (t >= AVALANCHE ? 1e-4 * exp(-(t - AVALANCHE) / 50.0) : 0.0);
}

static double phi_avalanche(double t)
{
    return PHI0 + (t >= AVALANCHE ? 5e-4 * (1.0 - exp(-(t - AVALANCHE) / 50.0)) : 0.0);
}

/* A stage held to t = 1600 (protocol.c: it ends at the first jammed check
 * at or after its hold): the detector keeps its first jamming (time and phi)
 * and its t_jam, and jams again once the avalanche has settled.  Were t_jam
 * free to move, the burst's decay would put it near 1600 and the stage
 * would need until 3200 to jam again. */
static void test_first_jamming_is_kept_and_t_jam_stays_through_a_hold(void **state)
{
    (void)state;
    gp_jamming cfg = defaults();
    gp_jam_detector d;
    gp_jam_init(&d, &cfg, PDAMP, 0);
    assert_true(isnan(d.t_jammed) && isnan(d.phi_jammed));
    const double hold = 1600.0;
    double first = -1, again = -1, t_jam_at_first = NAN;
    gp_jam_observe(&d, phi_avalanche(0), P_TARGET, 1, (double[3]){0.0, 0.0, 0.0});
    for (long k = 1; k * DT <= 5000.0 && again < 0; k++) {
        double t = k * DT;
        gp_jam_observe(&d, phi_avalanche(t), P_TARGET, 1, (double[3]){0.0, 0.0, 0.0});
        if (k % 500 != 0 || !gp_jam_sample(&d, t, ke_avalanche(t), P_TARGET))
            continue;
        if (first < 0)
            first = t, t_jam_at_first = d.t_jam;
        if (t >= hold)
            again = t;
    }
    print_message("  first jamming at %g (t_jam %g), again at %g after the hold (t_jam %g), phi %.6f then\n",
                  d.t_jammed, t_jam_at_first, again, d.t_jam, d.phi_jammed);
    assert_true(fabs(t_jam_at_first - T_INFLECTION) < 0.05 * T_INFLECTION);
    assert_true(first >= 2.0 * t_jam_at_first && first < 2.0 * t_jam_at_first + 10.0 + 1e-9);
    assert_true(d.t_jammed == first);
    assert_true(d.phi_jammed == PHI0); /* the phi of the first jamming's step */
    assert_true(d.t_jam == t_jam_at_first);
    /* KE below ke_tol P from 1500 + 50 ln 100 = 1730 on; phi's range over
     * the window below phi_tol from about 1780 on. */
    assert_true(again > 1730.0 && again < 1900.0);
    gp_jam_free(&d);
}

GP_TEST_MAIN("jamming", NULL, NULL,
             cmocka_unit_test(test_settled_stage_jams_at_twice_the_inflection_time),
             cmocka_unit_test(test_ringing_cell_is_jammed_only_once_the_ringing_is_below_tolerance),
             cmocka_unit_test(test_late_kinetic_energy_dips_do_not_move_t_jam),
             cmocka_unit_test(test_fixed_volume_stage_waits_for_the_pressure_to_settle),
             cmocka_unit_test(test_stress_off_target_for_one_step_in_the_window_is_not_jammed),
             cmocka_unit_test(test_shear_rocking_about_zero_is_jammed_by_its_mean),
             cmocka_unit_test(test_mean_shear_above_tolerance_is_not_jammed),
             cmocka_unit_test(test_first_jamming_is_kept_and_t_jam_stays_through_a_hold))
