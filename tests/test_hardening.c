/* test_hardening: hostile or unusual input read safely: LAMMPS data files
 * with image flags (as write_data writes them), job keys and strings full
 * of control characters in one-line messages, a neighbour list asked for
 * more pairs than it can count, and checkpoints that are not valid ones of
 * the job (damaged, truncated, hostile, foreign, not checkpoints at all),
 * each reported in one line before the job starts afresh to the result of
 * an uninterrupted run; outputs a job asks for that cannot be written
 * (a full disk, a missing directory) fail the run with a result that says
 * so.  The overflows these guard against show under -fsanitize=address. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>
#include "test_main.h"

#include "integrate.h"
#include "job.h"
#include "lammps_io.h"
#include "lmp_compare.h"
#include "protocol.h"
#include "run_capture.h"
#include "sim_fixture.h"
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
    memset(s, 0, sizeof *s);
    gp_test_read_data(path, &s->box, &s->p);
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
    char path[512];
    write_file("images.data", IMAGE_DATA, path, sizeof path);
    gp_box box;
    gp_particles p;
    gp_test_read_data(path, &box, &p);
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
    assert_int_equal(gp_lammps_read_data(path, &box, &p, 1, err, sizeof err), -1);
    printf("  %s\n", err);
    assert_null(strchr(err, '\n'));
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, why));
}

/* A data file of n atoms in a cell of side 40, ids in reverse order, with
 * velocities (and a blank line and a comment among the atom lines); line
 * `bad_atom` (an index, or -1) has diameter -1 and line `bad_velocity` an
 * unknown id.  Returns the text (free it). */
static char *big_data_text(int n, int bad_atom, int bad_velocity)
{
    size_t cap = (size_t)n * 200 + 1024, at = 0;
    char *t = malloc(cap);
    assert_non_null(t);
    at += (size_t)snprintf(t + at, cap - at,
                           "title\n\n%d atoms\n1 atom types\n0 40 xlo xhi\n0 40 ylo yhi\n0 40 zlo zhi\n\n"
                           "Atoms # sphere\n\n", n);
    for (int k = 0; k < n; k++) {
        if (k == n / 2)
            at += (size_t)snprintf(t + at, cap - at, "\n# a comment\n");
        at += (size_t)snprintf(t + at, cap - at, "%d 1 %.17g 1 %.17g %.17g %.17g\n", n - k,
                               k == bad_atom ? -1.0 : 0.9 + 1e-5 * k, 0.37 * k - 40.0 * (int)(0.37 * k / 40.0),
                               1e-3 * k, 39.9 - 7e-3 * k);
    }
    at += (size_t)snprintf(t + at, cap - at, "\nVelocities\n\n");
    for (int k = 0; k < n; k++)
        at += (size_t)snprintf(t + at, cap - at, "%d %.17g -1e-3 0 0 %.17g 2.5\n",
                               k == bad_velocity ? n + 7 : k + 1, 1e-4 * k, -3.25e-7 * k);
    return t;
}

static void assert_same_particles(const gp_particles *a, const gp_particles *b)
{
    assert_int_equal(a->n, b->n);
    const size_t bytes = (size_t)a->n * sizeof(double);
    const double *fa[] = {a->x, a->y, a->z, a->vx, a->vy, a->vz, a->wx, a->wy, a->wz, a->radius, a->mass};
    const double *fb[] = {b->x, b->y, b->z, b->vx, b->vy, b->vz, b->wx, b->wy, b->wz, b->radius, b->mass};
    for (size_t f = 0; f < sizeof fa / sizeof fa[0]; f++)
        assert_memory_equal(fa[f], fb[f], bytes);
    assert_memory_equal(a->id, b->id, (size_t)a->n * sizeof a->id[0]);
}

/* A section of more than 4096 lines is parsed on the threads: what is read,
 * and the error of a damaged file (the first wrong line's, in file order,
 * whichever thread met it and whatever comes after), are the same on 1, 2
 * and 3 threads. */
