/* test_trajectory: output.trajectory of granpack-solve's job mode end to
 * end.  One small job (method I, 80 spheres, about two seconds) runs once
 * uninterrupted; then
 *  (a) its trajectory has a frame after step 1 and every trajectory_interval
 *      tau after it, and a last frame at the job's last step equal to the
 *      final data file (ids, positions, velocities, tilts) bit for bit;
 *  (b) LAMMPS reads it with rerun, and the last frame LAMMPS has in memory
 *      (written back out by a dump) is the final data file's packing;
 *  (c) the same job killed twice with SIGKILL and resumed from its
 *      checkpoint writes the same trajectory, time series, final data and
 *      result bit for bit.
 * (b) skips loudly when lmp is not on PATH. */
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>
#include "test_main.h"

#include "lmp_compare.h"
#include "solve_job.h"

#define INTERVAL_TAU 50.0
#define DT 0.02 /* the job's default time step */

static char dir[256];
static char job_path[512], traj[512], data[512], series[512];
/* The uninterrupted run's files, moved aside before (c) writes the paths again. */
static char plain_traj[512], plain_data[512], plain_series[512];
static char *plain_result; /* its result without timings */
static long plain_steps;

/* What a job's result holds apart from timings, as text. */
static char *result_text(cJSON *result)
{
    gp_test_drop_timing(result);
    char *text = cJSON_PrintUnformatted(result);
    assert_non_null(text);
    return text;
}

static int run_plain(void **state)
{
    (void)state;
    if (gp_test_tempdir(dir, sizeof dir))
        return -1;
    snprintf(job_path, sizeof job_path, "%s/traj_job.json", dir);
    snprintf(traj, sizeof traj, "%s/traj.dump", dir);
    snprintf(data, sizeof data, "%s/final.data", dir);
    snprintf(series, sizeof series, "%s/series.txt", dir);
    snprintf(plain_traj, sizeof plain_traj, "%s/plain.dump", dir);
    snprintf(plain_data, sizeof plain_data, "%s/plain.data", dir);
    snprintf(plain_series, sizeof plain_series, "%s/plain.series", dir);
    char job[2048];
    snprintf(job, sizeof job,
             "{\"n_particles\": 80, \"seed\": 3, \"friction\": 0.2,"
             " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.0, \"stress\": \"tri\"},"
             " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2},"
             " \"output\": {\"time_series\": \"%s\", \"final_data\": \"%s\", \"trajectory\": \"%s\","
             " \"trajectory_interval\": %g}}",
             series, data, traj, INTERVAL_TAU);
    cJSON *result = NULL;
    char err[4096];
    /* gp_test_solve writes the job to DIR/traj_job.json, which (c) runs again. */
    int rc = gp_test_solve(dir, "traj_job", job, NULL, &result, err, sizeof err);
    if (rc != 0 || !result) {
        fprintf(stderr, "the uninterrupted run failed (exit %d): %s\n", rc, err);
        cJSON_Delete(result);
        return -1;
    }
    plain_steps = (long)cJSON_GetNumberValue(cJSON_GetObjectItem(result, "steps"));
    plain_result = result_text(result);
    cJSON_Delete(result);
    if (rename(traj, plain_traj) || rename(data, plain_data) || rename(series, plain_series))
        return -1;
    return 0;
}

static int clean_up(void **state)
{
    (void)state;
    free(plain_result);
    return 0;
}

/* --- reading the files back ---------------------------------------------- */

typedef struct {
    long id;
    double x[3], v[3];
} atom_row;

typedef struct {
    long *steps;        /* each frame's timestep */
    int frames;
    int n;              /* atoms of the last frame */
    atom_row *atoms;    /* the last frame's, in file order */
    double tilt[3];     /* xy xz yz of the last frame */
    double zlo, zhi;
} dump_file;

static void free_dump(dump_file *d)
{
    free(d->steps);
    free(d->atoms);
}

/* Reads a dump custom file whose ATOMS columns start with id x y z vx vy vz
 * (granpack's, and the one the rerun input writes). */
