/* fake_solve.c: a stand-in for granpack-solve with the same command line and
 * exit statuses, for the scheduler tests.  It "simulates" in chunks of sleep,
 * checkpointing after each, and writes a result whose numbers depend only on
 * the job text (so they are identical however often it was interrupted).
 *
 *   fake_solve JOB.json -o RESULT.json --checkpoint CKPT [--threads N] [--deadline S]
 *
 * The result records N (default 1) as its "threads", as the real one does;
 * --deadline is only logged (it never stops at it, and writes no CKPT.progress:
 * to the scheduler, a fake solver stopped at its time limit made no progress).
 * Environment (seed lists are comma-separated):
 *   FAKE_SOLVE_MS            total sleep in ms (default 200), in 10 chunks
 *   FAKE_SOLVE_REVISION      the revision its --version prints and its results' provenance
 *                            names (default "fake-solve")
 *   FAKE_SOLVE_CRASH_SEEDS   abort() halfway (a crash), every attempt
 *   FAKE_SOLVE_CRASH_ONCE_SEEDS  crash on the first attempt only (marker CKPT.crashed)
 *   FAKE_SOLVE_CRASH_SIGNAL  crash by this signal (e.g. 9: as if killed by the OOM killer)
 *                            instead of abort()
 *   FAKE_SOLVE_HANG_SEEDS    never finish, and ignore SIGTERM
 *   FAKE_SOLVE_FAIL_SEEDS    write a result with status "error", exit 1
 *   FAKE_SOLVE_REJECT_SEEDS  exit 2 (bad job), no result
 *   FAKE_SOLVE_LOG           append "start", "resume", "end" and "OVERLAP" lines here, and
 *                            "threads N cpus C" (C: $SLURM_CPUS_PER_TASK, 0 outside Slurm), and
 *                            "SLURM_JWT set" or "SLURM_JWT unset" (a solver must not get the token)
 *   FAKE_SOLVE_THREADS_FILE  "RUNNING MOST": the threads of the fake solvers running now and the
 *                            most ever running at once (each adds its N while it holds its
 *                            checkpoint; a crashed one is never taken off)
 *   FAKE_SOLVE_RESULT_FROM   instead of writing a result, make RESULT.json a symbolic link to this
 *                            path (any file, a directory, /dev/zero) and exit 0: what the
 *                            scheduler's result reader must survive
 *   FAKE_SOLVE_KWW           "phi_0,phi_inf,alpha,beta,noise": method III's phi at cycle k follows
 *                            KWW, phi_inf - (phi_inf - phi_0) exp(-(k/alpha)^beta), plus a uniform
 *                            deviate of width `noise` per seed and cycle (default: random phi)
 * States have the real solver's shape: I "final"; II "initial", "final"; III "cycle k"
 * (k = 1..cycles, index k); IV "step k" (k = 0..steps, step 0 at p_initial); V "step k"
 * (k = 0..3, step 0 jammed at p_initial, then volume steps of dphi with pressure_applied
 * null and a falling measured pressure).
 * Two fake solvers on the same checkpoint at once is the bug the lease tests
 * look for: each holds flock(CKPT.lock); one that cannot get it logs OVERLAP.
 * SIGTERM/SIGINT: checkpoint at the next chunk boundary and exit 75. */
#include "util.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <time.h>
#include <unistd.h>

#define CHUNKS 10

/* The revision it claims to be built from: $FAKE_SOLVE_REVISION, else
 * "fake-solve". */
static const char *fake_revision(void)
{
    const char *v = getenv("FAKE_SOLVE_REVISION");
    return v && *v ? v : "fake-solve";
}

static volatile sig_atomic_t stop_requested;

static void on_term(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    if (b)
        b[n] = '\0';
    fclose(f);
    return b;
}

static void write_atomic(const char *path, const char *text)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "w");
    if (!f) {
        fprintf(stderr, "fake_solve: cannot write %s: %s\n", tmp, strerror(errno));
        exit(1);
    }
    fputs(text, f);
    fflush(f);
    fsync(fileno(f));
    fclose(f);
    rename(tmp, path);
}

static void logf_line(const char *fmt, const char *a, long b)
{
    const char *path = getenv("FAKE_SOLVE_LOG");
    if (!path)
        return;
    FILE *f = fopen(path, "a");
    if (!f)
        return;
    fprintf(f, fmt, a, b);
    fputc('\n', f);
    fclose(f);
}