static void test_data_file_reads_the_same_on_any_thread_count(void **state)
{
    (void)state;
    const int n = 5000;
    char path[512], err[3][512];
    char *text = big_data_text(n, -1, -1);
    write_file("big.data", text, path, sizeof path);
    free(text);
    gp_box box[3];
    gp_particles p[3];
    for (int t = 0; t < 3; t++) {
        memset(&p[t], 0, sizeof p[t]);
        assert_int_equal(gp_lammps_read_data(path, &box[t], &p[t], t + 1, err[t], sizeof err[t]), 0);
    }
    assert_int_equal(p[0].n, n);
    assert_true(p[0].id[0] == 1 && p[0].vx[0] == 0.0 && p[0].wz[n - 1] == 2.5);
    for (int t = 1; t < 3; t++) {
        assert_memory_equal(&box[t], &box[0], sizeof box[0]);
        assert_same_particles(&p[t], &p[0]);
    }
    for (int t = 0; t < 3; t++)
        gp_particles_free(&p[t]);

    /* Bad atom lines at k = 300 and 4700 (the first and the last thread's),
     * then a bad velocity line: the message names the atom at 300 (line 12
     * of the header and blanks plus 300, before the comment) on any count. */
    const struct { int atom, velocity; const char *why; int line; } cases[] = {
        {300, 10, "diameter must be > 0", 10 + 300 + 1},
        {4700, 10, "diameter must be > 0", 10 + 4700 + 1 + 2},
        {-1, 4999, "velocity for unknown atom id 5007", 10 + n + 2 + 3 + 4999 + 1},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        text = big_data_text(n, cases[c].atom, cases[c].velocity);
        if (cases[c].atom == 300) {
            char *second = strstr(text, "\n4300 1 "); /* atom index 700: a second bad line */
            assert_non_null(second);
            second[8] = '-';
        }
        write_file("bad-big.data", text, path, sizeof path);
        free(text);
        for (int t = 0; t < 3; t++) {
            gp_particles q;
            gp_box b;
            memset(&q, 0, sizeof q);
            assert_int_equal(gp_lammps_read_data(path, &b, &q, t + 1, err[t], sizeof err[t]), -1);
            assert_string_equal(err[t], err[0]);
        }
        printf("  %s\n", err[0]);
        char where[600];
        snprintf(where, sizeof where, "%s:%d: %s", path, cases[c].line, cases[c].why);
        assert_non_null(strstr(err[0], where));
    }
}

/* LAMMPS splits a data file's lines on any whitespace: tabs between the
 * header's words and the section names read as spaces (before, a tab in
 * "0 4\txlo xhi" or "Atoms\t# sphere" refused the file). */
static void test_data_file_with_tabs_reads(void **state)
{
    (void)state;
    char path[512];
    write_file("tabs.data",
               "title\n\n2\tatoms\n2\tatom   types\n0\t4\txlo\txhi\n0 4  ylo\t yhi\n0 4 zlo zhi\n"
               "0\t0\t0\txy xz\tyz\n\nAtoms\t# sphere\n\n1\t2\t1\t1\t1\t1\t1\n2 1 1 1 3 3 3\n",
               path, sizeof path);
    gp_box box;
    gp_particles p;
    gp_test_read_data(path, &box, &p);
    assert_int_equal(p.n, 2);
    assert_true(box.h[0] == 4.0 && box.h[1] == 4.0 && box.h[2] == 4.0);
    gp_particles_free(&p);
}

static void test_atom_lines_of_the_wrong_shape_are_rejected(void **state)
{
    (void)state;
    assert_data_rejected("eleven.data", "1 1 1 1 1 1 1 0 0 0 7", "atom line needs");
    assert_data_rejected("eight.data", "1 1 1 1 1 1 1 0", "atom line needs");
    assert_data_rejected("fractional_image.data", "1 1 1 1 1 1 1 0 0.5 0", "image flags must be integers");
    assert_data_rejected("huge_id.data", "1e300 1 1 1 1 1 1", "atom id");
    /* Types outside the header's "1 atom types" (both were read before) */
    assert_data_rejected("type_zero.data", "1 0 1 1 1 1 1", "atom type must be an integer 1..1");
    assert_data_rejected("type_five.data", "1 5 1 1 1 1 1", "atom type must be an integer 1..1");
    assert_data_rejected("type_half.data", "1 1.5 1 1 1 1 1", "atom type must be an integer 1..1");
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

/* --- checkpoints that are not valid ones of the job ---------------------- */

/* Method II: a checkpoint taken in its second stage holds one state, a
 * jamming detector with samples and a neighbour list.  About 0.25 s a run,
 * once for each file tried. */
#define CKPT_N 50
#define CKPT_JOB(seed)                                                                                    \
    "{\"n_particles\": 50, \"seed\": " #seed ", \"friction\": 0.2,"                                        \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 1.0, \"stress\": \"tri\"},"                                \
    " \"protocol\": {\"method\": \"II\", \"p_initial\": 1e-1, \"pressure\": 1e-2}, \"jamming\": {\"window\": 100}}"

typedef struct {
    unsigned char *b;
    size_t len;
} bytes;

static int read_bytes(const char *path, bytes *out)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    size_t cap = 1 << 16, n = 0, got;
    unsigned char *b = malloc(cap);
    while (b && (got = fread(b + n, 1, cap - n, f)) > 0)
        if ((n += got) == cap)
            b = realloc(b, cap *= 2);
    fclose(f);
    if (!b)
        return -1;
    out->b = b;
    out->len = n;
    return 0;
}

static void write_bytes(const char *path, const unsigned char *b, size_t len)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(b, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
}

/* The checksum of checkpoint.c, to make hostile files that pass it. */
static uint64_t fnv1a(const unsigned char *b, size_t n)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t k = 0; k < n; k++)
        h = (h ^ b[k]) * 0x100000001b3ULL;
    return h;
}

static void reseal(bytes *c)
{
    uint64_t sum = fnv1a(c->b, c->len - 8);
    memcpy(c->b + c->len - 8, &sum, 8);
}

/* Where the fields are, from checkpoint.c's layout (packed, native endian):
 * worked out from the counts in the file, and checked against its length. */
