/* cli/run.c: granpack run: claims queued jobs and runs each in a worker
 * process through a backend (backend.h: the local fork/exec one, or Slurm job
 * arrays), until nothing is left to claim or a signal asks it to stop.
 *
 * This process is the only writer of its jobs' rows: it claims a job (a
 * lease: owner host + pid + expiry), writes the job file, starts the solver,
 * renews its leases on a heartbeat, and records each attempt with
 * gp_store_finish, whose one transaction stores the result and marks the job
 * done.  If this process dies at any moment, its solvers die with it
 * (PR_SET_PDEATHSIG), the leases are reclaimed by the next runner, and the
 * solver resumes from the job's checkpoint file, whose path depends only on
 * the job: DB.d/c<campaign>-<key>.ckpt.
 *
 * Threads: each solver runs with --threads N, N its campaign's threads as
 * the job was claimed.  Locally a job takes N of the runner's --cores while
 * it runs, and the runner claims only jobs that fit in the cores still free,
 * so the threads running at once never exceed --cores (-j only caps the
 * number of solvers); a queued job asking for more than --cores is refused
 * before anything runs.  In Slurm each task asks for --cpus-per-task=N.
 *
 * With --backend slurm the solvers run in Slurm and outlive this process:
 * each submitted task is journalled in the database (gp_store_slurm_*), a
 * runner started after this one dies adopts them instead of submitting them
 * again, and SIGINT/SIGTERM leave them running.  This process alone opens
 * the database; the tasks only read and write files in the work directory. */
#include "run/backend.h"
#include "cli/cli.h"
#include "run/solver_info.h"
#include "gp_limits.h"
#include "run/notify.h"
#include "run/outcome.h"
#include "run/progress.h"
#include "result.h"
#include "run/slurm.h"
#include "queue/store.h"
#include "util.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define GP_RUN_LEASE_SECONDS 60.0   /* a dead runner's jobs return to the queue after this */
#define GP_RUN_KILL_GRACE 10.0      /* seconds a solver gets to checkpoint before SIGKILL */
#define GP_RUN_SLURM_POLL 10.0      /* seconds between two looks at the Slurm cluster */
#define GP_RUN_SLURM_LOST 120.0     /* seconds a task may be missing from Slurm's list, no end record */

static const char help[] =
    "usage: granpack run [--db FILE] [-j N] [--cores C] [--campaign ID] [--solver PATH]\n"
    "                    [--notify URL]\n"
    "       granpack run --backend slurm [--partition P] [--max-array K] [--throttle M]\n"
    "                    [--workdir DIR] [--slurm-rest URL] [--db FILE] [--campaign ID] ...\n\n"
    "Runs queued jobs, each a separate granpack-solve process with --threads T (T: its\n"
    "campaign's threads, default 1), as many at a time as the cores allow, until none\n"
    "is left: the threads of the solvers running at once never exceed C, and -j caps\n"
    "the number of solvers (-j 4 with threads 2 on --cores 4 runs two at a time, and\n"
    "says so).  A queued job whose threads exceed C is an error (exit 2) before\n"
    "anything runs.  Each attempt's exit status, wall time, stderr tail and result are\n"
    "stored; a failed job is retried up to the campaign's max_attempts.  An attempt\n"
    "may take the campaign's task_time_limit (the solver gets it as --deadline): one\n"
    "that ends at that limit with a checkpoint of more steps than before is continued\n"
    "(requeued, not a failure), one without is a failed attempt; a job whose attempts\n"
    "have used the campaign's time_limit fails (out_of_time).  granpack show JOB\n"
    "lists a job's attempts.\n"
    "SIGINT or SIGTERM stops dispatching, lets running solvers checkpoint, requeues\n"
    "them and exits; granpack run again resumes.  Jobs of a runner that died are\n"
    "reclaimed (at once on this host, else when their lease expires).\n\n"
    "  --db FILE        database (default $GRANPACK_DB, else granpack.db)\n"
    "  -j, --jobs N     solver processes at most (default: as many as --cores allows,\n"
    "                   cores / threads)\n"
    "  --cores C        cores the solvers' threads may use at once (default: all online\n"
    "                   CPUs)\n"
    "  --campaign ID    only this campaign (id or name)\n"
    "  --solver PATH    solver program (default $GRANPACK_SOLVE, else granpack-solve\n"
    "                   next to the granpack executable)\n"
    "  --notify URL     post {\"text\": ...} to this webhook (Slack, Mattermost) when a\n"
    "                   campaign finishes and when a job fails for good\n\n"
    "Slurm (the solvers run as Slurm job arrays, a task with --cpus-per-task T and its\n"
    "solver with --threads T; only this process opens the database):\n"
    "  --backend B      local (default) or slurm\n"
    "  --partition P    submit to partition P (default: the cluster's default)\n"
    "  --max-array K    tasks per array at most (default: the cluster's MaxArraySize)\n"
    "  --throttle M     tasks of one array running at once at most (sbatch --array=...%M)\n"
    "  --workdir DIR    job, result and checkpoint files, on a filesystem the compute\n"
    "                   nodes share (default DB.d); Slurm's output goes to DIR/slurm/\n"
    "  --slurm-rest URL talk to slurmrestd at URL (REST API v0.0.38, token from\n"
    "                   $SLURM_JWT) instead of running sbatch, squeue and scancel\n"
    "A failed task is submitted again (up to max_attempts); a requeued or preempted one\n"
    "goes on from its checkpoint, and one continued at its time limit goes on in a new\n"
    "array (a task's limit is also at most the partition's MaxTime).  SIGINT or SIGTERM\n"
    "leave the submitted tasks running; granpack run --backend slurm again re-attaches\n"
    "to them (nothing is submitted twice) and takes in the results that came meanwhile.\n\n"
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
    gp_run_budget b;   /* its task's time limit (the campaign's task_time_limit, cut to what
                          is left of the job's time_limit and, in Slurm, to the partition's
                          MaxTime) and the job's attempts before it */
    int threads;    /* the solver's --threads (0: an adopted Slurm task's own) */
    int lost;       /* the lease was lost (cancelled or reclaimed): discard the outcome */
    char *prefix;   /* WORK/c<campaign>-<key>: the job's files are PREFIX.job.json, ... */
} slot;

