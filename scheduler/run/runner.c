/* run/runner.c: granpack run's runner (runner.h): it claims queued jobs and
 * starts each through a backend (backend.h), renews their leases on a
 * heartbeat, and records each attempt with gp_store_finish, whose one
 * transaction stores the result and marks the job done; the outcome of an
 * attempt is gp_run_outcome's (outcome.h).
 *
 * This process is the only writer of its jobs' rows.  If it dies at any
 * moment, its solvers die with it (PR_SET_PDEATHSIG), the leases are
 * reclaimed by the next runner, and the solver resumes from the job's
 * checkpoint file, whose path depends only on the job:
 * DB.d/c<campaign>-<key>.ckpt.  Slurm tasks outlive it instead: each
 * submitted array is journalled in the database first (gp_runner_journal),
 * so that a runner started later adopts them (gp_runner_adopt). */
#include "runner.h"
#include "sbatch.h"
#include "gp_limits.h"
#include "outputs.h"
#include "result.h"
#include "notify.h"
#include "outcome.h"
#include "preflight.h"
#include "util.h"
#include "campaign.h"
#include "gp_threads.h"

#include <cjson/cJSON.h>

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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

int gp_runner_signal(void)
{
    return got_signal;
}

int gp_runner_wake_fd(void)
{
    return wake_pipe[0];
}

typedef struct gp_runner_slot {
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
    char *sbatch;   /* its campaign's sbatch options at its start (sbatch.h), or NULL */
} slot;

/* Every message goes through the progress display, which clears its line first. */
#define say(r, ...) gp_progress_say(&(r)->progress, __VA_ARGS__)

static void event_line(gp_runner *r, const slot *s, const char *what)
{
    gp_progress_event(&r->progress, s->job, s->campaign_name, s->seed, what);
}

static slot *find_slot(gp_runner *r, long long job)
{
    for (int i = 0; i < r->n_slots; i++)
        if (r->slots[i].job == job)
            return &r->slots[i];
    return NULL;
}

