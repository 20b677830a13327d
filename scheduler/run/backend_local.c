/* run/backend_local.c: the local backend: each task is a fork/exec of
 * granpack-solve (no shell) with stdin and stdout on /dev/null and stderr on
 * a pipe whose last GP_BACKEND_TAIL bytes are kept.  A task of N threads
 * runs with --threads N and holds N of the backend's cores while it runs;
 * start() refuses one that does not fit (the runner claims only jobs that do).
 *
 * A solver must not outlive its runner: if the runner is killed (even with
 * -9), PR_SET_PDEATHSIG kills the solver too, so a runner started later can
 * safely run the same job from the same checkpoint; and the lock on the
 * task's lock_path, taken before exec and held by the solver itself, makes
 * the new solver wait for the old one's last moment.  It is a POSIX record
 * lock (fcntl), which belongs to the process that took it: kept through
 * exec, never inherited by a fork, so it ends with the solver whatever its
 * children do (a flock belongs to the open file, and a wrapper's leftover
 * child holding the descriptor kept it, and every retry waited for it). */
#include "backend.h"
#include "util.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

typedef struct {
    long long job_id;
    pid_t pid;
    int err_fd;             /* -1 once closed */
    double started;         /* monotonic */
    double deadline;        /* monotonic time limit, 0 for none */
    double kill_at;         /* monotonic time to SIGKILL, 0 when not stopping */
    int cores;              /* of the budget: its threads, at least 1 */
    int timed_out, stopped;
    char tail[GP_BACKEND_TAIL];
    size_t tail_len;
} task;

typedef struct {
    gp_backend base;
    char *solver;
    int wake_fd;
    double grace;
    task *tasks;
    int n;
} local;

static void tail_add(task *t, const char *buf, size_t n)
{
    if (n >= GP_BACKEND_TAIL) {
        memcpy(t->tail, buf + n - GP_BACKEND_TAIL, GP_BACKEND_TAIL);
        t->tail_len = GP_BACKEND_TAIL;
        return;
    }
    if (t->tail_len + n > GP_BACKEND_TAIL) {
        size_t drop = t->tail_len + n - GP_BACKEND_TAIL;
        memmove(t->tail, t->tail + drop, t->tail_len - drop);
        t->tail_len -= drop;
    }
    memcpy(t->tail + t->tail_len, buf, n);
    t->tail_len += n;
}

/* Reads what the pipe holds now; closes it at end of file. */
static void drain(task *t)
{
    char buf[4096];
    while (t->err_fd >= 0) {
        ssize_t r = read(t->err_fd, buf, sizeof buf);
        if (r > 0) {
            tail_add(t, buf, (size_t)r);
            continue;
        }
        if (r < 0 && errno == EINTR)
            continue;
        if (r == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) {
            close(t->err_fd);
            t->err_fd = -1;
        }
        break;
    }
}

void gp_backend_solver_argv(char **argv, const char *solver, const char *job, const char *result,
                            const char *checkpoint, const char *threads, const char *deadline)
{
    int n = 0;
    argv[n++] = (char *)solver;
    argv[n++] = (char *)job;
    argv[n++] = "-o";
    argv[n++] = (char *)result;
    argv[n++] = "--checkpoint";
    argv[n++] = (char *)checkpoint;
    if (threads) {
        argv[n++] = "--threads";
        argv[n++] = (char *)threads;
    }
    if (deadline) {
        argv[n++] = "--deadline";
        argv[n++] = (char *)deadline;
    }
    argv[n] = NULL;
}

extern char **environ;

/* The solver's environment: ours less what a solver must not see, the Slurm
 * REST token (SLURM_JWT: a runner may hold one for --slurm-rest, and a solver
 * is a program anyone may put in GRANPACK_SOLVE).  A new array of pointers
 * into environ (free() it), made before the fork; NULL when out of memory. */
static char **solver_environment(void)
{
    size_t n = 0;
    for (char **e = environ; e && *e; e++)
        n++;
    char **v = malloc((n + 1) * sizeof *v);
    if (!v)
        return NULL;
    size_t k = 0;
    for (char **e = environ; e && *e; e++)
        if (strncmp(*e, "SLURM_JWT=", 10) != 0)
            v[k++] = *e;
    v[k] = NULL;
    return v;
}

/* In the child, between fork and exec: only async-signal-safe calls
 * (`threads` and `deadline` are the --threads and --deadline values,
 * formatted before the fork, or NULL). */
