/* require.h: skip a test, loudly, while a program it needs is missing. */
#ifndef GP_TEST_REQUIRE_H
#define GP_TEST_REQUIRE_H

#include <stdio.h>

/* Skips the calling cmocka test unless ok, printing "SKIPPED test: what is
 * not on PATH; why" to stderr. */
#define GP_TEST_REQUIRE(what, ok, why)                                                          \
    do {                                                                                        \
        if (!(ok)) {                                                                            \
            fprintf(stderr, "SKIPPED %s: %s is not on PATH; %s\n", __func__, what, why);        \
            skip();                                                                             \
        }                                                                                       \
    } while (0)

/* The same for gnuplot (gp_plot_available, report/plot.h). */
#define REQUIRE_GNUPLOT() GP_TEST_REQUIRE("gnuplot", gp_plot_available(), "install gnuplot-nox (.ci/packages)")

#endif
