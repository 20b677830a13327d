/* fuzz_util.h: what the libFuzzer harnesses of tests/fuzz/ share.  Each
 * harness feeds its input to one of granpack's real readers, then checks what
 * the reader promises (an error is one line; what it accepted is usable) and
 * frees everything, so that LeakSanitizer sees any leak.  Nothing is written
 * to disk: readers that take a path read an anonymous memory file. */
#ifndef GP_FUZZ_UTIL_H
#define GP_FUZZ_UTIL_H

#ifndef _GNU_SOURCE
#define _GNU_SOURCE /* memfd_create */
#endif
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

/* The input as a NUL-terminated string (the readers of text take one; an
 * embedded NUL ends the text, as it would for a file read into a string). */
static inline char *fuzz_text(const uint8_t *data, size_t size)
{
    char *t = malloc(size + 1);
    if (!t)
        abort();
    if (size)
        memcpy(t, data, size);
    t[size] = '\0';
    return t;
}

/* Makes the memory file hold exactly these bytes and writes its path
 * ("/proc/self/fd/N", a regular file to open, stat and read) into path. */
static inline void fuzz_file(const uint8_t *data, size_t size, char *path, size_t pathlen)
{
    static int fd = -1;
    if (fd < 0 && (fd = memfd_create("granpack-fuzz-input", MFD_CLOEXEC)) < 0) {
        perror("memfd_create");
        abort();
    }
    if (ftruncate(fd, 0) != 0) {
        perror("ftruncate");
        abort();
    }
    for (size_t done = 0; done < size;) {
        ssize_t w = pwrite(fd, data + done, size - done, (off_t)done);
        if (w <= 0) {
            perror("pwrite");
            abort();
        }
        done += (size_t)w;
    }
    snprintf(path, pathlen, "/proc/self/fd/%d", fd);
}

/* With GP_FUZZ_VERBOSE set (when replaying a file by hand), what the reader
 * said of the input, on stderr. */
static inline void fuzz_say(const char *reader, const char *verdict)
{
    static int verbose = -1;
    if (verbose < 0)
        verbose = getenv("GP_FUZZ_VERBOSE") != NULL;
    if (verbose)
        fprintf(stderr, "%s: %s\n", reader, verdict);
}

/* A reader's error must be one line (docs/guide.md: "every error is one line"),
 * and not empty.  GP_FUZZ_MULTILINE_OK set skips the one-line check (to
 * look for other findings while a known multi-line message is unfixed). */
static inline void fuzz_check_error(const char *reader, const char *err)
{
    static int multiline_ok = -1;
    if (multiline_ok < 0)
        multiline_ok = getenv("GP_FUZZ_MULTILINE_OK") != NULL;
    fuzz_say(reader, err);
    if (err[0] == '\0' || (!multiline_ok && strchr(err, '\n'))) {
        fprintf(stderr, "%s: the error message is %s: \"%s\"\n", reader, err[0] ? "not one line" : "empty", err);
        abort();
    }
}

/* Fails the run: a property the reader promises does not hold. */
#define FUZZ_REQUIRE(cond, ...)                                                                                        \
    do {                                                                                                               \
        if (!(cond)) {                                                                                                 \
            fprintf(stderr, "fuzz: %s:%d: %s failed: ", __FILE__, __LINE__, #cond);                                    \
            fprintf(stderr, __VA_ARGS__);                                                                              \
            fputc('\n', stderr);                                                                                       \
            abort();                                                                                                   \
        }                                                                                                              \
    } while (0)

#endif
