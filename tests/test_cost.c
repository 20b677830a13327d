/* test_cost.c: the cost model of submit --dry-run (scheduler/model/cost.h).  Its
 * steps are checked against the steps build/granpack-solve takes on small
 * jobs (within 2x, the promise of the estimate); its corrections against
 * done jobs given by hand: the speed from this build's only, the steps per
 * method.  No timed assertion: the wall-time comparison of a whole campaign
 * is bench/bench-estimate.sh (make bench). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>
#include "test_main.h"

#include "cost.h"
#include "lmp_compare.h"
#include "solve_job.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char dir[4096];

static int make_dir(void **state)
{
    (void)state;
    return gp_test_tempdir(dir, sizeof dir);
}

#define JOB(n, drag, protocol, jamming)                                                               \
    "{\"n_particles\": " #n ", \"seed\": 1, \"friction\": 0.2,"                                       \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": " #drag ", \"stress\": \"tri\"},"                    \
    " \"protocol\": " protocol jamming "}"

static gp_cost_job model_of(const char *text)
{
    cJSON *job = cJSON_Parse(text);
    assert_non_null(job);
    gp_cost_job c;
    gp_cost_model(job, 1, &c);
    cJSON_Delete(job);
    return c;
}

/* The solver's steps on `text` against the model's. */
static void assert_steps_within_2x(const char *name, const char *text)
{
    cJSON *r = NULL;
    char err[4096];
    int rc = gp_test_solve(dir, name, text, NULL, &r, err, sizeof err);
    if (rc != 0)
        fail_msg("%s: granpack-solve exit %d: %s", name, rc, err);
    double steps = gp_test_number(r, "steps");
    cJSON_Delete(r);
    gp_cost_job c = model_of(text);
    fprintf(stderr, "%s: the model's %.0f steps, the solver's %.0f\n", name, c.steps, steps);
    if (!(c.steps >= steps / 2 && c.steps <= steps * 2))
        fail_msg("%s: the model's %.0f steps, the solver's %.0f", name, c.steps, steps);
}

static void test_steps_of_method_I_within_2x_of_the_solver(void **state)
{
    (void)state;
    /* drag 0: the cell's ringing sets the length; drag 1: t_jam = 0.9 f Pdamp / P */
    assert_steps_within_2x("I-drag0-1e-3", JOB(100, 0.0, "{\"method\": \"I\", \"pressure\": 1e-3}", ""));
    assert_steps_within_2x("I-drag1-1e-2", JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-2}", ""));
    assert_steps_within_2x("I-drag1-1e-3", JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-3}", ""));
}

static void test_steps_of_a_held_stage_within_2x_of_the_solver(void **state)
{
    (void)state;
    /* unheld some 400 tau; held to 2000 */
    assert_steps_within_2x("I-held", JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-2}",
                                         ", \"jamming\": {\"hold_time\": 2000}"));
}

static void test_steps_of_method_III_within_2x_of_the_solver(void **state)
{
    (void)state;
    assert_steps_within_2x("III", JOB(100, 0.1,
                                      "{\"method\": \"III\", \"p_initial\": 0.1, \"pressure\": 1e-2, \"cycles\": 3}",
                                      ""));
}

static void test_holds_lengthen_the_stage(void **state)
{
    (void)state;
    gp_cost_job plain = model_of(JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-3}", ""));
    gp_cost_job held = model_of(JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-3}",
                                    ", \"jamming\": {\"hold_time\": 20000}"));
    gp_cost_job by_p = model_of(JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-3}",
                                    ", \"jamming\": {\"hold_pressure_time\": 30}"));
    assert_true(plain.tau < 20000);
    assert_true(fabs(held.tau - 20000) < 1e-9);
    assert_true(fabs(by_p.tau - 30 / 1e-3) < 1e-6);
    assert_true(held.seconds > plain.seconds);
    assert_true(fabs(held.steps - 20000 / 0.02) < 1e-6);
}

static void test_lower_pressure_and_more_particles_cost_more(void **state)
{
    (void)state;
    gp_cost_job a = model_of(JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-2}", ""));
    gp_cost_job b = model_of(JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-4}", ""));
    gp_cost_job c = model_of(JOB(1000, 1.0, "{\"method\": \"I\", \"pressure\": 1e-4}", ""));
    assert_true(b.steps > 10 * a.steps); /* t_jam ~ 1 / P */
    assert_true(c.seconds > b.seconds);
    assert_true(fabs(c.steps - b.steps) < 1e-9); /* steps do not depend on N */
    assert_int_equal(a.method, 0);
}

