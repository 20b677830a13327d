/* cmd_run.c: granpack run: claims queued jobs and runs each in a worker
 * process through a backend (backend.h; here the local fork/exec one), until
 * nothing is left to claim or a signal asks it to stop.
 *
 * This process is the only writer of its jobs' rows: it claims a job (a
 * lease: owner host + pid + expiry), writes the job file, starts the solver,
 * renews its leases on a heartbeat, and records each attempt with
 * gp_store_finish, whose one transaction stores the result and marks the job
 * done.  If this process dies at any moment, its solvers die with it
 * (PR_SET_PDEATHSIG), the leases are reclaimed by the next runner, and the
 * solver resumes from the job's checkpoint file, whose path depends only on
 * the job: DB.d/c<campaign>-<key>.ckpt. */
#include "backend.h"
#include "cli.h"
#include "result.h"
#include "store.h"
#include "util.h"

#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define GP_RUN_LEASE_SECONDS 60.0   /* a dead runner's jobs return to the queue after this */
#define GP_RUN_KILL_GRACE 10.0      /* seconds a solver gets to checkpoint before SIGKILL */
#define GP_RUN_EXIT_INTERRUPTED 75  /* the solver's "checkpointed and stopped" (EX_TEMPFAIL) */
#define GP_RUN_EXIT_BAD_JOB 2       /* the solver's "bad job, no result" */

static const char help[] =
    "usage: granpack run [--db FILE] [-j N] [--campaign ID] [--solver PATH]\n\n"
    "Runs queued jobs, N at a time (default: the number of cores), each a separate\n"
    "granpack-solve process, until none is left.  Each attempt's exit status, wall\n"
    "time, stderr tail and result are stored; a failed job is retried up to the\n"
    "campaign's max_attempts, a job is stopped at the campaign's time_limit.\n"
    "SIGINT or SIGTERM stops dispatching, lets running solvers checkpoint, requeues\n"
    "them and exits; granpack run again resumes.  Jobs of a runner that died are\n"
    "reclaimed (at once on this host, else when their lease expires).\n\n"
    "  --db FILE        database (default $GRANPACK_DB, else granpack.db)\n"
    "  -j, --jobs N     worker processes (default: cores)\n"
    "  --campaign ID    only this campaign (id or name)\n"
    "  --solver PATH    solver program (default $GRANPACK_SOLVE, else granpack-solve\n"
    "                   next to the granpack executable)\n\n"
    "Exit status: 0 all selected jobs done, 1 some failed (or an error),\n"
    "128+signal when stopped by a signal.\n";

static volatile sig_atomic_t got_signal;
static int wake_pipe[2] = {-1, -1};

static void on_signal(int sig)
{
    int saved = errno;
    if (sig != SIGCHLD && !got_signal)
        got_signal = sig;
    ssize_t ignored = write(wake_pipe[1], "x", 1);
    (void)ignored;
    errno = saved;
}

typedef struct {
    long long job;
    long long campaign;
    int seed;
    char key[65];
    char campaign_name[128];
    double started; /* epoch */
    double time_limit;
    int lost;       /* the lease was lost (cancelled or reclaimed): discard the outcome */
    char job_path[PATH_MAX], result_path[PATH_MAX], ckpt_path[PATH_MAX], lock_path[PATH_MAX];
} slot;

typedef struct {
    gp_store *store;
    gp_backend *be;
    gp_owner self;
    long long campaign;
    char work[PATH_MAX - 256]; /* room for the job file names below it */
    double lease, heartbeat_due, progress_due;
    slot *slots;
    int n_slots;
    int stopping, tty, progress_shown;
    long long done_here, failed_here;
    double wall_here;
    double start_mono;
} runner;

static double env_double(const char *name, double dflt)
{
    const char *v = getenv(name);
    char *end;
    double d = v ? strtod(v, &end) : 0;
    return v && *v && !*end && d > 0 ? d : dflt;
}

