/* lammps_io.c: LAMMPS data files and dump frames (see lammps_io.h). */
#include "lammps_io.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gp_limits.h"
#include "input_file.h"

typedef struct {
    const char *path;
    int line;
    char *err;
    size_t errlen;
    long size;  /* of the file when opened */
    long bytes; /* read so far */
} reader;

/* Says what is wrong in r's error, naming the file and line; a NULL r (a
 * line checked on a worker thread, whose message is made again later in
 * order) says nothing. */
static int fail(reader *r, const char *fmt, ...)
{
    if (!r)
        return -1;
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (r->line > 0)
        snprintf(r->err, r->errlen, "%s:%d: %s", r->path, r->line, msg);
    else
        snprintf(r->err, r->errlen, "%s: %s", r->path, msg);
    return -1;
}

/* A line as next_line reads it: GP_LIMIT_LINE_CHARS characters and the NUL. */
#define LINE_BUF (GP_LIMIT_LINE_CHARS + 1)

/* Reads the next line, without its newline, into buf (LINE_BUF bytes): 1,
 * 0 at the end of the file, or -1 (err set) for a line longer than
 * GP_LIMIT_LINE_CHARS, rather than reading its tail as a line of its own,
 * or holding a NUL byte (a sparse or binary file is not a data file). */
static int next_line(reader *r, FILE *f, char *buf)
{
    int c = getc_unlocked(f);
    if (c == EOF)
        return ferror(f) ? fail(r, "cannot read: %s", strerror(errno)) : 0;
    r->line++;
    size_t n = 0;
    for (; c != EOF && c != '\n'; c = getc_unlocked(f)) {
        if (c == '\0')
            return fail(r, "a NUL byte: not a text file");
        if (n == GP_LIMIT_LINE_CHARS)
            return fail(r, "line longer than %d characters", GP_LIMIT_LINE_CHARS);
        buf[n++] = (char)c;
    }
    if (ferror(f))
        return fail(r, "cannot read: %s", strerror(errno));
    /* A file that grows while it is read is read no further than its limit. */
    if ((r->bytes += (long)n + 1) > GP_LIMIT_DATA_BYTES)
        return fail(r, "grew past the %ld bytes a data file may have while being read", GP_LIMIT_DATA_BYTES);
    buf[n] = '\0';
    return 1;
}

/* Strips a '#' comment and the blanks around the rest, and makes every run
 * of blanks inside it (spaces and tabs: LAMMPS splits its lines on any
 * whitespace) one space, so that keywords compare as words; returns the
 * first non-blank. */
static char *trim(char *s)
{
    char *hash = strchr(s, '#');
    if (hash)
        *hash = '\0';
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r')
        s++; /* (not moved: a caller may trim the tail of a line it still reads) */
    char *out = s;
    int blank = 0;
    for (const char *in = s; *in; in++) {
        const int is_blank = *in == ' ' || *in == '\t' || *in == '\n' || *in == '\r';
        if (is_blank && !blank)
            *out++ = ' ';
        else if (!is_blank)
            *out++ = *in;
        blank = is_blank;
    }
    if (out > s && out[-1] == ' ')
        out--;
    *out = '\0';
    return s;
}

/* Parses exactly `count` numbers from s (an optional tail of `optional` more
 * is allowed) into out[0..cap-1]; returns how many were read, or -1 (also
 * when the line has more numbers than out holds).  Call it through
 * PARSE_NUMBERS, which passes the array's size. */
static int parse_numbers(const char *s, double *out, size_t cap, int count, int optional)
{
    int k = 0;
    char *end;
    while (k < count + optional && (size_t)k < cap) {
        while (*s == ' ' || *s == '\t')
            s++;
        if (*s == '\0')
            break;
        double v = strtod(s, &end);
        if (end == s || (*end != '\0' && *end != ' ' && *end != '\t'))
            return -1;
        if (!isfinite(v))
            return -1;
        out[k++] = v;
        s = end;
    }
    while (*s == ' ' || *s == '\t')
        s++;
    if (*s != '\0' || k < count)
        return -1;
    return k;
}
#define PARSE_NUMBERS(s, v, count, optional) \
    parse_numbers((s), (v), sizeof(v) / sizeof((v)[0]), (count), (optional))