static void read_dump(const char *path, dump_file *d)
{
    memset(d, 0, sizeof *d);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[4096];
    int cap = 0;
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "ITEM: TIMESTEP", 14) == 0) {
            if (d->frames == cap) {
                cap = cap ? 2 * cap : 64;
                d->steps = realloc(d->steps, (size_t)cap * sizeof *d->steps);
                assert_non_null(d->steps);
            }
            assert_non_null(fgets(line, sizeof line, f));
            d->steps[d->frames++] = atol(line);
        } else if (strncmp(line, "ITEM: NUMBER OF ATOMS", 21) == 0) {
            assert_non_null(fgets(line, sizeof line, f));
            int n = atoi(line);
            assert_true(n > 0);
            if (n != d->n) {
                free(d->atoms);
                d->atoms = calloc((size_t)n, sizeof *d->atoms);
                assert_non_null(d->atoms);
                d->n = n;
            }
        } else if (strncmp(line, "ITEM: BOX BOUNDS xy xz yz", 25) == 0) {
            double lo, hi;
            for (int k = 0; k < 3; k++) {
                assert_non_null(fgets(line, sizeof line, f));
                assert_int_equal(sscanf(line, "%lf %lf %lf", &lo, &hi, &d->tilt[k]), 3);
            }
            d->zlo = lo, d->zhi = hi;
        } else if (strncmp(line, "ITEM: ATOMS id x y z vx vy vz", 29) == 0) {
            for (int i = 0; i < d->n; i++) {
                atom_row *a = &d->atoms[i];
                assert_non_null(fgets(line, sizeof line, f));
                assert_int_equal(sscanf(line, "%ld %lf %lf %lf %lf %lf %lf", &a->id, &a->x[0], &a->x[1],
                                        &a->x[2], &a->v[0], &a->v[1], &a->v[2]),
                                 7);
            }
        } else {
            fail_msg("%s: unexpected line %s", path, line);
        }
    }
    fclose(f);
    assert_true(d->frames > 0 && d->n > 0);
}

typedef struct {
    int n;
    atom_row *atoms;    /* in file order (granpack writes them in id order) */
    double lo[3], hi[3], tilt[3];
} data_file;

/* Reads a data file as gp_lammps_write_data writes it. */
static void read_data(const char *path, data_file *d)
{
    memset(d, 0, sizeof *d);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[4096];
    while (fgets(line, sizeof line, f)) {
        int n;
        double a, b, c;
        char word[32];
        if (sscanf(line, "%d atoms", &n) == 1 && strstr(line, "atoms")) {
            d->n = n;
            d->atoms = calloc((size_t)n, sizeof *d->atoms);
            assert_non_null(d->atoms);
        } else if (sscanf(line, "%lf %lf %lf xy xz yz", &a, &b, &c) == 3 && strstr(line, "xy xz yz")) {
            d->tilt[0] = a, d->tilt[1] = b, d->tilt[2] = c;
        } else if (sscanf(line, "%lf %lf %31s", &a, &b, word) == 3 && strlen(word) == 3 && word[1] == 'l') {
            int k = word[0] - 'x'; /* xlo, ylo, zlo */
            assert_true(k >= 0 && k < 3);
            d->lo[k] = a, d->hi[k] = b;
        } else if (strncmp(line, "Atoms", 5) == 0 || strncmp(line, "Velocities", 10) == 0) {
            int atoms = line[0] == 'A';
            assert_non_null(d->atoms);
            assert_non_null(fgets(line, sizeof line, f)); /* the blank line */
            for (int i = 0; i < d->n; i++) {
                atom_row *r = &d->atoms[i];
                long id;
                double diameter, density;
                assert_non_null(fgets(line, sizeof line, f));
                if (atoms) {
                    assert_int_equal(sscanf(line, "%ld 1 %lf %lf %lf %lf %lf", &r->id, &diameter, &density,
                                            &r->x[0], &r->x[1], &r->x[2]),
                                     6);
                } else {
                    assert_int_equal(sscanf(line, "%ld %lf %lf %lf", &id, &r->v[0], &r->v[1], &r->v[2]), 4);
                    assert_int_equal(id, r->id);
                }
            }
        }
    }
    fclose(f);
    assert_true(d->n > 0);
}

/* The last frame of the dump is the data file's packing: same atoms in the
 * same order, same velocities; positions equal up to a cell vector, which
 * LAMMPS may add when it maps an atom back into the cell (pos_tol 0: equal
 * exactly, as granpack writes both from the same doubles). */
