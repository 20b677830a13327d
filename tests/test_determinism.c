/* test_determinism: the same numbers, bit for bit, on 1, 2 and 3 threads and
 * on every instruction-set path of the pair kernel (GRANPACK_ISA); a path
 * this CPU lacks is skipped, and said so.
 *
 * The dumps' system is large enough that every blocked sum has many
 * blocks (256 particles per kinetic and per virial block: with two or
 * three, a reduction that groups by thread would still happen to group
 * alike, and this test would miss it),
 * the particles are re-sorted at neighbour rebuilds, and pairs come into and
 * out of contact, so that each place where threads or vector lanes could
 * change an order is crossed.  The dumps use kt = 0.7 and the job kt = 1,
 * for both ways the kernel divides by kt.  Where each thread's share of the
 * particles ends follows the threads' measured speeds; a third test moves
 * those ends at every step and requires the same numbers. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include "test_main.h"
#include <cjson/cJSON.h>
#include <gsl/gsl_rng.h>

#include "isa.h"
#include "lmp_compare.h"
#include "run_capture.h"
#include "sim_fixture.h"
#include "solve_job.h"

static char dir[256];

static int setup(void **state)
{
    (void)state;
    return gp_test_tempdir(dir, sizeof dir);
}

/* N unit spheres at random (overlapping) positions in a cube at volume
 * fraction phi, with random velocities: a violent start, so that contacts
 * form and break and the list is rebuilt. */
static void write_random_data(const char *path, int n, double phi, unsigned long seed)
{
    double side = cbrt(n * M_PI / 6.0 / phi);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, seed);
    fprintf(f, "random spheres\n\n%d atoms\n1 atom types\n\n0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n"
               "0.5 -0.25 0.75 xy xz yz\n\nAtoms # sphere\n\n", n, side, side, side);
    for (int i = 0; i < n; i++)
        fprintf(f, "%d 1 1 %.17g %.17g %.17g %.17g\n", i + 1, 6.0 / M_PI, side * gsl_rng_uniform(rng),
                side * gsl_rng_uniform(rng), side * gsl_rng_uniform(rng));
    fprintf(f, "\nVelocities\n\n");
    for (int i = 0; i < n; i++)
        fprintf(f, "%d %.17g %.17g %.17g %.17g %.17g %.17g\n", i + 1, 0.1 * (gsl_rng_uniform(rng) - 0.5),
                0.1 * (gsl_rng_uniform(rng) - 0.5), 0.1 * (gsl_rng_uniform(rng) - 0.5),
                0.2 * (gsl_rng_uniform(rng) - 0.5), 0.2 * (gsl_rng_uniform(rng) - 0.5),
                0.2 * (gsl_rng_uniform(rng) - 0.5));
    gsl_rng_free(rng);
    assert_int_equal(fclose(f), 0);
}

static const gp_isa paths[] = {GP_ISA_SCALAR, GP_ISA_AVX2, GP_ISA_AVX512};
enum { N_PATHS = sizeof paths / sizeof paths[0] };

static int usable(gp_isa isa)
{
    if (gp_isa_supported(isa))
        return 1;
    printf("  SKIPPED: this CPU cannot run the %s path; it is not compared\n", gp_isa_name(isa));
    return 0;
}

/* Runs argv with GRANPACK_ISA set; asserts exit 0. */
static void run_with_isa(char *const argv[], gp_isa isa)
{
    char err[4096];
    setenv("GRANPACK_ISA", gp_isa_name(isa), 1);
    int rc = gp_test_run_stderr(argv, err, sizeof err);
    unsetenv("GRANPACK_ISA");
    if (rc != 0)
        fprintf(stderr, "%s", err);
    assert_int_equal(rc, 0);
}

/* The thread counts of the dumps' runs; the last changes between 2 and 1
 * every 7 steps (GRANPACK_GOVERNOR, governor.h), so that granpack-solve's
 * own switching is compared too. */
static const struct {
    int threads;
    const char *governor;
} counts[] = {{1, NULL}, {2, NULL}, {3, NULL}, {2, "alternate:7"}};
enum { N_COUNTS = sizeof counts / sizeof counts[0] };

