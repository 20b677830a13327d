/* lmp_compare.c: see lmp_compare.h. */
#include "lmp_compare.h"

#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gsl/gsl_rng.h>

int gp_test_tempdir(char *buf, size_t len)
{
    snprintf(buf, len, "/tmp/granpack-test-XXXXXX");
    return mkdtemp(buf) ? 0 : -1;
}

int gp_test_write_lattice(const char *path, const gp_test_lattice *lat)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, lat->seed);
    int m = lat->cells, n = m * m * m;
    double len = m * lat->spacing;
    double xy = lat->tilt[0] * len, xz = lat->tilt[1] * len, yz = lat->tilt[2] * len;
    fprintf(f, "granpack test lattice\n\n%d atoms\n1 atom types\n\n", n);
    fprintf(f, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n%.17g %.17g %.17g xy xz yz\n\n", len, len,
            len, xy, xz, yz);
    fprintf(f, "Atoms # sphere\n\n");
    int id = 1;
    for (int c = 0; c < m; c++)
        for (int b = 0; b < m; b++)
            for (int a = 0; a < m; a++, id++) {
                double s[3] = {(a + 0.5) / m, (b + 0.5) / m, (c + 0.5) / m};
                double x = len * s[0] + xy * s[1] + xz * s[2];
                double y = len * s[1] + yz * s[2];
                double z = len * s[2];
                x += lat->jitter * (2 * gsl_rng_uniform(rng) - 1);
                y += lat->jitter * (2 * gsl_rng_uniform(rng) - 1);
                z += lat->jitter * (2 * gsl_rng_uniform(rng) - 1);
                fprintf(f, "%d 1 1 %.17g %.17g %.17g %.17g\n", id, 6.0 / M_PI, x, y, z);
            }
    fprintf(f, "\nVelocities\n\n");
    double *v = calloc(6 * (size_t)n, sizeof *v), mean[3] = {0, 0, 0};
    for (int i = 0; i < n; i++) {
        double *vi = &v[6 * i];
        for (int k = 0; k < 3; k++)
            vi[k] = lat->speed * (2 * gsl_rng_uniform(rng) - 1);
        for (int k = 3; k < 6; k++)
            vi[k] = lat->spin * (2 * gsl_rng_uniform(rng) - 1);
        vi[0] += lat->shear_flow * vi[1];
        for (int k = 0; k < 3; k++)
            mean[k] += vi[k] / n;
    }
    /* Zero net momentum, so that the barostat's velocity scaling keeps it zero. */
    for (int i = 0; i < n; i++) {
        double *vi = &v[6 * i];
        fprintf(f, "%d %.17g %.17g %.17g %.17g %.17g %.17g\n", i + 1, vi[0] - mean[0], vi[1] - mean[1],
                vi[2] - mean[2], vi[3], vi[4], vi[5]);
    }
    free(v);
    gsl_rng_free(rng);
    return fclose(f) ? -1 : 0;
}

static const char *barostat_keywords(const char *stress)
{
    if (strcmp(stress, "tri") == 0)
        return "tri";
    if (strcmp(stress, "tri-couple") == 0)
        return "tri";
    if (strcmp(stress, "ortho") == 0)
        return "aniso";
    if (strcmp(stress, "iso") == 0)
        return "iso";
    return NULL;
}