/* Adds delta to the running threads of FAKE_SOLVE_THREADS_FILE (under its
 * flock) and keeps the most seen. */
static void count_threads(int delta)
{
    const char *path = getenv("FAKE_SOLVE_THREADS_FILE");
    int fd = path ? open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644) : -1;
    if (fd < 0)
        return;
    while (flock(fd, LOCK_EX) != 0 && errno == EINTR)
        ;
    char buf[64] = "";
    ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
    long running = 0, most = 0;
    if (n > 0)
        sscanf(buf, "%ld %ld", &running, &most);
    running += delta;
    if (running > most)
        most = running;
    int len = snprintf(buf, sizeof buf, "%ld %ld\n", running, most);
    if (ftruncate(fd, 0) != 0 || pwrite(fd, buf, (size_t)len, 0) != len)
        fprintf(stderr, "fake_solve: cannot write %s\n", path);
    close(fd); /* releases the lock */
}

/* A crash: abort(), or FAKE_SOLVE_CRASH_SIGNAL's signal. */
static void crash(void)
{
    const char *sig = getenv("FAKE_SOLVE_CRASH_SIGNAL");
    if (sig && atoi(sig) > 0) {
        fflush(stderr);
        raise(atoi(sig));
    }
    abort();
}

static int seed_listed(const char *var, long seed)
{
    const char *v = getenv(var);
    if (!v)
        return 0;
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", v);
    for (char *t = strtok(buf, ","); t; t = strtok(NULL, ","))
        if (atol(t) == seed)
            return 1;
    return 0;
}

/* A number in [0, 1) from the job text and a salt (FNV-1a, 64 bits). */
static double u01(const char *text, unsigned salt)
{
    uint64_t h = 1469598103934665603ULL;
    for (const unsigned char *p = (const unsigned char *)text; *p; p++)
        h = (h ^ *p) * 1099511628211ULL;
    h = (h ^ salt) * 1099511628211ULL;
    h ^= h >> 29;
    h *= 0xbf58476d1ce4e5b9ULL;
    h ^= h >> 32;
    return (double)(h >> 11) / 9007199254740992.0;
}

static void sleep_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR && !stop_requested)
        ;
}

/* One state; p_applied NaN is written as null (method V's volume steps). */
static cJSON *state(const char *job_text, const char *label, int index, double p_applied, double pressure,
                    double phi)
{
    cJSON *s = cJSON_CreateObject();
    unsigned salt = (unsigned)index * 16u;
    double z = 4.0 + 2.0 * u01(job_text, salt + 1);
    cJSON_AddStringToObject(s, "label", label);
    cJSON_AddNumberToObject(s, "index", index);
    if (isnan(p_applied))
        cJSON_AddNullToObject(s, "pressure_applied");
    else
        cJSON_AddNumberToObject(s, "pressure_applied", p_applied);
    cJSON_AddNumberToObject(s, "pressure_measured", pressure * (1.0 + 0.01 * (u01(job_text, salt + 2) - 0.5)));
    cJSON_AddNumberToObject(s, "phi", phi);
    cJSON_AddNumberToObject(s, "z", z);
    cJSON_AddNumberToObject(s, "z_all", z - 0.3 * u01(job_text, salt + 4));
    double rf = 0.02 + 0.05 * u01(job_text, salt + 5);
    cJSON_AddNumberToObject(s, "rattler_fraction", rf);
    cJSON_AddNumberToObject(s, "n_rattlers", (int)(rf * 100));
    cJSON_AddNumberToObject(s, "f_slide", 0.1 * u01(job_text, salt + 6));
    cJSON_AddNumberToObject(s, "contacts", 100 + (int)(100 * u01(job_text, salt + 7)));
    double t[6];
    for (int k = 0; k < 6; k++) /* diagonal within 1% of the pressure, off-diagonal within 0.5% */
        t[k] = pressure * (k < 3 ? 1.0 + 0.02 * (u01(job_text, salt + 9 + k) - 0.5)
                                 : 0.01 * (u01(job_text, salt + 9 + k) - 0.5));
    cJSON_AddItemToObject(s, "pressure_tensor", cJSON_CreateDoubleArray(t, 6));
    double len[3] = {10, 10, 10}, ang[3] = {90, 90, 90};
    cJSON_AddItemToObject(s, "cell_lengths", cJSON_CreateDoubleArray(len, 3));
    cJSON_AddItemToObject(s, "cell_angles", cJSON_CreateDoubleArray(ang, 3));
    cJSON_AddNumberToObject(s, "kinetic_energy", 1e-12);
    cJSON_AddNumberToObject(s, "t_jam", 1000.0 * u01(job_text, salt + 8));
    cJSON_AddNumberToObject(s, "time", 5000.0);
    cJSON_AddNumberToObject(s, "steps", 1000 * (index + 1));
    cJSON *h = cJSON_AddObjectToObject(s, "force_ratio_histogram");
    double edges[3] = {0, 0.5, 1}, low = 0.6 + 0.2 * u01(job_text, salt + 15), prob[2] = {low, 1.0 - low};
    cJSON_AddItemToObject(h, "bin_edges", cJSON_CreateDoubleArray(edges, 3));
    cJSON_AddItemToObject(h, "probability", cJSON_CreateDoubleArray(prob, 2));
    /* A coarse series of the real one's shape: 21 samples, 5 a decade, to the state's time. */
    double ct[21], cphi[21], cp[21], cke[21];
    for (int k = 0; k < 21; k++) {
        ct[k] = 5000.0 * pow(10.0, (k - 20) / 5.0);
        cphi[k] = 0.05 + (phi - 0.05) * (1.0 - exp(-ct[k] / 100.0));
        cp[k] = pressure * (1.0 - exp(-ct[k] / 100.0)) + 1e-9;
        cke[k] = 1e-3 * exp(-ct[k] / 300.0) + 1e-12;
    }
    cJSON *c = cJSON_AddObjectToObject(s, "coarse_series");
    cJSON_AddItemToObject(c, "t", cJSON_CreateDoubleArray(ct, 21));
    cJSON_AddItemToObject(c, "phi", cJSON_CreateDoubleArray(cphi, 21));
    cJSON_AddItemToObject(c, "pressure", cJSON_CreateDoubleArray(cp, 21));
    cJSON_AddItemToObject(c, "kinetic_energy", cJSON_CreateDoubleArray(cke, 21));
    return s;
}