/* Validation mode: every position, velocity, angular velocity, force and
 * torque of every dumped step, and the thermo rows (box, pressure tensor). */
static void test_dumps_are_identical_on_any_thread_count_and_path(void **state)
{
    (void)state;
    char data[512];
    snprintf(data, sizeof data, "%s/random.data", dir);
    write_random_data(data, 17000, 0.55, 7);
    char *want_dump = NULL, *want_thermo = NULL;
    int runs = 0;
    for (int k = 0; k < N_PATHS; k++) {
        if (!usable(paths[k]))
            continue;
        for (int v = 0; v < N_COUNTS; v++) {
            const int threads = counts[v].threads;
            char dump[512], thermo[512], nt[16];
            snprintf(dump, sizeof dump, "%s/run.dump", dir);
            snprintf(thermo, sizeof thermo, "%s/run.thermo", dir);
            snprintf(nt, sizeof nt, "%d", threads);
            char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", data, "--steps", "100", "--stress", "tri",
                            "--pressure", "1e-2", "--drag", "1", "--friction", "0.3", "--kt", "0.7", "--dump", dump,
                            "--dump-every", "50", "--thermo", thermo, "--threads", nt, NULL};
            if (counts[v].governor)
                setenv("GRANPACK_GOVERNOR", counts[v].governor, 1);
            run_with_isa(argv, paths[k]);
            unsetenv("GRANPACK_GOVERNOR");
            char *d = gp_test_slurp(dump), *t = gp_test_slurp(thermo);
            assert_non_null(d);
            assert_non_null(t);
            if (!want_dump) {
                want_dump = d, want_thermo = t;
            } else {
                if (strcmp(d, want_dump) != 0 || strcmp(t, want_thermo) != 0)
                    printf("  %s path, %d threads%s%s: differs from the first run\n", gp_isa_name(paths[k]), threads,
                           counts[v].governor ? ", GRANPACK_GOVERNOR=" : "",
                           counts[v].governor ? counts[v].governor : "");
                assert_string_equal(d, want_dump);
                assert_string_equal(t, want_thermo);
                free(d);
                free(t);
            }
            runs++;
        }
    }
    printf("  %d runs (paths x 1, 2, 3 threads, and 2 and 1 alternately) gave the same dump and thermo, bit for "
           "bit\n", runs);
    assert_true(runs >= N_COUNTS);
    free(want_dump);
    free(want_thermo);
}

/* Job mode: every number of every state of a two-cycle method III job (its
 * 300 particles are one block of each sum: the dumps above cross blocks). */
static void test_results_are_identical_on_any_thread_count_and_path(void **state)
{
    (void)state;
    const char *job = "{\"n_particles\": 300, \"seed\": 5, \"friction\": 0.3,"
                      " \"barostat\": {\"pdamp\": 2.25, \"drag\": 1, \"stress\": \"tri\"},"
                      " \"protocol\": {\"method\": \"III\", \"p_initial\": 1e-1, \"pressure\": 1e-2,"
                      " \"cycles\": 2}}";
    char *want = NULL;
    int runs = 0;
    for (int k = 0; k < N_PATHS; k++) {
        if (!usable(paths[k]))
            continue;
        for (int threads = 1; threads <= 3; threads++) {
            char nt[16];
            snprintf(nt, sizeof nt, "%d", threads);
            const char *const extra[] = {"--threads", nt, NULL};
            cJSON *r = NULL;
            char err[4096];
            setenv("GRANPACK_ISA", gp_isa_name(paths[k]), 1);
            int rc = gp_test_solve(dir, "job", job, extra, &r, err, sizeof err);
            unsetenv("GRANPACK_ISA");
            if (rc != 0)
                fprintf(stderr, "%s", err);
            assert_int_equal(rc, 0);
            assert_non_null(r);
            char *states = cJSON_PrintUnformatted(cJSON_GetObjectItem(r, "states"));
            cJSON_Delete(r);
            if (!want) {
                want = states;
                assert_non_null(strstr(want, "\"phi\""));
            } else {
                assert_string_equal(states, want);
                free(states);
            }
            runs++;
        }
    }
    printf("  %d runs (paths x 1, 2, 3 threads) gave the same states, bit for bit\n", runs);
    free(want);
}

