/* run/backend_slurm.c: the Slurm backend (see backend.h): tasks become tasks of
 * job arrays, and the cluster (slurm.h: sbatch or slurmrestd) runs them.
 *
 * start() only gathers a task; the next wait() submits what was gathered,
 * as arrays of at most max_array tasks of one time limit and one thread
 * count each (each task asks for --cpus-per-task = its threads, and the
 * solver gets --threads), every array journalled (its name and tasks)
 * before it is submitted and its Slurm job id after.  The batch script of an array is data for granpack slurm-task
 * (cli/slurm_task.c), which writes each task's PREFIX.end.json.
 *
 * wait() looks at the cluster every poll_seconds with ONE listing of all of
 * this user's tasks (one squeue, or one GET /jobs), never one per job.  A
 * task is over when the cluster reports it in a final state (COMPLETED,
 * FAILED, TIMEOUT, ...), or when it is missing from the listing (Slurm
 * forgets finished jobs after MinJobAge) and either its end record exists
 * or lost_seconds have passed.  A task listed in a final state whose end
 * record is not there yet (a shared filesystem's attribute cache on this
 * node can lag the compute node by seconds) gets end_grace_seconds for it to
 * appear; the record is read again when the grace ends, before the attempt
 * is charged.  Until then a requeued or preempted task is
 * just pending again: it reruns from its checkpoint under the same ids, and
 * the end record it may have left is not read.  Then the end record tells
 * the exit status; without one the task was lost (killed hard, node gone). */
#include "backend.h"
#include "gp_limits.h"
#include "slurm.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define GP_SLURM_INTERPRETER_MAX 255 /* a "#!" line the kernel reads whole (BINPRM_BUF_SIZE - 1) */

typedef struct {
    long long job_id;
    char *prefix;
    char *sbatch;           /* its campaign's sbatch options, one a line; NULL: none */
    double time_limit;
    int threads;            /* --cpus-per-task and the solver's --threads; 0: neither */
    int submitted;          /* 0 while gathered, not yet sent */
    char array_name[64];
    int array_index;
    long long array_job_id; /* 0 until known */
    char state[32];         /* last state seen, "" never seen */
    double missing_since;   /* monotonic; 0 when last seen */
    double final_since;     /* monotonic: listed in a final state, no end record yet; 0 otherwise */
    double started;         /* monotonic */
    int stop_requested;
} stask;

typedef struct {
    gp_backend base;
    gp_slurm *cluster;
    gp_slurm_options o;
    char *granpack, *solver, *work_dir, *partition;
    stask *tasks;
    size_t n, cap;
    gp_task_end *ended; /* reported by wait(), one per call, from ended[head] */
    size_t n_ended, cap_ended, head;
    double next_poll;
    unsigned seq;
    char tag[32];
} slurm;

int gp_backend_task_prefix(const gp_task *t, char *out, size_t len)
{
    static const char suffix[] = ".job.json";
    size_t n = strlen(t->job_path), k = sizeof suffix - 1;
    if (n <= k || strcmp(t->job_path + n - k, suffix) != 0 || n - k >= len)
        return -1;
    snprintf(out, len, "%.*s", (int)(n - k), t->job_path);
    return 0;
}

/* PREFIX + suffix into out. */
static void task_file(const stask *k, const char *suffix, char *out, size_t len)
{
    snprintf(out, len, "%s%s", k->prefix, suffix);
}