static void remove_slot(gp_runner *r, slot *s)
{
    free(s->prefix);
    free(s->sbatch);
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
static slot *add_slot(gp_runner *r, long long job, long long campaign, const char *key,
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
static void notify(gp_runner *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void notify(gp_runner *r, const char *fmt, ...)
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

static void touch_campaign(gp_runner *r, long long campaign)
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

void gp_runner_notify_finished(gp_runner *r)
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

/* Stops the run for a fault of its environment (preflight.h): says so once;
 * no job is claimed after it, the ones running finish. */
static void environment_fault(gp_runner *r, const char *why)
{
    if (!r->fatal)
        say(r, "%s: stopping; no job is charged for it (fix it, then granpack run again)", why);
    r->fatal = 1;
}

/* Records an ended task: reads what gp_run_outcome needs (the result file,
 * the checkpoint's steps), stores the attempt and says what became of the
 * job.  Returns 0, or -1 on a database error. */
static int record_end(gp_runner *r, slot *s, const gp_task_end *e)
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
    int errno_of_read = text ? 0 : errno;
    int missing = !text && errno == ENOENT;
    if (!text && !missing)
        snprintf(perr, sizeof perr, "the result file cannot be read: %s", why);
    gp_result res = {0};
    /* Checked against the job file the solver was given (the stored job
     * plus its output paths), else, when it is gone, the stored job. */
    char *job_json = text ? gp_util_read_file(slot_file(s, ".job.json", path, sizeof path), GP_LIMIT_JOB_BYTES,
                                              NULL, NULL, 0)
                          : NULL;
    if (text && !job_json && gp_store_job_json(r->store, s->job, &job_json) != 0)
        snprintf(perr, sizeof perr, "%s", gp_store_errmsg(r->store));
    int checked = job_json ? gp_result_parse_for_job(text, job_json, &res, perr, sizeof perr) : -1;
    int parsed = checked == 0;
    free(job_json);
    if (parsed && res.revision[0])
        a.solver_revision = res.revision; /* what made this result */

    gp_run_result found = {missing ? GP_RUN_RESULT_NONE : !parsed ? GP_RUN_RESULT_REFUSED
                           : res.ok ? GP_RUN_RESULT_OK : GP_RUN_RESULT_ERROR,
                           parsed ? res.error : perr};
    a.outcome = gp_run_outcome(e, &s->b, a.checkpoint_steps, &found, error, sizeof error);
    /* The environment's fault, not the job's: the result file could not be
     * read for it, or the machine fails the preflight now (a disk that
     * filled up during the job, say).  The job goes back uncharged, and the
     * run starts no other. */
    char env[1024] = "";
    /* (EFBIG from the reader is its "too large", not a ulimit: refused.) */
    if (a.outcome == GP_OUTCOME_FAILED && !text && !missing && errno_of_read != EFBIG &&
        gp_preflight_environment_errno(errno_of_read))
        snprintf(env, sizeof env, "%s", perr);
    if (a.outcome == GP_OUTCOME_FAILED &&
        (env[0] || gp_preflight_check(r->work, r->outputs, env, sizeof env) != 0)) {
        a.outcome = GP_OUTCOME_INTERRUPTED;
        environment_fault(r, env);
        char said[768]; /* the attempt's own message, cut to fit beside env */
        snprintf(said, sizeof said, "%.767s", error);
        snprintf(error, sizeof error, "environment fault, not charged: %s (the attempt: %s)", env, said);
    }
    if (a.outcome == GP_OUTCOME_DONE) {
        a.states = res.states;
        a.n_states = res.n_states;
    }
    if (e->not_submitted && a.outcome == GP_OUTCOME_INTERRUPTED && !e->stopped && !r->fatal) {
        char line[512];
        gp_run_last_line(e->stderr_tail, line, sizeof line);
        r->fatal = 1;
        say(r, "cannot submit to Slurm: %s; stopping (submitted tasks go on)", line);
    }
    if (error[0])
        a.error = error;
    /* A malformed result is not kept; one that is not believed (checked ==
     * 1) is, in the failed attempt, for inspection: never aggregated. */
    a.result = checked >= 0 ? text : NULL;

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
        } else if (a.outcome == GP_OUTCOME_INTERRUPTED) {
            snprintf(what, sizeof what, "%s", env[0] ? "requeued, not charged: the environment failed it"
                     : e->not_submitted ? "not submitted; requeued" : "checkpointed and requeued");
        } else {
            r->failed_here++;
            snprintf(what, sizeof what, "failed: %s%s", error,
                     next == GP_JOB_FAILED ? " (no attempts left)" : " (will retry)");
        }
        event_line(r, s, what);
        touch_campaign(r, s->campaign);
        if (next == GP_JOB_FAILED) {
            r->failed_for_good++;
            notify(r, "granpack: job %lld (%s seed %d) failed for good: %s", s->job,
                   s->campaign_name, s->seed, error);
        }
    }
    free(text);
    gp_result_free(&res);
    return rc < 0 ? -1 : 0;
}

/* Reads the job's chain of attempts so far into the slot and sets its
 * task's time limit: the campaign's task_time_limit, at most the partition's
 * MaxTime, at most what is left of the job's time_limit (then it is the last
 * task).  Returns 0, or -1 on a database error (said). */
static int load_chain(gp_runner *r, slot *s)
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

/* What the runner reads from a campaign's stored text when it starts a job. */
typedef struct {
    gp_outputs o;
    char sbatch[GP_SBATCH_TEXT_MAX];
} campaign_settings;

static int read_outputs(const gp_campaign_text *t, void *arg)
{
    campaign_settings *cs = arg;
    gp_outputs_from_spec(t->spec, &cs->o);
    gp_sbatch_from_spec(t->spec, cs->sbatch, sizeof cs->sbatch);
    return 0;
}

/* The job file's text: the stored job JSON, plus the paths of the files its
 * campaign's `output` asks for now (outputs.h), which depend only on the
 * job; the campaign's sbatch options into s->sbatch.  NULL with the reason
 * in err. */