int gp_test_write_lmp_input(const char *path, const char *data, const char *dump, const gp_test_run_spec *spec)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f, "units lj\natom_style sphere\nboundary p p p\ncomm_modify vel yes\n");
    fprintf(f, "read_data %s\n", data);
    fprintf(f, "pair_style gran/hooke/history 1.0 1.0 0.5 0.5 %.17g 1\npair_coeff * *\n", spec->mu);
    /* Rebuild every step so that tilt flips happen on the step they are due. */
    fprintf(f, "neighbor 0.3 bin\nneigh_modify delay 0 every 1 check no\n");
    fprintf(f, "timestep %.17g\n", spec->dt);
    const char *kw = barostat_keywords(spec->stress);
    if (kw)
        fprintf(f, "fix 1 all nph/sphere %s %.17g %.17g %.17g pchain 0 ptemp 1 drag %.17g%s\n", kw,
                spec->pressure, spec->pressure, spec->pdamp, spec->drag,
                strcmp(spec->stress, "tri-couple") == 0 ? " couple xyz" : "");
    else
        fprintf(f, "fix 1 all nve/sphere\n");
    fprintf(f, "dump 1 all custom 1 %s id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz\n", dump);
    fprintf(f, "dump_modify 1 format float %%.17g sort id\n");
    fprintf(f, "thermo 50\nrun %ld\n", spec->steps);
    return fclose(f) ? -1 : 0;
}

int gp_test_run_program(char *const argv[], const char *log)
{
    pid_t pid = fork();
    if (pid < 0)
        return -1;
    if (pid == 0) {
        int fd = open(log ? log : "/dev/null", O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            dup2(fd, 1);
            dup2(fd, 2);
            close(fd);
        }
        execvp(argv[0], argv);
        _exit(127);
    }
    int status;
    if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status))
        return -1;
    return WEXITSTATUS(status);
}

int gp_test_have_lmp(void)
{
    char *argv[] = {"lmp", "-h", NULL};
    return gp_test_run_program(argv, NULL) == 0;
}

typedef struct {
    long step;
    int n;
    double h[6], lo[3]; /* Lx Ly Lz yz xz xy */
    double *atom;       /* n rows of id x y z vx vy vz wx wy wz (ids sorted) */
} frame;

static int read_frame(FILE *f, frame *fr)
{
    char line[4096];
    double b[3][3];
    if (!fgets(line, sizeof line, f))
        return 1;
    if (strncmp(line, "ITEM: TIMESTEP", 14) || fscanf(f, "%ld\n", &fr->step) != 1)
        return -1;
    if (!fgets(line, sizeof line, f) || fscanf(f, "%d\n", &fr->n) != 1)
        return -1;
    if (!fgets(line, sizeof line, f) || strncmp(line, "ITEM: BOX BOUNDS xy xz yz", 25))
        return -1;
    for (int k = 0; k < 3; k++)
        if (fscanf(f, "%lf %lf %lf\n", &b[k][0], &b[k][1], &b[k][2]) != 3)
            return -1;
    double xy = b[0][2], xz = b[1][2], yz = b[2][2];
    fr->lo[0] = b[0][0] - fmin(0.0, xy) - fmin(0.0, xz);
    double xhi = b[0][1] - fmax(0.0, xy) - fmax(0.0, xz);
    fr->lo[1] = b[1][0] - fmin(0.0, yz);
    double yhi = b[1][1] - fmax(0.0, yz);
    fr->lo[2] = b[2][0];
    double h[6] = {xhi - fr->lo[0], yhi - fr->lo[1], b[2][1] - b[2][0], yz, xz, xy};
    memcpy(fr->h, h, sizeof h);
    if (!fgets(line, sizeof line, f) || strncmp(line, "ITEM: ATOMS id x y z vx vy vz omegax", 36))
        return -1;
    fr->atom = realloc(fr->atom, (size_t)fr->n * 10 * sizeof(double));
    for (int i = 0; i < fr->n; i++) {
        double *r = &fr->atom[10 * i], skip[6];
        if (fscanf(f, "%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf\n", &r[0], &r[1], &r[2],
                   &r[3], &r[4], &r[5], &r[6], &r[7], &r[8], &r[9], &skip[0], &skip[1], &skip[2], &skip[3],
                   &skip[4], &skip[5]) != 16)
            return -1;
    }
    return 0;
}

