/* test_governor: the thread-count rule (solver/governor.h) on step times the
 * test chooses, and the threads "auto" rule (solver/include/gp_threads.h)
 * either side of its threshold.
 * That a change of count changes no number is test_determinism's. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include "test_main.h"

#include "governor.h"
#include "particles.h"
#include "lmp_compare.h"
#include "run_capture.h"

/* A machine on which a step takes one_thread seconds on one thread and
 * many seconds on the governor's threads: runs the governor from clock time
 * *now for `seconds`, and returns the fraction of those steps on one thread
 * (*n_steps, when not NULL, gets their number). */
static double run_for_steps(gp_governor *g, double *now, double seconds, double one_thread, double many,
                            long *n_steps)
{
    long steps = 0, on_one = 0;
    const double end = *now + seconds;
    while (*now < end) {
        int t = gp_governor_step_begin(g, *now);
        *now += t == 1 ? one_thread : many;
        gp_governor_step_end(g, *now);
        steps++;
        on_one += t == 1;
    }
    if (n_steps)
        *n_steps = steps;
    return (double)on_one / (double)steps;
}

static double run_for(gp_governor *g, double *now, double seconds, double one_thread, double many)
{
    return run_for_steps(g, now, seconds, one_thread, many, NULL);
}

/* A quiet machine: two threads 1.8x as fast.  The run stays on them; it
 * tries one thread after the first window, then ever more rarely, so that
 * in a minute it spends well under 1 % of its steps there. */
static void test_threads_that_pay_are_kept(void **state)
{
    (void)state;
    gp_governor g;
    double now = 100.0;
    gp_governor_init(&g, 2, now);
    assert_int_equal(gp_governor_step_begin(&g, now), 2);
    double on_one = run_for(&g, &now, 60.0, 1.8e-3, 1e-3);
    printf("  quiet: %.2f %% of the steps on one thread, %ld changes in 60 s\n", 100.0 * on_one, g.changes);
    assert_int_equal(g.best, 2);
    assert_true(on_one < 0.01);
    assert_true(g.interval == GP_GOVERNOR_MAX_INTERVAL);
    /* Tries at 1 s, then 2, 4, 8, 16, 16 s apart: about 6 in a minute, each
     * two changes. */
    assert_true(g.changes >= 8 && g.changes <= 16);
}

/* A loaded machine: two threads 4x slower than one (each waits at every
 * fork-join for the other, descheduled).  The run is on one thread after its
 * first window and try, and its tries of two cost little. */
static void test_threads_that_hurt_are_dropped(void **state)
{
    (void)state;
    gp_governor g;
    double now = 0.0;
    gp_governor_init(&g, 2, now);
    run_for(&g, &now, 1.3, 1e-3, 4e-3);
    assert_int_equal(g.best, 1);
    assert_int_equal(gp_governor_step_begin(&g, now), 1);
    double on_one = run_for(&g, &now, 60.0, 1e-3, 4e-3);
    printf("  loaded: %.2f %% of the steps on one thread in 60 s\n", 100.0 * on_one);
    assert_true(on_one > 0.995);
    assert_int_equal(g.best, 1);
}

/* The cost of the whole run on the loaded machine, start included: at most
 * a few percent over one thread throughout (the bound is 25 %). */
static void test_a_loaded_run_costs_little_more_than_one_thread(void **state)
{
    (void)state;
    gp_governor g;
    double now = 0.0;
    gp_governor_init(&g, 2, now);
    long steps;
    run_for_steps(&g, &now, 30.0, 1e-3, 4e-3, &steps);
    double one_thread_time = (double)steps * 1e-3;
    printf("  loaded, 30 s: %.3f of the one-thread time\n", now / one_thread_time);
    assert_true(now / one_thread_time < 1.05);
}

/* Cores that free up: threads again within an interval of it. */
static void test_threads_come_back_when_the_cores_free_up(void **state)
{
    (void)state;
    gp_governor g;
    double now = 0.0;
    gp_governor_init(&g, 4, now);
    run_for(&g, &now, 100.0, 1e-3, 4e-3);
    assert_int_equal(g.best, 1);
    const double freed = now;
    while (gp_governor_step_begin(&g, now) == 1 && now < freed + 60.0) {
        now += 1e-3;
        gp_governor_step_end(&g, now);
    }
    printf("  back on 4 threads %.1f s after the cores freed up\n", now - freed);
    assert_true(now - freed <= GP_GOVERNOR_MAX_INTERVAL + 2 * GP_GOVERNOR_WINDOW);
    run_for(&g, &now, 1.0, 1e-3, 0.3e-3);
    assert_int_equal(g.best, 4);
    assert_int_equal(gp_governor_step_begin(&g, now), 4);
}

/* Threads only when GP_GOVERNOR_GAIN faster: 3 % faster is not worth it. */
static void test_a_marginal_gain_is_not_worth_threads(void **state)
{
    (void)state;
    gp_governor g;
    double now = 0.0;
    gp_governor_init(&g, 2, now);
    run_for(&g, &now, 1.5, 1.03e-3, 1e-3); /* past the first try at 1 s */
    assert_int_equal(g.best, 1);
}

/* The test schedule alternates every `period` steps, whatever the times. */
static void test_the_alternate_schedule(void **state)
{
    (void)state;
    gp_governor g;
    gp_governor_init_alternate(&g, 3, 4);
    int seen[12];
    for (int k = 0; k < 12; k++) {
        seen[k] = gp_governor_step_begin(&g, 0.0);
        gp_governor_step_end(&g, 1.0);
    }
    const int want[12] = {3, 3, 3, 3, 1, 1, 1, 1, 3, 3, 3, 3};
    assert_memory_equal(seen, want, sizeof want);
}