static int add_task(slurm *s, const gp_task *t, char *err, size_t errlen)
{
    char prefix[PATH_MAX], want[PATH_MAX + 32];
    if (gp_backend_task_prefix(t, prefix, sizeof prefix) != 0 || prefix[0] != '/' ||
        strpbrk(prefix, "\t\n")) {
        snprintf(err, errlen, "Slurm backend: job file %s is not PREFIX.job.json with an "
                 "absolute PREFIX free of tabs and newlines", t->job_path);
        return -1;
    }
    const char *given[] = {t->result_path, t->checkpoint_path, t->lock_path};
    const char *suffix[] = {".result.json", ".ckpt", ".lock"};
    for (int i = 0; i < 3; i++) {
        snprintf(want, sizeof want, "%s%s", prefix, suffix[i]);
        if (strcmp(given[i], want) != 0) {
            snprintf(err, errlen, "Slurm backend: %s should be %s (the task derives it)", given[i],
                     want);
            return -1;
        }
    }
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 64;
        stask *bigger = realloc(s->tasks, cap * sizeof *bigger);
        if (!bigger) {
            snprintf(err, errlen, "Slurm backend: out of memory");
            return -1;
        }
        s->tasks = bigger;
        s->cap = cap;
    }
    stask *k = &s->tasks[s->n];
    memset(k, 0, sizeof *k);
    if (!(k->prefix = strdup(prefix)) || (t->sbatch && t->sbatch[0] && !(k->sbatch = strdup(t->sbatch)))) {
        free(k->prefix);
        snprintf(err, errlen, "Slurm backend: out of memory");
        return -1;
    }
    k->job_id = t->job_id;
    k->time_limit = t->time_limit;
    k->threads = t->threads;
    k->started = gp_util_monotonic();
    s->n++;
    return 0;
}

static int slurm_start(gp_backend *b, const gp_task *t, char *err, size_t errlen)
{
    slurm *s = (slurm *)b;
    if ((int)s->n >= b->slots) {
        snprintf(err, errlen, "Slurm backend: %d tasks in flight already", b->slots);
        return -1;
    }
    if (add_task(s, t, err, errlen) != 0)
        return -1;
    char end[PATH_MAX + 16];
    task_file(&s->tasks[s->n - 1], ".end.json", end, sizeof end);
    unlink(end); /* never mistake an earlier attempt's end for this one's */
    return 0;
}

int gp_backend_slurm_adopt(gp_backend *b, const gp_task *t, const char *name, int index,
                           long long array_job_id)
{
    slurm *s = (slurm *)b;
    char err[256];
    if (add_task(s, t, err, sizeof err) != 0)
        return -1;
    stask *k = &s->tasks[s->n - 1];
    k->submitted = 1;
    snprintf(k->array_name, sizeof k->array_name, "%s", name);
    k->array_index = index;
    k->array_job_id = array_job_id;
    s->next_poll = 0; /* look at once */
    return 0;
}

/* Queues the report of a task's end and forgets the task (index i). */
static void report(slurm *s, size_t i, const gp_task_end *e)
{
    if (s->n_ended == s->cap_ended) {
        size_t cap = s->cap_ended ? 2 * s->cap_ended : 16;
        gp_task_end *bigger = realloc(s->ended, cap * sizeof *bigger);
        if (!bigger)
            return; /* cannot happen in practice; the task is then never reported */
        s->ended = bigger;
        s->cap_ended = cap;
    }
    s->ended[s->n_ended++] = *e;
    free(s->tasks[i].prefix);
    free(s->tasks[i].sbatch);
    s->tasks[i] = s->tasks[--s->n];
}

/* Ends a gathered task that could not be submitted. */
static void report_unsubmitted(slurm *s, size_t i, const char *why)
{
    gp_task_end *e = calloc(1, sizeof *e);
    if (!e)
        return;
    e->job_id = s->tasks[i].job_id;
    e->exit_code = -1;
    e->not_submitted = 1;
    e->stopped = s->tasks[i].stop_requested;
    snprintf(e->stderr_tail, sizeof e->stderr_tail, "%s", why);
    report(s, i, e);
    free(e);
}

/* The batch script of an array of tasks with files prefix[0..n) (of one
 * thread count, time limit and campaign's options `extra`, one a line, or
 * NULL): the options of o->sbatch, then those of `extra`, as #SBATCH lines
 * (sbatch reads them before the first line that is no comment), then data
 * for granpack slurm-task, which reads only its KEY<TAB>VALUE lines. */
