/* run_capture.h: run a program (no shell) and capture its stderr or stdout. */
#ifndef GP_TEST_RUN_CAPTURE_H
#define GP_TEST_RUN_CAPTURE_H

#include <stddef.h>

/* Runs argv, stdout to /dev/null, stderr into err (NUL-terminated,
 * truncated to len).  Returns the exit status, or -1 on a crash. */
int gp_test_run_stderr(char *const argv[], char *err, size_t len);

/* gp_test_run_stderr, calling child(arg) in the child just before the
 * exec (to set a limit, say).  Returns the exit status, or -1 - signal when
 * it was killed (-1 when it could not be started). */
int gp_test_run_stderr_with(char *const argv[], void (*child)(const void *arg), const void *arg, char *err,
                            size_t len);

/* The same with stdout into out and stderr to /dev/null. */
int gp_test_run_stdout(char *const argv[], char *out, size_t len);

/* Number of lines in s (a trailing newline ends the last line). */
int gp_test_count_lines(const char *s);

#endif
