/* run/slurm_cli.c: the Slurm client of the command-line tools (see slurm.h):
 * sbatch (the script on its stdin), one squeue for all tasks, scancel,
 * scontrol show config.  Each is fork/exec'd with an argv found in PATH, so
 * nothing the user typed passes through a shell; each has a time limit, and
 * dies with us (PR_SET_PDEATHSIG), so that a submission never lands long
 * after the scheduler that made it is gone. */
#include "slurm_client.h"
#include "util.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#define GP_SLURM_CMD_SECONDS 120.0 /* a command that takes longer is killed */
#define GP_SLURM_CMD_OUTPUT (256L << 20) /* bytes of a command's stdout (squeue of 10^6 tasks: ~50 MB) */
#define GP_SLURM_CMD_ERRORS 65536 /* bytes of its stderr kept, the last ones: for its last line */

typedef struct {
    char *data;
    size_t len, cap;
} buffer;

static int buffer_add(buffer *b, const char *p, size_t n)
{
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->len + n + 1)
            cap *= 2;
        char *bigger = realloc(b->data, cap);
        if (!bigger)
            return -1;
        b->data = bigger;
        b->cap = cap;
    }
    memcpy(b->data + b->len, p, n);
    b->len += n;
    b->data[b->len] = '\0';
    return 0;
}

/* In the child: stdin, stdout, stderr on the pipes, then exec. */
static void exec_child(char *const argv[], int in, int out, int err, pid_t parent)
{
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent)
        _exit(127);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    signal(SIGPIPE, SIG_DFL);
    dup2(in, 0);
    dup2(out, 1);
    dup2(err, 2);
    execvp(argv[0], argv);
    dprintf(2, "cannot execute %s: %s\n", argv[0], strerror(errno));
    _exit(127);
}

/* Feeds `input` and drains both outputs until they close or time runs out
 * (-1), or stdout passes GP_SLURM_CMD_OUTPUT (-2); stderr keeps its end.
 * Returns 0 when both closed. */
static int pump(int in, int out, int err, const char *input, buffer *o, buffer *e)
{
    int rc = 0;
    size_t sent = 0, to_send = input ? strlen(input) : 0;
    if (to_send == 0) {
        close(in);
        in = -1;
    }
    double deadline = gp_util_monotonic() + GP_SLURM_CMD_SECONDS;
    while (out >= 0 || err >= 0) {
        struct pollfd p[3];
        int np = 0, io = -1, ie = -1, ii = -1;
        if (out >= 0)
            io = np, p[np++] = (struct pollfd){.fd = out, .events = POLLIN};
        if (err >= 0)
            ie = np, p[np++] = (struct pollfd){.fd = err, .events = POLLIN};
        if (in >= 0)
            ii = np, p[np++] = (struct pollfd){.fd = in, .events = POLLOUT};
        int ms = (int)((deadline - gp_util_monotonic()) * 1000.0);
        if (ms <= 0) {
            rc = -1;
            break;
        }
        if (poll(p, (nfds_t)np, ms) < 0) {
            if (errno == EINTR)
                continue;
            rc = -1;
            break;
        }
        char buf[8192];
        int *fds[2] = {&out, &err};
        int idx[2] = {io, ie};
        buffer *dst[2] = {o, e};
        for (int k = 0; k < 2; k++) {
            if (idx[k] < 0 || !(p[idx[k]].revents & (POLLIN | POLLHUP | POLLERR)))
                continue;
            ssize_t r = read(*fds[k], buf, sizeof buf);
            if (r > 0 && k == 0 && o->len + (size_t)r > GP_SLURM_CMD_OUTPUT) {
                rc = -2;
                break;
            }
            if (r > 0 && k == 1 && e->len + (size_t)r > GP_SLURM_CMD_ERRORS) { /* keep the end */
                size_t keep = e->len > GP_SLURM_CMD_ERRORS / 2 ? GP_SLURM_CMD_ERRORS / 2 : e->len;
                memmove(e->data, e->data + e->len - keep, keep);
                e->len = keep;
                e->data[keep] = '\0';
            }
            if (r > 0 && buffer_add(dst[k], buf, (size_t)r) != 0) {
                rc = -1;
                break;
            }
            if (r == 0 || (r < 0 && errno != EINTR && errno != EAGAIN)) {
                close(*fds[k]);
                *fds[k] = -1;
            }
        }
        if (rc != 0)
            break;
        if (ii >= 0 && (p[ii].revents & (POLLOUT | POLLERR | POLLHUP))) {
            ssize_t w = write(in, input + sent, to_send - sent);
            if (w > 0)
                sent += (size_t)w;
            if (sent == to_send || (w < 0 && errno != EINTR && errno != EAGAIN)) {
                close(in);
                in = -1;
            }
        }
    }
    /* Every descriptor is closed here, whatever the outcome (a command
     * that was given up on is killed by the caller). */
    if (in >= 0)
        close(in);
    if (out >= 0)
        close(out);
    if (err >= 0)
        close(err);
    return rc;
}