static void exec_child(const char *solver, const gp_task *t, const char *threads,
                       const char *deadline, char **envp, int err_w, pid_t parent)
{
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) /* the runner died before prctl took effect */
        _exit(127);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    signal(SIGPIPE, SIG_DFL);
    /* Held (through exec, by this process only) until the solver exits;
     * waits for a solver of a killed runner to finish dying.  The time
     * limit counts. */
    int lock = open(t->lock_path, O_RDWR | O_CREAT, 0644);
    struct flock whole = {.l_type = F_WRLCK, .l_whence = SEEK_SET};
    while (lock >= 0 && fcntl(lock, F_SETLKW, &whole) != 0 && errno == EINTR)
        ;
    int null = open("/dev/null", O_RDWR);
    if (null >= 0) {
        dup2(null, 0);
        dup2(null, 1);
    }
    dup2(err_w, 2);
    char *argv[GP_BACKEND_ARGV];
    gp_backend_solver_argv(argv, solver, t->job_path, t->result_path, t->checkpoint_path, threads,
                           deadline);
    execve(solver, argv, envp);
    static const char msg[] = "granpack: cannot execute the solver\n";
    ssize_t ignored = write(2, msg, sizeof msg - 1);
    (void)ignored;
    _exit(127);
}

static int local_start(gp_backend *b, const gp_task *t, char *err, size_t errlen)
{
    local *l = (local *)b;
    if (l->n >= b->slots) {
        snprintf(err, errlen, "local backend: all %d slots are busy", b->slots);
        return -1;
    }
    int cores = t->threads > 0 ? t->threads : 1, used = 0;
    for (int i = 0; i < l->n; i++)
        used += l->tasks[i].cores;
    if (used + cores > b->cores) {
        snprintf(err, errlen, "local backend: %d threads with %d running would be more than the %d cores",
                 cores, used, b->cores);
        return -1;
    }
    char threads[16], deadline[64];
    snprintf(threads, sizeof threads, "%d", t->threads);
    /* The solver stops itself shortly before the limit (with a checkpoint);
     * the SIGTERM at the limit is for one that does not. */
    snprintf(deadline, sizeof deadline, "%.3f", t->time_limit);
    char **envp = solver_environment();
    int fds[2];
    if (!envp || pipe2(fds, O_CLOEXEC) != 0) {
        snprintf(err, errlen, "local backend: %s", envp ? strerror(errno) : "out of memory");
        free(envp);
        return -1;
    }
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0) {
        snprintf(err, errlen, "local backend: fork: %s", strerror(errno));
        close(fds[0]);
        close(fds[1]);
        free(envp);
        return -1;
    }
    if (pid == 0)
        exec_child(l->solver, t, t->threads > 0 ? threads : NULL, t->time_limit > 0 ? deadline : NULL,
                   envp, fds[1], parent);
    free(envp);
    close(fds[1]);
    fcntl(fds[0], F_SETFL, fcntl(fds[0], F_GETFL) | O_NONBLOCK);
    task *k = &l->tasks[l->n++];
    memset(k, 0, sizeof *k);
    k->job_id = t->job_id;
    k->pid = pid;
    k->err_fd = fds[0];
    k->started = gp_util_monotonic();
    k->deadline = t->time_limit > 0 ? k->started + t->time_limit : 0;
    k->cores = cores;
    return 0;
}

static void begin_stop(local *l, task *k, int timed_out)
{
    if (k->kill_at)
        return;
    kill(k->pid, SIGTERM);
    k->kill_at = gp_util_monotonic() + l->grace;
    if (timed_out)
        k->timed_out = 1;
    else
        k->stopped = 1;
}

static void enforce_limits(local *l)
{
    double now = gp_util_monotonic();
    for (int i = 0; i < l->n; i++) {
        task *k = &l->tasks[i];
        if (k->deadline && now >= k->deadline && !k->kill_at)
            begin_stop(l, k, 1);
        if (k->kill_at && now >= k->kill_at)
            kill(k->pid, SIGKILL);
    }
}