static void test_governor_from_the_environment(void **state)
{
    (void)state;
    gp_governor g;
    char err[128];
    unsetenv("GRANPACK_GOVERNOR");
    assert_int_equal(gp_governor_from_env(&g, 2, err, sizeof err), 1);
    assert_int_equal(g.mode, GP_GOVERN_ADAPT);
    assert_int_equal(gp_governor_from_env(&g, 1, err, sizeof err), 0); /* one thread: nothing to govern */
    setenv("GRANPACK_GOVERNOR", "off", 1);
    assert_int_equal(gp_governor_from_env(&g, 2, err, sizeof err), 0);
    setenv("GRANPACK_GOVERNOR", "alternate:5", 1);
    assert_int_equal(gp_governor_from_env(&g, 2, err, sizeof err), 1);
    assert_int_equal(g.mode, GP_GOVERN_ALTERNATE);
    assert_int_equal(g.period, 5);
    const char *bad[] = {"alternate:0", "alternate:", "alternate:2x", "fast"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        setenv("GRANPACK_GOVERNOR", bad[k], 1);
        err[0] = '\0';
        assert_int_equal(gp_governor_from_env(&g, 2, err, sizeof err), -1);
        assert_non_null(strstr(err, "GRANPACK_GOVERNOR"));
    }
    unsetenv("GRANPACK_GOVERNOR");
}

/* threads "auto": one below GP_PARALLEL_MIN particles, whatever the cores;
 * above, one per GP_AUTO_PARTICLES_PER_THREAD, capped by the cores and by
 * GP_AUTO_MAX_THREADS. */
static void test_threads_auto_either_side_of_the_threshold(void **state)
{
    (void)state;
    assert_int_equal(GP_PARALLEL_MIN, 2048); /* the numbers below are for it */
    assert_int_equal(gp_threads_auto(200, 16), 1);
    assert_int_equal(gp_threads_auto(GP_PARALLEL_MIN - 1, 16), 1);
    assert_int_equal(gp_threads_auto(GP_PARALLEL_MIN, 16), 2);
    assert_int_equal(gp_threads_auto(GP_PARALLEL_MIN, 1), 1);
    assert_int_equal(gp_threads_auto(4000, 16), 3);
    assert_int_equal(gp_threads_auto(4000, 2), 2);
    assert_int_equal(gp_threads_auto(32000, 16), GP_AUTO_MAX_THREADS);
    assert_int_equal(gp_threads_auto(32000, 4), 4);
    assert_true(gp_cores_available() >= 1);
}

/* granpack-solve --threads auto on spheres either side of the threshold:
 * the validation mode's summary names the count the rule gives. */
static void test_solver_threads_auto(void **state)
{
    (void)state;
    char dir[256];
    assert_int_equal(gp_test_tempdir(dir, sizeof dir), 0);
    const int sizes[] = {GP_PARALLEL_MIN - 48, GP_PARALLEL_MIN + 52};
    for (int k = 0; k < 2; k++) {
        const int n = sizes[k];
        char data[512], out[4096], want[64];
        snprintf(data, sizeof data, "%s/lattice%d.data", dir, n);
        FILE *f = fopen(data, "w");
        assert_non_null(f);
        const int side = 14; /* 14^3 = 2744 sites, spacing 1.2: no contacts */
        fprintf(f, "lattice\n\n%d atoms\n1 atom types\n\n0 %g xlo xhi\n0 %g ylo yhi\n0 %g zlo zhi\n\nAtoms # sphere\n\n",
                n, 1.2 * side, 1.2 * side, 1.2 * side);
        for (int i = 0; i < n; i++)
            fprintf(f, "%d 1 1 1.9098593171027443 %g %g %g\n", i + 1, 1.2 * (i % side) + 0.6,
                    1.2 * (i / side % side) + 0.6, 1.2 * (i / (side * side)) + 0.6);
        assert_int_equal(fclose(f), 0);
        char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", data, "--steps", "2", "--threads", "auto", NULL};
        int rc = gp_test_run_stdout(argv, out, sizeof out);
        assert_int_equal(rc, 0);
        const int expect = gp_threads_auto(n, gp_cores_available());
        snprintf(want, sizeof want, "path, %d threads", expect);
        printf("  N = %d, %d cores: %d threads\n", n, gp_cores_available(), expect);
        if (!strstr(out, want))
            printf("  no \"%s\" in: %s\n", want, out);
        assert_non_null(strstr(out, want));
    }
}

GP_TEST_MAIN("governor", NULL, NULL,
             cmocka_unit_test(test_threads_that_pay_are_kept),
             cmocka_unit_test(test_threads_that_hurt_are_dropped),
             cmocka_unit_test(test_a_loaded_run_costs_little_more_than_one_thread),
             cmocka_unit_test(test_threads_come_back_when_the_cores_free_up),
             cmocka_unit_test(test_a_marginal_gain_is_not_worth_threads),
             cmocka_unit_test(test_the_alternate_schedule),
             cmocka_unit_test(test_governor_from_the_environment),
             cmocka_unit_test(test_threads_auto_either_side_of_the_threshold),
             cmocka_unit_test(test_solver_threads_auto))