static void assert_last_frame_is_data(const dump_file *d, const data_file *df, double pos_tol)
{
    assert_int_equal(d->n, df->n);
    const double L[3] = {df->hi[0] - df->lo[0], df->hi[1] - df->lo[1], df->hi[2] - df->lo[2]};
    double worst = 0;
    for (int i = 0; i < d->n; i++) {
        const atom_row *a = &d->atoms[i], *b = &df->atoms[i];
        assert_int_equal(a->id, b->id);
        for (int k = 0; k < 3; k++)
            if (a->v[k] != b->v[k])
                fail_msg("atom %ld: v[%d] %.17g in the dump, %.17g in the data file", a->id, k, a->v[k], b->v[k]);
        double dx = a->x[0] - b->x[0], dy = a->x[1] - b->x[1], dz = a->x[2] - b->x[2];
        double m = round(dz / L[2]);
        dz -= m * L[2], dy -= m * df->tilt[2], dx -= m * df->tilt[1];
        m = round(dy / L[1]);
        dy -= m * L[1], dx -= m * df->tilt[0];
        dx -= round(dx / L[0]) * L[0];
        worst = fmax(worst, fmax(fabs(dx), fmax(fabs(dy), fabs(dz))));
        if (pos_tol == 0 && (a->x[0] != b->x[0] || a->x[1] != b->x[1] || a->x[2] != b->x[2]))
            fail_msg("atom %ld: position differs from the data file's", a->id);
    }
    if (!(worst <= pos_tol))
        fail_msg("positions differ from the data file's by up to %g (beyond a cell vector)", worst);
}

/* --- (a) frames ------------------------------------------------------------ */

static void test_frames_every_interval_and_last_is_final_data(void **state)
{
    (void)state;
    dump_file d;
    data_file df;
    read_dump(plain_traj, &d);
    read_data(plain_data, &df);
    /* Like the time series: the first frame after the first step, then one
     * each INTERVAL_TAU of simulation time, and the final packing last. */
    const long every = lround(INTERVAL_TAU / DT);
    printf("  %d frames, every %ld steps, the last at step %ld\n", d.frames, every, d.steps[d.frames - 1]);
    assert_true(d.frames >= 3);
    for (int k = 0; k < d.frames - 1; k++)
        assert_int_equal(d.steps[k], 1 + k * every);
    assert_int_equal(d.steps[d.frames - 1], plain_steps);
    long gap = d.steps[d.frames - 1] - d.steps[d.frames - 2];
    assert_true(gap > 0 && gap <= every);
    assert_last_frame_is_data(&d, &df, 0.0);
    for (int k = 0; k < 3; k++)
        assert_true(d.tilt[k] == df.tilt[k]);
    assert_true(d.zlo == df.lo[2] && d.zhi == df.hi[2]);
    free_dump(&d);
    free(df.atoms);
}

/* --- (b) LAMMPS rerun ------------------------------------------------------ */

static void test_lmp_rerun_reads_the_trajectory(void **state)
{
    (void)state;
    if (!gp_test_have_lmp()) {
        printf("SKIPPED LOUDLY: lmp is not installed (apt-get install lammps); "
               "the trajectory was not read back by LAMMPS rerun\n");
        skip();
    }
    char input[600], out[600], log[600];
    snprintf(input, sizeof input, "%s/in.rerun", dir);
    snprintf(out, sizeof out, "%s/rerun.dump", dir);
    snprintf(log, sizeof log, "%s/rerun.log", dir);
    FILE *f = fopen(input, "w");
    assert_non_null(f);
    /* No forces are needed to read frames: pair_style none.  The tilt may
     * pass half a box length between two flips, as LAMMPS's own fix nph
     * lets it: box tilt large.  The dump fires on every frame's timestep. */
    fprintf(f,
            "units lj\natom_style sphere\natom_modify map array\nboundary p p p\nbox tilt large\n"
            "read_data %s\npair_style none\ncomm_modify cutoff 2.0\n"
            "dump back all custom 1 %s id x y z vx vy vz\n"
            "dump_modify back sort id format float %%.17g\n"
            "rerun %s dump x y z vx vy vz box yes\n",
            plain_data, out, plain_traj);
    fclose(f);
    char *argv[] = {"lmp", "-in", input, "-log", "none", "-screen", log, NULL};
    int rc = gp_test_run_program(argv, NULL);
    if (rc != 0) {
        char *text = gp_test_slurp(log);
        fail_msg("lmp rerun exited %d:\n%s", rc, text ? text : "(no log)");
    }
    dump_file ours, back;
    data_file df;
    read_dump(plain_traj, &ours);
    read_dump(out, &back);
    read_data(plain_data, &df);
    /* Every frame was read, at its timestep. */
    assert_int_equal(back.frames, ours.frames);
    for (int k = 0; k < ours.frames; k++)
        assert_int_equal(back.steps[k], ours.steps[k]);
    assert_last_frame_is_data(&back, &df, 1e-9);
    for (int k = 0; k < 3; k++)
        assert_true(fabs(back.tilt[k] - df.tilt[k]) < 1e-12);
    free_dump(&ours);
    free_dump(&back);
    free(df.atoms);
}