static char *script_text(const gp_slurm_options *o, const char *extra, const char *const *prefix, int n,
                         int threads, double limit)
{
    size_t len = strlen(o->granpack) + strlen(o->solver) + 200 + (extra ? 2 * strlen(extra) + 8 : 0);
    for (int i = 0; i < o->n_sbatch; i++)
        len += strlen(o->sbatch[i]) + 10;
    for (int i = 0; i < n; i++)
        len += strlen(prefix[i]) + 8;
    char *text = malloc(len);
    if (!text)
        return NULL;
    size_t at = (size_t)snprintf(text, len, "#!%s slurm-task\n", o->granpack);
    for (int i = 0; i < o->n_sbatch; i++)
        at += (size_t)snprintf(text + at, len - at, "#SBATCH %s\n", o->sbatch[i]);
    for (const char *p = extra; p && *p;) {
        size_t k = strcspn(p, "\n");
        at += (size_t)snprintf(text + at, len - at, "#SBATCH %.*s\n", (int)k, p);
        p += k + (p[k] == '\n');
    }
    at += (size_t)snprintf(text + at, len - at, "# granpack job array: task i runs the solver on task line i\n"
                                                "solver\t%s\n", o->solver);
    if (threads > 0)
        at += (size_t)snprintf(text + at, len - at, "threads\t%d\n", threads);
    if (limit > 0) /* the solver's deadline, to the second and below */
        at += (size_t)snprintf(text + at, len - at, "limit\t%.3f\n", fmin(limit, GP_LIMIT_TIME_LIMIT));
    for (int i = 0; i < n; i++)
        at += (size_t)snprintf(text + at, len - at, "task\t%s\n", prefix[i]);
    return text;
}

/* The batch script of tasks idx[0..n) (of one thread count). */
static char *array_script(const slurm *s, const size_t *idx, int n)
{
    const char **prefix = malloc((size_t)(n > 0 ? n : 1) * sizeof *prefix);
    if (!prefix)
        return NULL;
    for (int i = 0; i < n; i++)
        prefix[i] = s->tasks[idx[i]].prefix;
    char *text = script_text(&s->o, s->tasks[idx[0]].sbatch, prefix, n, s->tasks[idx[0]].threads,
                             s->tasks[idx[0]].time_limit);
    free(prefix);
    return text;
}

/* A campaign stored by an older granpack may hold any positive double
 * (1e308 overflowed the int, and Slurm got no limit at all): such a one gets
 * the longest limit a campaign may now have. */
int gp_backend_slurm_minutes(double limit)
{
    if (!(limit > 0))
        return 0;
    return (int)ceil(fmin(limit, GP_LIMIT_TIME_LIMIT) / 60.0);
}

/* Submits tasks idx[0..n) (all of one time limit and thread count) as one array. */
static void submit_array(slurm *s, size_t *idx, int n)
{
    char name[64], err[1024], out[PATH_MAX];
    snprintf(name, sizeof name, "granpack-%s-%u", s->tag, s->seq++);
    snprintf(out, sizeof out, "%s/slurm/%%A_%%a.out", s->work_dir);
    long long *jobs = malloc((size_t)n * sizeof *jobs);
    char *script = array_script(s, idx, n);
    long long id = 0;
    double limit = s->tasks[idx[0]].time_limit;
    gp_slurm_array a = {
        .name = name,
        .script = script,
        .n_tasks = n,
        .throttle = s->o.throttle,
        .time_minutes = gp_backend_slurm_minutes(limit),
        .cpus_per_task = s->tasks[idx[0]].threads,
        .partition = s->partition,
        .work_dir = s->work_dir,
        .output = out,
    };
    int ok = jobs && script;
    snprintf(err, sizeof err, "out of memory");
    for (int i = 0; ok && i < n; i++)
        jobs[i] = s->tasks[idx[i]].job_id;
    if (ok && s->o.journal.submitting(s->o.journal.arg, name, jobs, n) != 0) {
        snprintf(err, sizeof err, "cannot record the submission of %s", name);
        ok = 0;
    } else if (ok && gp_slurm_submit(s->cluster, &a, &id, err, sizeof err) != 0) {
        s->o.journal.submitted(s->o.journal.arg, name, 0);
        ok = 0;
    }
    if (ok) {
        s->o.journal.submitted(s->o.journal.arg, name, id);
        for (int i = 0; i < n; i++) {
            stask *k = &s->tasks[idx[i]];
            k->submitted = 1;
            snprintf(k->array_name, sizeof k->array_name, "%s", name);
            k->array_index = i;
            k->array_job_id = id;
        }
    }
    free(jobs);
    free(script);
    if (ok)
        return;
    /* idx ascends; report from the highest down, as report() moves the last
     * task into the hole it leaves. */
    for (int i = n; i-- > 0;)
        report_unsubmitted(s, idx[i], err);
}

