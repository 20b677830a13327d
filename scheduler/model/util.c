/* util.c: file, hash, JSON and clock helpers (see util.h).  Nothing here
 * knows about campaigns or the database. */
#include "util.h"
#include "gp_limits.h"
#include "job.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static char *read_fail(int saved, char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static char *read_fail(int saved, char *err, size_t errlen, const char *fmt, ...)
{
    if (err && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    errno = saved;
    return NULL;
}

/* Why a file of this type is not read. */
static char *not_regular(const struct stat *sb, char *err, size_t errlen)
{
    if (S_ISDIR(sb->st_mode))
        return read_fail(EISDIR, err, errlen, "is a directory");
    return read_fail(EINVAL, err, errlen, "not a regular file (%s)",
                     S_ISCHR(sb->st_mode) ? "a character device" : S_ISBLK(sb->st_mode) ? "a block device"
                     : S_ISFIFO(sb->st_mode) ? "a FIFO" : S_ISSOCK(sb->st_mode) ? "a socket" : "a special file");
}

static char *too_large(long long size, size_t max, char *err, size_t errlen)
{
    return read_fail(EFBIG, err, errlen, "too large: %s%lld bytes, more than the limit of %zu bytes",
                     size < 0 ? "more than " : "", size < 0 ? (long long)max : size, max);
}

char *gp_util_read_file(const char *path, size_t max, size_t *len, char *err, size_t errlen)
{
    /* stat first, so that a device or FIFO is never even opened (opening
     * one can block or have effects); fstat again on what was opened, in
     * case the path changed in between. */
    struct stat sb;
    if (stat(path, &sb) != 0)
        return read_fail(errno, err, errlen, "%s", strerror(errno));
    if (!S_ISREG(sb.st_mode))
        return not_regular(&sb, err, errlen);
    if (sb.st_size < 0 || (unsigned long long)sb.st_size > max)
        return too_large((long long)sb.st_size, max, err, errlen);
    int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
    if (fd < 0)
        return read_fail(errno, err, errlen, "%s", strerror(errno));
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        int saved = errno;
        close(fd);
        if (!S_ISREG(sb.st_mode))
            return not_regular(&sb, err, errlen);
        return read_fail(saved, err, errlen, "%s", strerror(saved));
    }
    /* The size is a hint (files in /proc say 0, a file may grow): read to
     * the end, but never more than max + 1 bytes. */
    size_t cap = (size_t)sb.st_size < max ? (size_t)sb.st_size + 1 : max + 1;
    if (cap < 4096 && max >= 4096)
        cap = 4096;
    size_t n = 0;
    char *buf = malloc(cap + 1);
    if (!buf) {
        close(fd);
        return read_fail(ENOMEM, err, errlen, "out of memory");
    }
    for (;;) {
        if (n == cap) {
            if (cap > max)
                break; /* max + 1 bytes read: too large */
            size_t bigger = cap > max / 2 ? max + 1 : 2 * cap;
            char *b = realloc(buf, bigger + 1);
            if (!b) {
                free(buf);
                close(fd);
                return read_fail(ENOMEM, err, errlen, "out of memory");
            }
            buf = b;
            cap = bigger;
        }
        ssize_t got = read(fd, buf + n, cap - n);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            int saved = errno;
            free(buf);
            close(fd);
            return read_fail(saved, err, errlen, "%s", strerror(saved));
        }
        if (got == 0)
            break;
        n += (size_t)got;
    }
    close(fd);
    if (n > max) {
        free(buf);
        return too_large(-1, max, err, errlen);
    }
    buf[n] = '\0';
    if (len)
        *len = n;
    return buf;
}