/* Reaps one ended task if any; returns 1 with *end filled. */
static int reap(local *l, gp_task_end *end)
{
    for (int i = 0; i < l->n; i++) {
        task *k = &l->tasks[i];
        int status;
        pid_t r = waitpid(k->pid, &status, WNOHANG);
        if (r != k->pid)
            continue;
        drain(k);
        if (k->err_fd >= 0) {
            close(k->err_fd);
            k->err_fd = -1;
        }
        memset(end, 0, sizeof *end);
        end->job_id = k->job_id;
        if (WIFEXITED(status)) {
            end->exit_code = WEXITSTATUS(status);
        } else {
            end->exit_code = -1;
            end->signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
        }
        end->timed_out = k->timed_out;
        end->stopped = k->stopped;
        end->wall_seconds = gp_util_monotonic() - k->started;
        gethostname(end->host, sizeof end->host - 1);
        memcpy(end->stderr_tail, k->tail, k->tail_len);
        end->stderr_tail[k->tail_len] = '\0';
        l->tasks[i] = l->tasks[--l->n];
        return 1;
    }
    return 0;
}

static int local_wait(gp_backend *b, int timeout_ms, gp_task_end *end)
{
    local *l = (local *)b;
    double until = gp_util_monotonic() + timeout_ms / 1000.0;
    for (;;) {
        enforce_limits(l);
        if (reap(l, end))
            return 1;
        double now = gp_util_monotonic();
        if (now >= until)
            return 0;
        double next = until;
        for (int i = 0; i < l->n; i++) {
            task *k = &l->tasks[i];
            if (k->deadline && !k->kill_at && k->deadline < next)
                next = k->deadline;
            if (k->kill_at && k->kill_at < next)
                next = k->kill_at;
        }
        struct pollfd pfd[1 + 256];
        int np = 0;
        if (l->wake_fd >= 0)
            pfd[np++] = (struct pollfd){.fd = l->wake_fd, .events = POLLIN};
        for (int i = 0; i < l->n && np < (int)(sizeof pfd / sizeof pfd[0]); i++)
            if (l->tasks[i].err_fd >= 0)
                pfd[np++] = (struct pollfd){.fd = l->tasks[i].err_fd, .events = POLLIN};
        /* A task whose stderr is closed can only be noticed by waitpid: poll in short steps. */
        int ms = (int)((next - now) * 1000.0) + 1;
        for (int i = 0; i < l->n; i++)
            if (l->tasks[i].err_fd < 0 && ms > 50)
                ms = 50;
        int pr = poll(pfd, (nfds_t)np, ms);
        if (pr < 0 && errno != EINTR)
            return -1;
        for (int i = 0; i < l->n; i++)
            drain(&l->tasks[i]);
        if (pr < 0 || (l->wake_fd >= 0 && (pfd[0].revents & POLLIN))) {
            /* A signal arrived: SIGCHLD is handled by the next reap; others by the caller.
             * Drain the pipe, or every later poll would return at once (a busy loop). */
            char buf[64];
            while (l->wake_fd >= 0 && read(l->wake_fd, buf, sizeof buf) > 0)
                ;
            if (reap(l, end))
                return 1;
            return 0;
        }
    }
}

static void local_stop(gp_backend *b, long long job_id, gp_stop_how how)
{
    local *l = (local *)b;
    for (int i = 0; i < l->n; i++) {
        task *k = &l->tasks[i];
        if (k->job_id != job_id)
            continue;
        if (how == GP_STOP_KILL) {
            k->stopped = 1;
            kill(k->pid, SIGKILL);
        } else {
            begin_stop(l, k, 0);
        }
    }
}

static void local_destroy(gp_backend *b)
{
    local *l = (local *)b;
    for (int i = 0; i < l->n; i++) {
        kill(l->tasks[i].pid, SIGKILL);
        waitpid(l->tasks[i].pid, NULL, 0);
        if (l->tasks[i].err_fd >= 0)
            close(l->tasks[i].err_fd);
    }
    free(l->tasks);
    free(l->solver);
    free(l);
}

static const gp_backend_ops local_ops = {
    .name = "local",
    .start = local_start,
    .wait = local_wait,
    .stop = local_stop,
    .destroy = local_destroy,
};

gp_backend *gp_backend_local_new(const char *solver, int slots, int cores, int wake_fd, double grace)
{
    local *l = calloc(1, sizeof *l);
    if (!l)
        return NULL;
    l->base.ops = &local_ops;
    l->base.slots = slots < 1 ? 1 : slots > 256 ? 256 : slots;
    l->base.cores = cores < 1 ? 1 : cores;
    l->solver = strdup(solver);
    l->tasks = calloc((size_t)l->base.slots, sizeof *l->tasks);
    l->wake_fd = wake_fd;
    l->grace = grace;
    if (!l->solver || !l->tasks) {
        free(l->solver);
        free(l->tasks);
        free(l);
        return NULL;
    }
    return l->base.ops ? &l->base : NULL;
}
