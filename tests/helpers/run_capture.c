/* run_capture.c: see run_capture.h. */
#include "run_capture.h"

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

/* Runs argv with descriptor `captured` (1 or 2) into buf, the other to
 * /dev/null, calling child(arg) in the child before the exec when child is
 * not NULL.  Returns the exit status, or -1 - signal. */
static int run_capturing(char *const argv[], int captured, void (*child)(const void *), const void *arg, char *buf,
                         size_t len)
{
    char path[] = "/tmp/granpack-output-XXXXXX";
    int fd = mkstemp(path);
    if (fd < 0)
        return -1;
    pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 3 - captured);
        dup2(fd, captured);
        if (child)
            child(arg);
        execv(argv[0], argv);
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    lseek(fd, 0, SEEK_SET);
    ssize_t n = read(fd, buf, len - 1);
    buf[n > 0 ? n : 0] = '\0';
    close(fd);
    unlink(path);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1 - WTERMSIG(status);
}

int gp_test_run_stderr(char *const argv[], char *err, size_t len)
{
    int rc = run_capturing(argv, 2, NULL, NULL, err, len);
    return rc < 0 ? -1 : rc;
}

int gp_test_run_stderr_with(char *const argv[], void (*child)(const void *arg), const void *arg, char *err,
                            size_t len)
{
    return run_capturing(argv, 2, child, arg, err, len);
}

int gp_test_run_stdout(char *const argv[], char *out, size_t len)
{
    int rc = run_capturing(argv, 1, NULL, NULL, out, len);
    return rc < 0 ? -1 : rc;
}

int gp_test_count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        if (*s == '\n')
            n++;
    return n;
}
