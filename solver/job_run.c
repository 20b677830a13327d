/* job_run.c: the job mode of granpack-solve (see job_run.h). */
#include "job_run.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "initial.h"
#include "lammps_io.h"
#include "protocol.h"
#include "version.h"

/* Skin of the Verlet list: LAMMPS's default for lj units. */
#define JOB_SKIN 0.3

static volatile int stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

typedef struct {
    const char *job_path, *result_path, *checkpoint_path;
} job_args;

static int parse_args(int argc, char **argv, job_args *a)
{
    memset(a, 0, sizeof *a);
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "-o") == 0 && k + 1 < argc)
            a->result_path = argv[++k];
        else if (strcmp(argv[k], "--checkpoint") == 0 && k + 1 < argc)
            a->checkpoint_path = argv[++k];
        else if (argv[k][0] == '-' || a->job_path) {
            fprintf(stderr, "granpack-solve: unexpected argument '%s' (see --help)\n", argv[k]);
            return 2;
        } else
            a->job_path = argv[k];
    }
    if (!a->job_path) {
        fprintf(stderr, "granpack-solve: no job file given (see --help)\n");
        return 2;
    }
    return 0;
}

static char *read_file(const char *path, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (n + 1 == cap) {
            char *b = realloc(buf, cap *= 2);
            if (!b)
                free(buf);
            buf = b;
        }
    }
    fclose(f);
    if (!buf)
        snprintf(err, errlen, "%s: out of memory", path);
    else
        buf[n] = '\0';
    return buf;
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

static cJSON *state_json(const gp_state *st, int nbins)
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
    cJSON *h = cJSON_CreateObject();
    double *edges = malloc(((size_t)nbins + 1) * sizeof *edges);
    for (int k = 0; edges && k <= nbins; k++)
        edges[k] = (double)k / nbins;
    cJSON_AddItemToObject(h, "bin_edges", edges ? num_array(edges, nbins + 1) : cJSON_CreateArray());
    cJSON_AddItemToObject(h, "probability", num_array(st->histogram, nbins));
    free(edges);
    cJSON_AddItemToObject(o, "force_ratio_histogram", h);
    return o;
}

static cJSON *result_json(const gp_job *job, const gp_outcome *out, double wall, int n)
{
    cJSON *r = cJSON_CreateObject();
    cJSON_AddStringToObject(r, "solver_version", GP_SOLVER_VERSION);
    cJSON_AddStringToObject(r, "status", out->failed ? "error" : "ok");
    if (out->failed)
        cJSON_AddStringToObject(r, "error", out->error);
    else
        cJSON_AddNullToObject(r, "error");
    cJSON_AddItemToObject(r, "job", gp_job_to_json(job));
    cJSON_AddNumberToObject(r, "steps", (double)out->steps);
    add_num(r, "wall_seconds", wall);
    add_num(r, "us_per_particle_step", out->steps ? 1e6 * wall / ((double)out->steps * n) : 0.0);
    cJSON *chk = cJSON_CreateObject();
    add_num(chk, "max_momentum", out->max_momentum);
    cJSON_AddNumberToObject(chk, "flips", (double)out->flips);
    cJSON_AddNumberToObject(chk, "rebuilds", (double)out->rebuilds);
    cJSON_AddItemToObject(r, "self_check", chk);
    cJSON *states = cJSON_CreateArray();
    for (int k = 0; k < out->n_states; k++)
        cJSON_AddItemToArray(states, state_json(&out->states[k], job->histogram_bins));
    cJSON_AddItemToObject(r, "states", states);
    return r;
}

/* Writes text to path atomically (temporary file, then rename), or stdout. */
static int write_result(const char *path, const char *text)
{
    if (!path)
        return puts(text) < 0 ? -1 : 0;
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "w");
    if (!f)
        return -1;
    int bad = fputs(text, f) < 0 || fputc('\n', f) < 0;
    bad |= fflush(f) != 0 || fsync(fileno(f)) != 0;
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        unlink(tmp);
        return -1;
    }
    return 0;
}

static int run_job(const job_args *a, const gp_job *job)
{
    char err[512];
    gp_sim s;
    memset(&s, 0, sizeof s);
    gsl_rng *rng = gp_initial_rng(job->seed);
    if (!rng || gp_initial_state(&s, job, rng, err, sizeof err)) {
        fprintf(stderr, "granpack-solve: %s: %s\n", a->job_path, rng ? err : "out of memory");
        gsl_rng_free(rng);
        gp_sim_free(&s);
        return 1;
    }
    gsl_rng_free(rng);
    s.law = (gp_contact_law){job->kn, job->kt, job->gamma_n, job->gamma_t, job->friction, job->dt};
    s.skin = JOB_SKIN;
    s.barostat_on = 1;
    double p0 = job->protocol.method == GP_METHOD_I ? job->protocol.pressure : job->protocol.p_initial;
    gp_barostat_init(&s.baro, job->stress, p0, job->pdamp, job->drag, job->dt, s.p.n, &s.box);

    FILE *series = NULL;
    if (job->time_series_path && !(series = fopen(job->time_series_path, "w"))) {
        fprintf(stderr, "granpack-solve: %s: cannot write: %s\n", job->time_series_path, strerror(errno));
        gp_sim_free(&s);
        return 1;
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    gp_outcome out;
    memset(&out, 0, sizeof out);
    gp_sim_status st = gp_sim_setup(&s);
    int rc;
    if (st != GP_SIM_OK) {
        out.failed = 1;
        snprintf(out.error, sizeof out.error, "setup failed: %s", gp_sim_status_text(st));
        rc = 1;
    } else {
        rc = gp_protocol_run(&s, job, &out, &stop_requested, series);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (series)
        fclose(series);
    double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    int exit_code = rc == 0 ? 0 : (rc == 2 ? GP_EXIT_STOPPED : 1);
    if (rc == 0 && job->final_data_path &&
        gp_lammps_write_data(job->final_data_path, &s.box, &s.p, "granpack-solve final packing")) {
        fprintf(stderr, "granpack-solve: %s: cannot write: %s\n", job->final_data_path, strerror(errno));
        exit_code = 1;
    }
    if (rc != 2) {
        cJSON *res = result_json(job, &out, wall, s.p.n);
        char *text = cJSON_PrintUnformatted(res);
        if (!text || write_result(a->result_path, text)) {
            fprintf(stderr, "granpack-solve: %s: cannot write the result: %s\n",
                    a->result_path ? a->result_path : "stdout", strerror(errno));
            exit_code = 1;
        }
        free(text);
        cJSON_Delete(res);
    }
    if (out.failed)
        fprintf(stderr, "granpack-solve: %s: %s\n", a->job_path, out.error);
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
    char *text = read_file(a.job_path, err, sizeof err);
    if (!text) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        return 2;
    }
    gp_job job;
    rc = gp_job_parse(text, a.job_path, &job, err, sizeof err);
    free(text);
    if (rc) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        return 2;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    rc = run_job(&a, &job);
    gp_job_free(&job);
    return rc;
}
