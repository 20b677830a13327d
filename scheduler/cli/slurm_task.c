/* cli/slurm_task.c: granpack slurm-task SCRIPT: one task of a Slurm job
 * array that the Slurm backend (run/backend_slurm.c) submitted.  The batch
 * script is not a shell script: its first line is "#!GRANPACK slurm-task",
 * so the kernel runs this command on it, and the rest of it is data:
 *
 *   solver<TAB>/abs/path/granpack-solve
 *   threads<TAB>N                    (the array's --cpus-per-task; absent in
 *                                     scripts of a granpack before threads)
 *   limit<TAB>SECONDS                (the task's time limit, which Slurm's --time
 *                                     rounds up to minutes; absent: none)
 *   task<TAB>/abs/work/c1-KEY        (one line per array index, in order)
 *
 * Task i (SLURM_ARRAY_TASK_ID) takes the i-th task line's PREFIX, holds a
 * POSIX record lock on PREFIX.lock (fcntl: its own, which the solver and
 * its children do not inherit) until the solver has ended, runs
 *
 *   granpack-solve PREFIX.job.json -o PREFIX.result.json.tmp --checkpoint PREFIX.ckpt
 *       --threads N                  (when the script has N)
 *       --deadline S                 (when it has a limit: S is what is left of
 *                                     it when the solver starts, so the solver
 *                                     checkpoints and exits 75 before Slurm's kill)
 *
 * with stderr passed through (to the array's output file) and its tail kept,
 * stops the solver at the limit (SIGTERM, SIGKILL after $GRANPACK_KILL_GRACE),
 * renames the result into place (readers never see a torn one), and last
 * writes PREFIX.end.json atomically: exit code, signal, wall time, whether it
 * was stopped at the limit (timed_out), its Slurm ids and the stderr tail.  The scheduler reads the end record once Slurm
 * says the task is over.  It never touches the database (SQLite must not be
 * shared over NFS).  A requeued task runs again from its checkpoint. */
#include "backend.h"
#include "cli.h"
#include "gp_limits.h"
#include "slurm.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#define FILE_LEN (PATH_MAX + 32) /* PREFIX (< PATH_MAX) plus a suffix */

static volatile pid_t solver_pid;
static volatile sig_atomic_t limit_hits; /* SIGALRMs of the task's limit: 1 SIGTERM sent, 2 SIGKILL */

/* The task's limit in seconds: Slurm's --time is whole minutes, so the
 * task enforces its own limit as the local backend does: SIGTERM to the
 * solver at the limit (it has normally stopped at its deadline already),
 * SIGKILL a grace period later ($GRANPACK_KILL_GRACE, default 10 s). */
static void on_limit(int sig)
{
    (void)sig;
    if (solver_pid <= 0)
        return;
    limit_hits++;
    kill(solver_pid, limit_hits == 1 ? SIGTERM : SIGKILL);
}

/* A one-shot timer at `limit` seconds from now, then every `grace` seconds. */
static void arm_limit(double limit, double grace)
{
    struct itimerval it;
    memset(&it, 0, sizeof it);
    it.it_value.tv_sec = (time_t)limit;
    it.it_value.tv_usec = (suseconds_t)((limit - (double)(time_t)limit) * 1e6);
    it.it_interval.tv_sec = (time_t)grace;
    it.it_interval.tv_usec = (suseconds_t)((grace - (double)(time_t)grace) * 1e6);
    if (it.it_value.tv_sec == 0 && it.it_value.tv_usec == 0)
        it.it_value.tv_usec = 1;
    if (it.it_interval.tv_sec == 0 && it.it_interval.tv_usec == 0)
        it.it_interval.tv_usec = 1;
    setitimer(ITIMER_REAL, &it, NULL);
}

/* Slurm signals the batch step; the solver must hear it too (it
 * checkpoints and exits 75 on SIGTERM). */
static void forward(int sig)
{
    if (solver_pid > 0)
        kill(solver_pid, sig);
}

/* The value of the line "KEY<TAB>VALUE" number `nth` (0-based) among those
 * with that key, copied into out; -1 when there is none. */
static int script_line(const char *text, const char *key, long nth, char *out, size_t len)
{
    size_t klen = strlen(key);
    for (const char *p = text; p && *p; p = strchr(p, '\n'), p = p ? p + 1 : NULL) {
        if (strncmp(p, key, klen) != 0 || p[klen] != '\t' || nth-- > 0)
            continue;
        const char *v = p + klen + 1, *e = strchr(v, '\n');
        size_t n = e ? (size_t)(e - v) : strlen(v);
        if (n >= len)
            return -1;
        memcpy(out, v, n);
        out[n] = '\0';
        return 0;
    }
    return -1;
}

typedef struct {
    char buf[2 * GP_BACKEND_TAIL];
    size_t len;
} tail;

