/* run/preflight.c: the environment every job needs (preflight.h).  Each
 * check is cheap (a probe file created and removed, two statvfs calls, a
 * listing of /proc/self/fd), so the runner makes it before every claim. */
#include "preflight.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

/* A file can be created, written and removed in directory dir. */
static int probe_dir(const char *what, const char *dir, char *err, size_t len)
{
    struct stat sb;
    if (stat(dir, &sb) != 0) {
        snprintf(err, len, "%s %s: %s", what, dir, strerror(errno));
        return -1;
    }
    if (!S_ISDIR(sb.st_mode)) {
        snprintf(err, len, "%s %s: not a directory (move the file away)", what, dir);
        return -1;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/.granpack-probe-%ld", dir, (long)getpid());
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0600);
    int bad = fd < 0 || write(fd, "", 1) != 1;
    int e = errno;
    if (fd >= 0) {
        close(fd);
        unlink(path);
    }
    if (bad) {
        snprintf(err, len, "%s %s: cannot write a file there: %s", what, dir, strerror(e));
        return -1;
    }
    return 0;
}

static int free_space(const char *what, const char *dir, char *err, size_t len)
{
    const char *env = getenv("GRANPACK_MIN_FREE_MB");
    char *end;
    double need = env && *env ? strtod(env, &end) : GP_PREFLIGHT_MIN_FREE_MB;
    if (env && *env && (*end || !(need >= 0)))
        need = GP_PREFLIGHT_MIN_FREE_MB;
    struct statvfs vs;
    if (statvfs(dir, &vs) != 0)
        return 0; /* no figure: probe_dir has said what it could */
    double mb = (double)vs.f_bavail * (double)vs.f_frsize / 1e6;
    if (mb < need) {
        snprintf(err, len, "%s %s: %.1f MB free, less than the %.0f MB a job needs ($GRANPACK_MIN_FREE_MB)",
                 what, dir, mb, need);
        return -1;
    }
    return 0;
}

static int spare_fds(char *err, size_t len)
{
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY)
        return 0;
    DIR *d = opendir("/proc/self/fd");
    if (!d && (errno == EMFILE || errno == ENFILE)) {
        snprintf(err, len, "no file descriptor left (ulimit -n %llu)", (unsigned long long)rl.rlim_cur);
        return -1;
    }
    if (!d)
        return 0; /* no /proc: nothing to count */
    long open_fds = -1; /* the listing's own */
    while (readdir(d))
        open_fds++;
    closedir(d);
    open_fds -= 2; /* . and .. */
    long spare = (long)rl.rlim_cur - open_fds;
    if (spare < GP_PREFLIGHT_FDS_PER_JOB) {
        snprintf(err, len, "%ld file descriptors to spare, less than the %d a job needs (ulimit -n %llu)",
                 spare, GP_PREFLIGHT_FDS_PER_JOB, (unsigned long long)rl.rlim_cur);
        return -1;
    }
    return 0;
}

int gp_preflight_check(const char *work, const char *outputs, char *err, size_t len)
{
    if (spare_fds(err, len) != 0 || probe_dir("work directory", work, err, len) != 0 ||
        free_space("work directory", work, err, len) != 0)
        return -1;
    struct stat sb;
    if (outputs && outputs[0] && lstat(outputs, &sb) == 0 &&
        (probe_dir("outputs directory", outputs, err, len) != 0 ||
         free_space("outputs directory", outputs, err, len) != 0))
        return -1;
    return 0;
}

int gp_preflight_environment_errno(int e)
{
    switch (e) {
    case ENOSPC:
    case EDQUOT:
    case EROFS:
    case EACCES:
    case EPERM:
    case EMFILE:
    case ENFILE:
    case ENOTDIR:
    case EFBIG: return 1;
    default: return 0;
    }
}