/* Whether two tasks' campaign sbatch options are the same (NULL: none). */
static int same_options(const char *a, const char *b)
{
    return strcmp(a ? a : "", b ? b : "") == 0;
}

/* Submits every gathered task: arrays of one time limit, thread count and
 * campaign's sbatch options, max_array at most. */
static void flush(slurm *s)
{
    for (size_t i = s->n; i-- > 0;) /* cancelled before they were sent */
        if (!s->tasks[i].submitted && s->tasks[i].stop_requested)
            report_unsubmitted(s, i, "stopped before it was submitted");
    size_t *idx = malloc((s->n ? s->n : 1) * sizeof *idx);
    if (!idx)
        return;
    for (;;) {
        int n = 0, threads = 0;
        double limit = 0;
        const char *opts = NULL;
        for (size_t i = 0; i < s->n && n < s->o.max_array; i++) {
            stask *k = &s->tasks[i];
            if (k->submitted || (n > 0 && (k->time_limit != limit || k->threads != threads ||
                                           !same_options(k->sbatch, opts))))
                continue;
            limit = k->time_limit;
            threads = k->threads;
            opts = k->sbatch;
            idx[n++] = i;
        }
        if (n == 0)
            break;
        submit_array(s, idx, n);
    }
    free(idx);
}

static int by_ids(const void *a, const void *b)
{
    const gp_slurm_task_state *x = a, *y = b;
    if (x->array_job_id != y->array_job_id)
        return x->array_job_id < y->array_job_id ? -1 : 1;
    return (x->array_index > y->array_index) - (x->array_index < y->array_index);
}

/* The listed state of a task, or NULL.  `list` is sorted by_ids. */
static const gp_slurm_task_state *find_listed(stask *k, const gp_slurm_task_state *list, size_t n)
{
    if (k->array_job_id == 0) { /* adopted before sbatch's answer was recorded */
        for (size_t i = 0; i < n; i++)
            if (list[i].array_index == k->array_index && strcmp(list[i].name, k->array_name) == 0) {
                k->array_job_id = list[i].array_job_id;
                return &list[i];
            }
        return NULL;
    }
    gp_slurm_task_state key = {.array_job_id = k->array_job_id, .array_index = k->array_index};
    return n ? bsearch(&key, list, n, sizeof *list, by_ids) : NULL; /* an empty list is NULL */
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* An end record is ours (cli/slurm_task.c): a few numbers and a stderr
 * tail of GP_BACKEND_TAIL bytes, each escaped by cJSON to at most 6. */
#define GP_SLURM_END_BYTES (6 * GP_BACKEND_TAIL + 4096)

/* The number at key when it is an integer in [lo, hi]: 1 with *out set, else 0
 * (a double out of int's range must not be converted). */
static int int_in(const cJSON *o, const char *key, int lo, int hi, int *out)
{
    double v = num(o, key);
    if (!(v >= lo && v <= hi) || v != floor(v))
        return 0;
    *out = (int)v;
    return 1;
}

/* Fills *e from the task's end record; 0, or -1 when there is none (of this
 * submission). */
static int read_end(const stask *k, gp_task_end *e)
{
    char path[PATH_MAX + 16];
    task_file(k, ".end.json", path, sizeof path);
    char *text = gp_util_read_file(path, GP_SLURM_END_BYTES, NULL, NULL, 0);
    cJSON *doc = text ? cJSON_Parse(text) : NULL;
    free(text);
    int exit_code = 0, sig = 0;
    double wall = num(doc, "wall_seconds");
    int ok = doc && num(doc, "array_index") == k->array_index &&
             (k->array_job_id == 0 || num(doc, "array_job_id") == (double)k->array_job_id) &&
             int_in(doc, "exit_code", -1, 255, &exit_code);
    if (ok) {
        e->exit_code = exit_code;
        e->signal = int_in(doc, "signal", 0, 255, &sig) ? sig : 0;
        e->wall_seconds = wall >= 0 && wall < 1e12 ? wall : 0;
        e->timed_out |= cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(doc, "timed_out"));
        const cJSON *h = cJSON_GetObjectItemCaseSensitive(doc, "host");
        snprintf(e->host, sizeof e->host, "%s", cJSON_IsString(h) ? h->valuestring : "");
        const cJSON *t = cJSON_GetObjectItemCaseSensitive(doc, "stderr_tail");
        snprintf(e->stderr_tail, sizeof e->stderr_tail, "%s", cJSON_IsString(t) ? t->valuestring : "");
    }
    cJSON_Delete(doc);
    return ok ? 0 : -1;
}