typedef struct {
    size_t n, np, dn, ns, bins;
    size_t off_format, off_order, off_sizes, off_revlen, off_rev, off_hash, off_keylen;
    size_t off_n, off_box, off_law, off_x, off_radius, off_npairs, off_list_cut, off_row, off_i, off_j, off_image;
    size_t off_stage, off_started, off_k, off_cfg, off_detn, off_peak, off_t_jammed, off_nbins, off_nstates, off_wall;
    size_t off_coarse, cn; /* the stage's coarse series: its count, then cn samples of 4 doubles */
} layout;

static int get_int(const bytes *c, size_t off)
{
    int v;
    memcpy(&v, c->b + off, sizeof v);
    return v;
}

static int layout_of(const bytes *c, layout *L)
{
    uint32_t key_len, rev_len;
    /* The header: magic, format, byte order, 11 record sizes, revision
     * (length and bytes), job hash, job echo (length and bytes). */
    if (c->len < 128 || memcmp(c->b, "GPCKPT\0\n", 8) != 0)
        return -1;
    L->off_format = 8;
    L->off_order = 12;
    L->off_sizes = 20;
    L->off_revlen = L->off_sizes + 11 * 4;
    memcpy(&rev_len, c->b + L->off_revlen, 4);
    if (rev_len > 256)
        return -1;
    L->off_rev = L->off_revlen + 4;
    L->off_hash = L->off_rev + rev_len;
    L->off_keylen = L->off_hash + 8;
    memcpy(&key_len, c->b + L->off_keylen, 4);
    if (key_len > c->len - L->off_keylen - 64)
        return -1;
    L->off_n = L->off_keylen + 4 + key_len;
    L->n = (size_t)get_int(c, L->off_n);
    if (L->n != CKPT_N)
        return -1;
    L->off_box = L->off_n + 4;
    L->off_law = L->off_box + sizeof(gp_box);
    size_t off_ids = L->off_law + sizeof(gp_contact_law) + sizeof(gp_barostat) + 4 + 8 + 48 + 4 * 8;
    L->off_x = off_ids + 8 * L->n;
    L->off_radius = L->off_x + 15 * 8 * L->n;
    L->off_npairs = L->off_x + 20 * 8 * L->n;
    if (L->off_npairs + 4 > c->len)
        return -1;
    L->np = (size_t)get_int(c, L->off_npairs);
    L->off_list_cut = L->off_npairs + 4 + 16;
    L->off_row = L->off_npairs + 4 + 32 + sizeof(gp_box);
    L->off_i = L->off_row + 4 * (L->n + 1);
    L->off_j = L->off_i + 4 * L->np;
    L->off_image = L->off_j + 4 * L->np;
    L->off_stage = L->off_image + L->np * (1 + 24 + 1 + 16);
    L->off_started = L->off_stage + 4;
    L->off_k = L->off_stage + 8;
    L->off_cfg = L->off_stage + 24;
    L->off_detn = L->off_cfg + sizeof(gp_jamming) + 8 + 4 + 2 * sizeof(gp_jam_interval);
    if (L->off_detn + 4 > c->len)
        return -1;
    L->dn = (size_t)get_int(c, L->off_detn);
    L->off_peak = L->off_detn + 4;
    /* best_slope, t_jam, then the first jamming: t_jammed, phi_jammed */
    L->off_t_jammed = L->off_peak + 4 + 16;
    L->off_coarse = L->off_t_jammed + 16 + L->dn * (16 + sizeof(gp_jam_interval));
    if (L->off_coarse + 4 > c->len)
        return -1;
    L->cn = (size_t)get_int(c, L->off_coarse);
    L->off_nbins = L->off_coarse + 4 + 32 * L->cn;
    if (L->off_nbins + 8 > c->len)
        return -1;
    L->bins = (size_t)get_int(c, L->off_nbins);
    L->off_nstates = L->off_nbins + 4;
    L->ns = (size_t)get_int(c, L->off_nstates);
    /* Each state: its record, its histogram, its coarse series (count, samples). */
    size_t off = L->off_nstates + 4;
    for (size_t k = 0; k < L->ns && k < 16; k++) {
        off += sizeof(gp_state) + 8 * L->bins;
        if (off + 4 > c->len)
            return -1;
        off += 4 + 32 * (size_t)get_int(c, off);
    }
    L->off_wall = off + 4 + 256 + 4 + 256 + 4 * 8;
    return L->off_wall + 8 + 8 + 8 == c->len ? 0 : -1;
}

/* Runs granpack-solve on the job with --checkpoint (and an interval, or
 * NULL), stderr into err.  Returns the exit status, -1 on a crash (printed),
 * -2 when still running after timeout_s seconds (then killed). */