static double number(const cJSON *o, const char *key, double dflt)
{
    const cJSON *x = cJSON_GetObjectItem(o, key);
    return cJSON_IsNumber(x) ? x->valuedouble : dflt;
}

/* phi of every state but method III's KWW cycles. */
static double random_phi(const char *job_text, int index)
{
    return 0.60 + 0.04 * u01(job_text, (unsigned)index * 16u + 3);
}

static double cycle_phi(const char *job_text, int k)
{
    double a[5];
    const char *kww = getenv("FAKE_SOLVE_KWW");
    if (!kww || sscanf(kww, "%lf,%lf,%lf,%lf,%lf", &a[0], &a[1], &a[2], &a[3], &a[4]) != 5)
        return random_phi(job_text, k);
    return a[1] - (a[1] - a[0]) * exp(-pow(k / a[2], a[3])) + a[4] * (u01(job_text, (unsigned)k * 16u + 3) - 0.5);
}

/* The states of the job's protocol, in the real solver's shape (see the top). */
static void add_states(cJSON *states, const char *job_text, const cJSON *proto)
{
    const char *m = cJSON_GetStringValue(cJSON_GetObjectItem(proto, "method"));
    double p = number(proto, "pressure", 1e-3), p0 = number(proto, "p_initial", 1e-1);
    char label[32];
    if (strcmp(m, "III") == 0) {
        int n = (int)number(proto, "cycles", 1);
        for (int k = 1; k <= n; k++) {
            snprintf(label, sizeof label, "cycle %d", k);
            cJSON_AddItemToArray(states, state(job_text, label, k, p, p, cycle_phi(job_text, k)));
        }
    } else if (strcmp(m, "IV") == 0) {
        int n = (int)number(proto, "steps", 1);
        for (int k = 0; k <= n; k++) {
            double pk = k == n ? p : p0 - k * (p0 - p) / n;
            snprintf(label, sizeof label, "step %d", k);
            cJSON_AddItemToArray(states, state(job_text, label, k, pk, pk, random_phi(job_text, k)));
        }
    } else if (strcmp(m, "V") == 0) {
        double dphi = number(proto, "dphi", 0.01), phi = 0.64 + 0.01 * u01(job_text, 99);
        for (int k = 0; k <= 3; k++) {
            snprintf(label, sizeof label, "step %d", k);
            cJSON_AddItemToArray(states, state(job_text, label, k, k == 0 ? p0 : NAN, p0 * pow(10.0, -k),
                                               phi - k * dphi));
        }
    } else {
        if (strcmp(m, "II") == 0)
            cJSON_AddItemToArray(states, state(job_text, "initial", 0, p0, p0, random_phi(job_text, 0)));
        int i = strcmp(m, "II") == 0;
        cJSON_AddItemToArray(states, state(job_text, "final", i, p, p, random_phi(job_text, i)));
    }
}