/* Reports the end of task i, which Slurm runs no more. */
static void finish(slurm *s, size_t i)
{
    stask *k = &s->tasks[i];
    gp_task_end *e = calloc(1, sizeof *e);
    if (!e)
        return;
    e->job_id = k->job_id;
    e->slurm_job_id = k->array_job_id;
    e->slurm_array_index = k->array_index;
    snprintf(e->slurm_state, sizeof e->slurm_state, "%s", k->state);
    snprintf(e->log_path, sizeof e->log_path, "%s/slurm/%lld_%d.out", s->work_dir,
             k->array_job_id, k->array_index);
    e->stopped = k->stop_requested || strcmp(k->state, "PREEMPTED") == 0;
    e->timed_out = strcmp(k->state, "TIMEOUT") == 0;
    if (k->array_job_id == 0 && !k->state[0]) {
        /* Adopted, never found: its scheduler died before sbatch took the array. */
        e->exit_code = -1;
        e->stopped = 1;
        snprintf(e->stderr_tail, sizeof e->stderr_tail, "array %s never reached Slurm",
                 k->array_name);
    } else if (read_end(k, e) != 0) {
        e->exit_code = -1;
        e->lost = !e->stopped;
        e->wall_seconds = gp_util_monotonic() - k->started;
        snprintf(e->stderr_tail, sizeof e->stderr_tail,
                 "Slurm task %lld_%d ended %s without an end record (see %.1024s)", k->array_job_id,
                 k->array_index, k->state[0] ? k->state : "(no longer listed)", e->log_path);
    }
    report(s, i, e);
    free(e);
}

/* One look at the cluster: updates every submitted task, reports those over. */
static void poll_cluster(slurm *s)
{
    gp_slurm_task_state *list;
    size_t n;
    char err[1024];
    if (gp_slurm_list(s->cluster, &list, &n, err, sizeof err) != 0) {
        gp_util_line(stderr, "granpack run: %s (trying again)", err);
        return; /* a cluster that does not answer says nothing about the tasks */
    }
    if (n > 1) /* an empty list is NULL, which qsort must not get even with 0 */
        qsort(list, n, sizeof *list, by_ids);
    double now = gp_util_monotonic();
    for (size_t i = s->n; i-- > 0;) {
        stask *k = &s->tasks[i];
        if (!k->submitted)
            continue;
        const gp_slurm_task_state *t = find_listed(k, list, n);
        char end[PATH_MAX + 16];
        task_file(k, ".end.json", end, sizeof end);
        if (t) {
            snprintf(k->state, sizeof k->state, "%s", t->state);
            k->missing_since = 0;
            if (!gp_slurm_state_final(k->state)) {
                k->final_since = 0;
                continue;
            }
            if (k->final_since == 0)
                k->final_since = now;
            if (access(end, F_OK) == 0 || k->stop_requested || now - k->final_since >= s->o.end_grace_seconds)
                finish(s, i);
            continue;
        }
        if (k->missing_since == 0)
            k->missing_since = now;
        if (access(end, F_OK) == 0 || now - k->missing_since >= s->o.lost_seconds)
            finish(s, i);
    }
    free(list);
}