/* --- (c) SIGKILL and resume ------------------------------------------------ */

static long file_size(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0 ? (long)sb.st_size : -1;
}

static pid_t start_solver(const char *result, const char *ckpt, const char *log)
{
    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        if (!freopen("/dev/null", "w", stdout) || !freopen(log, "a", stderr))
            _exit(127);
        execl(GP_BUILD_DIR "/granpack-solve", GP_BUILD_DIR "/granpack-solve", job_path, "-o", result,
              "--checkpoint", ckpt, "--checkpoint-interval", "0.25", (char *)NULL);
        _exit(127);
    }
    return pid;
}

static void assert_same_file(const char *got, const char *want)
{
    char *a = gp_test_slurp(got), *b = gp_test_slurp(want);
    assert_non_null(a);
    assert_non_null(b);
    if (strcmp(a, b) != 0)
        fail_msg("%s (%zu bytes) differs from the uninterrupted run's %s (%zu bytes)", got, strlen(a), want,
                 strlen(b));
    free(a);
    free(b);
}

static void test_sigkill_and_resume_gives_the_same_trajectory(void **state)
{
    (void)state;
    char result[600], ckpt[600], log[600];
    snprintf(result, sizeof result, "%s/killed.result.json", dir);
    snprintf(ckpt, sizeof ckpt, "%s/killed.ckpt", dir);
    snprintf(log, sizeof log, "%s/killed.stderr", dir);
    unlink(log);
    int kills = 0, cuts = 0, status = 0;
    for (int attempt = 0; attempt < 10; attempt++) {
        pid_t pid = start_solver(result, ckpt, log);
        /* Killed after a checkpoint past a third of the job (then two
         * thirds), once the trajectory has grown past its length at that
         * checkpoint: the resumed run must cut those bytes off.  Frames
         * come every few milliseconds and checkpoints every 0.25 s, so the
         * kill nearly always lands before the next checkpoint (a "cut"). */
        long kill_at = (kills + 1) * plain_steps / 3, seen = -1, size_then = -1;
        struct timespec nap = {0, 1000000L};
        for (int waited = 0; waitpid(pid, &status, WNOHANG) == 0; waited++) {
            long steps = kills < 2 ? gp_test_progress_steps(ckpt) : -1;
            if (steps >= kill_at && seen < 0) {
                seen = steps;
                size_then = file_size(traj);
            }
            if (seen >= 0 && file_size(traj) > size_then) {
                kill(pid, SIGKILL);
                kills++;
                assert_int_equal(waitpid(pid, &status, 0), pid);
                cuts += gp_test_progress_steps(ckpt) == seen; /* no checkpoint came in between */
                break;
            }
            if (waited > 60000) { /* a minute: far more than the job takes */
                kill(pid, SIGKILL);
                waitpid(pid, &status, 0);
                fail_msg("granpack-solve still running after 60 s");
            }
            nanosleep(&nap, NULL);
        }
        if (WIFEXITED(status))
            break;
        assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    }
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    char *err = gp_test_slurp(log);
    int resumed = 0;
    for (const char *q = err; q && (q = strstr(q, "continuing from step")); q++)
        resumed++;
    printf("  %d kills (%d with the trajectory longer than at its checkpoint), %d runs continued from the "
           "checkpoint\n", kills, cuts, resumed);
    free(err);
    assert_int_equal(kills, 2);
    assert_true(cuts >= 1);
    assert_int_equal(resumed, kills);
    assert_same_file(traj, plain_traj);
    assert_same_file(series, plain_series);
    assert_same_file(data, plain_data);
    cJSON *r = gp_test_read_json(result);
    char *got = result_text(r);
    cJSON_Delete(r);
    assert_string_equal(got, plain_result);
    free(got);
    assert_int_equal(access(ckpt, F_OK), -1); /* removed once the result is written */
}

GP_TEST_MAIN("trajectory", run_plain, clean_up,
             cmocka_unit_test(test_frames_every_interval_and_last_is_final_data),
             cmocka_unit_test(test_lmp_rerun_reads_the_trajectory),
             cmocka_unit_test(test_sigkill_and_resume_gives_the_same_trajectory))
