/* test_solve_cli: granpack-solve's validation mode rejects bad input with
 * one line naming the file or option and what is wrong, exit code 2. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include "test_main.h"

#include "lmp_compare.h"
#include "run_capture.h"

static char data_path[300];
static char dir[256];

static int make_valid_data(void **state)
{
    (void)state;
    if (gp_test_tempdir(dir, sizeof dir))
        return -1;
    snprintf(data_path, sizeof data_path, "%s/ok.data", dir);
    gp_test_lattice lat = {.cells = 3, .spacing = 1.2, .seed = 1};
    return gp_test_write_lattice(data_path, &lat);
}

static void expect_one_line_error(char *const argv[], const char *must_contain)
{
    char err[4096];
    int rc = gp_test_run_stderr(argv, err, sizeof err);
    printf("  -> exit %d: %s", rc, err);
    assert_int_equal(rc, 2);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, must_contain));
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_malformed_data_file_names_file_and_line(void **state)
{
    (void)state;
    char bad[320];
    snprintf(bad, sizeof bad, "%s/bad.data", dir);
    write_file(bad, "title\n\n2 atoms\n0 5 xlo xhi\n0 5 ylo yhi\n0 5 zlo zhi\n\nAtoms # sphere\n\n"
                    "1 1 1 1.9 1 1 1\n2 1 one 1.9 2 2 2\n");
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", bad, "--steps", "10", NULL};
    char where[340];
    snprintf(where, sizeof where, "%s:11:", bad);
    expect_one_line_error(argv, where);
}

static void test_truncated_data_file_is_rejected(void **state)
{
    (void)state;
    char bad[320];
    snprintf(bad, sizeof bad, "%s/short.data", dir);
    write_file(bad, "title\n\n3 atoms\n0 5 xlo xhi\n0 5 ylo yhi\n0 5 zlo zhi\n\nAtoms\n\n1 1 1 1.9 1 1 1\n");
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", bad, "--steps", "10", NULL};
    expect_one_line_error(argv, "after 1 of 3 atoms");
}

static void test_missing_data_file_is_rejected(void **state)
{
    (void)state;
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", "/nonexistent/x.data", "--steps", "1", NULL};
    expect_one_line_error(argv, "/nonexistent/x.data");
}

static void test_negative_pressure_is_rejected(void **state)
{
    (void)state;
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", data_path, "--steps", "10", "--pressure", "-1e-3", NULL};
    expect_one_line_error(argv, "--pressure");
}

static void test_unknown_stress_mode_is_rejected(void **state)
{
    (void)state;
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", data_path, "--steps", "10", "--stress", "triclinic",
                    NULL};
    expect_one_line_error(argv, "unknown stress mode");
}

static void test_valid_input_runs(void **state)
{
    (void)state;
    char dump[320];
    snprintf(dump, sizeof dump, "%s/ok.dump", dir);
    char *argv[] = {GP_BUILD_DIR "/granpack-solve", "--data", data_path, "--steps", "5", "--dump", dump, NULL};
    char err[1024];
    assert_int_equal(gp_test_run_stderr(argv, err, sizeof err), 0);
    assert_int_equal(access(dump, R_OK), 0);
}

GP_TEST_MAIN("solve_cli", make_valid_data, NULL,
             cmocka_unit_test(test_malformed_data_file_names_file_and_line),
             cmocka_unit_test(test_truncated_data_file_is_rejected),
             cmocka_unit_test(test_missing_data_file_is_rejected),
             cmocka_unit_test(test_negative_pressure_is_rejected),
             cmocka_unit_test(test_unknown_stress_mode_is_rejected),
             cmocka_unit_test(test_valid_input_runs))