static int run_solver(const char *job, const char *result, const char *ckpt, const char *interval, char *err,
                      size_t errlen, double timeout_s)
{
    char log[600];
    snprintf(log, sizeof log, "%s.stderr", result);
    fflush(NULL); /* or the child's freopen writes out what this one buffered */
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        if (!freopen("/dev/null", "w", stdout) || !freopen(log, "w", stderr))
            _exit(127);
        if (interval)
            execl(GP_BUILD_DIR "/granpack-solve", GP_BUILD_DIR "/granpack-solve", job, "-o", result,
                  "--checkpoint", ckpt, "--checkpoint-interval", interval, (char *)NULL);
        else
            execl(GP_BUILD_DIR "/granpack-solve", GP_BUILD_DIR "/granpack-solve", job, "-o", result,
                  "--checkpoint", ckpt, (char *)NULL);
        _exit(127);
    }
    int status = 0;
    for (double t = 0; waitpid(pid, &status, WNOHANG) == 0; t += 0.005) {
        if (t > timeout_s) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            snprintf(err, errlen, "(still running after %g s)\n", timeout_s);
            return -2;
        }
        struct timespec d = {0, 5000000L};
        nanosleep(&d, NULL);
    }
    char *text = gp_test_slurp(log);
    snprintf(err, errlen, "%s", text ? text : "");
    free(text);
    unlink(log);
    if (WIFSIGNALED(status))
        printf("  killed by signal %d\n", WTERMSIG(status));
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* A checkpoint of the job in its second stage (one state kept): the solver
 * checkpoints every 10 ms, and is killed once the file holds a state. */
static void take_checkpoint(const char *job_path, const char *name, bytes *out)
{
    char ckpt[512], result[512];
    snprintf(ckpt, sizeof ckpt, "%s/%s.snap.ckpt", dir, name);
    snprintf(result, sizeof result, "%s/%s.snap.result.json", dir, name);
    for (int attempt = 0; attempt < 5; attempt++) {
        unlink(ckpt);
        fflush(NULL);
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr))
                _exit(127);
            execl(GP_BUILD_DIR "/granpack-solve", GP_BUILD_DIR "/granpack-solve", job_path, "-o", result,
                  "--checkpoint", ckpt, "--checkpoint-interval", "0.01", (char *)NULL);
            _exit(127);
        }
        int status, got = 0;
        while (!got && waitpid(pid, &status, WNOHANG) == 0) {
            layout L;
            if (read_bytes(ckpt, out) == 0) {
                if (layout_of(out, &L) == 0 && L.ns == 1 && L.dn > 0 && L.np > 0)
                    got = 1;
                else
                    free(out->b);
            }
            struct timespec d = {0, 2000000L};
            nanosleep(&d, NULL);
        }
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        unlink(ckpt);
        if (got)
            return;
    }
    fail_msg("no checkpoint with a state in 5 runs of %s", job_path);
}

typedef struct {
    char job[512], result[512], ckpt[512];
    char *want;          /* the uninterrupted run's result, timings dropped */
    bytes snap, other;   /* a checkpoint of the job, and one of another job */
    int variants;
} ckpt_fixture;

static char *result_without_timing(const char *path)
{
    cJSON *r = gp_test_read_json(path);
    assert_non_null(cJSON_GetArrayItem(cJSON_GetObjectItem(r, "states"), 1));
    gp_test_drop_timing(r);
    char *out = cJSON_PrintUnformatted(r);
    cJSON_Delete(r);
    return out;
}

/* Runs the job on whatever is at the checkpoint path: exit 0, one line
 * naming the file (containing `why`, and "afresh" unless `resumes`), and
 * the uninterrupted run's result. */
static void expect_run(ckpt_fixture *fx, const char *what, const char *why, int resumes)
{
    char err[4096];
    unlink(fx->result);
    int rc = run_solver(fx->job, fx->result, fx->ckpt, NULL, err, sizeof err, 20.0);
    int ok = rc == 0 && gp_test_count_lines(err) == 1 && strstr(err, fx->ckpt) && strstr(err, why) &&
             (resumes ? strstr(err, "continuing from step") != NULL : strstr(err, "afresh") != NULL);
    if (!ok)
        printf("  %s: exit %d, stderr: %s", what, rc, err);
    assert_true(ok);
    char *got = result_without_timing(fx->result);
    if (strcmp(got, fx->want) != 0)
        printf("  %s: the result differs from the uninterrupted run's\n", what);
    assert_string_equal(got, fx->want);
    free(got);
    fx->variants++;
}

static void expect_afresh(ckpt_fixture *fx, const bytes *c, const char *what, const char *why)
{
    write_bytes(fx->ckpt, c->b, c->len);
    expect_run(fx, what, why, 0);
    assert_int_equal(access(fx->ckpt, F_OK), -1); /* removed once the result is written */
}

/* A --checkpoint that is not granpack's (no magic, not a regular file):
 * refused before anything runs, one line naming it, exit 2, no result, and
 * the file left as it was (today's code once took it for a damaged
 * checkpoint, started afresh and deleted it at the end). */