/* The last non-empty line of a command's stderr, for one-line errors. */
static void last_line(const char *text, char *out, size_t len)
{
    size_t n = text ? strlen(text) : 0;
    while (n > 0 && (text[n - 1] == '\n' || text[n - 1] == '\r' || text[n - 1] == ' '))
        n--;
    size_t b = n;
    while (b > 0 && text[b - 1] != '\n')
        b--;
    snprintf(out, len, "%.*s", (int)(n - b), n ? text + b : "");
}

/* Runs argv (found in PATH) with `input` on its stdin.  Returns its exit
 * status with its stdout in *out (malloc'd, may be NULL), or -1 when it could
 * not run, was killed or ran out of time; err gets "ARGV0: last stderr line". */
static int run(char *const argv[], const char *input, char **out, char *err, size_t errlen)
{
    int pin[2], pout[2], perr[2];
    *out = NULL;
    if (pipe2(pin, O_CLOEXEC) != 0)
        goto pipe_fail;
    if (pipe2(pout, O_CLOEXEC) != 0) {
        close(pin[0]), close(pin[1]);
        goto pipe_fail;
    }
    if (pipe2(perr, O_CLOEXEC) != 0) {
        close(pin[0]), close(pin[1]), close(pout[0]), close(pout[1]);
        goto pipe_fail;
    }
    pid_t parent = getpid(), pid = fork();
    if (pid < 0) {
        snprintf(err, errlen, "%s: fork: %s", argv[0], strerror(errno));
        close(pin[0]), close(pin[1]), close(pout[0]), close(pout[1]), close(perr[0]), close(perr[1]);
        return -1;
    }
    if (pid == 0)
        exec_child(argv, pin[0], pout[1], perr[1], parent);
    close(pin[0]), close(pout[1]), close(perr[1]);
    signal(SIGPIPE, SIG_IGN);
    buffer o = {0}, e = {0};
    int pumped = pump(pin[1], pout[0], perr[0], input, &o, &e), ok = pumped == 0;
    if (!ok)
        kill(pid, SIGKILL);
    int status;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
        ;
    char line[512];
    last_line(e.data, line, sizeof line);
    free(e.data);
    if (!ok || !WIFEXITED(status)) {
        snprintf(err, errlen, "%s: %s", argv[0], pumped == -2 ? "more output than granpack reads (killed)"
                 : !ok ? "no answer in time (killed)" : "killed by a signal");
        free(o.data);
        return -1;
    }
    if (strncmp(line, argv[0], strlen(argv[0])) == 0) /* "sbatch: error: ..." */
        snprintf(err, errlen, "%s", line);
    else
        snprintf(err, errlen, "%s: %s", argv[0], line[0] ? line : "failed without a message");
    *out = o.data;
    return WEXITSTATUS(status);
pipe_fail:
    snprintf(err, errlen, "%s: pipe: %s", argv[0], strerror(errno));
    return -1;
}