/* Every per-particle number of s, and its box and virial, equal bit for
 * bit to those of ref. */
static void assert_same_state(const gp_sim *s, const gp_sim *ref, int step)
{
    const gp_particles *p = &s->p, *q = &ref->p;
    const double *a[] = {p->x, p->y, p->z, p->vx, p->vy, p->vz, p->wx, p->wy, p->wz, p->fx, p->fy, p->fz,
                         p->tx, p->ty, p->tz};
    const double *b[] = {q->x, q->y, q->z, q->vx, q->vy, q->vz, q->wx, q->wy, q->wz, q->fx, q->fy, q->fz,
                         q->tx, q->ty, q->tz};
    for (size_t k = 0; k < sizeof a / sizeof a[0]; k++)
        if (memcmp(a[k], b[k], (size_t)p->n * sizeof(double)) != 0) {
            printf("  step %d: field %zu differs on %d threads\n", step, k, s->threads);
            fail();
        }
    assert_memory_equal(s->box.h, ref->box.h, sizeof s->box.h);
    assert_memory_equal(s->virial, ref->virial, sizeof s->virial);
}

/* `count` copies of one compressing start: n spheres at random positions
 * (phi 0.55) with random velocities, re-sorted at rebuilds, barostatted at
 * 0.05 with drag 1, set up; sims[k] on threads[k]. */
static void random_compressing_start(gp_sim *sims, int count, int n, unsigned long seed, const int *threads)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, seed);
    const double side = cbrt(n * M_PI / 6.0 / 0.55);
    for (int k = 0; k < count; k++) {
        gp_test_sim_init(&sims[k], n, side, 0.5, 0.3, 0.02);
        sims[k].keep_order = 0; /* re-sorted at rebuilds, as jobs are */
        sims[k].threads = threads[k];
    }
    for (int i = 0; i < n; i++) {
        const double v[9] = {side * gsl_rng_uniform(rng), side * gsl_rng_uniform(rng), side * gsl_rng_uniform(rng),
                             0.1 * (gsl_rng_uniform(rng) - 0.5), 0.1 * (gsl_rng_uniform(rng) - 0.5),
                             0.1 * (gsl_rng_uniform(rng) - 0.5), 0.2 * (gsl_rng_uniform(rng) - 0.5),
                             0.2 * (gsl_rng_uniform(rng) - 0.5), 0.2 * (gsl_rng_uniform(rng) - 0.5)};
        for (int k = 0; k < count; k++) {
            gp_particles *p = &sims[k].p;
            p->x[i] = v[0], p->y[i] = v[1], p->z[i] = v[2], p->vx[i] = v[3], p->vy[i] = v[4];
            p->vz[i] = v[5], p->wx[i] = v[6], p->wy[i] = v[7], p->wz[i] = v[8];
        }
    }
    for (int k = 0; k < count; k++) {
        sims[k].barostat_on = 1;
        gp_barostat_init(&sims[k].baro, GP_STRESS_TRI, 0.05, 1.0, 1.0, 0.02, n, &sims[k].box);
        assert_int_equal(gp_sim_setup(&sims[k]), GP_SIM_OK);
    }
    gsl_rng_free(rng);
}

/* The threads' shares (the near list's parts) cut anew, at random block
 * boundaries, before every step of a compressing, re-sorting 5000-sphere
 * start on 2 and 3 threads: the same numbers as one thread at every step. */