int gp_util_write_atomic(const char *path, const void *data, size_t len)
{
    size_t plen = strlen(path);
    char *tmp = malloc(plen + 32);
    if (!tmp)
        return -1;
    snprintf(tmp, plen + 32, "%s.tmp.%ld", path, (long)getpid());
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        free(tmp);
        return -1;
    }
    const char *p = data;
    size_t left = len;
    while (left > 0) {
        ssize_t w = write(fd, p, left);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            goto fail;
        }
        p += w;
        left -= (size_t)w;
    }
    if (fsync(fd) != 0)
        goto fail;
    if (close(fd) != 0) {
        fd = -1;
        goto fail;
    }
    fd = -1;
    if (rename(tmp, path) != 0)
        goto fail;
    free(tmp);
    return 0;
fail:;
    int saved = errno;
    if (fd >= 0)
        close(fd);
    unlink(tmp);
    free(tmp);
    errno = saved;
    return -1;
}

/* SHA-256 (FIPS 180-4). */
static const uint32_t sha_k[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

#define ROR(x, n) (((x) >> (n)) | ((x) << (32 - (n))))

static void sha_block(uint32_t h[8], const unsigned char *b)
{
    uint32_t w[64];
    for (int i = 0; i < 16; i++)
        w[i] = (uint32_t)b[4 * i] << 24 | (uint32_t)b[4 * i + 1] << 16 |
               (uint32_t)b[4 * i + 2] << 8 | (uint32_t)b[4 * i + 3];
    for (int i = 16; i < 64; i++) {
        uint32_t s0 = ROR(w[i - 15], 7) ^ ROR(w[i - 15], 18) ^ (w[i - 15] >> 3);
        uint32_t s1 = ROR(w[i - 2], 17) ^ ROR(w[i - 2], 19) ^ (w[i - 2] >> 10);
        w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    uint32_t a = h[0], bb = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; i++) {
        uint32_t t1 = hh + (ROR(e, 6) ^ ROR(e, 11) ^ ROR(e, 25)) + ((e & f) ^ (~e & g)) + sha_k[i] + w[i];
        uint32_t t2 = (ROR(a, 2) ^ ROR(a, 13) ^ ROR(a, 22)) + ((a & bb) ^ (a & c) ^ (bb & c));
        hh = g; g = f; f = e; e = d + t1; d = c; c = bb; bb = a; a = t1 + t2;
    }
    h[0] += a; h[1] += bb; h[2] += c; h[3] += d; h[4] += e; h[5] += f; h[6] += g; h[7] += hh;
}

void gp_util_sha256_hex(const void *data, size_t len, char out[65])
{
    uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                     0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
    const unsigned char *p = data;
    size_t n = len;
    while (n >= 64) {
        sha_block(h, p);
        p += 64;
        n -= 64;
    }
    unsigned char last[128] = {0};
    memcpy(last, p, n);
    last[n] = 0x80;
    size_t total = n + 9 <= 64 ? 64 : 128;
    uint64_t bits = (uint64_t)len * 8;
    for (int i = 0; i < 8; i++)
        last[total - 1 - i] = (unsigned char)(bits >> (8 * i));
    sha_block(h, last);
    if (total == 128)
        sha_block(h, last + 64);
    for (int i = 0; i < 8; i++)
        snprintf(out + 8 * i, 9, "%08x", h[i]);
}

static int cmp_items(const void *a, const void *b)
{
    const cJSON *x = *(cJSON *const *)a, *y = *(cJSON *const *)b;
    return strcmp(x->string, y->string);
}

static int sort_keys(cJSON *item)
{
    if (cJSON_IsArray(item)) {
        for (cJSON *c = item->child; c; c = c->next)
            if (sort_keys(c) != 0)
                return -1;
        return 0;
    }
    if (!cJSON_IsObject(item))
        return 0;
    size_t n = 0;
    for (cJSON *c = item->child; c; c = c->next)
        n++;
    if (n == 0)
        return 0;
    cJSON **v = malloc(n * sizeof *v);
    if (!v)
        return -1;
    size_t i = 0;
    for (cJSON *c = item->child; c; c = c->next)
        v[i++] = c;
    qsort(v, n, sizeof *v, cmp_items);
    /* Relink in sorted order; cJSON keeps child->prev pointing at the tail. */
    for (i = 0; i < n; i++) {
        v[i]->prev = i ? v[i - 1] : v[n - 1];
        v[i]->next = i + 1 < n ? v[i + 1] : NULL;
    }
    item->child = v[0];
    free(v);
    for (cJSON *c = item->child; c; c = c->next)
        if (sort_keys(c) != 0)
            return -1;
    return 0;
}

void gp_util_format_double(double x, char *buf, size_t n)
{
    if (x == 0) /* -0 too: one text for one value */
        snprintf(buf, n, "0");
    else
        gp_job_format_number(x, buf, n); /* as the solver's echo prints it */
}

cJSON *gp_util_json_exact_tree(const cJSON *item)
{
    if (cJSON_IsNumber(item)) {
        char buf[40];
        gp_util_format_double(item->valuedouble, buf, sizeof buf);
        return cJSON_CreateRaw(buf);
    }
    if (!cJSON_IsArray(item) && !cJSON_IsObject(item))
        return cJSON_Duplicate(item, 0);
    cJSON *out = cJSON_IsArray(item) ? cJSON_CreateArray() : cJSON_CreateObject();
    for (const cJSON *c = item->child; out && c; c = c->next) {
        cJSON *x = gp_util_json_exact_tree(c);
        int ok = x && (cJSON_IsArray(item) ? cJSON_AddItemToArray(out, x)
                                           : cJSON_AddItemToObject(out, c->string, x));
        if (!ok) {
            cJSON_Delete(x);
            cJSON_Delete(out);
            out = NULL;
        }
    }
    return out;
}

char *gp_util_json_exact(const cJSON *item)
{
    cJSON *copy = gp_util_json_exact_tree(item);
    char *text = copy ? cJSON_PrintUnformatted(copy) : NULL;
    cJSON_Delete(copy);
    return text;
}

char *gp_util_json_canonical(cJSON *item)
{
    if (sort_keys(item) != 0)
        return NULL;
    return gp_util_json_exact(item);
}

int gp_util_json_key_without(const char *json, const char *member, char key[65])
{
    cJSON *o = cJSON_Parse(json);
    if (!cJSON_IsObject(o)) {
        cJSON_Delete(o);
        return -1;
    }
    cJSON_DeleteItemFromObjectCaseSensitive(o, member);
    char *text = gp_util_json_exact(o);
    cJSON_Delete(o);
    if (!text)
        return -1;
    gp_util_sha256_hex(text, strlen(text), key);
    free(text);
    return 0;
}

size_t gp_util_json_values(const char *text)
{
    size_t n = 1;
    int in_string = 0;
    for (const char *p = text; *p; p++) {
        if (in_string) {
            if (*p == '\\' && p[1])
                p++;
            else if (*p == '"')
                in_string = 0;
        } else if (*p == '"') {
            in_string = 1;
        } else if (*p == '[' || *p == '{' || *p == ',') {
            n++;
        }
    }
    return n;
}

/* The number (0-based, in document order) of the first string token of
 * the text that holds the escape \u0000, or -1. */
static long nul_string(const char *text)
{
    long k = -1;
    int in_string = 0;
    for (const char *p = text; *p; p++) {
        if (!in_string) {
            if (*p == '"') {
                in_string = 1;
                k++;
            }
        } else if (*p == '"') {
            in_string = 0;
        } else if (*p == '\\' && p[1]) {
            if (p[1] == 'u' && strncmp(p + 2, "0000", 4) == 0)
                return k;
            p++;
        }
    }
    return -1;
}

/* Walks the tree in document order (a member's key before its value),
 * counting strings down in *k; builds the path of the one where it reaches
 * 0.  Returns 1 when found.  cJSON limits nesting to CJSON_NESTING_LIMIT. */
static int nul_walk(const cJSON *x, long *k, char *path, size_t len, size_t at)
{
    if (cJSON_IsString(x) && (*k)-- == 0)
        return 1;
    int object = cJSON_IsObject(x);
    if (!object && !cJSON_IsArray(x))
        return 0;
    size_t i = 0;
    for (const cJSON *c = x->child; c; c = c->next, i++) {
        int n = object ? snprintf(path + at, len - at, ".%s", c->string)
                       : snprintf(path + at, len - at, "[%zu]", i);
        size_t next = n < 0 || (size_t)n >= len - at ? len - 1 : at + (size_t)n;
        if ((object && (*k)-- == 0) || nul_walk(c, k, path, len, next))
            return 1;
        path[at] = '\0';
    }
    return 0;
}

int gp_util_json_find_nul(const char *text, const cJSON *root, char *path, size_t len)
{
    long k = nul_string(text);
    if (k < 0 || len < 2)
        return 0;
    snprintf(path, len, "$");
    if (!nul_walk(root, &k, path, len, 1))
        snprintf(path, len, "$"); /* cannot happen for the tree of this text */
    /* The path quotes the file's keys: their control characters escaped, so
     * that the message that names it stays one line. */
    char *raw = strdup(path);
    if (raw) {
        gp_util_one_line(raw, path, len);
        free(raw);
    }
    return 1;
}

/* The code point of a UTF-8 control that reorders or hides what follows
 * on a terminal (C1 controls, bidi marks, embeddings, overrides and
 * isolates: a right-to-left override makes "exe.txt" of "txt.exe") at p,
 * with its length in *n; 0 when there is none. */
static unsigned format_control(const unsigned char *p, size_t *n)
{
    if (p[0] == 0xc2 && p[1] >= 0x80 && p[1] <= 0x9f) {
        *n = 2;
        return p[1]; /* U+0080..U+009F */
    }
    if (p[0] == 0xd8 && p[1] == 0x9c) {
        *n = 2;
        return 0x061c; /* arabic letter mark */
    }
    if (p[0] == 0xe2 && p[1] && p[2]) {
        unsigned cp = (unsigned)(p[0] & 0x0f) << 12 | (unsigned)(p[1] & 0x3f) << 6 | (p[2] & 0x3f);
        if ((cp >= 0x200e && cp <= 0x200f) || (cp >= 0x202a && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069)) {
            *n = 3;
            return cp;
        }
    }
    return 0;
}

void gp_util_one_line(const char *in, char *out, size_t len)
{
    if (len == 0)
        return;
    size_t at = 0;
    for (const unsigned char *p = (const unsigned char *)in; *p; p++) {
        char esc[8];
        size_t n, skip;
        unsigned cp = *p >= 0x80 ? format_control(p, &skip) : 0;
        if (cp) {
            n = (size_t)snprintf(esc, sizeof esc, "\\u%04x", cp);
            p += skip - 1;
        } else if (*p == '\n' || *p == '\r' || *p == '\t')
            n = (size_t)snprintf(esc, sizeof esc, "\\%c", *p == '\n' ? 'n' : *p == '\r' ? 'r' : 't');
        else if (*p < 0x20 || *p == 0x7f)
            n = (size_t)snprintf(esc, sizeof esc, "\\x%02x", *p);
        else
            esc[0] = (char)*p, n = 1;
        if (at + n >= len)
            break;
        memcpy(out + at, esc, n);
        at += n;
    }
    out[at] = '\0';
}

/* The parts of a URL: scheme "://" [userinfo "@"] host [path] ["?" query]
 * ["#" fragment].  0 with the pieces, or -1 when it has no scheme:// or no
 * host (not a URL to be shown at all: it may be all secret). */
typedef struct {
    const char *scheme_end, *host, *host_end, *path_end;
} url_parts;

static int url_split(const char *url, url_parts *u)
{
    const char *sep = strstr(url, "://");
    if (!sep || sep == url || strspn(url, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789+.-") !=
                                  (size_t)(sep - url))
        return -1;
    const char *auth = sep + 3, *end = auth + strcspn(auth, "/?#");
    u->scheme_end = auth;
    u->host = auth;
    for (const char *p = auth; p < end; p++)
        if (*p == '@')
            u->host = p + 1; /* an '@' after the host is the path's */
    u->host_end = end;
    u->path_end = end + strcspn(end, "?#");
    return u->host == u->host_end ? -1 : 0;
}

void gp_util_redact_url(const char *url, char *out, size_t len)
{
    url_parts u;
    if (url_split(url, &u) != 0)
        snprintf(out, len, "(a URL not of the form scheme://host)");
    else
        snprintf(out, len, "%.*s%.*s", (int)(u.scheme_end - url), url, (int)(u.host_end - u.host), u.host);
}

void gp_util_url_without_secrets(const char *url, char *out, size_t len)
{
    url_parts u;
    if (url_split(url, &u) != 0)
        snprintf(out, len, "%s", url);
    else
        snprintf(out, len, "%.*s%.*s", (int)(u.scheme_end - url), url, (int)(u.path_end - u.host), u.host);
}

void gp_util_vline(FILE *f, const char *fmt, va_list ap)
{
    char msg[4096], line[4 * sizeof msg];
    vsnprintf(msg, sizeof msg, fmt, ap);
    gp_util_one_line(msg, line, sizeof line);
    fprintf(f, "%s\n", line);
}

void gp_util_catch_signals(void (*handler)(int), const int *sigs, size_t n)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = handler;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    for (size_t i = 0; i < n; i++)
        sigaction(sigs[i], &sa, NULL);
}

/* Room in t for `more` bytes and a NUL: 0, or -1 with t->failed set. */
static int text_room(gp_util_text *t, size_t more)
{
    if (t->failed)
        return -1;
    if (t->p && more < t->cap - t->n)
        return 0;
    size_t need = t->n + more, cap = t->cap ? t->cap : 1024;
    while (need >= t->n && cap <= need && cap <= SIZE_MAX / 2)
        cap *= 2;
    if (need < t->n || cap <= need) { /* past SIZE_MAX */
        t->failed = 1;
        return -1;
    }
    char *bigger = realloc(t->p, cap);
    if (!bigger) {
        t->failed = 1;
        return -1;
    }
    t->p = bigger;
    t->cap = cap;
    return 0;
}

void gp_util_text_put(gp_util_text *t, const char *s, size_t n)
{
    if (text_room(t, n) != 0)
        return;
    memcpy(t->p + t->n, s, n);
    t->n += n;
    t->p[t->n] = '\0';
}

void gp_util_text_printf(gp_util_text *t, const char *fmt, ...)
{
    for (int tries = 0; !t->failed && tries < 2; tries++) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(t->p ? t->p + t->n : NULL, t->p ? t->cap - t->n : 0, fmt, ap);
        va_end(ap);
        if (k < 0) {
            t->failed = 1;
            return;
        }
        if (t->p && (size_t)k < t->cap - t->n) {
            t->n += (size_t)k;
            return;
        }
        if (text_room(t, (size_t)k) != 0)
            return;
    }
}

void gp_util_line(FILE *f, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    gp_util_vline(f, fmt, ap);
    va_end(ap);
}

double gp_util_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

double gp_util_monotonic(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

int gp_util_name_ok(const char *name)
{
    size_t len = strlen(name);
    return len > 0 && len <= GP_LIMIT_NAME_CHARS &&
           strspn(name, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.-") == len &&
           name[0] != '.' && name[0] != '-';
}

int gp_util_parse_id(const char *s, long long *id)
{
    long long v = 0;
    size_t n = 0;
    for (; s[n]; n++) {
        if (s[n] < '0' || s[n] > '9')
            return -1;
        int d = s[n] - '0';
        if (v > (LLONG_MAX - d) / 10)
            return -1; /* past LLONG_MAX: strtoll would saturate, and match the last id */
        v = v * 10 + d;
    }
    if (n == 0 || v == 0)
        return -1;
    *id = v;
    return 0;
}

int gp_util_printable(const char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || (unsigned char)*s > 0x7e)
            return 0;
    return 1;
}
