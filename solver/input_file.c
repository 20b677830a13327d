/* input_file.c: see input_file.h. */
#include "input_file.h"
#include "job_json.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *kind_of(mode_t m)
{
    return S_ISDIR(m)    ? "a directory"
           : S_ISFIFO(m) ? "a FIFO"
           : S_ISCHR(m)  ? "a character device"
           : S_ISBLK(m)  ? "a block device"
           : S_ISSOCK(m) ? "a socket"
                         : "an unknown kind of file";
}

FILE *gp_input_open(const char *path, const char *what, long limit, long *size, char *err, size_t errlen)
{
    /* Not blocking: a FIFO in the file's place is reported, not waited on
     * (O_NONBLOCK changes nothing for the regular files read after). */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    struct stat sb;
    if (fstat(fd, &sb) != 0) {
        snprintf(err, errlen, "%s: cannot read: %s", path, strerror(errno));
        close(fd);
        return NULL;
    }
    if (!S_ISREG(sb.st_mode)) {
        snprintf(err, errlen, "%s: %s, not a regular file", path, kind_of(sb.st_mode));
        close(fd);
        return NULL;
    }
    if (sb.st_size > limit) {
        snprintf(err, errlen, "%s: %lld bytes, more than the %ld a %s may have", path, (long long)sb.st_size,
                 limit, what);
        close(fd);
        return NULL;
    }
    FILE *f = fdopen(fd, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        close(fd);
        return NULL;
    }
    *size = (long)sb.st_size;
    return f;
}

char *gp_input_read_text(const char *path, const char *what, long limit, size_t *len, char *err, size_t errlen)
{
    long size;
    FILE *f = gp_input_open(path, what, limit, &size, err, errlen);
    if (!f)
        return NULL;
    /* One byte more than its size: a file that grew (or shrank) while being
     * read is noticed, and never read past its size. */
    char *buf = malloc((size_t)size + 2);
    size_t n = 0;
    if (!buf) {
        snprintf(err, errlen, "%s: out of memory reading %ld bytes", path, size);
    } else if ((n = fread(buf, 1, (size_t)size + 1, f)) != (size_t)size || ferror(f)) {
        if (ferror(f))
            snprintf(err, errlen, "%s: cannot read: %s", path, strerror(errno));
        else
            snprintf(err, errlen, "%s: changed while being read", path);
        free(buf);
        buf = NULL;
    } else if (memchr(buf, '\0', n)) {
        snprintf(err, errlen, "%s: a NUL byte at offset %zu: not a text file", path,
                 (size_t)((char *)memchr(buf, '\0', n) - buf));
        free(buf);
        buf = NULL;
    } else {
        buf[n] = '\0';
        *len = n;
    }
    fclose(f);
    return buf;
}

/* Whether an allocation of cJSON's failed in this thread since the flag was
 * cleared. */
static _Thread_local int json_alloc_failed;

static void *json_malloc(size_t n)
{
    void *p = malloc(n);
    if (!p)
        json_alloc_failed = 1;
    return p;
}

static void json_hooks(void)
{
    cJSON_Hooks h = {json_malloc, free};
    cJSON_InitHooks(&h);
}

cJSON *gp_input_parse_json(const char *text, const char **end, int *oom)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, json_hooks);
    json_alloc_failed = 0;
    cJSON *root = cJSON_ParseWithOpts(text, end, 1);
    *oom = !root && json_alloc_failed;
    return root;
}