static void expect_refused(ckpt_fixture *fx, const char *what, const char *why)
{
    char err[4096];
    struct stat before, after;
    assert_int_equal(lstat(fx->ckpt, &before), 0);
    unlink(fx->result);
    int rc = run_solver(fx->job, fx->result, fx->ckpt, NULL, err, sizeof err, 20.0);
    int ok = rc == 2 && gp_test_count_lines(err) == 1 && strstr(err, fx->ckpt) && strstr(err, why);
    if (!ok)
        printf("  %s: exit %d, stderr: %s", what, rc, err);
    assert_true(ok);
    assert_int_equal(access(fx->result, F_OK), -1);
    assert_int_equal(lstat(fx->ckpt, &after), 0);
    assert_true(before.st_ino == after.st_ino && before.st_size == after.st_size &&
                before.st_mtime == after.st_mtime);
    fx->variants++;
}

static void expect_refused_bytes(ckpt_fixture *fx, const bytes *c, const char *what)
{
    write_bytes(fx->ckpt, c->b, c->len);
    expect_refused(fx, what, "is not a granpack checkpoint; left alone");
    unlink(fx->ckpt);
}

/* The snapshot with `size` bytes at `off` replaced by `value`, resealed:
 * the checksum passes, and the check of that field must refuse it. */
static void expect_hostile(ckpt_fixture *fx, size_t off, const void *value, size_t size, const char *what,
                           const char *why)
{
    bytes c = {malloc(fx->snap.len), fx->snap.len};
    assert_non_null(c.b);
    memcpy(c.b, fx->snap.b, c.len);
    assert_true(off + size <= c.len - 8);
    memcpy(c.b + off, value, size);
    reseal(&c);
    expect_afresh(fx, &c, what, why);
    free(c.b);
}

static void expect_hostile_int(ckpt_fixture *fx, size_t off, int value, const char *what, const char *why)
{
    expect_hostile(fx, off, &value, sizeof value, what, why);
}

static void expect_hostile_double(ckpt_fixture *fx, size_t off, double value, const char *what, const char *why)
{
    expect_hostile(fx, off, &value, sizeof value, what, why);
}

/* Made once for the tests that use it (freed at the end). */
static ckpt_fixture the_fixture;

static ckpt_fixture *ckpt_setup(void)
{
    ckpt_fixture *fx = &the_fixture;
    if (fx->want)
        return fx;
    char err[4096];
    cJSON *r;
    /* The uninterrupted run, then a checkpoint of it and of another seed. */
    assert_int_equal(gp_test_solve(dir, "ck_other", CKPT_JOB(8), NULL, &r, err, sizeof err), 0);
    cJSON_Delete(r);
    assert_int_equal(gp_test_solve(dir, "ck", CKPT_JOB(7), NULL, &r, err, sizeof err), 0);
    cJSON_Delete(r);
    snprintf(fx->job, sizeof fx->job, "%s/ck.json", dir);
    snprintf(fx->result, sizeof fx->result, "%s/ck.result.json", dir);
    snprintf(fx->ckpt, sizeof fx->ckpt, "%s/ck.ckpt", dir);
    fx->want = result_without_timing(fx->result);
    char other_job[512];
    snprintf(other_job, sizeof other_job, "%s/ck_other.json", dir);
    take_checkpoint(fx->job, "ck", &fx->snap);
    take_checkpoint(other_job, "ck_other", &fx->other);
    return fx;
}

static int free_fixture(void **state)
{
    (void)state;
    free(the_fixture.want);
    free(the_fixture.snap.b);
    free(the_fixture.other.b);
    return 0;
}

static void test_valid_checkpoint_resumes_with_the_same_result(void **state)
{
    (void)state;
    ckpt_fixture *fx = ckpt_setup();
    write_bytes(fx->ckpt, fx->snap.b, fx->snap.len);
    expect_run(fx, "valid checkpoint", "continuing from step", 1);
    /* Resealing changes nothing: the hostile variants below pass the
     * checksum, so what refuses them is the check of the field changed. */
    bytes c = {malloc(fx->snap.len), fx->snap.len};
    memcpy(c.b, fx->snap.b, c.len);
    reseal(&c);
    assert_memory_equal(c.b, fx->snap.b, c.len);
    free(c.b);
    /* The other job's checkpoint is a valid one of that job: only its job
     * makes it refused below. */
    char job[512], result[512], ckpt[512], err[4096];
    snprintf(job, sizeof job, "%s/ck_other.json", dir);
    snprintf(result, sizeof result, "%s/ck_other.resumed.json", dir);
    snprintf(ckpt, sizeof ckpt, "%s/ck_other.ckpt", dir);
    write_bytes(ckpt, fx->other.b, fx->other.len);
    assert_int_equal(run_solver(job, result, ckpt, NULL, err, sizeof err, 20.0), 0);
    assert_non_null(strstr(err, "continuing from step"));
}