/* The shortest atom line: "1 1 1 1 1 1 1" and its newline. */
#define MIN_ATOM_LINE 14

typedef struct {
    long natoms, ntypes; /* ntypes: 1 when the header does not say */
    int have_x, have_y, have_z, have_tilt, tilt_line;
    double lo[3], hi[3], tilt[3];
} data_header;

static int header_line(reader *r, char *s, data_header *h)
{
    double v[3];
    char *end;
    long n = strtol(s, &end, 10);
    if (end != s && strcmp(trim(end), "atoms") == 0) {
        if (n < 1 || n > GP_LIMIT_PARTICLES)
            return fail(r, "number of atoms must be 1..%d, got %ld", GP_LIMIT_PARTICLES, n);
        /* Checked before the atoms are allocated: each takes a line. */
        if (n > r->size / MIN_ATOM_LINE)
            return fail(r, "%ld atoms cannot be in a file of %ld bytes (an atom line has at least %d)", n,
                        r->size, MIN_ATOM_LINE);
        h->natoms = n;
        return 0;
    }
    if (end != s && strcmp(trim(end), "atom types") == 0) {
        if (n < 1 || n > INT_MAX)
            return fail(r, "number of atom types must be at least 1, got %ld", n);
        h->ntypes = n;
        return 0;
    }
    static const char *axis_kw[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
    for (int a = 0; a < 3; a++) {
        size_t kl = strlen(axis_kw[a]), sl = strlen(s);
        if (sl > kl && strcmp(s + sl - kl, axis_kw[a]) == 0) {
            s[sl - kl] = '\0';
            if (PARSE_NUMBERS(s, v, 2, 0) != 2 || !(v[1] > v[0]))
                return fail(r, "expected two numbers lo < hi before '%s'", axis_kw[a]);
            /* A length, and its inverse, the solver can compute with. */
            double len = v[1] - v[0];
            if (!isfinite(len) || !isfinite(1.0 / len))
                return fail(r, "box length %g is too %s for the solver", len, isfinite(len) ? "small" : "large");
            h->lo[a] = v[0];
            h->hi[a] = v[1];
            int *have[3] = {&h->have_x, &h->have_y, &h->have_z};
            *have[a] = 1;
            return 0;
        }
    }
    size_t sl = strlen(s);
    if (sl > 8 && strcmp(s + sl - 8, "xy xz yz") == 0) {
        s[sl - 8] = '\0';
        if (PARSE_NUMBERS(s, v, 3, 0) != 3)
            return fail(r, "expected three tilt factors before 'xy xz yz'");
        memcpy(h->tilt, v, sizeof v);
        h->have_tilt = 1;
        h->tilt_line = r->line;
        return 0;
    }
    return fail(r, "unsupported header line '%s' (granpack reads atom_style sphere data files)", s);
}

/* The header's cell, if the solver can use it: tilts within GP_LIMIT_TILT of the length each is flipped
 * against (box.h), so that one flip per rebuild brings them back in range
 * (LAMMPS keeps them within 0.5 of it, and 0.6 while a barostat runs). */
static int header_box(reader *r, const data_header *h, gp_box *box)
{
    gp_box_set(box, h->lo, h->hi, h->tilt[0], h->tilt[1], h->tilt[2]);
    static const char *const tilt_name[3] = {"xy", "xz", "yz"};
    const double against[3] = {box->h[0], box->h[0], box->h[1]};
    int rc = 0, at = r->line;
    r->line = h->tilt_line; /* the message names the tilt's line */
    for (int t = 0; t < 3 && rc == 0; t++)
        if (!(fabs(h->tilt[t]) <= GP_LIMIT_TILT * against[t]))
            rc = fail(r, "tilt %s = %g is out of range: |%s| must be at most %g times the %c length (%g)",
                      tilt_name[t], h->tilt[t], tilt_name[t], GP_LIMIT_TILT, t < 2 ? 'x' : 'y', against[t]);
    r->line = at;
    for (int a = 0; a < 6 && rc == 0; a++)
        if (!isfinite(box->h_inv[a]))
            rc = fail(r, "the box is too thin for the solver");
    return rc;
}

/* A LAMMPS atom id: a positive integer that a long holds exactly. */
static int is_atom_id(double v)
{
    return v >= 1 && v == floor(v) && v <= 9007199254740992.0;
}

static int find_atom(const gp_particles *p, long id)
{
    /* Atoms are kept sorted by id, so binary search. */
    int lo = 0, hi = p->n - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (p->id[mid] == id)
            return mid;
        if (p->id[mid] < id)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

typedef struct {
    long id;
    double diameter, density, x[3];
} atom_row;

static int cmp_row(const void *a, const void *b)
{
    long x = ((const atom_row *)a)->id, y = ((const atom_row *)b)->id;
    return (x > y) - (x < y);
}

/* An atom's position, if it is at most GP_LIMIT_IMAGE periods outside the
 * cell along each lattice vector (setup wraps it in). */
static int position_near_cell(reader *r, const gp_box *box, const double x[3])
{
    double s[3];
    gp_box_to_frac(box, x, s);
    for (int a = 0; a < 3; a++)
        if (!(s[a] >= -GP_LIMIT_IMAGE && s[a] < GP_LIMIT_IMAGE + 1.0))
            return fail(r, "atom at %g %g %g is %.4g periods outside the cell along %c (at most %d)", x[0], x[1],
                        x[2], s[a] < 0 ? -s[a] : s[a] - 1.0, "xyz"[a], GP_LIMIT_IMAGE);
    return 0;
}

/* A section's lines (Atoms, Velocities): read one by one as next_line
 * reads them, trimmed, and, for a large section on more than one thread,
 * kept a chunk at a time and parsed on the threads (strtod gives the same
 * numbers on any).  A parse writes only its line's slot and says nothing
 * (r NULL) on a worker; the first bad line in file order is parsed again
 * on this thread to say what is wrong, so the message is the one a
 * line-by-line reader gives, and so is a read error after it, which such a
 * reader never reaches. */
typedef int (*line_parse)(reader *r, const char *s, void *ctx, long k);

enum { PARALLEL_LINES = 4096, CHUNK_LINES = 4096 };

/* Lines of a section kept to be parsed on threads, CHUNK_LINES at a time
 * (the same memory for every chunk: on some virtual machines each page
 * touched for the first time costs as much as parsing a few lines). */
typedef struct {
    char text[CHUNK_LINES * LINE_BUF]; /* each NUL-terminated */
    size_t at[CHUNK_LINES];            /* line m's text */
    int line[CHUNK_LINES];             /* and its line number */
} section_chunk;

/* The threads a section of count lines is parsed on: one (line by line as
 * it is read, with no copy kept) below PARALLEL_LINES. */
static int section_threads(int threads, long count)
{
    return threads > 1 && count >= PARALLEL_LINES ? threads : 1;
}

static int read_section(reader *r, FILE *f, const char *name, long count, int threads, line_parse parse,
                        void *ctx)
{
    char buf[LINE_BUF];
    int got_line = 1;
    threads = section_threads(threads, count);
    if (threads == 1) {
        long k = 0;
        while (k < count && (got_line = next_line(r, f, buf)) != 0) {
            if (got_line < 0)
                return -1;
            char *s = trim(buf);
            if (*s != '\0' && parse(r, s, ctx, k++))
                return -1;
        }
        return k < count ? fail(r, "%s section ends after %ld of %ld atoms", name, k, count) : 0;
    }
    section_chunk *ch = malloc(sizeof *ch);
    if (!ch)
        return fail(r, "out of memory");
    char read_err[512] = "";
    long k0 = 0; /* the chunk's first line's slot */
    int rc = 0;
    for (;;) {
        int n = 0;
        size_t used = 0;
        while (n < CHUNK_LINES && k0 + n < count && (got_line = next_line(r, f, buf)) != 0) {
            if (got_line < 0) {
                snprintf(read_err, sizeof read_err, "%s", r->err);
                break;
            }
            const char *s = trim(buf);
            if (*s == '\0')
                continue;
            const size_t len = strlen(s) + 1;
            memcpy(ch->text + used, s, len);
            ch->at[n] = used, ch->line[n] = r->line;
            used += len;
            n++;
        }
        const int at_end = r->line;
        int bad = n;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(min : bad)
        for (int m = 0; m < n; m++)
            if (m < bad && parse(NULL, ch->text + ch->at[m], ctx, k0 + m))
                bad = m;
        if (bad < n) {
            r->line = ch->line[bad];
            rc = parse(r, ch->text + ch->at[bad], ctx, k0 + bad);
            break;
        }
        if (read_err[0]) {
            snprintf(r->err, r->errlen, "%s", read_err);
            rc = -1;
            break;
        }
        k0 += n;
        if (k0 == count)
            break;
        if (got_line == 0) {
            r->line = at_end;
            rc = fail(r, "%s section ends after %ld of %ld atoms", name, k0, count);
            break;
        }
    }
    free(ch);
    return rc;
}

typedef struct {
    const gp_box *box;
    atom_row *rows;
    long ntypes;
} atoms_ctx;

static int atom_line(reader *r, const char *s, void *ctx, long k)
{
    const atoms_ctx *a = ctx;
    double v[10];
    int got = PARSE_NUMBERS(s, v, 7, 3);
    if (got != 7 && got != 10)
        return fail(r, "atom line needs 'id type diameter density x y z [ix iy iz]'");
    if (!is_atom_id(v[0]))
        return fail(r, "atom id must be a positive integer");
    if (!(v[1] >= 1 && v[1] <= (double)a->ntypes && v[1] == floor(v[1])))
        return fail(r, "atom type must be an integer 1..%ld (the header's atom types), got %g", a->ntypes, v[1]);
    /* Image flags (write_data writes them) only say which periodic
     * image x is of: the physics is the same, and x is kept as LAMMPS
     * keeps it (setup wraps it into the cell, as read_data does). */
    for (int c = 7; c < got; c++)
        if (v[c] != floor(v[c]))
            return fail(r, "image flags must be integers, got %g", v[c]);
    if (!(v[2] > 0.0))
        return fail(r, "diameter must be > 0, got %g", v[2]);
    if (!(v[3] > 0.0))
        return fail(r, "density must be > 0, got %g", v[3]);
    if (position_near_cell(r, a->box, v + 4))
        return -1;
    atom_row *row = &a->rows[k];
    row->id = (long)v[0];
    row->diameter = v[2];
    row->density = v[3];
    row->x[0] = v[4];
    row->x[1] = v[5];
    row->x[2] = v[6];
    return 0;
}

static int read_atoms(reader *r, FILE *f, const gp_box *box, atom_row *rows, long natoms, long ntypes,
                      int threads)
{
    atoms_ctx a = {box, rows, ntypes};
    return read_section(r, f, "Atoms", natoms, threads, atom_line, &a);
}

/* A velocity line's numbers go into the particles as the line is read,
 * or, parsed on threads, to a slot of their own and into the particles in
 * file order after the parse (two lines may name one atom: the later wins
 * either way). */
typedef struct {
    gp_particles *p;
    double (*v)[7]; /* the slots, or NULL */
    int *atom;
} velocities_ctx;

static void set_velocity(gp_particles *p, int i, const double v[7])
{
    p->vx[i] = v[1], p->vy[i] = v[2], p->vz[i] = v[3];
    p->wx[i] = v[4], p->wy[i] = v[5], p->wz[i] = v[6];
}

static int velocity_line(reader *r, const char *s, void *ctx, long k)
{
    const velocities_ctx *c = ctx;
    double line[7], *v = c->v ? c->v[k] : line;
    if (parse_numbers(s, v, 7, 7, 0) != 7)
        return fail(r, "velocity line needs 'id vx vy vz wx wy wz'");
    int i = is_atom_id(v[0]) ? find_atom(c->p, (long)v[0]) : -1;
    if (i < 0)
        return fail(r, "velocity for unknown atom id %.17g", v[0]);
    if (c->v)
        c->atom[k] = i;
    else
        set_velocity(c->p, i, v);
    return 0;
}

static int read_velocities(reader *r, FILE *f, gp_particles *p, int threads)
{
    velocities_ctx c = {p, NULL, NULL};
    const int slots = section_threads(threads, p->n) > 1;
    if (slots && (!(c.v = malloc((size_t)p->n * sizeof *c.v)) || !(c.atom = malloc((size_t)p->n * sizeof(int))))) {
        free(c.v);
        return fail(r, "out of memory");
    }
    int rc = read_section(r, f, "Velocities", p->n, threads, velocity_line, &c);
    for (int k = 0; slots && rc == 0 && k < p->n; k++)
        set_velocity(p, c.atom[k], c.v[k]);
    free(c.v);
    free(c.atom);
    return rc;
}

static int fill_particles(reader *r, atom_row *rows, long natoms, gp_particles *p)
{
    qsort(rows, (size_t)natoms, sizeof *rows, cmp_row);
    for (long k = 1; k < natoms; k++)
        if (rows[k].id == rows[k - 1].id)
            return fail(r, "atom id %ld appears twice", rows[k].id);
    if (gp_particles_alloc(p, (int)natoms))
        return fail(r, "out of memory for %ld atoms", natoms);
    for (int i = 0; i < p->n; i++) {
        p->id[i] = rows[i].id;
        p->radius[i] = 0.5 * rows[i].diameter;
        p->mass[i] = gp_particles_sphere_mass(rows[i].density, p->radius[i]);
        p->x[i] = rows[i].x[0];
        p->y[i] = rows[i].x[1];
        p->z[i] = rows[i].x[2];
    }
    return 0;
}

static int read_body(reader *r, FILE *f, gp_box *box, gp_particles *p, int threads)
{
    data_header h = {0};
    char buf[LINE_BUF];
    atom_row *rows = NULL;
    int have_atoms = 0, rc = 0;
    /* The first line is a title (any text, of at most GP_LIMIT_LINE_CHARS). */
    int got_line = next_line(r, f, buf);
    if (got_line <= 0)
        return got_line < 0 ? -1 : fail(r, "empty file");
    while (rc == 0 && (got_line = next_line(r, f, buf)) != 0) {
        if (got_line < 0) {
            rc = -1;
            break;
        }
        char *s = trim(buf);
        if (*s == '\0')
            continue;
        if (strcmp(s, "Atoms") == 0) {
            if (have_atoms)
                rc = fail(r, "a second Atoms section");
            else if (!h.natoms || !h.have_x || !h.have_y || !h.have_z)
                rc = fail(r, "Atoms section before the atom count and the three box bounds");
            else if (header_box(r, &h, box))
                rc = -1;
            else if (!(rows = calloc((size_t)h.natoms, sizeof *rows)))
                rc = fail(r, "out of memory");
            else if ((rc = read_atoms(r, f, box, rows, h.natoms, h.ntypes ? h.ntypes : 1, threads)) == 0 &&
                     (rc = fill_particles(r, rows, h.natoms, p)) == 0)
                have_atoms = 1;
        } else if (strcmp(s, "Velocities") == 0) {
            rc = have_atoms ? read_velocities(r, f, p, threads) : fail(r, "Velocities section before Atoms");
        } else if (!have_atoms && (s[0] == '-' || s[0] == '.' || (s[0] >= '0' && s[0] <= '9'))) {
            rc = header_line(r, s, &h);
        } else {
            rc = fail(r, "unsupported section '%s' (expected Atoms or Velocities)", s);
        }
    }
    free(rows);
    if (rc == 0 && !have_atoms) {
        r->line = 0;
        rc = fail(r, "no Atoms section");
    }
    /* *box was set (by header_box) before the atoms were read. */
    if (rc != 0 && have_atoms)
        gp_particles_free(p);
    return rc;
}

int gp_lammps_read_data(const char *path, gp_box *box, gp_particles *p, int threads, char *err, size_t errlen)
{
    reader r = {path, 0, err, errlen, 0, 0};
    FILE *f = gp_input_open(path, "data file", GP_LIMIT_DATA_BYTES, &r.size, err, errlen);
    if (!f)
        return -1;
    int rc = read_body(&r, f, box, p, threads);
    fclose(f);
    return rc;
}

/* Rows of a file in id order, formatted by `threads` threads into buffers
 * and written in order, so that the bytes do not depend on the thread count.
 * At most ROUND_ROWS rows are formatted at a time into one buffer, so that
 * it stays small whatever N and its pages, touched for the first time by
 * the first round (on some virtual machines as costly as formatting a few
 * rows each), serve every round; below PARALLEL_ROWS no parallel region is
 * opened. */
enum { ROW_MAX = 512, ROUND_ROWS = 1 << 12, PARALLEL_ROWS = 4096 };
typedef int (*row_format)(char *buf, const gp_particles *p, int i);

/* Writes n bytes in pieces smaller than a stdio buffer, so that they pass
 * through it as fprintf's rows did: a failed write (a full disk) then leaves
 * the stream in error with the bytes still buffered, and fclose reports the
 * write's own errno (one fwrite of megabytes would bypass the buffer, and
 * fclose would succeed on an empty one). */
static void put(FILE *f, const char *s, size_t n)
{
    enum { PIECE = 1024 };
    for (size_t at = 0; at < n; at += PIECE)
        fwrite(s + at, 1, n - at < PIECE ? n - at : PIECE, f);
}

static int write_rows(FILE *f, const gp_particles *p, const int *order, int threads, row_format row)
{
    const int n = p->n, round = n < ROUND_ROWS ? n : ROUND_ROWS;
    if (threads < 1 || n < PARALLEL_ROWS)
        threads = 1;
    char *buf = malloc((size_t)round * ROW_MAX + 1);
    size_t *used = calloc((size_t)threads, sizeof(size_t));
    if (!buf || !used) {
        free(buf);
        free(used);
        errno = ENOMEM;
        return -1;
    }
    for (int k0 = 0; k0 < n; k0 += round) {
        const int rows = n - k0 < round ? n - k0 : round;
#pragma omp parallel for num_threads(threads) schedule(static, 1) if (threads > 1)
        for (int t = 0; t < threads; t++) {
            const int a = (int)((long long)rows * t / threads), b = (int)((long long)rows * (t + 1) / threads);
            size_t at = (size_t)a * ROW_MAX;
            for (int k = a; k < b; k++)
                at += (size_t)row(buf + at, p, order[k0 + k]);
            used[t] = at - (size_t)a * ROW_MAX;
        }
        for (int t = 0; t < threads; t++)
            put(f, buf + (size_t)((long long)rows * t / threads) * ROW_MAX, used[t]);
    }
    free(buf);
    free(used);
    return 0;
}

/* The rows: at most ROW_MAX bytes each (an id and 15 numbers of at most 24
 * characters). */
static int atoms_row(char *buf, const gp_particles *p, int i)
{
    double r = p->radius[i];
    double density = p->mass[i] / (4.0 * M_PI / 3.0 * r * r * r);
    return snprintf(buf, ROW_MAX, "%ld 1 %.17g %.17g %.17g %.17g %.17g\n", p->id[i], 2.0 * r, density, p->x[i],
                    p->y[i], p->z[i]);
}

static int velocities_row(char *buf, const gp_particles *p, int i)
{
    return snprintf(buf, ROW_MAX, "%ld %.17g %.17g %.17g %.17g %.17g %.17g\n", p->id[i], p->vx[i], p->vy[i],
                    p->vz[i], p->wx[i], p->wy[i], p->wz[i]);
}

static int dump_row(char *buf, const gp_particles *p, int i)
{
    return snprintf(buf, ROW_MAX,
                    "%ld %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
                    "%.17g\n",
                    p->id[i], p->x[i], p->y[i], p->z[i], p->vx[i], p->vy[i], p->vz[i], p->wx[i], p->wy[i],
                    p->wz[i], p->fx[i], p->fy[i], p->fz[i], p->tx[i], p->ty[i], p->tz[i]);
}

char *gp_lammps_stream_buffer(FILE *f)
{
    char *buf = malloc(GP_LAMMPS_STREAM_BUFFER);
    if (buf && setvbuf(f, buf, _IOFBF, GP_LAMMPS_STREAM_BUFFER) != 0) {
        free(buf);
        buf = NULL;
    }
    return buf;
}

int gp_lammps_write_data(const char *path, const gp_box *box, const gp_particles *p, const char *title,
                         int threads)
{
    int *order;
    if (gp_particles_id_order(p, &order))
        return -1;
    FILE *f = fopen(path, "w");
    if (!f) {
        free(order);
        return -1;
    }
    char *buffer = gp_lammps_stream_buffer(f);
    fprintf(f, "LAMMPS data file: %s\n\n%d atoms\n1 atom types\n\n", title, p->n);
    fprintf(f, "%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n", box->lo[0], box->hi[0],
            box->lo[1], box->hi[1], box->lo[2], box->hi[2]);
    fprintf(f, "%.17g %.17g %.17g xy xz yz\n\nAtoms # sphere\n\n", box->xy, box->xz, box->yz);
    int rc = write_rows(f, p, order, threads, atoms_row);
    fprintf(f, "\nVelocities\n\n");
    if (rc == 0)
        rc = write_rows(f, p, order, threads, velocities_row);
    free(order);
    int bad = ferror(f);
    bad |= fclose(f) != 0;
    free(buffer);
    return bad || rc ? -1 : 0;
}

int gp_lammps_write_dump_frame(FILE *f, long step, const gp_box *box, const gp_particles *p, int threads)
{
    int *order;
    if (gp_particles_id_order(p, &order))
        return -1;
    double xlo = box->lo[0] + fmin(0.0, box->xy) + fmin(0.0, box->xz);
    double xhi = box->hi[0] + fmax(0.0, box->xy) + fmax(0.0, box->xz);
    double ylo = box->lo[1] + fmin(0.0, box->yz), yhi = box->hi[1] + fmax(0.0, box->yz);
    fprintf(f, "ITEM: TIMESTEP\n%ld\nITEM: NUMBER OF ATOMS\n%d\n", step, p->n);
    fprintf(f, "ITEM: BOX BOUNDS xy xz yz pp pp pp\n");
    fprintf(f, "%.17g %.17g %.17g\n%.17g %.17g %.17g\n%.17g %.17g %.17g\n", xlo, xhi, box->xy, ylo, yhi,
            box->xz, box->lo[2], box->hi[2], box->yz);
    fprintf(f, "ITEM: ATOMS id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz\n");
    int rc = write_rows(f, p, order, threads, dump_row);
    free(order);
    return rc;
}