static int cli_submit(gp_slurm *c, const gp_slurm_array *a, long long *id, char *err,
                      size_t errlen)
{
    (void)c;
    char name[128], array[64], chdir_opt[4200], output[4200], time_opt[32], part[512], cpus[48];
    snprintf(name, sizeof name, "--job-name=%s", a->name);
    if (a->throttle > 0)
        snprintf(array, sizeof array, "--array=0-%d%%%d", a->n_tasks - 1, a->throttle);
    else
        snprintf(array, sizeof array, "--array=0-%d", a->n_tasks - 1);
    snprintf(chdir_opt, sizeof chdir_opt, "--chdir=%s", a->work_dir);
    snprintf(output, sizeof output, "--output=%s", a->output);
    char *argv[12] = {"sbatch", "--parsable", "--requeue", name, array, chdir_opt, output};
    int n = 7;
    if (a->time_minutes > 0) {
        snprintf(time_opt, sizeof time_opt, "--time=%d", a->time_minutes);
        argv[n++] = time_opt;
    }
    if (a->partition) {
        snprintf(part, sizeof part, "--partition=%s", a->partition);
        argv[n++] = part;
    }
    if (a->cpus_per_task > 0) {
        snprintf(cpus, sizeof cpus, "--cpus-per-task=%d", a->cpus_per_task);
        argv[n++] = cpus;
    }
    argv[n] = NULL;
    char *out;
    int rc = run(argv, a->script, &out, err, errlen);
    char *end = NULL;
    long long v = out ? strtoll(out, &end, 10) : 0;
    if (rc == 0 && v > 0 && end && (*end == '\n' || *end == ';' || *end == '\0')) {
        *id = v;
        free(out);
        return 0;
    }
    if (rc == 0)
        snprintf(err, errlen, "sbatch: unexpected answer \"%.100s\"", out ? out : "");
    free(out);
    return -1;
}

/* Parses one "ARRAYID|INDEX|JOBID|STATE|NAME" line of squeue; 0 when it is
 * not an array task (INDEX "N/A"). */
static int parse_squeue_line(char *line, gp_slurm_task_state *t)
{
    char *f[5];
    for (int i = 0; i < 4; i++) {
        f[i] = line;
        char *bar = strchr(line, '|');
        if (!bar)
            return 0;
        *bar = '\0';
        line = bar + 1;
    }
    f[4] = line;
    char *e1, *e2, *e3;
    memset(t, 0, sizeof *t);
    t->array_job_id = strtoll(f[0], &e1, 10);
    long index = strtol(f[1], &e2, 10);
    t->job_id = strtoll(f[2], &e3, 10);
    if (*e1 || *e2 || *e3 || e2 == f[1] || t->array_job_id <= 0 || index < 0 || index > INT_MAX)
        return 0;
    t->array_index = (int)index;
    snprintf(t->state, sizeof t->state, "%s", f[3]);
    snprintf(t->name, sizeof t->name, "%s", f[4]);
    return 1;
}

static int cli_list(gp_slurm *c, gp_slurm_task_state **out, size_t *n, char *err, size_t errlen)
{
    (void)c;
    *out = NULL;
    *n = 0;
    char *argv[] = {"squeue", "--me", "--array", "--noheader", "--states=all",
                    "--format=%F|%K|%A|%T|%j", NULL};
    char *text;
    int rc = run(argv, NULL, &text, err, errlen);
    if (rc != 0) {
        free(text);
        return -1;
    }
    size_t cap = 0;
    /* No output at all (no tasks: all ended long ago) leaves text NULL, and
     * strtok(NULL) crashed granpack run. */
    for (char *line = text ? strtok(text, "\n") : NULL; line; line = strtok(NULL, "\n")) {
        gp_slurm_task_state t;
        if (parse_squeue_line(line, &t) && gp_slurm_push_task(out, n, &cap, &t) != 0) {
            snprintf(err, errlen, "squeue: out of memory");
            free(text);
            free(*out);
            *out = NULL;
            *n = 0;
            return -1;
        }
    }
    free(text);
    return 0;
}