static void test_damaged_truncated_or_foreign_checkpoints_start_afresh(void **state)
{
    (void)state;
    ckpt_fixture *fx = ckpt_setup();
    fx->variants = 0;
    const bytes *snap = &fx->snap;
    size_t len = snap->len;
    layout L;
    assert_int_equal(layout_of(snap, &L), 0);
    printf("  checkpoint: %zu bytes, %zu pairs, %zu detector samples, %zu state\n", len, L.np, L.dn, L.ns);
    char what[64];

    /* Cut short anywhere: in the header, the key, the arrays, the checksum. */
    size_t cuts[] = {7, 12, 40, L.off_rev + 2, L.off_keylen + 6, L.off_x + 100, len / 4, L.off_stage, len / 2, L.off_nbins + 6, 3 * len / 4,
                     len - 8, len - 1};
    for (size_t k = 0; k < sizeof cuts / sizeof cuts[0]; k++) {
        bytes c = {snap->b, cuts[k]};
        snprintf(what, sizeof what, "cut to %zu bytes", cuts[k]);
        expect_afresh(fx, &c, what, "damaged");
    }
    /* One more byte at the end. */
    bytes longer = {malloc(len + 1), len + 1};
    memcpy(longer.b, snap->b, len);
    longer.b[len] = 0;
    expect_afresh(fx, &longer, "one byte appended", "damaged");
    free(longer.b);

    /* One bit flipped, at 16 places spread over the whole file: the magic,
     * the header's fields, the key, the contents and the checksum.  A
     * header field is read before the checksum, so its flip is named; a flip
     * in the magic's stem makes a file that is not granpack's: refused. */
    bytes flip = {malloc(len), len};
    const struct {
        size_t off;
        const char *why;
    } head[] = {{3, "is not a granpack checkpoint"}, {7, "older granpack format"},
                {L.off_format, "format version"}, {L.off_order + 1, "byte order"},
                {L.off_sizes + 12, "another build or machine type"}, {L.off_revlen + 3, "solver revision of"},
                {L.off_rev, "checkpoint of solver revision"}, {L.off_hash + 5, "another job"},
                {L.off_keylen + 4, "damaged"}};
    for (int k = 0; k < 16; k++) {
        size_t nh = sizeof head / sizeof head[0];
        size_t off = k < (int)nh ? head[k].off : (k == 15 ? len - 1 : (size_t)k * (len / 15));
        memcpy(flip.b, snap->b, len);
        flip.b[off] ^= (unsigned char)(1u << (k % 8 == 7 && k < (int)nh ? 6 : k % 8));
        snprintf(what, sizeof what, "bit %d of byte %zu flipped", k % 8, off);
        if (off < 6)
            expect_refused_bytes(fx, &flip, what);
        else
            expect_afresh(fx, &flip, what, k < (int)nh ? head[k].why : "damaged");
    }
    free(flip.b);

    /* Hostile counts and fields, with a checksum that passes. */
    expect_hostile_int(fx, L.off_keylen, -1, "key length 2^32 - 1", "another job");
    /* A header field of another build, machine or job, resealed: the same
     * file but for that field, each refused by name. */
    expect_hostile_int(fx, L.off_format, 4, "format version 4", "format version 4");
    expect_hostile_int(fx, L.off_format, 6, "format version 6, before the coarse series", "format version 6 (this solver reads 7)");
    expect_hostile_int(fx, L.off_order, 0x04030201, "bytes in the other order", "byte order");
    expect_hostile_int(fx, L.off_sizes + 4, 4, "a long of 4 bytes", "sizes of its records");
    expect_hostile_int(fx, L.off_sizes - 4, 12, "12 record sizes", "number of record sizes");
    expect_hostile(fx, L.off_rev, "Z", 1, "another solver revision", "checkpoint of solver revision Z");
    expect_hostile_int(fx, L.off_revlen, 257, "a revision of 257 bytes", "revision of 257 bytes");
    expect_hostile(fx, L.off_hash, "\xff", 1, "another job's hash", "another job");
    expect_hostile_int(fx, L.off_n, 1000000000, "1e9 particles", "particles");
    expect_hostile_int(fx, L.off_n, CKPT_N - 1, "one particle less", "particles");
    expect_hostile_int(fx, L.off_n, -1, "-1 particles", "particles");
    expect_hostile_double(fx, L.off_box, NAN, "a NaN cell", "cell");
    expect_hostile_double(fx, L.off_law, 2.0, "another stiffness", "contact law");
    expect_hostile_double(fx, L.off_x, 1e300, "a sphere at x = 1e300", "far outside");
    expect_hostile_double(fx, L.off_radius, 0.0, "a sphere of radius 0", "radius");
    expect_hostile_int(fx, L.off_npairs, 0x7ffffff0, "0x7ffffff0 pairs", "neighbour pairs");
    expect_hostile_int(fx, L.off_npairs, -5, "-5 pairs", "neighbour pairs");
    expect_hostile_int(fx, L.off_npairs, CKPT_N * 600, "600 pairs per particle", "neighbour pairs");
    expect_hostile_double(fx, L.off_list_cut, 0.0, "list cutoff 0", "cutoffs");
    expect_hostile_int(fx, L.off_row, 5, "first row at 5", "rows");
    expect_hostile_int(fx, L.off_row + 4, 1000, "second row past the pairs", "rows");
    expect_hostile_int(fx, L.off_j, 1000000, "pair with j = 1e6", "pair");
    expect_hostile_int(fx, L.off_i, CKPT_N, "pair with i = n", "pair");
    unsigned char code = 200;
    expect_hostile(fx, L.off_image, &code, 1, "image code 200", "pair");
    expect_hostile_int(fx, L.off_stage, 5, "stage 5", "states after");
    expect_hostile_int(fx, L.off_started, 7, "stage state 7", "stage state");
    long k = -1;
    expect_hostile(fx, L.off_k, &k, sizeof k, "-1 steps into the stage", "steps into");
    expect_hostile_double(fx, L.off_cfg, 1.0, "another ke_tol", "jamming detector");
    expect_hostile_int(fx, L.off_detn, 0x7fffffff, "2^31 - 1 detector samples", "samples");
    expect_hostile_int(fx, L.off_detn, -1, "-1 detector samples", "samples");
    expect_hostile_int(fx, L.off_peak, 1000000, "detector peak 1e6", "peak");
    expect_hostile_double(fx, L.off_t_jammed, 1e9, "jammed 1e9 tau into a shorter stage", "first jamming");
    expect_hostile_double(fx, L.off_t_jammed + 8, 0.6, "a phi of a first jamming that did not happen",
                          "first jamming");
    /* The coarse series of the stage in progress: its count, its order, its values. */
    assert_true(L.cn >= 2);
    expect_hostile_int(fx, L.off_coarse, 0x7fffffff, "2^31 - 1 coarse samples", "coarse-series samples");
    expect_hostile_int(fx, L.off_coarse, -1, "-1 coarse samples", "coarse-series samples");
    expect_hostile_double(fx, L.off_coarse + 4, 1e9, "a coarse sample later than the next", "do not increase");
    expect_hostile_double(fx, L.off_coarse + 4 + 8, NAN, "a coarse phi that is not a number", "not finite");
    expect_hostile_int(fx, L.off_nbins, 0, "0 histogram bins", "histogram bins");
    expect_hostile_int(fx, L.off_nbins, 1 << 30, "2^30 histogram bins", "histogram bins");
    expect_hostile_int(fx, L.off_nstates, 50000000, "5e7 states", "states");
    expect_hostile_int(fx, L.off_nstates, -1, "-1 states", "states");
    expect_hostile_int(fx, L.off_nstates, 0, "no state after a stage", "states after");
    expect_hostile_double(fx, L.off_wall, -1.0, "wall time -1", "wall time");
    /* A resealed file with a byte more than its contents. */
    bytes extra = {malloc(len + 1), len + 1};
    memcpy(extra.b, snap->b, len - 8);
    extra.b[len - 8] = 0;
    reseal(&extra);
    expect_afresh(fx, &extra, "a byte after the contents", "bytes after");
    free(extra.b);

    /* Not this job's, or not a checkpoint at all. */
    expect_afresh(fx, &fx->other, "another job's checkpoint", "another job");
    bytes garbage = {malloc(len), len};
    srand(5);
    for (size_t q = 0; q < len; q++)
        garbage.b[q] = (unsigned char)(rand() & 0xff);
    expect_refused_bytes(fx, &garbage, "random bytes");
    bytes empty = {snap->b, 0}, short_magic = {snap->b, 5};
    expect_refused_bytes(fx, &empty, "an empty file");
    expect_refused_bytes(fx, &short_magic, "5 bytes of the magic");
    memcpy(garbage.b, "GPCKPT\0\n", 8);
    memset(garbage.b + 8, 0, 4); /* format 0 */
    expect_afresh(fx, &garbage, "random bytes after the magic", "format version 0");
    memcpy(garbage.b, snap->b, len);
    memcpy(garbage.b, "GPCKPT04", 8);
    expect_afresh(fx, &garbage, "a checkpoint of the format before", "older granpack format (04)");
    free(garbage.b);
    /* Larger than any checkpoint of the job: refused before it is read. */
    write_bytes(fx->ckpt, snap->b, len);
    assert_int_equal(truncate(fx->ckpt, (off_t)5 << 30), 0);
    expect_run(fx, "a sparse 5 GiB file", "more than", 0);
    assert_int_equal(mkdir(fx->ckpt, 0700), 0);
    expect_refused(fx, "a directory", "is a directory");
    assert_int_equal(rmdir(fx->ckpt), 0);
    assert_int_equal(mkfifo(fx->ckpt, 0600), 0);
    expect_refused(fx, "a FIFO", "not a regular file");
    unlink(fx->ckpt);
    printf("  %d checkpoints that are not valid ones of the job: each one line; a damaged one exit 0 and the "
           "same result, one that is not granpack's exit 2 and left alone\n", fx->variants);
    assert_true(fx->variants >= 25);
}

