/* job_run.c: the job mode of granpack-solve (see job_run.h). */
#include "job_run.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "checkpoint.h"
#include "exit_codes.h"
#include "gp_limits.h"
#include "governor.h"
#include "initial.h"
#include "input_file.h"
#include "isa.h"
#include "job_json.h"
#include "lammps_io.h"
#include "protocol.h"
#include "provenance.h"
#include "version.h"

/* Skin of the Verlet list: LAMMPS's default for lj units. */
#define JOB_SKIN 0.3

static volatile int stop_requested;
static volatile sig_atomic_t deadline_reached; /* the stop came from the deadline's timer */

static void on_signal(int sig)
{
    if (sig == SIGALRM)
        deadline_reached = 1;
    stop_requested = 1;
}

/* Wall time between checkpoints: a few minutes of work lost at most. */
#define DEFAULT_CHECKPOINT_INTERVAL 300.0

/* The margin before a deadline at which the run checkpoints and stops: room
 * for the step in progress and the checkpoint's write (see deadline_margin). */
#define DEADLINE_MARGIN_MIN 5.0       /* seconds */
#define DEADLINE_MARGIN_FRACTION 0.02 /* of the time from the start to the deadline */

typedef struct {
    const char *job_path, *result_path, *checkpoint_path;
    double checkpoint_interval;
    double deadline;     /* wall seconds from the start: --deadline, $GRANPACK_DEADLINE; 0: none */
    double started;      /* Unix time when the arguments were read: the deadline counts from it */
    int threads_option, threads_env; /* --threads, $GRANPACK_THREADS; 0 when not given */
    int threads;                     /* what this run uses (see resolve_threads) */
} job_args;

/* A thread count from the command line or the environment: a whole number
 * 1..GP_JOB_MAX_THREADS, or "auto" (GP_JOB_THREADS_AUTO).  Returns 0, or
 * GP_SOLVE_EXIT_BAD_JOB after a one-line message. */