static void keep(tail *t, const char *p, size_t n)
{
    if (n > GP_BACKEND_TAIL) {
        p += n - GP_BACKEND_TAIL;
        n = GP_BACKEND_TAIL;
    }
    if (t->len + n > sizeof t->buf) { /* keep the newest GP_BACKEND_TAIL bytes */
        size_t keep_len = t->len > GP_BACKEND_TAIL ? GP_BACKEND_TAIL : t->len;
        memmove(t->buf, t->buf + t->len - keep_len, keep_len);
        t->len = keep_len;
    }
    memcpy(t->buf + t->len, p, n);
    t->len += n;
}

static pid_t start_solver(const char *solver, const char *prefix, const char *threads,
                          const char *deadline, int err_w)
{
    char job[FILE_LEN], tmp[FILE_LEN], ckpt[FILE_LEN];
    snprintf(job, sizeof job, "%s.job.json", prefix);
    snprintf(tmp, sizeof tmp, "%s.result.json.tmp", prefix);
    snprintf(ckpt, sizeof ckpt, "%s.ckpt", prefix);
    pid_t pid = fork();
    if (pid != 0)
        return pid;
    int null = open("/dev/null", O_RDONLY);
    if (null >= 0)
        dup2(null, 0);
    dup2(err_w, 2);
    signal(SIGTERM, SIG_DFL);
    signal(SIGINT, SIG_DFL);
    char *argv[GP_BACKEND_ARGV];
    gp_backend_solver_argv(argv, solver, job, tmp, ckpt, threads, deadline);
    execv(solver, argv);
    dprintf(2, "granpack slurm-task: cannot execute the solver %s: %s\n", solver, strerror(errno));
    _exit(127);
}

/* Runs the solver to its end, passing its stderr through, and stops it at
 * `limit` seconds (0: none); returns its wait status. */
static int run_solver(const char *solver, const char *prefix, const char *threads,
                      const char *deadline, double limit, tail *t)
{
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0)
        return -1;
    static const int forwarded[] = {SIGTERM, SIGINT, SIGUSR1, SIGUSR2}, limit_signal[] = {SIGALRM};
    gp_util_catch_signals(forward, forwarded, sizeof forwarded / sizeof forwarded[0]);
    gp_util_catch_signals(on_limit, limit_signal, 1);
    pid_t pid = start_solver(solver, prefix, threads, deadline, fds[1]);
    close(fds[1]);
    if (pid < 0) {
        close(fds[0]);
        return -1;
    }
    solver_pid = pid;
    if (limit > 0) {
        const char *g = getenv("GRANPACK_KILL_GRACE");
        char *end;
        double grace = g ? strtod(g, &end) : 0;
        arm_limit(limit, g && *g && !*end && grace > 0 && grace < 3600 ? grace : 10.0);
    }
    char buf[4096];
    ssize_t r;
    while ((r = read(fds[0], buf, sizeof buf)) != 0) {
        if (r < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        keep(t, buf, (size_t)r);
        ssize_t ignored = write(2, buf, (size_t)r);
        (void)ignored;
    }
    close(fds[0]);
    int status;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR)
            return -1;
    struct itimerval off;
    memset(&off, 0, sizeof off);
    setitimer(ITIMER_REAL, &off, NULL);
    return status;
}

static long long env_ll(const char *name)
{
    const char *v = getenv(name);
    return v ? strtoll(v, NULL, 10) : 0;
}