/* A list asked for more pairs than an int capacity can double to: refused
 * at once (it used to double an int until it overflowed, for ever). */
/* A FIFO where the run writes CKPT.progress: replaced by the progress file
 * (renamed into place), never opened.  Before, the run blocked at its first
 * checkpoint opening it, and SIGTERM did not end it. */
static void test_a_fifo_at_the_progress_path_does_not_block(void **state)
{
    (void)state;
    ckpt_fixture *fx = ckpt_setup();
    char progress[600], err[4096];
    snprintf(progress, sizeof progress, "%s.progress", fx->ckpt);
    unlink(fx->ckpt);
    assert_int_equal(mkfifo(progress, 0600), 0);
    int rc = run_solver(fx->job, fx->result, fx->ckpt, "0.001", err, sizeof err, 20.0);
    if (rc != 0)
        printf("  exit %d: %s", rc, err);
    assert_int_equal(rc, 0);
    char *got = result_without_timing(fx->result);
    assert_string_equal(got, fx->want);
    free(got);
    assert_int_equal(access(progress, F_OK), -1); /* the progress file, removed with the checkpoint */
    unlink(progress);
}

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

/* --- outputs that cannot be written --------------------------------------- */

#define OUTPUT_JOB(output)                                                                                  \
    "{\"n_particles\": 60, \"seed\": 1, \"friction\": 0.2, \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}," \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.0, \"stress\": \"tri\"}, \"output\": {" output "}}"

