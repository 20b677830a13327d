/* test_lammps_stepwise: granpack-solve against lmp, step by step.
 *
 * 64 spheres on a jittered, tilted lattice (every sphere overlaps its
 * neighbours, across every periodic face), random velocities and spins,
 * mu = 0.1 so contacts slide; 200 steps at dt = 0.02, dumped every step by
 * both codes from the same data file.  Positions (minimum image),
 * velocities, angular velocities and the box must agree to 1e-10. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include "test_main.h"

#include "lmp_compare.h"
#include "solve_job.h"

#define AGREEMENT 1e-10

typedef struct {
    const char *stress;
    double drag, tilt_xy, pdamp;
    int expect_flip;
} stepwise_case;

static void run_case(const stepwise_case *c)
{
    if (!gp_test_have_lmp()) {
        printf("SKIPPED LOUDLY: lmp is not installed (apt-get install lammps); "
               "the step-by-step comparison with LAMMPS did not run\n");
        skip();
    }
    char dir[256], data[320], input[320], lmp_dump[320], gp_dump[320], log[320];
    assert_int_equal(gp_test_tempdir(dir, sizeof dir), 0);
    snprintf(data, sizeof data, "%s/system.data", dir);
    snprintf(input, sizeof input, "%s/in.lmp", dir);
    snprintf(lmp_dump, sizeof lmp_dump, "%s/lmp.dump", dir);
    snprintf(gp_dump, sizeof gp_dump, "%s/granpack.dump", dir);
    snprintf(log, sizeof log, "%s/lmp.log", dir);

    gp_test_lattice lat = {.cells = 4, .spacing = 0.9, .tilt = {c->tilt_xy, 0.1, -0.15}, .jitter = 0.03,
                           .speed = 0.1, .spin = 0.2, .seed = 7};
    assert_int_equal(gp_test_write_lattice(data, &lat), 0);
    gp_test_run_spec spec = {c->stress, 0.05, c->pdamp, c->drag, 0.1, 0.02, 200};
    assert_int_equal(gp_test_write_lmp_input(input, data, lmp_dump, &spec), 0);

    char *lmp_argv[] = {"lmp", "-in", input, "-log", "none", NULL};
    assert_int_equal(gp_test_run_program(lmp_argv, log), 0);

    char pdamp[32], drag[32];
    snprintf(pdamp, sizeof pdamp, "%.17g", c->pdamp);
    snprintf(drag, sizeof drag, "%.17g", c->drag);
    char *gp_argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", data, "--steps", "200", "--stress", (char *)c->stress,
                       "--pressure", "0.05", "--pdamp", pdamp, "--drag", drag, "--friction", "0.1",
                       "--dt", "0.02", "--dump", gp_dump, NULL};
    assert_int_equal(gp_test_run_program(gp_argv, NULL), 0);

    gp_test_dump_diff d;
    char err[256] = "";
    int rc = gp_test_compare_dumps(gp_dump, lmp_dump, &d, err, sizeof err);
    if (rc)
        fail_msg("%s", err);
    printf("  %s drag %g: %ld frames, max |dx| %.2e |dv| %.2e |dw| %.2e |dbox| %.2e, |P| %.1e%s\n", c->stress,
           c->drag, d.frames, d.pos, d.vel, d.omega, d.box, d.momentum, d.flipped ? ", tilt flipped" : "");
    assert_int_equal(d.frames, 201);
    assert_true(d.pos < AGREEMENT);
    assert_true(d.vel < AGREEMENT);
    assert_true(d.omega < AGREEMENT);
    assert_true(d.box < AGREEMENT);
    /* Zero net momentum stays zero to roundoff under the barostat. */
    assert_true(d.momentum < 1e-12);
    if (c->expect_flip)
        assert_true(d.flipped);

    /* Two threads: the same dump bit for bit, so the same bounds.  (64
     * spheres are below the size at which the step runs threaded at all,
     * so this guards the thread-count plumbing; test_determinism runs the
     * threaded passes.) */
    char gp_dump2[340];
    snprintf(gp_dump2, sizeof gp_dump2, "%s/granpack-2threads.dump", dir);
    char *gp_argv2[] = {GP_BUILD_DIR "/granpack-solve", "--data", data, "--steps", "200", "--stress", (char *)c->stress,
                        "--pressure", "0.05", "--pdamp", pdamp, "--drag", drag, "--friction", "0.1",
                        "--dt", "0.02", "--dump", gp_dump2, "--threads", "2", NULL};
    assert_int_equal(gp_test_run_program(gp_argv2, NULL), 0);
    char *one = gp_test_slurp(gp_dump), *two = gp_test_slurp(gp_dump2);
    assert_non_null(one);
    assert_non_null(two);
    assert_string_equal(one, two);
    free(one);
    free(two);
}

#define CASE(name, ...)                                   \
    static void name(void **state)                        \
    {                                                     \
        (void)state;                                      \
        static const stepwise_case c = {__VA_ARGS__};     \
        run_case(&c);                                     \
    }

CASE(test_tri_matches_lammps, "tri", 0.0, 0.2, 2.25, 0)
CASE(test_tri_with_drag_matches_lammps, "tri", 1.0, 0.2, 2.25, 0)
CASE(test_tri_couple_matches_lammps, "tri-couple", 0.0, 0.2, 2.25, 0)
CASE(test_tri_couple_with_drag_matches_lammps, "tri-couple", 1.0, 0.2, 2.25, 0)
CASE(test_ortho_matches_lammps, "ortho", 0.0, 0.2, 2.25, 0)
CASE(test_ortho_with_drag_matches_lammps, "ortho", 1.0, 0.2, 2.25, 0)
CASE(test_iso_matches_lammps, "iso", 0.0, 0.2, 2.25, 0)
CASE(test_iso_with_drag_matches_lammps, "iso", 1.0, 0.2, 2.25, 0)
/* A soft barostat on a box tilted near its limit: the xy tilt crosses
 * 0.6 Lx during the run and both codes flip it on the same step. */
CASE(test_run_across_tilt_flip_matches_lammps, "tri", 0.0, 0.45, 0.2, 1)

GP_TEST_MAIN("lammps_stepwise", NULL, NULL,
             cmocka_unit_test(test_tri_matches_lammps),
             cmocka_unit_test(test_tri_with_drag_matches_lammps),
             cmocka_unit_test(test_tri_couple_matches_lammps),
             cmocka_unit_test(test_tri_couple_with_drag_matches_lammps),
             cmocka_unit_test(test_ortho_matches_lammps),
             cmocka_unit_test(test_ortho_with_drag_matches_lammps),
             cmocka_unit_test(test_iso_matches_lammps),
             cmocka_unit_test(test_iso_with_drag_matches_lammps),
             cmocka_unit_test(test_run_across_tilt_flip_matches_lammps))