typedef struct {
    gp_store *store;
    gp_backend *be;
    gp_owner self;
    long long campaign;
    char work[PATH_MAX - 256]; /* room for the job file names below it */
    char via[GP_SLURM_VIA_LEN]; /* Slurm: "sbatch" or the slurmrestd URL */
    double max_time;           /* Slurm: the partition's MaxTime in seconds, 0 for none */
    double lease, heartbeat_due;
    slot *slots;
    int n_slots, cap_slots;
    int stopping;
    int fatal;                 /* an error that ends the run (exit 1) */
    gp_progress progress;      /* the status line; its done and wall: this run's done jobs */
    long long failed_here;
    double start_mono;
    const char *notify;        /* webhook URL, or NULL */
    long long *touched;        /* campaigns with an attempt recorded by this run */
    size_t n_touched;
    char solver_revision[256]; /* the solver's --version revision, "" when unknown */
} runner;

static double env_double(const char *name, double dflt)
{
    const char *v = getenv(name);
    char *end;
    double d = v ? strtod(v, &end) : 0;
    return v && *v && !*end && d > 0 ? d : dflt;
}

static int online_cpus(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

/* Every message goes through the progress display, which clears its line first. */
#define say(r, ...) gp_progress_say(&(r)->progress, __VA_ARGS__)

static void event_line(runner *r, const slot *s, const char *what)
{
    gp_progress_event(&r->progress, s->job, s->campaign_name, s->seed, what);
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
    free(s->prefix);
    *s = r->slots[--r->n_slots];
}

/* One of the job's files: PREFIX + suffix (".job.json", ".result.json",
 * ".ckpt", ".lock", ".end.json"). */
static const char *slot_file(const slot *s, const char *suffix, char *buf, size_t len)
{
    snprintf(buf, len, "%s%s", s->prefix, suffix);
    return buf;
}

/* A new slot for a job of `campaign` with `key` whose files are in `work`;
 * NULL when out of memory. */
static slot *add_slot(runner *r, long long job, long long campaign, const char *key,
                      const char *campaign_name, int seed, double time_limit, int threads,
                      const char *work)
{
    if (r->n_slots == r->cap_slots) {
        int cap = r->cap_slots ? 2 * r->cap_slots : 16;
        slot *bigger = realloc(r->slots, (size_t)cap * sizeof *bigger);
        if (!bigger)
            return NULL;
        r->slots = bigger;
        r->cap_slots = cap;
    }
    slot *s = &r->slots[r->n_slots];
    memset(s, 0, sizeof *s);
    if (asprintf(&s->prefix, "%s/c%lld-%s", work, campaign, key) < 0)
        return NULL;
    s->job = job;
    s->campaign = campaign;
    s->seed = seed;
    s->started = gp_util_now();
    s->b.task_limit = time_limit;
    s->threads = threads;
    snprintf(s->key, sizeof s->key, "%s", key);
    snprintf(s->campaign_name, sizeof s->campaign_name, "%s", campaign_name);
    r->n_slots++;
    return s;
}

/* The backend's view of a slot; paths are written into `buf` (4 x PATH_MAX). */
static gp_task slot_task(const slot *s, char (*buf)[PATH_MAX])
{
    return (gp_task){
        .job_id = s->job,
        .job_path = slot_file(s, ".job.json", buf[0], PATH_MAX),
        .result_path = slot_file(s, ".result.json", buf[1], PATH_MAX),
        .checkpoint_path = slot_file(s, ".ckpt", buf[2], PATH_MAX),
        .lock_path = slot_file(s, ".lock", buf[3], PATH_MAX),
        .time_limit = s->b.task_limit,
        .threads = s->threads,
    };
}

/* Posts a notification; a failure is logged, never more. */
static void notify(runner *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void notify(runner *r, const char *fmt, ...)
{
    if (!r->notify)
        return;
    char text[2048], err[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (gp_notify_post(r->notify, text, err, sizeof err) != 0) {
        char url[GP_LIMIT_STRING_CHARS + 1];
        gp_util_redact_url(r->notify, url, sizeof url); /* a webhook URL may carry its token */
        say(r, "notification to %s failed: %s (the run goes on)", url, err);
    }
}

static void touch_campaign(runner *r, long long campaign)
{
    for (size_t i = 0; i < r->n_touched; i++)
        if (r->touched[i] == campaign)
            return;
    long long *bigger = realloc(r->touched, (r->n_touched + 1) * sizeof *bigger);
    if (bigger) {
        r->touched = bigger;
        r->touched[r->n_touched++] = campaign;
    }
}

/* At the end of a run: one message per campaign this run worked on that has
 * nothing queued or running any more. */
static void notify_finished(runner *r)
{
    gp_campaign_counts *v;
    size_t n;
    if (!r->notify || gp_store_counts(r->store, r->campaign, &v, &n) != 0)
        return;
    for (size_t i = 0; i < n; i++) {
        const long long *k = v[i].n;
        int touched = 0;
        for (size_t j = 0; j < r->n_touched; j++)
            touched |= r->touched[j] == v[i].id;
        if (!touched || k[GP_JOB_QUEUED] + k[GP_JOB_RUNNING] > 0)
            continue;
        notify(r, "granpack: campaign %s finished: %lld of %lld jobs done, %lld failed, "
               "%lld cancelled", v[i].name, k[GP_JOB_DONE], v[i].total, k[GP_JOB_FAILED],
               k[GP_JOB_CANCELLED]);
    }
    free(v);
}

/* The steps of the job's checkpoint, from CKPT.progress (granpack-solve
 * writes it after each checkpoint); 0 when there is none or it is not ours. */
static long long checkpoint_steps(const slot *s)
{
    char path[PATH_MAX];
    char *text = gp_util_read_file(slot_file(s, ".ckpt.progress", path, sizeof path), 256, NULL, NULL, 0);
    long long steps = 0;
    if (!text || sscanf(text, "steps %lld", &steps) != 1 || steps < 0)
        steps = 0;
    free(text);
    return steps;
}

/* Records an ended task: reads what gp_run_outcome needs (the result file,
 * the checkpoint's steps), stores the attempt and says what became of the
 * job.  Returns 0, or -1 on a database error. */
static int record_end(runner *r, slot *s, const gp_task_end *e)
{
    gp_attempt a = {
        .started = s->started,
        .finished = gp_util_now(),
        .wall_seconds = e->wall_seconds,
        .exit_code = e->exit_code,
        .signal = e->signal,
        .stderr_tail = e->stderr_tail,
        .slurm_job_id = e->slurm_job_id,
        .slurm_array_index = e->slurm_array_index,
        .slurm_state = e->slurm_state[0] ? e->slurm_state : NULL,
        .solver_revision = r->solver_revision[0] ? r->solver_revision : NULL,
        .node = e->host,
        .checkpoint_steps = checkpoint_steps(s),
    };
    char error[2048] = "", path[PATH_MAX], perr[512] = "";
    /* A result that is too large (or not a file) is refused unread: the
     * attempt fails and nothing of it is stored. */
    char why[256];
    char *text = gp_util_read_file(slot_file(s, ".result.json", path, sizeof path),
                                   GP_LIMIT_RESULT_BYTES, NULL, why, sizeof why);
    int missing = !text && errno == ENOENT;
    if (!text && !missing)
        snprintf(perr, sizeof perr, "the result file cannot be read: %s", why);
    gp_result res = {0};
    char *job_json = NULL;
    if (text && gp_store_job_json(r->store, s->job, &job_json) != 0)
        snprintf(perr, sizeof perr, "%s", gp_store_errmsg(r->store));
    int parsed = job_json && gp_result_parse_for_job(text, job_json, &res, perr, sizeof perr) == 0;
    free(job_json);
    if (parsed && res.revision[0])
        a.solver_revision = res.revision; /* what made this result */

    gp_run_result found = {missing ? GP_RUN_RESULT_NONE : !parsed ? GP_RUN_RESULT_REFUSED
                           : res.ok ? GP_RUN_RESULT_OK : GP_RUN_RESULT_ERROR,
                           parsed ? res.error : perr};
    a.outcome = gp_run_outcome(e, &s->b, a.checkpoint_steps, &found, error, sizeof error);
    if (a.outcome == GP_OUTCOME_DONE) {
        a.states = res.states;
        a.n_states = res.n_states;
    }
    if (e->not_submitted && a.outcome == GP_OUTCOME_REQUEUE && !e->stopped && !r->fatal) {
        char line[512];
        gp_run_last_line(e->stderr_tail, line, sizeof line);
        r->fatal = 1;
        say(r, "cannot submit to Slurm: %s; stopping (submitted tasks go on)", line);
    }
    if (error[0])
        a.error = error;
    a.result = parsed ? text : NULL; /* a result that is refused is not kept */

    gp_job_state next = GP_JOB_QUEUED;
    int rc = gp_store_finish(r->store, s->job, &r->self, &a, &next);
    if (rc < 0) {
        say(r, "%s", gp_store_errmsg(r->store));
    } else if (rc == 0) {
        event_line(r, s, "was cancelled or reclaimed meanwhile; its outcome is discarded");
    } else {
        char what[2200];
        if (next == GP_JOB_DONE) {
            r->progress.done++;
            r->progress.wall += e->wall_seconds;
            snprintf(what, sizeof what, "done in %.1f s", e->wall_seconds);
            static const char *const files[] = {".ckpt", ".ckpt.progress", ".job.json",
                                                ".result.json", ".end.json", ".lock"};
            for (size_t i = 0; i < sizeof files / sizeof files[0]; i++)
                unlink(slot_file(s, files[i], path, sizeof path)); /* done jobs never run again */
            if (e->log_path[0])
                unlink(e->log_path);
        } else if (a.outcome == GP_OUTCOME_CONTINUED) {
            snprintf(what, sizeof what, "reached its task time limit (%g s) with a checkpoint at step"
                     " %lld; continued (%.0f of its %g s used)", s->b.task_limit, a.checkpoint_steps,
                     s->b.wall_before + e->wall_seconds, s->b.job_limit);
        } else if (a.outcome == GP_OUTCOME_REQUEUE) {
            snprintf(what, sizeof what, e->not_submitted ? "not submitted; requeued"
                     : "checkpointed and requeued");
        } else {
            r->failed_here++;
            snprintf(what, sizeof what, "failed: %s%s", error,
                     next == GP_JOB_FAILED ? " (no attempts left)" : " (will retry)");
        }
        event_line(r, s, what);
        touch_campaign(r, s->campaign);
        if (next == GP_JOB_FAILED)
            notify(r, "granpack: job %lld (%s seed %d) failed for good: %s", s->job,
                   s->campaign_name, s->seed, error);
    }
    free(text);
    gp_result_free(&res);
    return rc < 0 ? -1 : 0;
}

/* Reads the job's chain of attempts so far into the slot and sets its
 * task's time limit: the campaign's task_time_limit, at most the partition's
 * MaxTime, at most what is left of the job's time_limit (then it is the last
 * task).  Returns 0, or -1 on a database error (said). */
static int load_chain(runner *r, slot *s)
{
    gp_job_chain c;
    if (gp_store_job_chain(r->store, s->job, &c) != 0) {
        say(r, "%s", gp_store_errmsg(r->store));
        return -1;
    }
    s->b.job_limit = c.time_limit;
    s->b.wall_before = c.wall_seconds;
    s->b.steps_before = c.checkpoint_steps;
    s->b.attempts_before = c.attempts;
    gp_run_task_limit(&s->b, c.task_time_limit, r->max_time);
    return 0;
}

static int start_one(runner *r, gp_claim *c)
{
    slot *s = add_slot(r, c->id, c->campaign, c->key, c->campaign_name, c->seed, c->time_limit,
                       c->threads, r->work);
    char err[PATH_MAX + 512] = "", paths[4][PATH_MAX];
    if (!s) {
        say(r, "out of memory");
        return -1;
    }
    if (load_chain(r, s) != 0) {
        remove_slot(r, s);
        return -1;
    }
    gp_outcome failed = gp_run_out_of_time(&s->b, err, sizeof err) ? GP_OUTCOME_OUT_OF_TIME
                                                                    : GP_OUTCOME_FAILED;
    gp_task t = slot_task(s, paths);
    unlink(t.result_path); /* never mistake an old attempt's result for this one's */
    if (!err[0] && gp_util_write_atomic(t.job_path, c->job_json, strlen(c->job_json)) != 0)
        snprintf(err, sizeof err, "cannot write %s: %s", t.job_path, strerror(errno));
    if (!err[0] && gp_backend_start(r->be, &t, err, sizeof err) == 0)
        return 0;
    /* Could not start: an attempt that failed, so it cannot loop forever. */
    gp_attempt a = {.outcome = failed, .started = s->started,
                    .finished = gp_util_now(), .exit_code = -1, .error = err,
                    .solver_revision = r->solver_revision[0] ? r->solver_revision : NULL};
    gp_job_state next;
    if (gp_store_finish(r->store, s->job, &r->self, &a, &next) < 0)
        say(r, "%s", gp_store_errmsg(r->store));
    event_line(r, s, err);
    remove_slot(r, s);
    return -1;
}

/* Cores the running solvers hold: their threads (at least one each). */
static int cores_used(const runner *r)
{
    int n = 0;
    for (int i = 0; i < r->n_slots; i++)
        n += r->slots[i].threads > 0 ? r->slots[i].threads : 1;
    return n;
}

/* Claims and starts jobs while slots, and cores for their threads, are free
 * (a job that does not fit waits; a smaller one behind it may go first).
 * Returns the number of jobs started, or -1 on a database error. */
static int fill(runner *r)
{
    int started = 0;
    while (!r->stopping && !r->fatal && !got_signal && r->n_slots < r->be->slots) {
        int fit = 0; /* threads a job may have: any */
        if (r->be->cores && (fit = r->be->cores - cores_used(r)) < 1)
            break;
        gp_claim c;
        int rc = gp_store_claim(r->store, r->campaign, &r->self, gp_util_now(), r->lease, fit, &c);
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

static int cmp_id(const void *a, const void *b)
{
    long long x = *(const long long *)a, y = *(const long long *)b;
    return (x > y) - (x < y);
}

static void heartbeat(runner *r)
{
    double now = gp_util_monotonic();
    if (now < r->heartbeat_due)
        return;
    r->heartbeat_due = now + r->lease / 4;
    long long *held;
    size_t n;
    if (gp_store_renew_all(r->store, &r->self, gp_util_now() + r->lease, &held, &n) != 0) {
        say(r, "%s", gp_store_errmsg(r->store));
        return;
    }
    for (int i = 0; i < r->n_slots; i++) {
        slot *s = &r->slots[i];
        /* held is NULL when this runner holds nothing (all cancelled): no bsearch then */
        if (!s->lost && (n == 0 || !bsearch(&s->job, held, n, sizeof *held, cmp_id))) {
            s->lost = 1; /* cancelled or reclaimed */
            gp_backend_stop(r->be, s->job, GP_STOP_KILL);
        }
    }
    free(held);
}

static void begin_stopping(runner *r)
{
    r->stopping = r->progress.stopping = 1;
    if (r->be->ops->detaches) { /* they are Slurm's: leave them be */
        say(r, "%s: no new jobs; %d submitted task%s go%s on in Slurm", strsignal(got_signal),
            r->n_slots, r->n_slots == 1 ? "" : "s", r->n_slots == 1 ? "es" : "");
        return;
    }
    say(r, "%s: no new jobs; letting %d running solver%s checkpoint",
        strsignal(got_signal), r->n_slots, r->n_slots == 1 ? "" : "s");
    for (int i = 0; i < r->n_slots; i++)
        gp_backend_stop(r->be, r->slots[i].job, GP_STOP_CHECKPOINT);
}

static int loop(runner *r)
{
    int detaches = r->be->ops->detaches;
    for (;;) {
        if (got_signal && !r->stopping)
            begin_stopping(r);
        if (fill(r) < 0)
            return -1;
        if (r->n_slots == 0)
            return 0;
        int leaving = detaches && (r->stopping || r->fatal);
        gp_task_end e;
        int rc = gp_backend_wait(r->be, leaving ? 0 : 1000, &e);
        if (rc == 0 && leaving)
            return 0; /* what ended is recorded; the rest runs on in Slurm */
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
        gp_progress_show(&r->progress, 0);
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

typedef struct {
    const char *db, *campaign, *solver, *notify;
    int jobs, jobs_given;
    int cores, cores_given;    /* --cores, default the online CPUs */
    int slurm;                 /* --backend slurm */
    const char *slurm_only;    /* the first Slurm option given, for a usage error */
    const char *partition, *workdir, *rest;
    int max_array, throttle;   /* 0 when not given */
} run_options;

static int url_option(const char *cmd, const char *name, const char *arg)
{
    char shown[GP_LIMIT_STRING_CHARS + 1];
    gp_util_redact_url(arg, shown, sizeof shown);
    if (strncmp(arg, "http://", 7) != 0 && strncmp(arg, "https://", 8) != 0)
        return gp_cli_usage(cmd, "%s wants an http:// or https:// URL, not \"%s\"", name, shown);
    if (strlen(arg) > GP_LIMIT_STRING_CHARS)
        return gp_cli_usage(cmd, "%s: a URL of more than %d characters", name, GP_LIMIT_STRING_CHARS);
    return 0;
}

/* Checks what the options say together; returns 0 or a usage error. */
static int check_options(run_options *o, const char *backend)
{
    if (backend && strcmp(backend, "slurm") != 0 && strcmp(backend, "local") != 0)
        return gp_cli_usage("run", "--backend wants local or slurm, not \"%s\"", backend);
    o->slurm = backend ? strcmp(backend, "slurm") == 0 : o->rest != NULL;
    if (!o->slurm && o->slurm_only)
        return gp_cli_usage("run", "--%s is for --backend slurm", o->slurm_only);
    if (o->slurm && o->jobs_given)
        return gp_cli_usage("run", "-j is for the local backend (with Slurm, see --throttle)");
    if (o->slurm && o->cores_given)
        return gp_cli_usage("run", "--cores is for the local backend (a Slurm task asks for "
                            "--cpus-per-task = its campaign's threads)");
    if (o->partition && (!*o->partition || strpbrk(o->partition, " \t\n")))
        return gp_cli_usage("run", "--partition wants a partition name, not \"%s\"", o->partition);
    if (o->workdir && (!*o->workdir || strpbrk(o->workdir, "\t\n")))
        return gp_cli_usage("run", "--workdir wants a directory path without tabs or newlines");
    if (o->rest && (!getenv("SLURM_JWT") || !*getenv("SLURM_JWT")))
        return gp_cli_usage("run", "--slurm-rest needs a token in SLURM_JWT (from scontrol token)");
    return 0;
}

/* Parses argv into *o.  Returns -1 to go on, else the exit status. */
static int parse_options(int argc, char **argv, run_options *o)
{
    memset(o, 0, sizeof *o);
    o->cores = online_cpus();
    const char *backend = NULL;
    enum { PARTITION, MAX_ARRAY, THROTTLE, WORKDIR, REST, N_SLURM_ONLY };
    int at[N_SLURM_ONLY] = {0}; /* where each Slurm option came first (0: not given) */
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&o->db),
        {"jobs", 'j', GP_CLI_INT, &o->jobs, 1, 256, &o->jobs_given, NULL},
        {"cores", 0, GP_CLI_INT, &o->cores, 1, 1 << 20, &o->cores_given, NULL},
        GP_CLI_OPT_CAMPAIGN(&o->campaign),
        {"solver", 0, GP_CLI_STRING, &o->solver, 0, 0, NULL, NULL},
        {"notify", 0, GP_CLI_STRING, &o->notify, 0, 0, NULL, url_option},
        {"backend", 0, GP_CLI_STRING, &backend, 0, 0, NULL, NULL},
        [7 + PARTITION] = {"partition", 0, GP_CLI_STRING, &o->partition, 0, 0, &at[PARTITION], NULL},
        [7 + MAX_ARRAY] = {"max-array", 0, GP_CLI_INT, &o->max_array, 1, 4000000, &at[MAX_ARRAY], NULL},
        [7 + THROTTLE] = {"throttle", 0, GP_CLI_INT, &o->throttle, 1, 4000000, &at[THROTTLE], NULL},
        [7 + WORKDIR] = {"workdir", 0, GP_CLI_STRING, &o->workdir, 0, 0, &at[WORKDIR], NULL},
        [7 + REST] = {"slurm-rest", 0, GP_CLI_STRING, &o->rest, 0, 0, &at[REST], url_option},
        GP_CLI_OPT_END,
    };
    int rc = gp_cli_parse(&(gp_cli_command){"run", help, opts, 1}, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    for (int k = 0, first = 0; k < N_SLURM_ONLY; k++)
        if (at[k] && (!first || at[k] < first)) {
            first = at[k];
            o->slurm_only = opts[7 + k].name;
        }
    if (!o->jobs_given) /* as many as the cores allow: the cores are the limit */
        o->jobs = o->cores < 256 ? o->cores : 256;
    return (rc = check_options(o, backend)) != 0 ? rc : -1;
}

/* The Slurm journal: every array is in the database before sbatch sees it. */
static int journal_submitting(void *arg, const char *name, const long long *jobs, int n)
{
    runner *r = arg;
    if (gp_store_slurm_submitting(r->store, name, r->via, r->work, jobs, n, gp_util_now()) == 0)
        return 0;
    say(r, "%s", gp_store_errmsg(r->store));
    return -1;
}

static void journal_submitted(void *arg, const char *name, long long array_job_id)
{
    runner *r = arg;
    int rc = array_job_id ? gp_store_slurm_submitted(r->store, name, array_job_id)
                          : gp_store_slurm_unsubmitted(r->store, name);
    if (rc != 0)
        say(r, "%s", gp_store_errmsg(r->store));
    else if (array_job_id)
        say(r, "submitted job array %lld (%s)", array_job_id, name);
}

/* The work directory of the Slurm tasks, absolute: --workdir (created when
 * missing) or DB.d.  Returns 0, or an exit status after saying why. */
static int slurm_work_dir(const run_options *o, const char *db, char *out, size_t len)
{
    char given[PATH_MAX], real[PATH_MAX], logs[PATH_MAX + 8];
    if (o->workdir)
        snprintf(given, sizeof given, "%s", o->workdir);
    if (!o->workdir && gp_cli_work_dir(db, given, sizeof given, 1) != 0) {
        gp_cli_error("run", "work directory %s.d: %s", db, strerror(errno));
        return GP_EXIT_FAIL;
    }
    if ((mkdir(given, 0755) != 0 && errno != EEXIST) || !realpath(given, real)) {
        gp_cli_error("run", "--workdir %s: %s", given, strerror(errno));
        return GP_EXIT_USAGE;
    }
    snprintf(logs, sizeof logs, "%s/slurm", real);
    if (strpbrk(real, "\t\n") || strlen(real) >= len ||
        (mkdir(logs, 0755) != 0 && errno != EEXIST)) {
        gp_cli_error("run", "work directory %s: %s", real,
                     strpbrk(real, "\t\n") ? "has a tab or newline in its path" : strerror(errno));
        return GP_EXIT_USAGE;
    }
    /* It fits (checked above); a snprintf here made GCC warn of truncation
     * (-Werror=format-truncation at -O1 with the sanitizers), as it cannot
     * see the check. */
    memcpy(out, real, strlen(real) + 1);
    return 0;
}

/* Makes the Slurm backend.  Returns 0, or an exit status after saying why. */
static int slurm_backend(runner *r, const run_options *o, const char *solver)
{
    char err[1024], self[PATH_MAX], solver_abs[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0 || !realpath(solver, solver_abs)) {
        gp_cli_error("run", "cannot find %s: %s", n <= 0 ? "this program" : solver, strerror(errno));
        return GP_EXIT_FAIL;
    }
    self[n] = '\0';
    gp_slurm *cluster = o->rest ? gp_slurm_rest_new(o->rest, getenv("SLURM_JWT"), err, sizeof err)
                                : gp_slurm_cli_new();
    if (!cluster) {
        gp_cli_error("run", "%s", o->rest ? err : "out of memory");
        return GP_EXIT_FAIL;
    }
    snprintf(r->via, sizeof r->via, "%s", gp_slurm_via(cluster));
    /* A task longer than the partition allows would be refused or killed
     * early: each gets at most MaxTime (and the job goes on in more tasks). */
    if (gp_slurm_max_time(cluster, o->partition, &r->max_time, err, sizeof err) != 0)
        say(r, "cannot read the partition's MaxTime (%s); tasks get their campaign's task_time_limit", err);
    gp_slurm_options so = {
        .granpack = self,
        .solver = solver_abs,
        .work_dir = r->work,
        .partition = o->partition,
        .max_array = o->max_array ? o->max_array
                     : o->rest ? GP_SLURM_DEFAULT_MAX_ARRAY : gp_slurm_max_array_size(),
        .throttle = o->throttle,
        .wake_fd = wake_pipe[0],
        .poll_seconds = env_double("GRANPACK_SLURM_POLL_SECONDS", GP_RUN_SLURM_POLL),
        .lost_seconds = env_double("GRANPACK_SLURM_LOST_SECONDS", GP_RUN_SLURM_LOST),
        .journal = {.arg = r, .submitting = journal_submitting, .submitted = journal_submitted},
    };
    if (!(r->be = gp_backend_slurm_new(cluster, &so, err, sizeof err))) {
        gp_cli_error("run", "%s", err);
        return GP_EXIT_FAIL;
    }
    return 0;
}

/* Re-attaches to the Slurm tasks of jobs whose scheduler is gone.  Returns
 * 0, or -1 on a database error. */
static int adopt_tasks(runner *r)
{
    gp_slurm_task_row *v;
    size_t n;
    if (gp_store_slurm_adopt(r->store, r->campaign, &r->self, gp_util_now(), r->lease, &v, &n) != 0) {
        say(r, "%s", gp_store_errmsg(r->store));
        return -1;
    }
    for (size_t i = 0; i < n; i++) {
        slot *s = add_slot(r, v[i].job, v[i].campaign, v[i].key, v[i].campaign_name, v[i].seed,
                           v[i].time_limit, 0, v[i].work_dir);
        if (s && load_chain(r, s) != 0) { /* its limits and progress, as at its submission */
            remove_slot(r, s);
            free(v);
            return -1;
        }
        char paths[4][PATH_MAX];
        gp_task t = s ? slot_task(s, paths) : (gp_task){0};
        if (!s || gp_backend_slurm_adopt(r->be, &t, v[i].array_name, v[i].array_index,
                                         v[i].array_job_id) != 0) {
            say(r, "cannot re-attach to job %lld: out of memory", v[i].job);
            if (s)
                remove_slot(r, s);
            continue;
        }
        s->started = v[i].started;
    }
    if (n > 0)
        say(r, "re-attached to %zu Slurm task%s submitted before", n, n == 1 ? "" : "s");
    free(v);
    return 0;
}

/* The local runner's cores against the threads of the queued jobs: a job
 * that can never fit is an error (exit 2, said in one line); -j solvers of
 * that many threads that cannot all run at once get a note.  Returns 0 or an
 * exit status. */
static int check_cores(runner *r, const run_options *o)
{
    int most;
    char name[128];
    if (gp_store_max_threads(r->store, r->campaign, &most, name, sizeof name) != 0) {
        gp_cli_error("run", "%s", gp_store_errmsg(r->store));
        return GP_EXIT_FAIL;
    }
    if (most > o->cores) {
        gp_cli_error("run", "campaign %s runs %d threads per job, more than --cores %d (give --cores %d, "
                     "or submit it with fewer threads)", name, most, o->cores, most);
        return GP_EXIT_USAGE;
    }
    if (o->jobs_given && most > 0 && (long)o->jobs * most > o->cores)
        say(r, "-j %d x %d threads (campaign %s) is more than --cores %d: at most %d such solvers at once",
            o->jobs, most, name, o->cores, o->cores / most);
    return 0;
}

/* Opens the database and the work directory and makes the backend.  Returns
 * 0, or an exit status (the store is closed again). */
static int setup(runner *r, const run_options *o)
{
    char solver[PATH_MAX];
    gp_solver_path(o->solver, solver, sizeof solver);
    if (access(solver, X_OK) != 0) {
        gp_cli_error("run", "solver %s: %s (build it with make, or set GRANPACK_SOLVE)", solver,
                     strerror(errno));
        return GP_EXIT_FAIL;
    }
    /* What every attempt records when its result names no revision. */
    char why[512];
    if (gp_solver_revision(solver, r->solver_revision, sizeof r->solver_revision, why, sizeof why) != 0) {
        r->solver_revision[0] = '\0';
        say(r, "%s: attempts record no solver revision", why);
    }
    const char *db = gp_cli_db_path(o->db);
    int rc = gp_cli_open("run", db, 0, &r->store);
    if (rc != 0)
        return rc;
    if ((rc = gp_cli_campaign("run", r->store, o->campaign, &r->campaign)) == 0) {
        if (o->slurm)
            rc = slurm_work_dir(o, db, r->work, sizeof r->work);
        else if (gp_cli_work_dir(db, r->work, sizeof r->work, 1) != 0) {
            gp_cli_error("run", "work directory %s.d: %s", db, strerror(errno));
            rc = GP_EXIT_FAIL;
        }
    }
    if (rc == 0 && !o->slurm)
        rc = check_cores(r, o);
    if (rc == 0 && setup_signals() != 0) {
        gp_cli_error("run", "signal pipe: %s", strerror(errno));
        rc = GP_EXIT_FAIL;
    }
    gp_store_owner_self(&r->self);
    r->lease = env_double("GRANPACK_LEASE_SECONDS", GP_RUN_LEASE_SECONDS);
    r->notify = o->notify;
    if (rc == 0 && o->slurm)
        rc = slurm_backend(r, o, solver);
    else if (rc == 0 && !(r->be = gp_backend_local_new(solver, o->jobs, o->cores, wake_pipe[0],
                                                       env_double("GRANPACK_KILL_GRACE",
                                                                  GP_RUN_KILL_GRACE)))) {
        gp_cli_error("run", "out of memory");
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0 && o->slurm && adopt_tasks(r) != 0)
        rc = GP_EXIT_FAIL;
    if (rc != 0) {
        gp_backend_destroy(r->be);
        gp_store_close(r->store);
    }
    return rc;
}

int gp_cmd_run(int argc, char **argv)
{
    run_options o;
    int rc = parse_options(argc, argv, &o);
    if (rc >= 0)
        return rc;
    runner r;
    memset(&r, 0, sizeof r);
    if ((rc = setup(&r, &o)) != 0)
        return rc;
    r.progress.store = r.store;
    r.progress.campaign = r.campaign;
    r.progress.slots = r.be->slots;
    r.progress.tty = isatty(2);
    r.start_mono = gp_util_monotonic();
    r.heartbeat_due = gp_util_monotonic() + r.lease / 4;

    int lrc = loop(&r);
    gp_progress_clear(&r.progress);
    gp_progress_totals t;
    gp_progress_count(&r.progress, &t);
    fprintf(stderr, "granpack run: %lld of %lld jobs done, %lld failed, %lld queued, %lld running"
            " elsewhere, %lld cancelled (this run: %lld done, %lld failed attempts, %.0f s)\n",
            t.n[GP_JOB_DONE], t.total, t.n[GP_JOB_FAILED], t.n[GP_JOB_QUEUED],
            t.n[GP_JOB_RUNNING] - r.n_slots, t.n[GP_JOB_CANCELLED], r.progress.done, r.failed_here,
            gp_util_monotonic() - r.start_mono);
    if (r.n_slots > 0 && r.be->ops->detaches)
        fprintf(stderr, "granpack run: %d task%s go%s on in Slurm; granpack run --backend slurm"
                " again re-attaches\n", r.n_slots, r.n_slots == 1 ? "" : "s",
                r.n_slots == 1 ? "es" : "");
    /* Jobs that never fit: a campaign submitted again with more threads than
     * --cores while this ran (checked at the start otherwise). */
    int most = 0;
    char name[128];
    if (lrc == 0 && !got_signal && !r.fatal && r.be->cores &&
        gp_store_max_threads(r.store, r.campaign, &most, name, sizeof name) == 0 && most > r.be->cores)
        fprintf(stderr, "granpack run: jobs of campaign %s are left queued: they run %d threads, more"
                " than --cores %d\n", name, most, r.be->cores);
    else
        most = 0;
    if (lrc == 0 && !got_signal && !r.fatal)
        notify_finished(&r);
    gp_backend_destroy(r.be);
    gp_store_close(r.store);
    while (r.n_slots > 0)
        remove_slot(&r, &r.slots[0]);
    free(r.slots);
    free(r.touched);
    if (lrc != 0 || r.fatal)
        return GP_EXIT_FAIL;
    if (got_signal) {
        fprintf(stderr, "granpack run: stopped by %s; run granpack run again to resume\n",
                strsignal(got_signal));
        return 128 + got_signal;
    }
    return t.n[GP_JOB_FAILED] > 0 || most > 0 ? GP_EXIT_FAIL : GP_EXIT_OK;
}