/* The run exits 1 (a runtime failure) with one line on stderr, and its
 * result has status "error" and says which output could not be written
 * and why; what was measured is kept (`states` of them). */
static void expect_output_failure(const char *name, const char *job, const char *error_start, int states)
{
    char err[4096];
    cJSON *r;
    int rc = gp_test_solve(dir, name, job, NULL, &r, err, sizeof err);
    printf("  exit %d: %s", rc, err);
    assert_int_equal(rc, 1);
    assert_non_null(r);
    const char *status = cJSON_GetStringValue(cJSON_GetObjectItem(r, "status"));
    const char *error = cJSON_GetStringValue(cJSON_GetObjectItem(r, "error"));
    assert_non_null(status);
    assert_string_equal(status, "error");
    assert_non_null(error);
    assert_int_equal(strncmp(error, error_start, strlen(error_start)), 0);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, error_start));
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(r, "states")), states);
    cJSON_Delete(r);
}

/* The result said "ok" with error null, exit 1, when output.final_data
 * could not be written; a time series that could not be opened gave no
 * result at all, and one that could not be written went unnoticed. */
static void test_outputs_that_cannot_be_written_fail_the_run_in_the_result(void **state)
{
    (void)state;
    expect_output_failure("final_full", OUTPUT_JOB("\"final_data\": \"/dev/full\""),
                          "cannot write output.final_data (No space left on device): /dev/full", 1);
    expect_output_failure("final_no_dir", OUTPUT_JOB("\"final_data\": \"/nonexistent-granpack-dir/final.data\""),
                          "cannot write output.final_data (No such file or directory): /nonexistent-granpack-dir/",
                          1);
    expect_output_failure("series_full", OUTPUT_JOB("\"time_series\": \"/dev/full\""),
                          "cannot write output.time_series (No space left on device): /dev/full", 1);
    expect_output_failure("series_no_dir", OUTPUT_JOB("\"time_series\": \"/nonexistent-granpack-dir/ts\""),
                          "cannot write output.time_series (No such file or directory): /nonexistent-granpack-dir/",
                          0);
    expect_output_failure("trajectory_full", OUTPUT_JOB("\"trajectory\": \"/dev/full\""),
                          "cannot write output.trajectory (No space left on device): /dev/full", 1);
    expect_output_failure("trajectory_no_dir", OUTPUT_JOB("\"trajectory\": \"/nonexistent-granpack-dir/t.dump\""),
                          "cannot write output.trajectory (No such file or directory): /nonexistent-granpack-dir/",
                          0);
    /* Both given, both writable: ok. */
    char job[1024], err[4096];
    snprintf(job, sizeof job, OUTPUT_JOB("\"time_series\": \"%s/ts\", \"final_data\": \"%s/final.data\""), dir, dir);
    cJSON *r;
    assert_int_equal(gp_test_solve(dir, "outputs_ok", job, NULL, &r, err, sizeof err), 0);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(r, "status")), "ok");
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(r, "error")));
    cJSON_Delete(r);
}

GP_TEST_MAIN("hardening", make_dir, free_fixture,
             cmocka_unit_test(test_data_file_with_image_flags_reads_positions),
             cmocka_unit_test(test_data_file_written_by_lmp_reads_positions),
             cmocka_unit_test(test_atom_lines_of_the_wrong_shape_are_rejected),
             cmocka_unit_test(test_data_file_with_tabs_reads),
             cmocka_unit_test(test_data_file_reads_the_same_on_any_thread_count),
             cmocka_unit_test(test_keys_and_strings_of_control_characters_give_one_line),
             cmocka_unit_test(test_contacts_reserve_refuses_impossible_sizes),
             cmocka_unit_test(test_valid_checkpoint_resumes_with_the_same_result),
             cmocka_unit_test(test_damaged_truncated_or_foreign_checkpoints_start_afresh),
             cmocka_unit_test(test_a_fifo_at_the_progress_path_does_not_block),
             cmocka_unit_test(test_outputs_that_cannot_be_written_fail_the_run_in_the_result))