static int write_end(const char *prefix, int status, double wall, long index, const tail *t)
{
    char path[FILE_LEN], host[256] = "";
    snprintf(path, sizeof path, "%s.end.json", prefix);
    gethostname(host, sizeof host - 1);
    size_t from = t->len > GP_BACKEND_TAIL ? t->len - GP_BACKEND_TAIL : 0;
    char *text = strndup(t->buf + from, t->len - from);
    cJSON *end = cJSON_CreateObject();
    cJSON_AddNumberToObject(end, "exit_code", WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    cJSON_AddNumberToObject(end, "signal", WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    cJSON_AddNumberToObject(end, "wall_seconds", wall);
    cJSON_AddBoolToObject(end, "timed_out", limit_hits > 0);
    cJSON_AddNumberToObject(end, "slurm_job_id", (double)env_ll("SLURM_JOB_ID"));
    cJSON_AddNumberToObject(end, "array_job_id", (double)env_ll("SLURM_ARRAY_JOB_ID"));
    cJSON_AddNumberToObject(end, "array_index", (double)index);
    cJSON_AddStringToObject(end, "host", host);
    cJSON_AddStringToObject(end, "stderr_tail", text ? text : "");
    char *json = cJSON_PrintUnformatted(end);
    cJSON_Delete(end);
    free(text);
    int rc = json ? gp_util_write_atomic(path, json, strlen(json)) : -1;
    if (rc != 0)
        fprintf(stderr, "granpack slurm-task: cannot write %s: %s\n", path, strerror(errno));
    free(json);
    return rc;
}

static const char usage[] =
    "usage: granpack slurm-task SCRIPT\n\n"
    "One task of a job array that granpack run --backend slurm submitted: Slurm runs\n"
    "it (the array's batch script starts with #!GRANPACK slurm-task).  Task\n"
    "$SLURM_ARRAY_TASK_ID runs granpack-solve on the job file of its line of SCRIPT,\n"
    "renames the result into place and writes PREFIX.end.json.  Not for use by hand.\n";

int gp_cmd_slurm_task(int argc, char **argv)
{
    double started = gp_util_monotonic();
    const char *idx = getenv("SLURM_ARRAY_TASK_ID");
    const gp_cli_option opts[] = {GP_CLI_OPT_END};
    int first, rc = gp_cli_parse(&(gp_cli_command){.cmd = "slurm-task", .usage = usage, .options = opts},
                                 argc, argv, &first);
    if (rc >= 0)
        return rc;
    if (argc - first != 1)
        return gp_cli_usage("slurm-task", "wants one SCRIPT, not %d arguments", argc - first);
    if (!idx)
        return gp_cli_usage("slurm-task", "no $SLURM_ARRAY_TASK_ID: Slurm runs it, in a task of an array");
    const char *script = argv[first];
    /* sbatch's --export=ALL brings the submitter's Slurm REST token along;
     * neither this task nor its solver has any use for it. */
    unsetenv("SLURM_JWT");
    char *end;
    long index = strtol(idx, &end, 10);
    char why[256];
    char *text = gp_util_read_file(script, GP_SLURM_SCRIPT_BYTES, NULL, why, sizeof why);
    if (!text) {
        gp_util_line(stderr, "granpack slurm-task: %s: cannot read: %s", script, why);
        return GP_EXIT_USAGE;
    }
    char solver[PATH_MAX], prefix[PATH_MAX], lock_path[FILE_LEN], tmp[FILE_LEN], result[FILE_LEN],
        end_path[FILE_LEN], threads[16];
    if (*end || index < 0 || script_line(text, "solver", 0, solver, sizeof solver) != 0 ||
        script_line(text, "task", index, prefix, sizeof prefix) != 0) {
        gp_util_line(stderr, "granpack slurm-task: %s has no task %s", script, idx);
        free(text);
        return GP_EXIT_USAGE;
    }
    int has_threads = script_line(text, "threads", 0, threads, sizeof threads) == 0;
    char limit_text[64], deadline[64];
    double limit = 0;
    if (script_line(text, "limit", 0, limit_text, sizeof limit_text) == 0) {
        limit = strtod(limit_text, &end);
        if (*end || !(limit > 0 && limit <= GP_LIMIT_TIME_LIMIT))
            limit = 0; /* not ours: Slurm's --time still holds */
    }
    free(text);
    snprintf(lock_path, sizeof lock_path, "%s.lock", prefix);
    snprintf(tmp, sizeof tmp, "%s.result.json.tmp", prefix);
    snprintf(result, sizeof result, "%s.result.json", prefix);
    snprintf(end_path, sizeof end_path, "%s.end.json", prefix);
    /* Held by this process until it ends, after the solver, so a requeued
     * task waits for the last moment of the one before it, and not for a
     * leftover child of a wrapper solver (a record lock is not inherited). */
    int lock = open(lock_path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    struct flock whole = {.l_type = F_WRLCK, .l_whence = SEEK_SET};
    while (lock >= 0 && fcntl(lock, F_SETLKW, &whole) != 0 && errno == EINTR)
        ;
    unlink(end_path);
    unlink(tmp);
    double t0 = gp_util_monotonic();
    /* The limit counts from the task's start: the wait for the lock is in it. */
    double left = limit - (t0 - started);
    snprintf(deadline, sizeof deadline, "%.3f", left > 0.001 ? left : 0.001);
    tail t = {.len = 0};
    /* Without a limit line, no timer at all: Slurm's --time holds. */
    int status = run_solver(solver, prefix, has_threads ? threads : NULL, limit > 0 ? deadline : NULL,
                            limit > 0 ? (left > 0.001 ? left : 0.001) : 0.0, &t);
    if (status == -1) {
        fprintf(stderr, "granpack slurm-task: cannot run the solver: %s\n", strerror(errno));
        status = 127 << 8;
    }
    if (access(tmp, F_OK) == 0 && rename(tmp, result) != 0)
        fprintf(stderr, "granpack slurm-task: rename %s: %s\n", tmp, strerror(errno));
    if (write_end(prefix, status, gp_util_monotonic() - t0, index, &t) != 0)
        return GP_EXIT_FAIL;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