static char *job_file_text(gp_runner *r, const gp_claim *c, slot *s, char *err, size_t errlen)
{
    campaign_settings cs;
    memset(&cs, 0, sizeof cs);
    if (gp_store_campaign_text(r->store, c->campaign, read_outputs, &cs) < 0) {
        snprintf(err, errlen, "%s", gp_store_errmsg(r->store));
        return NULL;
    }
    if (cs.sbatch[0] && !(s->sbatch = strdup(cs.sbatch))) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    const gp_outputs o = cs.o;
    if (!gp_outputs_any(&o) || !r->outputs[0]) {
        /* No output asked for: an "output" in the stored job (a database
         * edited by hand) is not written wherever it points. */
        cJSON *job = cJSON_Parse(c->job_json);
        cJSON_DeleteItemFromObjectCaseSensitive(job, "output");
        char *text = job ? gp_util_json_exact(job) : NULL;
        cJSON_Delete(job);
        if (!text)
            snprintf(err, errlen, "the job's JSON does not parse");
        return text;
    }
    if (!gp_util_name_ok(c->campaign_name)) {
        snprintf(err, errlen, "campaign name \"%s\" is no campaign name (letters, digits, '_', '.', '-'): "
                 "its outputs would not be under %s", c->campaign_name, r->outputs);
        return NULL;
    }
    return gp_outputs_job_file(c->job_json, &o, r->outputs, c->campaign_name, err, errlen);
}

static int start_one(gp_runner *r, gp_claim *c)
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
    char *job_text = err[0] ? NULL : job_file_text(r, c, s, err, sizeof err);
    t.sbatch = s->sbatch;
    /* A checkpoint cannot resume into a time series or trajectory that is
     * gone (clean --outputs, or output asked for since): start afresh, which
     * gives the same result. */
    if (job_text && access(t.checkpoint_path, F_OK) == 0 && gp_outputs_missing(job_text)) {
        char progress[PATH_MAX];
        unlink(t.checkpoint_path);
        unlink(slot_file(s, ".ckpt.progress", progress, sizeof progress));
        event_line(r, s, "its output files are gone: it starts afresh, not from its checkpoint");
    }
    int env_errno = 0;
    if (job_text && gp_util_write_atomic(t.job_path, job_text, strlen(job_text)) != 0) {
        env_errno = gp_preflight_environment_errno(errno);
        snprintf(err, sizeof err, "cannot write %s: %s", t.job_path, strerror(errno));
    }
    free(job_text);
    if (!err[0] && gp_backend_start(r->be, &t, err, sizeof err) == 0)
        return 0;
    /* A start the machine failed (the job file unwritable, no process or
     * descriptor to be had) is not the job's: back to the queue uncharged. */
    char env[1024] = "";
    if (failed == GP_OUTCOME_FAILED && (env_errno || gp_preflight_check(r->work, r->outputs, env, sizeof env) != 0)) {
        environment_fault(r, env[0] ? env : err);
        failed = GP_OUTCOME_INTERRUPTED;
    }
    /* Could not start: an attempt that failed, so it cannot loop forever. */
    gp_attempt a = {.outcome = failed, .started = s->started,
                    .finished = gp_util_now(), .exit_code = -1, .error = err,
                    .solver_revision = r->solver_revision[0] ? r->solver_revision : NULL};
    gp_job_state next;
    if (gp_store_finish(r->store, s->job, &r->self, &a, &next) < 0)
        say(r, "%s", gp_store_errmsg(r->store));
    else if (next == GP_JOB_FAILED)
        r->failed_for_good++;
    event_line(r, s, err);
    remove_slot(r, s);
    return -1;
}

/* Cores the running solvers hold: their threads (at least one each). */
static int cores_used(const gp_runner *r)
{
    int n = 0;
    for (int i = 0; i < r->n_slots; i++)
        n += r->slots[i].threads > 0 ? r->slots[i].threads : 1;
    return n;
}

/* The spheres of a job's JSON (for threads "auto"); 0 when unreadable. */
static long job_particles(const char *job_json)
{
    cJSON *j = cJSON_Parse(job_json);
    const cJSON *n = cJSON_GetObjectItemCaseSensitive(j, "n_particles");
    long v = cJSON_IsNumber(n) && n->valuedouble >= 0 && n->valuedouble < 1e15 ? (long)n->valuedouble : 0;
    cJSON_Delete(j);
    return v;
}