/* |d| after reducing d to its minimum image in the box of `fr`. */
static double min_image_norm(const frame *fr, double d[3])
{
    const double *h = fr->h;
    double s2 = d[2] / h[2];
    double s1 = (d[1] - h[3] * s2) / h[1];
    double s0 = (d[0] - h[5] * s1 - h[4] * s2) / h[0];
    s0 -= round(s0);
    s1 -= round(s1);
    s2 -= round(s2);
    double x = h[0] * s0 + h[5] * s1 + h[4] * s2, y = h[1] * s1 + h[3] * s2, z = h[2] * s2;
    return sqrt(x * x + y * y + z * z);
}

static void compare_frames(const frame *a, const frame *b, const frame *prev, gp_test_dump_diff *d)
{
    double box = 0.0;
    for (int k = 0; k < 6; k++)
        box = fmax(box, fabs(a->h[k] - b->h[k]));
    for (int k = 0; k < 3; k++)
        box = fmax(box, fabs(a->lo[k] - b->lo[k]));
    double pos = 0.0, vel = 0.0, omega = 0.0, mom[3] = {0, 0, 0};
    for (int i = 0; i < a->n; i++) {
        for (int k = 0; k < 3; k++)
            mom[k] += a->atom[10 * i + 4 + k];
        const double *ra = &a->atom[10 * i], *rb = &b->atom[10 * i];
        double dx[3] = {ra[1] - rb[1], ra[2] - rb[2], ra[3] - rb[3]};
        pos = fmax(pos, min_image_norm(b, dx));
        for (int k = 4; k < 7; k++)
            vel = fmax(vel, fabs(ra[k] - rb[k]));
        for (int k = 7; k < 10; k++)
            omega = fmax(omega, fabs(ra[k] - rb[k]));
    }
    for (int k = 0; k < 3; k++)
        d->momentum = fmax(d->momentum, fabs(mom[k]));
    double worst = fmax(fmax(box, pos), fmax(vel, omega));
    double before = fmax(fmax(d->box, d->pos), fmax(d->vel, d->omega));
    if (worst > before)
        d->worst_step = a->step;
    d->box = fmax(d->box, box);
    d->pos = fmax(d->pos, pos);
    d->vel = fmax(d->vel, vel);
    d->omega = fmax(d->omega, omega);
    if (prev && (fabs(b->h[5] - prev->h[5]) > 0.5 * b->h[0] || fabs(b->h[4] - prev->h[4]) > 0.5 * b->h[0] ||
                 fabs(b->h[3] - prev->h[3]) > 0.5 * b->h[1]))
        d->flipped = 1;
}

int gp_test_compare_dumps(const char *pa, const char *pb, gp_test_dump_diff *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    FILE *fa = fopen(pa, "r"), *fb = fopen(pb, "r");
    frame a = {0}, b = {0}, prev = {0};
    int rc = 0, have_prev = 0;
    if (!fa || !fb) {
        snprintf(err, errlen, "cannot open %s", fa ? pb : pa);
        rc = -1;
    }
    while (rc == 0) {
        int ra = read_frame(fa, &a), rb = read_frame(fb, &b);
        if (ra == 1 && rb == 1)
            break;
        if (ra || rb) {
            snprintf(err, errlen, "%s ends or is malformed after %ld frames", ra ? pa : pb, out->frames);
            rc = -1;
        } else if (a.step != b.step || a.n != b.n) {
            snprintf(err, errlen, "frame %ld: step %ld / %ld, atoms %d / %d", out->frames, a.step, b.step, a.n,
                     b.n);
            rc = -1;
        } else {
            compare_frames(&a, &b, have_prev ? &prev : NULL, out);
            out->frames++;
            frame t = prev;
            prev = b;
            b = t;
            have_prev = 1;
        }
    }
    if (fa)
        fclose(fa);
    if (fb)
        fclose(fb);
    free(a.atom);
    free(b.atom);
    free(prev.atom);
    return rc;
}