/* Sleeps until `until` (monotonic) or a signal; returns 1 when woken. */
static int sleep_until(slurm *s, double until)
{
    int ms = (int)((until - gp_util_monotonic()) * 1000.0) + 1;
    if (ms <= 0)
        return 0;
    struct pollfd p = {.fd = s->o.wake_fd, .events = POLLIN};
    int r = poll(&p, s->o.wake_fd >= 0 ? 1 : 0, ms);
    if (r > 0) {
        char buf[64];
        while (read(s->o.wake_fd, buf, sizeof buf) > 0)
            ;
        return 1;
    }
    return r < 0 && errno == EINTR;
}

static int slurm_wait(gp_backend *b, int timeout_ms, gp_task_end *end)
{
    slurm *s = (slurm *)b;
    double until = gp_util_monotonic() + timeout_ms / 1000.0;
    /* One round of requests (gp_slurm_round): the submissions and looks of
     * this wait, and the cancels until the next, take at most its time in
     * all, however slowly slurmrestd answers; what it left is sent again. */
    gp_slurm_round(s->cluster);
    flush(s);
    for (;;) {
        if (s->head < s->n_ended) {
            /* Taken from the head, not by moving the rest down: 10^5 tasks
             * ending in one poll (8 kB each) made that 10^5^2 copies. */
            *end = s->ended[s->head++];
            if (s->head == s->n_ended)
                s->head = s->n_ended = 0;
            return 1;
        }
        double now = gp_util_monotonic();
        if (now >= s->next_poll && s->n > 0) {
            poll_cluster(s);
            s->next_poll = now + s->o.poll_seconds;
            continue;
        }
        if (now >= until)
            return 0;
        if (sleep_until(s, s->next_poll < until && s->n > 0 ? s->next_poll : until))
            return 0;
    }
}

static void slurm_stop(gp_backend *b, long long job_id, gp_stop_how how)
{
    (void)how; /* Slurm's cancel is SIGTERM, then SIGKILL after KillWait */
    slurm *s = (slurm *)b;
    for (size_t i = 0; i < s->n; i++) {
        stask *k = &s->tasks[i];
        if (k->job_id != job_id || k->stop_requested)
            continue;
        k->stop_requested = 1;
        if (!k->submitted || k->array_job_id == 0)
            continue; /* not sent (flush drops it) or not found yet (cancelled when found) */
        char id[64], err[1024];
        const char *ids[] = {id};
        snprintf(id, sizeof id, "%lld_%d", k->array_job_id, k->array_index);
        if (gp_slurm_cancel(s->cluster, ids, 1, err, sizeof err) != 0)
            gp_util_line(stderr, "granpack run: cancelling Slurm task %s: %s", id, err);
    }
}

static void slurm_destroy(gp_backend *b)
{
    slurm *s = (slurm *)b;
    for (size_t i = 0; i < s->n; i++)
        free(s->tasks[i].prefix), free(s->tasks[i].sbatch);
    free(s->tasks);
    free(s->ended);
    gp_slurm_free(s->cluster);
    free(s->granpack);
    free(s->solver);
    free(s->work_dir);
    free(s->partition);
    free(s);
}

static const gp_backend_ops slurm_ops = {
    .name = "slurm",
    .start = slurm_start,
    .wait = slurm_wait,
    .stop = slurm_stop,
    .destroy = slurm_destroy,
    .detaches = 1,
};

