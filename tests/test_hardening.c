/* test_hardening: hostile or unusual input read safely: LAMMPS data files
 * with image flags (as write_data writes them), and job keys and strings
 * full of control characters in one-line messages.  The overflows these
 * guard against show under -fsanitize=address. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>

#include "integrate.h"
#include "job.h"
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

/* --- one-line messages for keys and strings of control characters -------- */

#define JOB_HEAD                                                                                               \
    "{\"n_particles\": 60, \"seed\": 1, \"friction\": 0.2, \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}," \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.0, \"stress\": "
#define TRI JOB_HEAD "\"tri\"}"

/* A string of `prefix` letters, then `controls` U+0001, as JSON text. */
static void control_string(char *buf, size_t len, int prefix, int controls)
{
    size_t k = 0;
    for (int i = 0; i < prefix && k + 1 < len; i++)
        buf[k++] = 'a';
    for (int i = 0; i < controls && k + 7 < len; i++)
        k += (size_t)snprintf(buf + k, len - k, "\\u0001");
    buf[k] = '\0';
}

static void assert_one_line_error(const char *json, const char *want)
{
    gp_job job;
    char err[1024];
    memset(err, 'x', sizeof err);
    assert_int_equal(gp_job_parse(json, "ctl.json", &job, err, sizeof err), -1);
    assert_non_null(memchr(err, '\0', sizeof err));
    assert_null(strchr(err, '\n'));
    assert_int_equal(strncmp(err, "ctl.json: ", 10), 0);
    if (!strstr(err, want))
        printf("  %s\n", err);
    assert_non_null(strstr(err, want));
    /* Cut short, and the quote closed after the cut. */
    assert_non_null(strstr(err, "...\""));
}

static void test_keys_and_strings_of_control_characters_give_one_line(void **state)
{
    (void)state;
    char s[4096], json[8192];
    /* Every prefix length puts the escapes at another offset in the
     * message's buffers (one of them used to end one byte past it). */
    for (int prefix = 0; prefix <= 12; prefix++) {
        control_string(s, sizeof s, prefix, 300);
        snprintf(json, sizeof json, TRI ", \"%s\": 1}", s);
        assert_one_line_error(json, "unknown key \"");
        snprintf(json, sizeof json, JOB_HEAD "\"%s\"}}", s);
        assert_one_line_error(json, "$.barostat.stress: unknown stress mode \"");
        snprintf(json, sizeof json, TRI ", \"dt\": \"%s\"}", s);
        assert_one_line_error(json, "$.dt: must be a number > 0, got string \"");
    }
    control_string(s, sizeof s, 0, 300);
    snprintf(json, sizeof json, TRI ", \"%s\": 1}", s);
    gp_job job;
    char err[1024];
    gp_job_parse(json, "ctl.json", &job, err, sizeof err);
    printf("  %s\n", err);
}

/* --- neighbour list ------------------------------------------------------ */

/* A list asked for more pairs than an int capacity can double to: refused
 * at once (it used to double an int until it overflowed, for ever). */
static void test_contacts_reserve_refuses_impossible_sizes(void **state)
{
    (void)state;
    gp_contacts c;
    assert_int_equal(gp_contacts_init(&c, 10, 0.5, 0.3), 0);
    alarm(10);
    assert_int_equal(gp_contacts_reserve(&c, 0x7ffffff0), -1);
    assert_int_equal(gp_contacts_reserve(&c, INT_MAX / 2 + 1), -1);
    alarm(0);
    assert_int_equal(gp_contacts_reserve(&c, 5000), 0);
    assert_true(c.capacity >= 5000);
    c.i[4999] = c.j[4999] = 1;
    gp_contacts_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_data_file_with_image_flags_reads_positions),
        cmocka_unit_test(test_data_file_written_by_lmp_reads_positions),
        cmocka_unit_test(test_atom_lines_of_the_wrong_shape_are_rejected),
        cmocka_unit_test(test_keys_and_strings_of_control_characters_give_one_line),
        cmocka_unit_test(test_contacts_reserve_refuses_impossible_sizes),
    };
    return cmocka_run_group_tests_name("hardening", tests, make_dir, NULL);
}
