/* run_capture.c: see run_capture.h. */
#include "run_capture.h"

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

/* Runs argv with descriptor `captured` (1 or 2) into buf, the other to
 * /dev/null. */
static int run_capturing(char *const argv[], int captured, char *buf, size_t len)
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
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int gp_test_run_stderr(char *const argv[], char *err, size_t len)
{
    return run_capturing(argv, 2, err, len);
}

int gp_test_run_stdout(char *const argv[], char *out, size_t len)
{
    return run_capturing(argv, 1, out, len);
}

int gp_test_count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        if (*s == '\n')
            n++;
    return n;
}