static int parse_threads(const char *what, const char *v, int *out)
{
    char *end;
    errno = 0;
    if (strcmp(v, "auto") == 0) {
        *out = GP_JOB_THREADS_AUTO;
        return 0;
    }
    long n = strtol(v, &end, 10);
    if (end == v || *end || errno || n < 1 || n > GP_JOB_MAX_THREADS) {
        fprintf(stderr, "granpack-solve: %s: expected a whole number from 1 to %d or auto, got '%s'\n", what,
                GP_JOB_MAX_THREADS, v);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    *out = (int)n;
    return 0;
}

static double wall_clock(void)
{
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A number of seconds from the command line or the environment: finite and
 * above `low`.  Returns 0, or GP_SOLVE_EXIT_BAD_JOB after a one-line message. */
static int parse_seconds(const char *what, const char *v, double low, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(v, &end);
    if (end == v || *end || errno || !isfinite(d) || !(d > low)) {
        fprintf(stderr, "granpack-solve: %s: expected %s, got '%s'\n", what,
                low > 0 ? "a Unix time in seconds" : "seconds > 0", v);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    *out = d;
    return 0;
}

/* The deadline in wall seconds from the start (t0, Unix time): the earlier
 * of --deadline and $GRANPACK_DEADLINE (an absolute Unix time, which a batch
 * task knows and its children inherit); 0 when neither is given.  Only a run
 * with a checkpoint has one: without, stopping early would save nothing. */
static int resolve_deadline(job_args *a, double option, double t0)
{
    if (option > 0 && !a->checkpoint_path) {
        fprintf(stderr, "granpack-solve: --deadline needs --checkpoint (see --help)\n");
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    if (!a->checkpoint_path)
        return 0;
    const char *env = getenv("GRANPACK_DEADLINE");
    double at = 0;
    if (env && *env && parse_seconds("GRANPACK_DEADLINE", env, 1.0, &at))
        return GP_SOLVE_EXIT_BAD_JOB;
    double span = option;
    if (at > 0 && (span == 0 || at - t0 < span))
        span = at - t0 > 1e-6 ? at - t0 : 1e-6; /* past already: stop at once */
    a->deadline = span;
    return 0;
}

/* ---- the files a run writes: only its own --------------------------------- */

/* Whether a and b name one file: the same inode when both exist, else the
 * same directory (resolved) and name. */
static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    if (stat(a, &sa) == 0 && stat(b, &sb) == 0)
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    char da[PATH_MAX], db[PATH_MAX], ra[PATH_MAX], rb[PATH_MAX];
    snprintf(da, sizeof da, "%s", a);
    snprintf(db, sizeof db, "%s", b);
    const char *na = strrchr(a, '/') ? strrchr(a, '/') + 1 : a, *nb = strrchr(b, '/') ? strrchr(b, '/') + 1 : b;
    char *sla = strrchr(da, '/'), *slb = strrchr(db, '/');
    if (sla)
        sla[sla == da ? 1 : 0] = '\0';
    if (slb)
        slb[slb == db ? 1 : 0] = '\0';
    if (!realpath(sla ? da : ".", ra) || !realpath(slb ? db : ".", rb))
        return 0;
    return strcmp(ra, rb) == 0 && strcmp(na, nb) == 0;
}

/* A file this run will write (what: "-o", "--checkpoint") can be: not a
 * directory, in a directory that exists and is writable.  Checked before
 * the run, so that hours of work are not lost at the end.  0, or exit 2
 * after one line. */
static int check_writable(const char *what, const char *path)
{
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode)) {
        fprintf(stderr, "granpack-solve: %s %s: is a directory\n", what, path);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash)
        slash[slash == dir ? 1 : 0] = '\0';
    const char *d = slash ? dir : ".";
    if (stat(d, &st) != 0 || !S_ISDIR(st.st_mode)) {
        fprintf(stderr, "granpack-solve: %s %s: no directory %s\n", what, path, d);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    if (access(d, W_OK | X_OK) != 0) {
        fprintf(stderr, "granpack-solve: %s %s: directory %s is not writable (%s)\n", what, path, d,
                strerror(errno));
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    return 0;
}

/* An existing --checkpoint file must be a granpack checkpoint (its magic):
 * any other file (a typo naming notes.txt, the job file) is refused and left
 * alone, since the run would replace it and remove it at the end.  A file
 * with the magic that fails its checks is damaged, and the job starts afresh
 * (gp_checkpoint_read).  0, or exit 2 after one line. */
static int check_checkpoint_is_ours(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return 0; /* none yet: the run makes it */
    if (!S_ISREG(st.st_mode)) {
        fprintf(stderr, "granpack-solve: --checkpoint %s: exists and is not a regular file\n", path);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    char head[GP_CHECKPOINT_MAGIC_STEM];
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(head, 1, sizeof head, f) : 0;
    if (f)
        fclose(f);
    if (!f || n != sizeof head || memcmp(head, GP_CHECKPOINT_MAGIC, sizeof head) != 0) {
        fprintf(stderr, "granpack-solve: --checkpoint %s: exists and is not a granpack checkpoint; left alone "
                        "(remove it, or give another path)\n", path);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    return 0;
}

/* The job, the result and the checkpoint are three files, each writable
 * where it is written. */
static int check_files(const job_args *a)
{
    const char *name[3] = {"the job", "-o", "--checkpoint"};
    const char *path[3] = {a->job_path, a->result_path, a->checkpoint_path};
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (path[i] && path[j] && same_file(path[i], path[j])) {
                fprintf(stderr, "granpack-solve: %s and %s are one file (%s): they must be three different files\n",
                        name[i], name[j], path[j]);
                return GP_SOLVE_EXIT_BAD_JOB;
            }
    if (a->result_path && check_writable("-o", a->result_path))
        return GP_SOLVE_EXIT_BAD_JOB;
    if (a->checkpoint_path && (check_writable("--checkpoint", a->checkpoint_path) ||
                               check_checkpoint_is_ours(a->checkpoint_path)))
        return GP_SOLVE_EXIT_BAD_JOB;
    return 0;
}

static int parse_args(int argc, char **argv, job_args *a)
{
    memset(a, 0, sizeof *a);
    double t0 = wall_clock(), deadline = 0;
    a->started = t0;
    a->checkpoint_interval = DEFAULT_CHECKPOINT_INTERVAL;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "-o") == 0 && k + 1 < argc)
            a->result_path = argv[++k];
        else if (strcmp(argv[k], "--checkpoint") == 0 && k + 1 < argc)
            a->checkpoint_path = argv[++k];
        else if (strcmp(argv[k], "--checkpoint-interval") == 0 && k + 1 < argc) {
            char *end;
            const char *v = argv[++k];
            a->checkpoint_interval = strtod(v, &end);
            if (end == v || *end || !(a->checkpoint_interval > 0) || !isfinite(a->checkpoint_interval)) {
                fprintf(stderr, "granpack-solve: --checkpoint-interval: expected seconds > 0, got '%s'\n", v);
                return GP_SOLVE_EXIT_BAD_JOB;
            }
        } else if (strcmp(argv[k], "--threads") == 0 && k + 1 < argc) {
            if (parse_threads("--threads", argv[++k], &a->threads_option))
                return GP_SOLVE_EXIT_BAD_JOB;
        } else if (strcmp(argv[k], "--deadline") == 0 && k + 1 < argc) {
            if (parse_seconds("--deadline", argv[++k], 0.0, &deadline))
                return GP_SOLVE_EXIT_BAD_JOB;
        } else if (argv[k][0] == '-' || a->job_path) {
            fprintf(stderr, "granpack-solve: unexpected argument '%s' (see --help)\n", argv[k]);
            return GP_SOLVE_EXIT_BAD_JOB;
        } else
            a->job_path = argv[k];
    }
    if (!a->job_path) {
        fprintf(stderr, "granpack-solve: no job file given (see --help)\n");
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    if (check_files(a))
        return GP_SOLVE_EXIT_BAD_JOB;
    /* Checked even when --threads overrides it: a bad setting is an error. */
    const char *env = getenv("GRANPACK_THREADS");
    if (env && *env && parse_threads("GRANPACK_THREADS", env, &a->threads_env))
        return GP_SOLVE_EXIT_BAD_JOB;
    gp_governor g;
    char err[128];
    if (gp_governor_from_env(&g, 2, err, sizeof err) < 0) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    return resolve_deadline(a, deadline, t0);
}

/* How long before its deadline a run stops: 2 % of the time it was given,
 * at least 5 s, but that 5 s at most a tenth of the time (a run given less
 * than 50 s, as in the tests, still works 90 % of it). */
static double deadline_margin(double span)
{
    return fmax(DEADLINE_MARGIN_FRACTION * span, fmin(DEADLINE_MARGIN_MIN, 0.1 * span));
}

/* Arms a one-shot timer (SIGALRM, on_signal) for the margin before the
 * deadline; the run then stops as on SIGTERM: a checkpoint, exit 75. */
static void arm_deadline(const job_args *a)
{
    if (a->deadline <= 0)
        return;
    double left = a->deadline - deadline_margin(a->deadline) - (wall_clock() - a->started);
    if (left > 1e9)
        return; /* decades away: as good as none, and a time_t it fits */
    if (left < 1e-6)
        left = 1e-6; /* a zero it_value would disarm the timer */
    struct itimerval it;
    memset(&it, 0, sizeof it);
    it.it_value.tv_sec = (time_t)left;
    it.it_value.tv_usec = (suseconds_t)((left - (double)it.it_value.tv_sec) * 1e6);
    setitimer(ITIMER_REAL, &it, NULL);
}

/* --threads, else the job's "threads", else $GRANPACK_THREADS, else 1: the
 * most specific setting wins (a scheduler passes --threads for the cores it
 * gave the run); "auto" by the job's size and this process's cores. */
static int resolve_threads(const job_args *a, const gp_job *job)
{
    int t = a->threads_option ? a->threads_option
            : job->threads    ? job->threads
            : a->threads_env  ? a->threads_env
                              : 1;
    return t == GP_JOB_THREADS_AUTO ? gp_threads_auto(job->n_particles, gp_cores_available()) : t;
}

/* Numbers go out with 17 significant digits: cJSON's own printer may drop
 * the last one, and results must round-trip exactly. */
static void add_num(cJSON *o, const char *key, double v)
{
    char buf[40];
    if (!isfinite(v)) {
        cJSON_AddNullToObject(o, key);
        return;
    }
    snprintf(buf, sizeof buf, "%.17g", v);
    cJSON_AddRawToObject(o, key, buf);
}

static cJSON *num_array(const double *v, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int k = 0; k < n; k++) {
        char buf[40];
        snprintf(buf, sizeof buf, "%.17g", v[k]);
        cJSON_AddItemToArray(a, isfinite(v[k]) ? cJSON_CreateRaw(buf) : cJSON_CreateNull());
    }
    return a;
}

/* The state's coarse series (coarse.h) as columns: t, phi, pressure,
 * kinetic_energy, one number a sample each. */
static cJSON *coarse_json(const gp_coarse *c)
{
    static const char *const keys[GP_COARSE_VALUES] = {"t", "phi", "pressure", "kinetic_energy"};
    cJSON *o = cJSON_CreateObject();
    double *col = malloc(((size_t)c->n + 1) * sizeof *col);
    for (int q = 0; o && q < GP_COARSE_VALUES; q++) {
        for (int i = 0; col && i < c->n; i++)
            col[i] = c->v[(size_t)i * GP_COARSE_VALUES + q];
        cJSON_AddItemToObject(o, keys[q], col ? num_array(col, c->n) : cJSON_CreateArray());
    }
    free(col);
    return o;
}

/* held: the job holds its stages (gp_job_holds); without a hold the state
 * is what it was before holds existed.  coarse: the job keeps the series. */
static cJSON *state_json(const gp_state *st, int nbins, int held, int coarse)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "label", st->label);
    cJSON_AddNumberToObject(o, "index", st->index);
    add_num(o, "pressure_applied", st->pressure_applied);
    add_num(o, "pressure_measured", st->pressure_measured);
    add_num(o, "phi", st->phi);
    add_num(o, "z", st->contacts.z);
    add_num(o, "z_all", st->contacts.z_all);
    add_num(o, "rattler_fraction", st->contacts.rattler_fraction);
    cJSON_AddNumberToObject(o, "n_rattlers", st->contacts.n_rattlers);
    add_num(o, "f_slide", st->contacts.f_slide);
    cJSON_AddNumberToObject(o, "contacts", st->contacts.n_contacts);
    cJSON_AddItemToObject(o, "pressure_tensor", num_array(st->pressure_tensor, 6));
    cJSON_AddItemToObject(o, "cell_lengths", num_array(st->cell_lengths, 3));
    cJSON_AddItemToObject(o, "cell_angles", num_array(st->cell_angles, 3));
    add_num(o, "kinetic_energy", st->kinetic_energy);
    add_num(o, "t_jam", st->t_jam);
    add_num(o, "time", st->time);
    cJSON_AddNumberToObject(o, "steps", (double)st->steps);
    if (held) {
        add_num(o, "time_jammed", st->time_jammed);
        add_num(o, "phi_jammed", st->phi_jammed);
    }
    cJSON *h = cJSON_CreateObject();
    double *edges = malloc(((size_t)nbins + 1) * sizeof *edges);
    for (int k = 0; edges && k <= nbins; k++)
        edges[k] = (double)k / nbins;
    cJSON_AddItemToObject(h, "bin_edges", edges ? num_array(edges, nbins + 1) : cJSON_CreateArray());
    cJSON_AddItemToObject(h, "probability", num_array(st->histogram, nbins));
    free(edges);
    cJSON_AddItemToObject(o, "force_ratio_histogram", h);
    if (coarse)
        cJSON_AddItemToObject(o, "coarse_series", coarse_json(&st->coarse));
    return o;
}