gp_backend *gp_backend_slurm_new(gp_slurm *cluster, const gp_slurm_options *o, char *err,
                                 size_t errlen)
{
    if (o->granpack[0] != '/' || strpbrk(o->granpack, " \t\n") ||
        strlen(o->granpack) + strlen(" slurm-task") > GP_SLURM_INTERPRETER_MAX) {
        snprintf(err, errlen, "%s cannot run Slurm tasks: a batch script's #! line needs an "
                 "absolute path without blanks, %d characters at most", o->granpack,
                 GP_SLURM_INTERPRETER_MAX - (int)strlen(" slurm-task"));
        gp_slurm_free(cluster);
        return NULL;
    }
    slurm *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "out of memory");
        gp_slurm_free(cluster);
        return NULL;
    }
    s->base.ops = &slurm_ops;
    s->base.slots = GP_SLURM_MAX_TASKS;
    s->cluster = cluster;
    s->o = *o;
    s->granpack = strdup(o->granpack);
    s->solver = strdup(o->solver);
    s->work_dir = strdup(o->work_dir);
    s->partition = o->partition ? strdup(o->partition) : NULL;
    s->o.granpack = s->granpack;
    s->o.solver = s->solver;
    s->o.work_dir = s->work_dir;
    if (s->o.max_array < 1)
        s->o.max_array = 1;
    /* Array names: unique per scheduler process and time (the journal needs no more). */
    snprintf(s->tag, sizeof s->tag, "%lx%lx", (unsigned long)gp_util_now() & 0xffffffUL,
             (unsigned long)getpid() & 0xffffUL);
    if (!s->granpack || !s->solver || !s->work_dir || (o->partition && !s->partition)) {
        snprintf(err, errlen, "out of memory");
        slurm_destroy(&s->base);
        return NULL;
    }
    return &s->base;
}

int gp_backend_slurm_dry_run(const gp_slurm_options *o, const gp_slurm_dry_task *t, size_t n, FILE *out)
{
    int max = o->max_array > 0 ? o->max_array : 1, arrays = 0, rc = 0;
    char *done = calloc(n ? n : 1, 1);
    const char **prefix = calloc(n ? n : 1, sizeof *prefix);
    char *paths = malloc((n ? n : 1) * PATH_MAX);
    if (!done || !prefix || !paths)
        rc = -1;
    for (size_t i = 0; rc == 0 && i < n; i++)
        snprintf(paths + i * PATH_MAX, PATH_MAX, "%s/c%lld-%s", o->work_dir, t[i].campaign, t[i].key);
    for (size_t first = 0; rc == 0; first++) {
        while (first < n && done[first])
            first++;
        if (first >= n)
            break;
        int k = 0;
        for (size_t i = first; i < n && k < max; i++)
            if (!done[i] && t[i].threads == t[first].threads && t[i].time_limit == t[first].time_limit &&
                same_options(t[i].sbatch, t[first].sbatch)) {
                done[i] = 1;
                prefix[k++] = paths + i * PATH_MAX;
            }
        char *script = script_text(o, t[first].sbatch, prefix, k, t[first].threads, t[first].time_limit);
        if (!script) {
            rc = -1;
            break;
        }
        int minutes = gp_backend_slurm_minutes(t[first].time_limit);
        fprintf(out, "# array %d: %d task%s; sbatch --parsable --requeue --job-name=granpack-... --array=0-%d",
                ++arrays, k, k == 1 ? "" : "s", k - 1);
        if (o->throttle > 0)
            fprintf(out, "%%%d", o->throttle);
        fprintf(out, " --chdir=%s --output=%s/slurm/%%A_%%a.out", o->work_dir, o->work_dir);
        if (minutes > 0)
            fprintf(out, " --time=%d", minutes);
        if (o->partition)
            fprintf(out, " --partition=%s", o->partition);
        if (t[first].threads > 0)
            fprintf(out, " --cpus-per-task=%d", t[first].threads);
        fprintf(out, " < script:\n%s\n", script);
        free(script);
    }
    if (rc == 0)
        fprintf(out, "# %d array%s of %zu task%s; nothing was submitted\n", arrays, arrays == 1 ? "" : "s", n,
                n == 1 ? "" : "s");
    free(done);
    free(prefix);
    free(paths);
    return rc;
}