static void write_result(const char *path, const char *job_text, cJSON *job, const char *error, int threads)
{
    cJSON *r = cJSON_CreateObject();
    cJSON_AddStringToObject(r, "solver_version", "fake_solve 1");
    /* The real solver's fields (schemas/result.schema.json), fixed values. */
    cJSON *prov = cJSON_AddObjectToObject(r, "provenance");
    cJSON_AddStringToObject(prov, "revision", fake_revision());
    cJSON_AddStringToObject(prov, "compiler", "fake");
    cJSON_AddStringToObject(prov, "flags", "");
    cJSON_AddStringToObject(prov, "isa", "scalar");
    cJSON_AddNumberToObject(prov, "threads", threads);
    cJSON_AddStringToObject(prov, "cjson_version", cJSON_Version());
    cJSON_AddStringToObject(prov, "gsl_version", "none");
    cJSON_AddStringToObject(prov, "host", "fake");
    cJSON_AddStringToObject(prov, "cpu", "fake");
    cJSON_AddStringToObject(prov, "started", "2026-01-01T00:00:00Z");
    cJSON_AddStringToObject(prov, "ended", "2026-01-01T00:00:00Z");
    cJSON_AddStringToObject(r, "status", error ? "error" : "ok");
    if (error)
        cJSON_AddStringToObject(r, "error", error);
    else
        cJSON_AddNullToObject(r, "error");
    /* the job as sent, every number exact, as granpack-solve echoes it */
    cJSON_AddItemToObject(r, "job", gp_util_json_exact_tree(job));
    cJSON_AddNumberToObject(r, "steps", CHUNKS * 1000);
    cJSON_AddNumberToObject(r, "wall_seconds", 0.1);
    cJSON_AddNumberToObject(r, "us_per_particle_step", 1.0);
    cJSON_AddNumberToObject(r, "threads", threads);
    cJSON *check = cJSON_AddObjectToObject(r, "self_check");
    cJSON_AddNumberToObject(check, "max_momentum", 1e-15);
    cJSON_AddNumberToObject(check, "flips", 0);
    cJSON_AddNumberToObject(check, "rebuilds", 0);
    cJSON *states = cJSON_AddArrayToObject(r, "states");
    if (!error)
        add_states(states, job_text, cJSON_GetObjectItem(job, "protocol"));
    char *text = cJSON_Print(r);
    write_atomic(path, text);
    free(text);
    cJSON_Delete(r);
}

