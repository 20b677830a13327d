/* test_hardening: hostile or unusual input read safely: LAMMPS data files
 * with image flags (as write_data writes them).  The overflows these guard
 * against show under -fsanitize=address. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>

#include "integrate.h"
#include "lammps_io.h"
#include "lmp_compare.h"
#include "run_capture.h"
#include "solve_job.h"

static char dir[256];

static int make_dir(void **state)
{
    (void)state;
    return gp_test_tempdir(dir, sizeof dir);
}

/* --- LAMMPS data files ---------------------------------------------------- */

/* A write_data file (atom_style sphere: id type diameter density x y z ix iy
 * iz) of a tilted cell, with nonzero image flags and positions outside the
 * cell (read_data accepts and wraps them). */
static const char IMAGE_DATA[] =
    "LAMMPS data file via write_data, version 29 Sep 2021, timestep = 0\n"
    "\n"
    "3 atoms\n"
    "1 atom types\n"
    "\n"
    "0 4 xlo xhi\n"
    "0 4 ylo yhi\n"
    "0 4 zlo zhi\n"
    "0.5 0.3 0.2 xy xz yz\n"
    "\n"
    "Atoms # sphere\n"
    "\n"
    "2 1 0.8 2 -1.5 2.5 3 -1 0 2\n"
    "1 1 1 1 5.25 1 1 1 -2 3\n"
    "3 1 1 1 1 -0.5 9 0 0 -7\n"
    "\n"
    "Velocities\n"
    "\n"
    "1 0.1 0.2 0.3 0.4 0.5 0.6\n"
    "2 -0.1 -0.2 -0.3 0 0 0\n"
    "3 0 0 0 1 2 3\n";

/* IMAGE_DATA's atoms 1, 2, 3 wrapped into the cell (worked out by hand;
 * LAMMPS read_data + write_data gives the same). */
static const double WRAPPED[3][3] = {{1.25, 1.0, 1.0}, {2.5, 2.5, 3.0}, {0.9, 3.1, 1.0}};

static void write_file(const char *name, const char *text, char *path, size_t len)
{
    snprintf(path, len, "%s/%s", dir, name);
    gp_test_write_text(path, text);
}

/* Reads a data file and wraps it as the solver's setup does. */
static void read_and_wrap(const char *path, gp_sim *s)
{
    char err[512];
    memset(s, 0, sizeof *s);
    int rc = gp_lammps_read_data(path, &s->box, &s->p, err, sizeof err);
    if (rc)
        printf("  %s\n", err);
    assert_int_equal(rc, 0);
    gp_sim_wrap(s);
}

static void assert_wrapped(const gp_sim *s)
{
    assert_int_equal(s->p.n, 3);
    for (int i = 0; i < 3; i++) {
        assert_int_equal(s->p.id[i], i + 1);
        assert_true(fabs(s->p.x[i] - WRAPPED[i][0]) < 1e-12);
        assert_true(fabs(s->p.y[i] - WRAPPED[i][1]) < 1e-12);
        assert_true(fabs(s->p.z[i] - WRAPPED[i][2]) < 1e-12);
    }
}