/* What made the result (provenance.h); `run_seconds`: this run's wall time,
 * which started and ended bracket (earlier runs of a resumed job are the
 * scheduler's attempts). */
static cJSON *provenance_json(int threads, double run_seconds)
{
    char host[256], cpu[256], started[32], ended[32];
    time_t now = time(NULL);
    gp_provenance_host(host, sizeof host);
    gp_provenance_cpu(cpu, sizeof cpu);
    gp_provenance_utc(now - (time_t)llround(run_seconds), started, sizeof started);
    gp_provenance_utc(now, ended, sizeof ended);
    cJSON *p = cJSON_CreateObject();
    cJSON_AddStringToObject(p, "revision", gp_provenance_revision());
    cJSON_AddStringToObject(p, "compiler", gp_provenance_compiler());
    cJSON_AddStringToObject(p, "flags", gp_provenance_flags());
    cJSON_AddStringToObject(p, "isa", gp_isa_name(gp_isa_active()));
    cJSON_AddNumberToObject(p, "threads", threads);
    cJSON_AddStringToObject(p, "cjson_version", gp_provenance_cjson_version());
    cJSON_AddStringToObject(p, "gsl_version", gp_provenance_gsl_version());
    cJSON_AddStringToObject(p, "host", host);
    cJSON_AddStringToObject(p, "cpu", cpu);
    cJSON_AddStringToObject(p, "started", started);
    cJSON_AddStringToObject(p, "ended", ended);
    return p;
}