static void test_unreadable_job_costs_nothing(void **state)
{
    (void)state;
    gp_cost_job c = model_of("{\"n_particles\": \"many\", \"protocol\": {\"method\": \"VI\"}}");
    assert_true(c.steps == 0 && c.seconds == 0 && c.tau == 0);
    assert_int_equal(c.method, -1);
    gp_cost_model(NULL, 1, &c);
    assert_true(c.seconds == 0);
    gp_cost_fit f;
    memset(&f, 0, sizeof f);
    gp_cost_estimate(&f, NULL, 1, &c);
    assert_true(c.seconds == 0);
}

static const char done_I[] = JOB(100, 1.0, "{\"method\": \"I\", \"pressure\": 1e-2}", "");
static const char done_III[] = JOB(100, 0.1, "{\"method\": \"III\", \"p_initial\": 0.1, \"pressure\": 1e-2, \"cycles\": 3}", "");

/* A done job of another build or host counts for the steps, not the speed. */
static void test_speed_comes_from_done_jobs_of_this_build_only(void **state)
{
    (void)state;
    cJSON *job = cJSON_Parse(done_I);
    gp_cost_job m;
    gp_cost_model(job, 1, &m);
    gp_cost_fit f;
    memset(&f, 0, sizeof f);
    long long n;
    gp_cost_fit_add(&f, job, m.steps, 100 * m.seconds, 1, 0); /* another build, 100 times slower */
    assert_true(gp_cost_speed_factor(&f, &n) == 1.0);
    assert_int_equal(n, 0);
    assert_true(fabs(gp_cost_steps_factor(&f, 0, &n) - 1.0) < 1e-12);
    assert_int_equal(n, 1);
    gp_cost_fit_add(&f, job, m.steps, 3 * m.seconds, 1, 1); /* this build, 3 times slower */
    assert_true(fabs(gp_cost_speed_factor(&f, &n) - 3.0) < 1e-9);
    assert_int_equal(n, 1);
    gp_cost_job e;
    gp_cost_estimate(&f, job, 1, &e);
    assert_true(fabs(e.seconds - 3 * m.seconds) < 1e-9 * m.seconds);
    assert_true(fabs(e.steps - m.steps) < 1e-6);
    /* without seconds or steps a result says nothing */
    gp_cost_fit_add(&f, job, 0, m.seconds, 1, 1);
    gp_cost_fit_add(&f, job, m.steps, 0, 1, 1);
    assert_true(fabs(gp_cost_speed_factor(&f, &n) - 3.0) < 1e-9);
    assert_int_equal(n, 1);
    cJSON_Delete(job);
}

/* The steps are fitted per method: method I's done jobs do not change III's. */
static void test_steps_are_fitted_per_method(void **state)
{
    (void)state;
    cJSON *one = cJSON_Parse(done_I), *three = cJSON_Parse(done_III);
    gp_cost_job m1, m3;
    gp_cost_model(one, 1, &m1);
    gp_cost_model(three, 1, &m3);
    gp_cost_fit f;
    memset(&f, 0, sizeof f);
    /* twice the steps, at the model's speed per step */
    gp_cost_fit_add(&f, one, 2 * m1.steps, 0.05 + 2 * (m1.seconds - 0.05), 1, 1);
    long long n;
    assert_true(fabs(gp_cost_steps_factor(&f, 0, &n) - 2.0) < 1e-9);
    assert_int_equal(n, 1);
    assert_true(gp_cost_steps_factor(&f, 2, &n) == 1.0);
    assert_int_equal(n, 0);
    assert_true(fabs(gp_cost_speed_factor(&f, NULL) - 1.0) < 1e-9);
    gp_cost_job e1, e3;
    gp_cost_estimate(&f, one, 1, &e1);
    gp_cost_estimate(&f, three, 1, &e3);
    assert_true(fabs(e1.steps - 2 * m1.steps) < 1e-6);
    assert_true(fabs(e1.seconds - (0.05 + 2 * (m1.seconds - 0.05))) < 1e-9);
    assert_true(fabs(e3.steps - m3.steps) < 1e-6 && fabs(e3.seconds - m3.seconds) < 1e-9);
    cJSON_Delete(one);
    cJSON_Delete(three);
}

GP_TEST_MAIN("cost", make_dir, NULL,
             cmocka_unit_test(test_steps_of_method_I_within_2x_of_the_solver),
             cmocka_unit_test(test_steps_of_a_held_stage_within_2x_of_the_solver),
             cmocka_unit_test(test_steps_of_method_III_within_2x_of_the_solver),
             cmocka_unit_test(test_holds_lengthen_the_stage),
             cmocka_unit_test(test_lower_pressure_and_more_particles_cost_more),
             cmocka_unit_test(test_unreadable_job_costs_nothing),
             cmocka_unit_test(test_speed_comes_from_done_jobs_of_this_build_only),
             cmocka_unit_test(test_steps_are_fitted_per_method))