static void test_data_file_with_image_flags_reads_positions(void **state)
{
    (void)state;
    char path[512], err[512];
    write_file("images.data", IMAGE_DATA, path, sizeof path);
    gp_box box;
    gp_particles p;
    memset(&p, 0, sizeof p);
    int rc = gp_lammps_read_data(path, &box, &p, err, sizeof err);
    if (rc)
        printf("  %s\n", err);
    assert_int_equal(rc, 0);
    /* x as written, sorted by id; the image flags change nothing else. */
    assert_int_equal(p.n, 3);
    double x[3][3] = {{5.25, 1, 1}, {-1.5, 2.5, 3}, {1, -0.5, 9}};
    double d[3] = {1, 0.8, 1};
    double v[3][6] = {{0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, {-0.1, -0.2, -0.3, 0, 0, 0}, {0, 0, 0, 1, 2, 3}};
    for (int i = 0; i < 3; i++) {
        assert_int_equal(p.id[i], i + 1);
        assert_true(p.x[i] == x[i][0] && p.y[i] == x[i][1] && p.z[i] == x[i][2]);
        assert_true(p.radius[i] == 0.5 * d[i]);
        assert_true(p.vx[i] == v[i][0] && p.vy[i] == v[i][1] && p.vz[i] == v[i][2]);
        assert_true(p.wx[i] == v[i][3] && p.wy[i] == v[i][4] && p.wz[i] == v[i][5]);
    }
    assert_true(box.xy == 0.5 && box.xz == 0.3 && box.yz == 0.2);
    gp_particles_free(&p);
    /* Setup wraps them into the cell, where LAMMPS read_data puts them. */
    gp_sim s;
    read_and_wrap(path, &s);
    assert_wrapped(&s);
    gp_sim_free(&s);
}

/* lmp reads IMAGE_DATA and writes it back with write_data (wrapped x and
 * adjusted image flags): granpack reads that file to the same packing. */
static void test_data_file_written_by_lmp_reads_positions(void **state)
{
    (void)state;
    if (!gp_test_have_lmp()) {
        printf("  lmp not on PATH\n");
        skip();
    }
    char in[512], out[600], input[512], log[600], script[2048];
    write_file("lmp_in.data", IMAGE_DATA, in, sizeof in);
    snprintf(out, sizeof out, "%s/lmp_out.data", dir);
    snprintf(log, sizeof log, "%s/lmp_out.log", dir);
    snprintf(script, sizeof script,
             "units lj\natom_style sphere\nboundary p p p\nread_data %s\nwrite_data %s\n", in, out);
    write_file("write_data.in", script, input, sizeof input);
    unlink(out);
    char *argv[] = {"lmp", "-in", input, "-log", "none", NULL};
    assert_int_equal(gp_test_run_program(argv, log), 0);
    /* The file has image flags on every atom line (10 columns). */
    char *text = gp_test_slurp(out);
    assert_non_null(text);
    char *atoms = strstr(text, "Atoms # sphere\n\n");
    assert_non_null(atoms);
    int columns = 0;
    for (char *q = atoms + 16; *q && *q != '\n'; q++)
        columns += (q == atoms + 16 || q[-1] == ' ') && *q != ' ';
    assert_int_equal(columns, 10);
    free(text);
    gp_sim s;
    read_and_wrap(out, &s);
    assert_wrapped(&s);
    gp_sim_free(&s);
}

static void assert_data_rejected(const char *name, const char *atom_line, const char *why)
{
    char text[4096], path[512], err[512];
    snprintf(text, sizeof text,
             "title\n\n1 atoms\n1 atom types\n0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\nAtoms # sphere\n\n%s\n",
             atom_line);
    write_file(name, text, path, sizeof path);
    gp_box box;
    gp_particles p;
    memset(&p, 0, sizeof p);
    assert_int_equal(gp_lammps_read_data(path, &box, &p, err, sizeof err), -1);
    printf("  %s\n", err);
    assert_null(strchr(err, '\n'));
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, why));
}

static void test_atom_lines_of_the_wrong_shape_are_rejected(void **state)
{
    (void)state;
    assert_data_rejected("eleven.data", "1 1 1 1 1 1 1 0 0 0 7", "atom line needs");
    assert_data_rejected("eight.data", "1 1 1 1 1 1 1 0", "atom line needs");
    assert_data_rejected("fractional_image.data", "1 1 1 1 1 1 1 0 0.5 0", "image flags must be integers");
    assert_data_rejected("huge_id.data", "1e300 1 1 1 1 1 1", "atom id");
    /* A line longer than the reader's buffer is refused, not read as two. */
    char line[2100];
    memset(line, ' ', sizeof line);
    memcpy(line + sizeof line - 16, "1 1 1 1 1 1 1", 14);
    assert_data_rejected("long_line.data", line, "line longer than");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_data_file_with_image_flags_reads_positions),
        cmocka_unit_test(test_data_file_written_by_lmp_reads_positions),
        cmocka_unit_test(test_atom_lines_of_the_wrong_shape_are_rejected),
    };
    return cmocka_run_group_tests_name("hardening", tests, make_dir, NULL);
}