/* Frees the job (LeakSanitizer checks this tool too) and returns rc. */
static int done(int rc, char *job_text, cJSON *job)
{
    cJSON_Delete(job);
    free(job_text);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "--version") == 0) {
        printf("fake_solve 1\nrevision: %s\n", fake_revision());
        return 0;
    }
    const char *threads_arg = "1", *deadline_arg = NULL;
    int bad = argc < 6 || strcmp(argv[2], "-o") != 0 || strcmp(argv[4], "--checkpoint") != 0;
    for (int k = 6; !bad && k < argc; k += 2) {
        if (k + 1 < argc && strcmp(argv[k], "--threads") == 0 && atoi(argv[k + 1]) >= 1)
            threads_arg = argv[k + 1];
        else if (k + 1 < argc && strcmp(argv[k], "--deadline") == 0 && atof(argv[k + 1]) > 0)
            deadline_arg = argv[k + 1];
        else
            bad = 1;
    }
    if (bad) {
        fprintf(stderr, "usage: fake_solve JOB.json -o RESULT.json --checkpoint CKPT [--threads N] [--deadline S]\n");
        return 2;
    }
    const char *job_path = argv[1], *result = argv[3], *ckpt = argv[5];
    int threads = atoi(threads_arg);
    const char *cpus = getenv("SLURM_CPUS_PER_TASK");
    char *job_text = slurp(job_path);
    cJSON *job = job_text ? cJSON_Parse(job_text) : NULL;
    cJSON *seed = cJSON_GetObjectItem(job, "seed");
    cJSON *proto = cJSON_GetObjectItem(job, "protocol");
    if (!cJSON_IsNumber(seed) || !cJSON_IsString(cJSON_GetObjectItem(proto, "method"))) {
        fprintf(stderr, "fake_solve: %s: $: not a job\n", job_path);
        return done(2, job_text, job);
    }
    long s = (long)seed->valuedouble;
    if (seed_listed("FAKE_SOLVE_REJECT_SEEDS", s)) {
        fprintf(stderr, "fake_solve: %s: $.seed: rejected on purpose\n", job_path);
        return done(2, job_text, job);
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_term;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    int hang = seed_listed("FAKE_SOLVE_HANG_SEEDS", s);
    if (hang)
        signal(SIGTERM, SIG_IGN);

    char lock[4200];
    snprintf(lock, sizeof lock, "%s.lock", ckpt);
    int lfd = open(lock, O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    int locked = 0;
    for (int i = 0; lfd >= 0 && i < 20 && !(locked = flock(lfd, LOCK_EX | LOCK_NB) == 0); i++)
        sleep_ms(10); /* a killed predecessor may take a moment to die */
    if (!locked) {
        logf_line("OVERLAP %s %ld", ckpt, (long)getpid());
        fprintf(stderr, "fake_solve: another solver holds %s\n", lock);
        return done(3, job_text, job);
    }
    int chunk = 0;
    char *ck = slurp(ckpt);
    if (ck) {
        chunk = atoi(ck);
        free(ck);
        logf_line("resume %s %ld", ckpt, chunk);
    }
    logf_line("start %s %ld", ckpt, (long)s);
    logf_line("threads %s cpus %ld", threads_arg, cpus ? atol(cpus) : 0);
    if (deadline_arg)
        logf_line("deadline %s%.0ld", deadline_arg, 0);
    logf_line("SLURM_JWT %s%.0ld", getenv("SLURM_JWT") ? "set" : "unset", 0);
    count_threads(threads);
    fprintf(stderr, "fake_solve: seed %ld from chunk %d\n", s, chunk);

    const char *ms_env = getenv("FAKE_SOLVE_MS");
    long total_ms = ms_env ? atol(ms_env) : 200;
    for (; chunk < CHUNKS; chunk++) {
        if (hang) {
            for (;;)
                pause();
        }
        if (chunk == CHUNKS / 2 && seed_listed("FAKE_SOLVE_CRASH_SEEDS", s)) {
            fprintf(stderr, "fake_solve: crashing on purpose (seed %ld)\n", s);
            crash();
        }
        if (chunk == CHUNKS / 2 && seed_listed("FAKE_SOLVE_CRASH_ONCE_SEEDS", s)) {
            char marker[4200];
            snprintf(marker, sizeof marker, "%s.crashed", ckpt);
            if (access(marker, F_OK) != 0) {
                write_atomic(marker, "crashed\n");
                fprintf(stderr, "fake_solve: crashing once on purpose (seed %ld)\n", s);
                crash();
            }
        }
        sleep_ms(total_ms / CHUNKS);
        char buf[32];
        snprintf(buf, sizeof buf, "%d\n", chunk + 1);
        write_atomic(ckpt, buf);
        if (stop_requested) {
            logf_line("interrupted %s %ld", ckpt, chunk + 1);
            count_threads(-threads);
            return done(75, job_text, job);
        }
    }
    if (seed_listed("FAKE_SOLVE_FAIL_SEEDS", s)) {
        fprintf(stderr, "fake_solve: failing on purpose\n");
        write_result(result, job_text, job, "did not jam within max_time (on purpose)", threads);
        count_threads(-threads);
        return done(1, job_text, job);
    }
    const char *from = getenv("FAKE_SOLVE_RESULT_FROM");
    if (from) {
        char tmp[4200];
        snprintf(tmp, sizeof tmp, "%s.tmp%ld", result, (long)getpid());
        unlink(tmp);
        if (symlink(from, tmp) != 0 || rename(tmp, result) != 0) {
            fprintf(stderr, "fake_solve: cannot link %s to %s: %s\n", result, from, strerror(errno));
            return 1;
        }
    } else {
        write_result(result, job_text, job, NULL, threads);
    }
    logf_line("end %s %ld", ckpt, (long)getpid());
    count_threads(-threads);
    return done(0, job_text, job);
}