static cJSON *result_json(const gp_job *job, const gp_outcome *out, double wall, double run_seconds, int n,
                          int threads)
{
    cJSON *r = cJSON_CreateObject();
    cJSON_AddStringToObject(r, "solver_version", GP_SOLVER_VERSION);
    cJSON_AddItemToObject(r, "provenance", provenance_json(threads, run_seconds));
    cJSON_AddStringToObject(r, "status", out->failed ? "error" : "ok");
    if (out->failed)
        cJSON_AddStringToObject(r, "error", out->error);
    else
        cJSON_AddNullToObject(r, "error");
    cJSON_AddItemToObject(r, "job", gp_job_to_json(job));
    if (out->ended)
        cJSON_AddStringToObject(r, "protocol_end", out->end);
    else
        cJSON_AddNullToObject(r, "protocol_end");
    cJSON_AddNumberToObject(r, "steps", (double)out->steps);
    add_num(r, "wall_seconds", wall);
    add_num(r, "us_per_particle_step", out->steps ? 1e6 * wall / ((double)out->steps * n) : 0.0);
    cJSON_AddNumberToObject(r, "threads", threads); /* this run's, outside the job echo */
    cJSON *chk = cJSON_CreateObject();
    add_num(chk, "max_momentum", out->max_momentum);
    cJSON_AddNumberToObject(chk, "flips", (double)out->flips);
    cJSON_AddNumberToObject(chk, "rebuilds", (double)out->rebuilds);
    cJSON_AddItemToObject(r, "self_check", chk);
    cJSON *states = cJSON_CreateArray();
    for (int k = 0; k < out->n_states; k++)
        cJSON_AddItemToArray(states, state_json(&out->states[k], job->histogram_bins, gp_job_holds(job), job->coarse_series));
    cJSON_AddItemToObject(r, "states", states);
    return r;
}