static int default_jobs(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* The solver: --solver, $GRANPACK_SOLVE, or granpack-solve next to us. */
static void solver_path(const char *opt, char *out, size_t len)
{
    const char *env = getenv("GRANPACK_SOLVE");
    if (opt || (env && *env)) {
        snprintf(out, len, "%s", opt ? opt : env);
        return;
    }
    char self[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) {
        snprintf(out, len, "granpack-solve");
        return;
    }
    self[n] = '\0';
    char *slash = strrchr(self, '/');
    if (slash)
        *slash = '\0';
    if ((size_t)snprintf(out, len, "%s/granpack-solve", self) >= len)
        snprintf(out, len, "granpack-solve");
}

static void clear_progress(runner *r)
{
    if (r->tty && r->progress_shown) {
        fputs("\r\033[K", stderr);
        r->progress_shown = 0;
    }
}

static void say(runner *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void say(runner *r, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    clear_progress(r);
    fputs("granpack run: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

typedef struct {
    long long n[GP_JOB_NSTATES], total;
} totals;

static void count(runner *r, totals *t)
{
    memset(t, 0, sizeof *t);
    gp_campaign_counts *v;
    size_t n;
    if (gp_store_counts(r->store, r->campaign, &v, &n) != 0)
        return;
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < GP_JOB_NSTATES; k++)
            t->n[k] += v[i].n[k];
        t->total += v[i].total;
    }
    free(v);
}

static void format_eta(runner *r, const totals *t, char *buf, size_t len)
{
    long long left = t->n[GP_JOB_QUEUED] + t->n[GP_JOB_RUNNING];
    if (r->done_here == 0 || left == 0) {
        snprintf(buf, len, left ? "--" : "0:00");
        return;
    }
    double per_job = r->wall_here / (double)r->done_here;
    long eta = (long)(per_job * (double)left / r->be->slots + 0.5);
    if (eta >= 3600)
        snprintf(buf, len, "%ld:%02ld:%02ld", eta / 3600, eta / 60 % 60, eta % 60);
    else
        snprintf(buf, len, "%ld:%02ld", eta / 60, eta % 60);
}

/* On a terminal, one line rewritten in place; elsewhere nothing (events print lines). */
static void show_progress(runner *r, int force)
{
    double now = gp_util_monotonic();
    if (!r->tty || (!force && now < r->progress_due))
        return;
    r->progress_due = now + 1.0;
    totals t;
    count(r, &t);
    char eta[32];
    format_eta(r, &t, eta, sizeof eta);
    fprintf(stderr, "\r\033[K[%lld/%lld done] %lld running, %lld queued, %lld failed, ETA %s%s",
            t.n[GP_JOB_DONE], t.total, t.n[GP_JOB_RUNNING], t.n[GP_JOB_QUEUED],
            t.n[GP_JOB_FAILED], eta, r->stopping ? " (stopping)" : "");
    fflush(stderr);
    r->progress_shown = 1;
}

static void event_line(runner *r, const slot *s, const char *what)
{
    if (r->tty) {
        say(r, "job %lld (%s seed %d) %s", s->job, s->campaign_name, s->seed, what);
        show_progress(r, 1);
        return;
    }
    totals t;
    count(r, &t);
    say(r, "job %lld (%s seed %d) %s [%lld/%lld done, %lld running, %lld failed]", s->job,
        s->campaign_name, s->seed, what, t.n[GP_JOB_DONE], t.total, t.n[GP_JOB_RUNNING],
        t.n[GP_JOB_FAILED]);
}

static slot *find_slot(runner *r, long long job)
{
    for (int i = 0; i < r->n_slots; i++)
        if (r->slots[i].job == job)
            return &r->slots[i];
    return NULL;
}

static void remove_slot(runner *r, slot *s)
{
    *s = r->slots[--r->n_slots];
}

/* The last non-empty line of a stderr tail, for one-line error messages. */
static void last_line(const char *tail, char *out, size_t len)
{
    size_t n = strlen(tail);
    while (n > 0 && (tail[n - 1] == '\n' || tail[n - 1] == '\r' || tail[n - 1] == ' '))
        n--;
    size_t b = n;
    while (b > 0 && tail[b - 1] != '\n')
        b--;
    snprintf(out, len, "%.*s", (int)(n - b), tail + b);
}

/* Decides the outcome of an ended task and records it.  Returns 0, or -1 on
 * a database error. */
static int record_end(runner *r, slot *s, const gp_task_end *e)
{
    gp_attempt a = {
        .started = s->started,
        .finished = gp_util_now(),
        .wall_seconds = e->wall_seconds,
        .exit_code = e->exit_code,
        .signal = e->signal,
        .stderr_tail = e->stderr_tail,
    };
    char error[1024] = "", line[512];
    char *text = gp_util_read_file(s->result_path, NULL);
    gp_result res = {0};
    char perr[512] = "";
    int parsed = text && gp_result_parse(text, &res, perr, sizeof perr) == 0;
    last_line(e->stderr_tail, line, sizeof line);

    if (e->exit_code == 0 && parsed && res.ok) {
        a.outcome = GP_OUTCOME_DONE;
        a.states = res.states;
        a.n_states = res.n_states;
    } else if (e->timed_out) {
        a.outcome = GP_OUTCOME_FAILED;
        snprintf(error, sizeof error, "time limit of %g s exceeded (stopped after %.1f s)",
                 s->time_limit, e->wall_seconds);
    } else if (e->exit_code == GP_RUN_EXIT_INTERRUPTED || (e->stopped && e->exit_code < 0)) {
        a.outcome = GP_OUTCOME_REQUEUE;
        snprintf(error, sizeof error, "interrupted (exit %d, signal %d); requeued", e->exit_code,
                 e->signal);
    } else if (e->exit_code == 0) {
        a.outcome = GP_OUTCOME_FAILED;
        snprintf(error, sizeof error, "exit 0 but %s", !text ? "no result file"
                 : !parsed ? perr : "result status is \"error\"");
    } else if (e->exit_code == GP_RUN_EXIT_BAD_JOB) {
        a.outcome = GP_OUTCOME_REJECTED;
        snprintf(error, sizeof error, "solver rejected the job (exit 2): %s", line);
    } else if (e->exit_code > 0) {
        a.outcome = GP_OUTCOME_FAILED;
        snprintf(error, sizeof error, "exit %d: %s", e->exit_code,
                 parsed && res.error[0] ? res.error : line[0] ? line : "no message");
    } else {
        a.outcome = GP_OUTCOME_FAILED;
        snprintf(error, sizeof error, "crashed: killed by signal %d (%s)%s%s", e->signal,
                 strsignal(e->signal), line[0] ? ": " : "", line);
    }
    if (error[0])
        a.error = error;
    a.result = text;

    gp_job_state next = GP_JOB_QUEUED;
    int rc = gp_store_finish(r->store, s->job, &r->self, &a, &next);
    if (rc < 0) {
        say(r, "%s", gp_store_errmsg(r->store));
    } else if (rc == 0) {
        event_line(r, s, "was cancelled or reclaimed meanwhile; its outcome is discarded");
    } else {
        char what[1200];
        if (next == GP_JOB_DONE) {
            r->done_here++;
            r->wall_here += e->wall_seconds;
            snprintf(what, sizeof what, "done in %.1f s", e->wall_seconds);
            unlink(s->ckpt_path);
            unlink(s->job_path);
            unlink(s->result_path);
            unlink(s->lock_path); /* done jobs never run again */
        } else if (a.outcome == GP_OUTCOME_REQUEUE) {
            snprintf(what, sizeof what, "checkpointed and requeued");
        } else {
            r->failed_here++;
            snprintf(what, sizeof what, "failed: %s%s", error,
                     next == GP_JOB_FAILED ? " (no attempts left)" : " (will retry)");
        }
        event_line(r, s, what);
    }
    free(text);
    gp_result_free(&res);
    return rc < 0 ? -1 : 0;
}

static int start_one(runner *r, gp_claim *c)
{
    slot *s = &r->slots[r->n_slots];
    memset(s, 0, sizeof *s);
    s->job = c->id;
    s->campaign = c->campaign;
    s->seed = c->seed;
    s->started = gp_util_now();
    s->time_limit = c->time_limit;
    snprintf(s->key, sizeof s->key, "%s", c->key);
    snprintf(s->campaign_name, sizeof s->campaign_name, "%s", c->campaign_name);
    snprintf(s->job_path, sizeof s->job_path, "%s/c%lld-%s.job.json", r->work, c->campaign, c->key);
    snprintf(s->result_path, sizeof s->result_path, "%s/c%lld-%s.result.json", r->work,
             c->campaign, c->key);
    snprintf(s->ckpt_path, sizeof s->ckpt_path, "%s/c%lld-%s.ckpt", r->work, c->campaign, c->key);
    snprintf(s->lock_path, sizeof s->lock_path, "%s/c%lld-%s.lock", r->work, c->campaign, c->key);
    r->n_slots++;

    char err[PATH_MAX + 512] = "";
    unlink(s->result_path); /* never mistake an old attempt's result for this one's */
    if (gp_util_write_atomic(s->job_path, c->job_json, strlen(c->job_json)) != 0)
        snprintf(err, sizeof err, "cannot write %s: %s", s->job_path, strerror(errno));
    gp_task t = {
        .job_id = c->id,
        .job_path = s->job_path,
        .result_path = s->result_path,
        .checkpoint_path = s->ckpt_path,
        .lock_path = s->lock_path,
        .time_limit = c->time_limit,
    };
    if (!err[0] && gp_backend_start(r->be, &t, err, sizeof err) == 0)
        return 0;
    /* Could not start: an attempt that failed, so it cannot loop forever. */
    gp_attempt a = {.outcome = GP_OUTCOME_FAILED, .started = s->started,
                    .finished = gp_util_now(), .exit_code = -1, .error = err};
    gp_job_state next;
    if (gp_store_finish(r->store, s->job, &r->self, &a, &next) < 0)
        say(r, "%s", gp_store_errmsg(r->store));
    event_line(r, s, err);
    remove_slot(r, s);
    return -1;
}

/* Claims and starts jobs while slots are free.  Returns the number of jobs
 * started, or -1 on a database error. */
static int fill(runner *r)
{
    int started = 0;
    while (!r->stopping && !got_signal && r->n_slots < r->be->slots) {
        gp_claim c;
        int rc = gp_store_claim(r->store, r->campaign, &r->self, gp_util_now(), r->lease, &c);
        if (rc < 0) {
            say(r, "%s", gp_store_errmsg(r->store));
            return -1;
        }
        if (rc == 0)
            break;
        if (start_one(r, &c) == 0)
            started++;
        free(c.job_json);
    }
    return started;
}

static void heartbeat(runner *r)
{
    double now = gp_util_monotonic();
    if (now < r->heartbeat_due)
        return;
    r->heartbeat_due = now + r->lease / 4;
    for (int i = 0; i < r->n_slots; i++) {
        slot *s = &r->slots[i];
        if (s->lost)
            continue;
        int rc = gp_store_renew(r->store, s->job, &r->self, gp_util_now() + r->lease);
        if (rc == 0) {
            s->lost = 1;
            gp_backend_stop(r->be, s->job, GP_STOP_KILL);
        } else if (rc < 0) {
            say(r, "%s", gp_store_errmsg(r->store));
        }
    }
}

static void begin_stopping(runner *r)
{
    r->stopping = 1;
    say(r, "%s: no new jobs; letting %d running solver%s checkpoint",
        strsignal(got_signal), r->n_slots, r->n_slots == 1 ? "" : "s");
    for (int i = 0; i < r->n_slots; i++)
        gp_backend_stop(r->be, r->slots[i].job, GP_STOP_CHECKPOINT);
}

static int loop(runner *r)
{
    for (;;) {
        if (got_signal && !r->stopping)
            begin_stopping(r);
        if (fill(r) < 0)
            return -1;
        if (r->n_slots == 0)
            return 0;
        gp_task_end e;
        int rc = gp_backend_wait(r->be, 1000, &e);
        if (rc < 0) {
            say(r, "waiting for solvers: %s", strerror(errno));
            return -1;
        }
        if (rc == 1) {
            slot *s = find_slot(r, e.job_id);
            if (s) {
                if (s->lost)
                    event_line(r, s, "stopped: its job was cancelled or reclaimed");
                else if (record_end(r, s, &e) != 0)
                    return -1;
                remove_slot(r, s);
            }
        }
        heartbeat(r);
        show_progress(r, 0);
    }
}

static int setup_signals(void)
{
    if (pipe2(wake_pipe, O_CLOEXEC | O_NONBLOCK) != 0)
        return -1;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    sigaction(SIGCHLD, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    return 0;
}

int gp_cmd_run(int argc, char **argv)
{
    static const struct option opts[] = {
        {"db", required_argument, NULL, 'd'},
        {"jobs", required_argument, NULL, 'j'},
        {"campaign", required_argument, NULL, 'c'},
        {"solver", required_argument, NULL, 's'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *db = NULL, *campaign = NULL, *solver_opt = NULL;
    int jobs = default_jobs(), c;
    optind = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "hj:", opts, NULL)) != -1) {
        char *end;
        switch (c) {
        case 'd': db = optarg; break;
        case 'c': campaign = optarg; break;
        case 's': solver_opt = optarg; break;
        case 'j':
            jobs = (int)strtol(optarg, &end, 10);
            if (*end || jobs < 1 || jobs > 256)
                return gp_cli_usage("run", "-j wants a number of workers from 1 to 256, not \"%s\"",
                                    optarg);
            break;
        case 'h': fputs(help, stdout); return GP_EXIT_OK;
        default: return gp_cli_usage("run", "bad option %s", argv[optind - 1]);
        }
    }
    if (optind != argc)
        return gp_cli_usage("run", "unexpected argument \"%s\"", argv[optind]);

    char solver[PATH_MAX];
    solver_path(solver_opt, solver, sizeof solver);
    if (access(solver, X_OK) != 0) {
        gp_cli_error("run", "solver %s: %s (build it with make, or set GRANPACK_SOLVE)", solver,
                     strerror(errno));
        return GP_EXIT_FAIL;
    }
    runner r;
    memset(&r, 0, sizeof r);
    db = gp_cli_db_path(db);
    int rc = gp_cli_open("run", db, 0, &r.store);
    if (rc != 0)
        return rc;
    if ((rc = gp_cli_campaign("run", r.store, campaign, &r.campaign)) != 0) {
        gp_store_close(r.store);
        return rc;
    }
    if (gp_cli_work_dir(db, r.work, sizeof r.work, 1) != 0) {
        gp_cli_error("run", "work directory %s.d: %s", db, strerror(errno));
        gp_store_close(r.store);
        return GP_EXIT_FAIL;
    }
    if (setup_signals() != 0) {
        gp_cli_error("run", "signal pipe: %s", strerror(errno));
        gp_store_close(r.store);
        return GP_EXIT_FAIL;
    }
    gp_store_owner_self(&r.self);
    r.lease = env_double("GRANPACK_LEASE_SECONDS", GP_RUN_LEASE_SECONDS);
    r.tty = isatty(2);
    r.start_mono = gp_util_monotonic();
    r.be = gp_backend_local_new(solver, jobs, wake_pipe[0],
                                env_double("GRANPACK_KILL_GRACE", GP_RUN_KILL_GRACE));
    r.slots = calloc((size_t)jobs, sizeof *r.slots);
    if (!r.be || !r.slots) {
        gp_cli_error("run", "out of memory");
        gp_store_close(r.store);
        return GP_EXIT_FAIL;
    }
    r.heartbeat_due = gp_util_monotonic() + r.lease / 4;

    int lrc = loop(&r);
    clear_progress(&r);
    totals t;
    count(&r, &t);
    fprintf(stderr, "granpack run: %lld of %lld jobs done, %lld failed, %lld queued, %lld running"
            " elsewhere, %lld cancelled (this run: %lld done, %lld failed attempts, %.0f s)\n",
            t.n[GP_JOB_DONE], t.total, t.n[GP_JOB_FAILED], t.n[GP_JOB_QUEUED],
            t.n[GP_JOB_RUNNING], t.n[GP_JOB_CANCELLED], r.done_here, r.failed_here,
            gp_util_monotonic() - r.start_mono);
    gp_backend_destroy(r.be);
    gp_store_close(r.store);
    free(r.slots);
    if (lrc != 0)
        return GP_EXIT_FAIL;
    if (got_signal) {
        fprintf(stderr, "granpack run: stopped by %s; run granpack run again to resume\n",
                strsignal(got_signal));
        return 128 + got_signal;
    }
    return t.n[GP_JOB_FAILED] > 0 ? GP_EXIT_FAIL : GP_EXIT_OK;
}