static int cli_cancel(gp_slurm *c, const char *const *tasks, size_t n, char *err, size_t errlen)
{
    (void)c;
    if (n == 0)
        return 0;
    char **argv = calloc(n + 3, sizeof *argv);
    if (!argv) {
        snprintf(err, errlen, "scancel: out of memory");
        return -1;
    }
    argv[0] = "scancel";
    argv[1] = "--quiet"; /* a task that already ended is no error */
    for (size_t i = 0; i < n; i++)
        argv[i + 2] = (char *)tasks[i];
    char *out;
    int rc = run(argv, NULL, &out, err, errlen);
    free(out);
    free(argv);
    return rc == 0 ? 0 : -1;
}

/* scontrol show partition -o: one line per partition, "KEY=VALUE" words;
 * the one named `partition`, or else the one with Default=YES. */
static int cli_max_time(gp_slurm *c, const char *partition, double *seconds, char *err, size_t errlen)
{
    (void)c;
    char *argv[] = {"scontrol", "show", "partition", "-o", NULL}, *out;
    if (run(argv, NULL, &out, err, errlen) != 0) {
        free(out);
        return -1;
    }
    int found = 0;
    for (char *line = out ? strtok(out, "\n") : NULL; line && !found; line = strtok(NULL, "\n")) {
        char name[256] = "", max[64] = "";
        int dflt = 0;
        for (char *w = line; w && *w; w = strchr(w, ' '), w = w ? w + 1 : NULL) {
            size_t n = strcspn(w, " ");
            if (strncmp(w, "PartitionName=", 14) == 0)
                snprintf(name, sizeof name, "%.*s", (int)(n - 14), w + 14);
            else if (strncmp(w, "MaxTime=", 8) == 0)
                snprintf(max, sizeof max, "%.*s", (int)(n - 8), w + 8);
            else if (strncmp(w, "Default=YES", n) == 0 && n == 11)
                dflt = 1;
        }
        if (partition ? strcmp(name, partition) != 0 : !dflt)
            continue;
        found = 1;
        *seconds = gp_slurm_parse_time(max);
        if (*seconds < 0) {
            snprintf(err, errlen, "scontrol: partition %s has a MaxTime granpack cannot read: \"%s\"", name, max);
            free(out);
            return -1;
        }
    }
    free(out);
    if (!found)
        snprintf(err, errlen, "scontrol: no partition %s", partition ? partition : "is the default");
    return found ? 0 : -1;
}

static void cli_destroy(gp_slurm *c)
{
    free(c);
}

static const gp_slurm_ops cli_ops = {
    .submit = cli_submit,
    .list = cli_list,
    .cancel = cli_cancel,
    .max_time = cli_max_time,
    .destroy = cli_destroy,
};

gp_slurm *gp_slurm_cli_new(void)
{
    gp_slurm *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    c->ops = &cli_ops;
    snprintf(c->via, sizeof c->via, "%s", GP_SLURM_VIA_SBATCH);
    return c;
}

int gp_slurm_max_array_size(void)
{
    char *argv[] = {"scontrol", "show", "config", NULL}, *out, err[256];
    int size = GP_SLURM_DEFAULT_MAX_ARRAY;
    if (run(argv, NULL, &out, err, sizeof err) == 0 && out) {
        char *p = strstr(out, "\nMaxArraySize");
        char *eq = p ? strchr(p, '=') : NULL;
        long v = eq ? strtol(eq + 1, NULL, 10) : 0;
        if (v > 0)
            size = v < 4000001 ? (int)v : 4000001; /* Slurm's own most */
    }
    free(out);
    return size;
}