/* Writes text to path atomically (temporary file, then rename), or stdout.
 * A path that exists and is not a regular file (/dev/null, /dev/stdout, a
 * FIFO) is written in place, unless regular_only: a rename would replace the
 * device or FIFO itself with a file, and as root that swaps out /dev/null
 * for everyone. */
static int write_file(const char *path, const char *text, int regular_only)
{
    if (!path)
        return puts(text) < 0 ? -1 : 0;
    struct stat sb;
    int in_place = !regular_only && stat(path, &sb) == 0 && !S_ISREG(sb.st_mode);
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(in_place ? path : tmp, "w");
    if (!f)
        return -1;
    int bad = fputs(text, f) < 0 || fputc('\n', f) < 0;
    bad |= fflush(f) != 0 || (!in_place && fsync(fileno(f)) != 0);
    bad |= fclose(f) != 0;
    if (in_place)
        return bad ? -1 : 0;
    if (bad || rename(tmp, path) != 0) {
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* The result: written in place when -o names a device or a pipe
 * (/dev/stdout), else atomically. */
static int write_result(const char *path, const char *text)
{
    return write_file(path, text, 0);
}

/* A fresh simulation from the job's seed, set up for its first stage. */
static int new_sim(const job_args *a, const gp_job *job, gp_sim *s)
{
    char err[512];
    gsl_rng *rng = gp_initial_rng(job->seed);
    if (!rng || gp_initial_state(s, job, rng, err, sizeof err)) {
        fprintf(stderr, "granpack-solve: %s: %s\n", a->job_path, rng ? err : "out of memory");
        gsl_rng_free(rng);
        return 1;
    }
    gsl_rng_free(rng);
    s->law = (gp_contact_law){job->kn, job->kt, job->gamma_n, job->gamma_t, job->friction, job->dt};
    s->skin = JOB_SKIN;
    s->barostat_on = 1;
    double p0 = job->protocol.method == GP_METHOD_I ? job->protocol.pressure : job->protocol.p_initial;
    gp_barostat_init(&s->baro, job->stress, p0, job->pdamp, job->drag, job->dt, s->p.n, &s->box);
    return 0;
}

typedef struct {
    const job_args *args;
    const gp_job *job;
    const char *key;          /* the job echo: which job a checkpoint belongs to */
    FILE *series;
    FILE *trajectory;         /* output.trajectory, or NULL */
    char *trajectory_buffer;  /* its stdio buffer (gp_lammps_stream_buffer), or NULL */
    double wall_before;       /* wall seconds of earlier runs (from the checkpoint) */
    struct timespec t0;
} run_state;

static double elapsed(const run_state *r)
{
    struct timespec t1;
    clock_gettime(CLOCK_MONOTONIC, &t1);
    return r->wall_before + (double)(t1.tv_sec - r->t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - r->t0.tv_nsec);
}

/* CKPT.progress, beside the checkpoint: "steps N" (the steps the checkpoint
 * holds) and "wall_seconds W" (of the whole job so far), written atomically
 * after each checkpoint.  A scheduler tells from it whether a run that
 * stopped at its time limit got further than the one before (it cannot read
 * the checkpoint itself, whose format is the solver's).  A run killed between
 * the two writes leaves the older count: progress is never overstated. */
static void progress_path(const job_args *a, char *out, size_t len)
{
    snprintf(out, len, "%s.progress", a->checkpoint_path);
}

static void write_progress(const run_state *r, long steps, double wall)
{
    char path[4200], text[128];
    progress_path(r->args, path, sizeof path);
    snprintf(text, sizeof text, "steps %ld\nwall_seconds %.3f", steps, wall);
    /* Always a new file renamed into place: whatever stands at the path (a
     * FIFO blocked the run at its first checkpoint, SIGTERM included) is
     * replaced, never opened. */
    if (write_file(path, text, 1) != 0)
        fprintf(stderr, "granpack-solve: %s: cannot write: %s\n", path, strerror(errno));
}

static int save_checkpoint(void *ctx, const gp_sim *s, const gp_protocol_pos *pos, const gp_outcome *out)
{
    run_state *r = ctx;
    gp_checkpoint_extra extra = {r->job->histogram_bins, elapsed(r), r->series ? ftell(r->series) : 0,
                                 r->trajectory ? ftell(r->trajectory) : -1};
    /* A length it cannot tell would leave the trajectory record out of the checkpoint. */
    if (r->trajectory && extra.trajectory_bytes < 0) {
        fprintf(stderr, "granpack-solve: %s: cannot tell its length: %s\n", r->job->trajectory_path,
                strerror(errno));
        return -1;
    }
    if (gp_checkpoint_write(r->args->checkpoint_path, r->key, s, pos, out, &extra) == 0) {
        write_progress(r, s->step, extra.wall_seconds);
        return 0;
    }
    fprintf(stderr, "granpack-solve: %s: cannot write the checkpoint: %s\n", r->args->checkpoint_path,
            strerror(errno));
    return -1;
}

/* Continues from the checkpoint when there is a valid one of this job: 0
 * resumed, 1 start afresh.  Any other file there (damaged, truncated,
 * another job's, not a checkpoint) is reported in one line and the job
 * starts afresh: a job is deterministic, so the result is the same, and
 * refusing would fail the job again on every retry while the file stays.
 * The next checkpoint replaces the file. */
static int resume(run_state *r, gp_sim *s, gp_protocol_pos *pos, gp_outcome *out, long *series_bytes,
                  long *trajectory_bytes)
{
    const char *path = r->args->checkpoint_path;
    if (!path)
        return 1;
    char err[512];
    gp_checkpoint_extra extra = {0, 0.0, 0, -1};
    int rc = gp_checkpoint_read(path, r->job, r->key, s, pos, out, &extra, err, sizeof err);
    if (rc == 0) {
        r->wall_before = extra.wall_seconds;
        *series_bytes = extra.series_bytes;
        *trajectory_bytes = extra.trajectory_bytes;
        fprintf(stderr, "granpack-solve: %s: continuing from step %ld\n", path, s->step);
        return 0;
    }
    gp_sim_free(s);
    gp_protocol_pos_free(pos);
    gp_outcome_free(out);
    memset(s, 0, sizeof *s);
    if (rc == -1)
        fprintf(stderr, "granpack-solve: %s; starting %s afresh\n", err, r->args->job_path);
    return 1;
}

/* The title line of a final packing's data file: what made it, so that a
 * file copied away from its folder still says which job it is.  Under
 * LAMMPS's 256-character line (read_data reads the title as one line). */
#define DATA_TITLE_MAX 240
static const char *data_title(const gp_job *job, char *buf, size_t len)
{
    const gp_protocol *p = &job->protocol;
    int n = snprintf(buf, len, "granpack-solve final packing: n_particles=%d seed=%lu friction=%.10g method=%s",
                     job->n_particles, job->seed, job->friction, gp_method_name(p->method));
    if (n > 0 && (size_t)n < len && p->method != GP_METHOD_V)
        n += snprintf(buf + n, len - (size_t)n, " pressure=%.10g", p->pressure);
    if (n > 0 && (size_t)n < len && p->method != GP_METHOD_I)
        n += snprintf(buf + n, len - (size_t)n, " p_initial=%.10g", p->p_initial);
    if (n > 0 && (size_t)n < len && p->method == GP_METHOD_III)
        n += snprintf(buf + n, len - (size_t)n, " cycles=%d", p->cycles);
    if (n > 0 && (size_t)n < len && p->method == GP_METHOD_IV)
        n += snprintf(buf + n, len - (size_t)n, " steps=%d", p->steps);
    if (n > 0 && (size_t)n < len && p->method == GP_METHOD_V)
        n += snprintf(buf + n, len - (size_t)n, " dphi=%.10g", p->dphi);
    if (n > 0 && (size_t)n < len)
        snprintf(buf + n, len - (size_t)n, " pdamp=%.10g drag=%.10g stress=%s", job->pdamp, job->drag,
                 gp_stress_mode_name(job->stress));
    return buf;
}

/* The time series or the trajectory: a new file (resume_bytes < 0), or cut
 * back to its length at the checkpoint, which drops what a killed run wrote
 * after it; with buffer, given a frame-sized stdio buffer (*buffer, to free
 * after it is closed). */
static FILE *open_output(const char *path, long resume_bytes, char **buffer)
{
    FILE *f = fopen(path, resume_bytes < 0 ? "w" : "r+");
    if (f && buffer)
        *buffer = gp_lammps_stream_buffer(f);
    if (f && resume_bytes >= 0 && (ftruncate(fileno(f), resume_bytes) != 0 || fseek(f, resume_bytes, SEEK_SET) != 0)) {
        const int e = errno;
        fclose(f);
        errno = e;
        return NULL;
    }
    return f;
}

/* Closes a file written with stdio: 0, or -1 with errno set when a write
 * failed (disk full), which shows in the error flag or when the last buffer
 * is flushed.  A stopped run's files are cut back to the checkpoint when it
 * resumes. */
static int close_output(FILE *f)
{
    int bad = ferror(f);
    if (fclose(f) != 0)
        return -1;
    if (bad)
        errno = EIO;
    return bad ? -1 : 0;
}

static int write_outcome(const run_state *r, const gp_sim *s, const gp_outcome *out)
{
    const double wall = elapsed(r);
    cJSON *res = result_json(r->job, out, wall, wall - r->wall_before, s->p.n, r->args->threads);
    char *text = cJSON_PrintUnformatted(res);
    int rc = 0;
    if (!text || write_result(r->args->result_path, text)) {
        fprintf(stderr, "granpack-solve: %s: cannot write the result: %s\n",
                r->args->result_path ? r->args->result_path : "stdout", strerror(errno));
        rc = 1;
    }
    free(text);
    cJSON_Delete(res);
    return rc;
}

/* A requested output that cannot be written fails the run like any runtime
 * failure: the result has status "error" and says which output and why, and
 * the exit code is 1.  The first failure is the one reported. */
static void output_failed(gp_outcome *out, const char *key, const char *path, int err)
{
    if (out->failed)
        return;
    out->failed = 1;
    /* The reason before the path, which may be cut at the message's length. */
    snprintf(out->error, sizeof out->error, "cannot write %s (%s): %s", key, strerror(err ? err : EIO), path);
}

static int run_job(const job_args *a, const gp_job *job, const char *key)
{
    run_state r = {a, job, key, NULL, NULL, NULL, 0.0, {0, 0}};
    clock_gettime(CLOCK_MONOTONIC, &r.t0);
    gp_sim s;
    gp_protocol_pos pos;
    gp_outcome out;
    memset(&s, 0, sizeof s);
    memset(&pos, 0, sizeof pos);
    memset(&out, 0, sizeof out);
    long series_bytes = -1, trajectory_bytes = -1;
    int fresh = resume(&r, &s, &pos, &out, &series_bytes, &trajectory_bytes);
    if (fresh && new_sim(a, job, &s)) {
        gp_sim_free(&s);
        return 1;
    }
    /* This invocation's thread count, fresh or resumed: a checkpoint does not
     * carry one (it resumes under any), so a run never inherits it. */
    s.threads = a->threads;
    gp_governor governor;
    char gerr[128];
    int rc = 0, governed = gp_governor_from_env(&governor, a->threads, gerr, sizeof gerr);
    if (governed < 0) { /* checked by parse_args: not reached */
        fprintf(stderr, "granpack-solve: %s\n", gerr);
        gp_sim_free(&s);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    s.governor = governed ? &governor : NULL;
    if (job->time_series_path && !(r.series = open_output(job->time_series_path, series_bytes, NULL))) {
        output_failed(&out, "output.time_series", job->time_series_path, errno);
        rc = 1;
    }
    if (rc == 0 && job->trajectory_path && !(r.trajectory = open_output(job->trajectory_path, trajectory_bytes, &r.trajectory_buffer))) {
        output_failed(&out, "output.trajectory", job->trajectory_path, errno);
        rc = 1;
    }
    if (rc == 0 && fresh) {
        gp_sim_status st = gp_sim_setup(&s);
        if (st != GP_SIM_OK) {
            out.failed = 1;
            out.deterministic = gp_sim_status_repeats(st);
            snprintf(out.error, sizeof out.error, "setup failed: %s", gp_sim_status_text(st));
            rc = 1;
        }
    }
    gp_protocol_io io = {&stop_requested, r.series, a->checkpoint_path ? save_checkpoint : NULL, &r,
                         a->checkpoint_interval, r.trajectory};
    if (rc == 0)
        rc = gp_protocol_run(&s, job, &pos, &out, &io);
    if (r.series && close_output(r.series) != 0 && rc != 2) {
        output_failed(&out, "output.time_series", job->time_series_path, errno);
        rc = 1;
    }
    if (r.trajectory && close_output(r.trajectory) != 0 && rc != 2) {
        output_failed(&out, "output.trajectory", job->trajectory_path, errno);
        rc = 1;
    }
    free(r.trajectory_buffer);
    char title[DATA_TITLE_MAX];
    if (rc == 0 && job->final_data_path &&
        gp_lammps_write_data(job->final_data_path, &s.box, &s.p, data_title(job, title, sizeof title), s.threads)) {
        output_failed(&out, "output.final_data", job->final_data_path, errno);
        rc = 1;
    }
    int exit_code = rc == 0   ? GP_SOLVE_EXIT_JAMMED
                    : rc == 2 ? GP_SOLVE_EXIT_STOPPED
                    : out.deterministic ? GP_SOLVE_EXIT_DETERMINISTIC
                                        : GP_SOLVE_EXIT_FAILED;
    if (rc != 2 && write_outcome(&r, &s, &out))
        exit_code = GP_SOLVE_EXIT_FAILED;
    /* The result is safely written: its checkpoint has served (a failure
     * that repeats needs it no more than a success). */
    if (rc != 2 && a->checkpoint_path && exit_code != GP_SOLVE_EXIT_FAILED) {
        char path[4200];
        progress_path(a, path, sizeof path);
        unlink(a->checkpoint_path);
        unlink(path);
    }
    if (rc == 2 && deadline_reached)
        fprintf(stderr, "granpack-solve: %s: checkpointed at step %ld, %.1f s before the deadline of %.1f s;"
                " run again to continue\n", a->job_path, s.step,
                fmax(0.0, a->deadline - (wall_clock() - a->started)), a->deadline);
    if (out.failed)
        fprintf(stderr, "granpack-solve: %s: %s\n", a->job_path, out.error);
    gp_protocol_pos_free(&pos);
    gp_outcome_free(&out);
    gp_sim_free(&s);
    return exit_code;
}

int gp_job_main(int argc, char **argv)
{
    job_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc)
        return rc;
    char err[1024];
    size_t len;
    char *text = gp_input_read_text(a.job_path, "job file", GP_LIMIT_JOB_BYTES, &len, err, sizeof err);
    if (!text) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    gp_job job;
    rc = gp_job_parse(text, a.job_path, &job, err, sizeof err);
    free(text);
    if (rc) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        return rc == GP_JOB_NOMEM ? GP_SOLVE_EXIT_FAILED : GP_SOLVE_EXIT_BAD_JOB; /* memory is no bad job */
    }
    a.threads = resolve_threads(&a, &job);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sa.sa_flags = SA_RESTART; /* the deadline's SIGALRM must not fail a write */
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGALRM, &sa, NULL);
    arm_deadline(&a);
    cJSON *echo = gp_job_to_json(&job);
    char *key = echo ? cJSON_PrintUnformatted(echo) : NULL;
    cJSON_Delete(echo);
    if (!key) {
        fprintf(stderr, "granpack-solve: %s: out of memory\n", a.job_path);
        gp_job_free(&job);
        return GP_SOLVE_EXIT_FAILED;
    }
    rc = run_job(&a, &job, key);
    free(key);
    gp_job_free(&job);
    return rc;
}