static void test_moving_the_thread_shares_changes_no_number(void **state)
{
    (void)state;
    enum { N = 5000, STEPS = 60 };
    gp_sim sims[3];
    random_compressing_start(sims, 3, N, 21, (const int[]){1, 2, 3});
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 121);
    int cuts[STEPS], distinct = 0;
    for (int step = 0; step < STEPS; step++) {
        for (int k = 1; k < 3; k++) {
            gp_near *nl = &sims[k].contacts.near;
            for (int t = 0; t <= k; t++)
                nl->part_speed[t] = 0.1 + 3.0 * gsl_rng_uniform(rng);
            nl->evals = 0; /* these speeds, not measured ones */
            nl->relayout = 1;
        }
        for (int k = 0; k < 3; k++)
            assert_int_equal(gp_sim_step(&sims[k]), GP_SIM_OK);
        for (int k = 1; k < 3; k++) {
            assert_int_equal(sims[k].contacts.near.parts, k + 1);
            assert_same_state(&sims[k], &sims[0], step);
        }
        cuts[step] = sims[1].contacts.near.part_start[1];
        int seen = 0;
        for (int e = 0; e < step; e++)
            seen = seen || cuts[e] == cuts[step];
        distinct += !seen;
    }
    printf("  %d steps, %d different cuts on 2 threads, %ld rebuilds: the same numbers as one thread\n", STEPS,
           distinct, sims[0].rebuilds);
    assert_true(distinct >= 10);
    assert_true(sims[0].rebuilds >= 2);
    for (int k = 0; k < 3; k++)
        gp_sim_free(&sims[k]);
    gsl_rng_free(rng);
}

/* The thread count changed between steps, as the governor (governor.h)
 * does on a loaded machine: 2 and 1 alternately every 3 steps, 3 and 1 every
 * 5 (the near list keeps the layout of the most threads), and 2 and 1 every 4
 * set by hand (each change lays the near list out anew: before the
 * histories went back to the neighbour list first, the first step on one
 * thread after two lost the contacts' shear histories), on a compressing,
 * re-sorting 5000-sphere start: the same numbers as one thread at every
 * step. */
static void test_switching_the_thread_count_mid_run_changes_no_number(void **state)
{
    (void)state;
    enum { N = 5000, STEPS = 60 };
    gp_sim sims[4];
    gp_governor governors[3];
    random_compressing_start(sims, 4, N, 22, (const int[]){1, 2, 3, 2});
    gp_governor_init_alternate(&governors[1], 2, 3);
    gp_governor_init_alternate(&governors[2], 3, 5);
    sims[1].governor = &governors[1];
    sims[2].governor = &governors[2];
    int seen[4][4] = {{0}}, layouts = 0;
    for (int step = 0; step < STEPS; step++) {
        sims[3].threads = step / 4 % 2 ? 1 : 2;
        for (int k = 0; k < 4; k++) {
            const int parts = sims[k].contacts.near.parts;
            assert_int_equal(gp_sim_step(&sims[k]), GP_SIM_OK);
            seen[k][sims[k].threads] = 1;
            if (k == 3)
                layouts += sims[k].contacts.near.parts != parts;
        }
        for (int k = 1; k < 4; k++)
            assert_same_state(&sims[k], &sims[0], step);
        /* the governed runs keep the layout of their most threads */
        assert_int_equal(sims[1].contacts.near.parts, 2);
        assert_int_equal(sims[2].contacts.near.parts, 3);
    }
    printf("  %d steps, %ld and %ld changes of the thread count, %ld rebuilds: the same numbers as one thread\n",
           STEPS, governors[1].changes, governors[2].changes, sims[0].rebuilds);
    /* Both counts of each schedule ran, on a list rebuilt meanwhile. */
    assert_true(seen[1][1] && seen[1][2] && seen[2][1] && seen[2][3] && seen[3][1] && seen[3][2]);
    assert_true(layouts >= 10); /* the run set by hand was laid out anew at its changes */
    assert_true(governors[1].changes >= 19 && governors[2].changes >= 11);
    assert_true(sims[0].rebuilds >= 2);
    for (int k = 0; k < 4; k++)
        gp_sim_free(&sims[k]);
}

GP_TEST_MAIN("determinism", setup, NULL,
             cmocka_unit_test(test_dumps_are_identical_on_any_thread_count_and_path),
             cmocka_unit_test(test_results_are_identical_on_any_thread_count_and_path),
             cmocka_unit_test(test_moving_the_thread_shares_changes_no_number),
             cmocka_unit_test(test_switching_the_thread_count_mid_run_changes_no_number))