/* The threads a claimed job runs on: run --threads, else its campaign's;
 * "auto" by its size (gp_threads_auto) on the cores free now (`fit`), or on
 * auto_cores where the backend counts none. */
static int job_threads(const gp_runner *r, const gp_claim *c, int fit)
{
    int t = r->threads_override >= 0 ? r->threads_override : c->threads;
    if (t != GP_CAMPAIGN_THREADS_AUTO)
        return t;
    return gp_threads_auto(job_particles(c->job_json), fit > 0 ? fit : r->auto_cores > 0 ? r->auto_cores : 1);
}

/* Claims and starts jobs while slots, and cores for their threads, are free
 * (a job that does not fit waits; a smaller one behind it may go first).
 * Returns the number of jobs started, or -1 on a database error. */
static int fill(gp_runner *r)
{
    int started = 0;
    while (!r->stopping && !r->fatal && !got_signal && r->n_slots < r->be->slots) {
        int fit = 0; /* threads a job may have: any */
        if (r->be->cores && (fit = r->be->cores - cores_used(r)) < 1)
            break;
        /* With run --threads, every job takes that many (auto: at least one). */
        if (r->threads_override > 0 && fit && r->threads_override > fit)
            break;
        char env[1024];
        if (gp_preflight_check(r->work, r->outputs, env, sizeof env) != 0) {
            environment_fault(r, env);
            break;
        }
        gp_claim c;
        int rc = gp_store_claim(r->store, r->campaign, &r->self, gp_util_now(), r->lease,
                                r->threads_override >= 0 ? 0 : fit, &c);
        if (rc < 0) {
            say(r, "%s", gp_store_errmsg(r->store));
            return -1;
        }
        if (rc == 0)
            break;
        c.threads = job_threads(r, &c, fit);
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

static void heartbeat(gp_runner *r)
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

static void begin_stopping(gp_runner *r)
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

int gp_runner_loop(gp_runner *r)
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

int gp_runner_signals(void)
{
    if (pipe2(wake_pipe, O_CLOEXEC | O_NONBLOCK) != 0)
        return -1;
    static const int caught[] = {SIGINT, SIGTERM, SIGHUP, SIGCHLD};
    gp_util_catch_signals(on_signal, caught, sizeof caught / sizeof caught[0]);
    signal(SIGPIPE, SIG_IGN);
    /* Past a `ulimit -f`, a write fails with EFBIG, which is said and is
     * the environment's fault (preflight.h), instead of killing the runner. */
    signal(SIGXFSZ, SIG_IGN);
    return 0;
}

/* The Slurm journal: every array is in the database before sbatch sees it. */
static int journal_submitting(void *arg, const char *name, const long long *jobs, int n)
{
    gp_runner *r = arg;
    char via[GP_SLURM_VIA_LEN];
    gp_util_url_without_secrets(r->via, via, sizeof via); /* no password in the database */
    if (gp_store_slurm_submitting(r->store, name, via, r->work, jobs, n, gp_util_now()) == 0)
        return 0;
    say(r, "%s", gp_store_errmsg(r->store));
    return -1;
}

static void journal_submitted(void *arg, const char *name, long long array_job_id)
{
    gp_runner *r = arg;
    int rc = array_job_id ? gp_store_slurm_submitted(r->store, name, array_job_id)
                          : gp_store_slurm_unsubmitted(r->store, name);
    if (rc != 0)
        say(r, "%s", gp_store_errmsg(r->store));
    else if (array_job_id)
        say(r, "submitted job array %lld (%s)", array_job_id, name);
}

gp_slurm_journal gp_runner_journal(gp_runner *r)
{
    return (gp_slurm_journal){.arg = r, .submitting = journal_submitting, .submitted = journal_submitted};
}

int gp_runner_adopt(gp_runner *r)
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

void gp_runner_free(gp_runner *r)
{
    while (r->n_slots > 0)
        remove_slot(r, &r->slots[0]);
    free(r->slots);
    free(r->touched);
}
