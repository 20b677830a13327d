/* run/solver_info.c: see run/solver_info.h. */
#include "solver_info.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "util.h"

/* A --version answer is a few lines; a program that writes more, or takes
 * longer, is not a granpack solver. */
#define ANSWER_BYTES 8192
#define ANSWER_SECONDS 10.0

void gp_solver_path(const char *opt, char *out, size_t len)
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

/* Runs `solver --version` and reads at most ANSWER_BYTES of its stdout
 * within ANSWER_SECONDS.  Returns the bytes read, or -1 (err). */
static ssize_t ask(const char *solver, char *buf, size_t cap, char *err, size_t errlen)
{
    int fd[2];
    if (pipe2(fd, O_CLOEXEC) != 0) {
        snprintf(err, errlen, "%s --version: %s", solver, strerror(errno));
        return -1;
    }
    pid_t pid = fork();
    if (pid < 0) {
        snprintf(err, errlen, "%s --version: %s", solver, strerror(errno));
        close(fd[0]);
        close(fd[1]);
        return -1;
    }
    if (pid == 0) {
        int null = open("/dev/null", O_RDWR);
        if (null >= 0) {
            dup2(null, STDIN_FILENO);
            dup2(null, STDERR_FILENO);
        }
        dup2(fd[1], STDOUT_FILENO);
        char *argv[] = {(char *)solver, "--version", NULL};
        execvp(solver, argv);
        _exit(127);
    }
    close(fd[1]);
    size_t got = 0;
    double until = gp_util_monotonic() + ANSWER_SECONDS;
    int timed_out = 0;
    for (;;) {
        double left = until - gp_util_monotonic();
        if (left <= 0) {
            timed_out = 1;
            break;
        }
        struct pollfd p = {fd[0], POLLIN, 0};
        int r = poll(&p, 1, (int)(left * 1000) + 1);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            continue;
        ssize_t k = read(fd[0], buf + got, cap - 1 - got);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            break;
        got += (size_t)k;
        if (got == cap - 1)
            break;
    }
    close(fd[0]);
    if (timed_out)
        kill(pid, SIGKILL);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    buf[got] = '\0';
    if (timed_out) {
        snprintf(err, errlen, "%s --version: no answer within %g s", solver, ANSWER_SECONDS);
        return -1;
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        snprintf(err, errlen, "%s --version: %s %d%s", solver, WIFEXITED(status) ? "exit" : "signal",
                 WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status),
                 WIFEXITED(status) && WEXITSTATUS(status) == 127 ? " (cannot run it)" : "");
        return -1;
    }
    return (ssize_t)got;
}

int gp_solver_revision(const char *solver, char *out, size_t len, char *err, size_t errlen)
{
    char *buf = malloc(ANSWER_BYTES);
    if (!buf) {
        snprintf(err, errlen, "%s --version: out of memory", solver);
        return -1;
    }
    int rc = -1;
    if (ask(solver, buf, ANSWER_BYTES, err, errlen) >= 0) {
        static const char tag[] = "revision: ";
        const char *line = buf;
        while (line && strncmp(line, tag, sizeof tag - 1) != 0)
            line = (line = strchr(line, '\n')) ? line + 1 : NULL;
        size_t n = line ? strcspn(line + sizeof tag - 1, "\r\n") : 0;
        if (!line || n == 0 || n >= len) {
            snprintf(err, errlen, "%s --version names no revision (not a granpack-solve of this version?)",
                     solver);
        } else {
            memcpy(out, line + sizeof tag - 1, n);
            out[n] = '\0';
            rc = 0;
        }
    }
    free(buf);
    return rc;
}
