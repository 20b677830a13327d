/* util.h: small helpers shared by the scheduler modules: whole-file reads,
 * atomic file writes, SHA-256, canonical JSON, one-line messages, URLs
 * without their secrets and the clock. */
#ifndef GP_UTIL_H
#define GP_UTIL_H

#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <cjson/cJSON.h>

/* Reads all of `path`, a regular file of at most `max` bytes, into a new
 * NUL-terminated buffer (free with free()); *len gets the byte count if len.
 * A directory, a device, a FIFO or a file larger than max is refused before
 * anything is read from it.  Returns NULL on failure with errno set and,
 * when err is given, the reason in err without the path ("is a directory",
 * "not a regular file", "too large: ...", strerror). */
char *gp_util_read_file(const char *path, size_t max, size_t *len, char *err, size_t errlen);

/* Writes `len` bytes to `path` through a temporary file in the same
 * directory, fsync and rename, so readers see the old or the new file,
 * never a torn one.  Returns 0, or -1 with errno set. */
int gp_util_write_atomic(const char *path, const void *data, size_t len);

/* SHA-256 of data as 64 lowercase hex digits plus NUL in out[65]. */
void gp_util_sha256_hex(const void *data, size_t len, char out[65]);

/* The shortest text of x that strtod reads back as the same double (an
 * integer up to 2^53 without exponent, as the solver's echo prints it;
 * -0 as "0"), into buf[n] (n >= 32). */
void gp_util_format_double(double x, char *buf, size_t n);

/* A copy of a JSON value whose numbers are raw text (cJSON_Raw) from
 * gp_util_format_double, for cJSON's printers to print exactly (read no
 * number back out of it); NULL when out of memory. */
cJSON *gp_util_json_exact_tree(const cJSON *item);

/* The text of a JSON value without whitespace, keys in their order, every
 * number as gp_util_format_double prints it (cJSON's own printer uses
 * %1.15g where that reads back within an epsilon: 0.30000000000000004 would
 * print as 0.3).  A new string (free with free()), or NULL when out of
 * memory. */
char *gp_util_json_exact(const cJSON *item);

/* The canonical text of a JSON value: object keys sorted (bytewise) at every
 * level, then as gp_util_json_exact.  Sorts `item` in place.  Returns a new
 * string (free with free()), or NULL when out of memory. */
char *gp_util_json_canonical(cJSON *item);

/* SHA-256 (as gp_util_sha256_hex) of gp_util_json_exact of the JSON object
 * `json` less its top-level `member`: a point's key is its job's text less
 * the seed.  Returns 0, or -1 when json is no object or out of memory. */
int gp_util_json_key_without(const char *json, const char *member, char key[65]);

/* An upper bound on the number of values (cJSON nodes) of a JSON text,
 * counted without parsing it (one per '[', '{' and ',' outside strings, plus
 * one), so that a text can be refused before cJSON allocates ~80 bytes a
 * value for it. */
size_t gp_util_json_values(const char *text);

/* Whether the JSON text, parsed into root (cJSON_Parse of the same text),
 * holds a string or key with an escaped NUL (\u0000), which cJSON's
 * NUL-terminated strings silently cut short ("ab\u0000c" reads as "ab").
 * Returns 1 with the JSON path of the first one in path ("$.name"), else 0. */
int gp_util_json_find_nul(const char *text, const cJSON *root, char *path, size_t len);

/* Copies `in` into out[len] (truncating) with every control character
 * escaped (\n, \r, \t, else \xNN), so that a message that quotes a
 * file's or a user's text stays one line; the UTF-8 controls that reorder
 * or hide text on a terminal (C1 controls, the bidi marks, embeddings,
 * overrides and isolates, U+061C) are escaped as \uNNNN. */
void gp_util_one_line(const char *in, char *out, size_t len);

/* Nonzero when every byte of s is printable ASCII (0x20..0x7e). */
int gp_util_printable(const char *s);

/* Prints the formatted message on f as one line: control characters
 * escaped (gp_util_one_line), then a newline.  Every error message goes
 * through here (a campaign name with a newline made a two-line error). */
void gp_util_line(FILE *f, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void gp_util_vline(FILE *f, const char *fmt, va_list ap);

/* Installs handler for each of the n signals in sigs, with SA_RESTART and
 * no signals blocked while it runs. */
void gp_util_catch_signals(void (*handler)(int), const int *sigs, size_t n);

/* Text that grows: p (malloc'd, NUL-terminated once anything was added),
 * n bytes long; `failed` is set when memory runs out, and then nothing more
 * is added.  Starts as {0}; the caller frees p. */
typedef struct {
    char *p;
    size_t n, cap;
    int failed;
} gp_util_text;

/* Appends the formatted text to t. */
void gp_util_text_printf(gp_util_text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Appends the n bytes at s to t. */
void gp_util_text_put(gp_util_text *t, const char *s, size_t n);

/* Copies `url` into out[len] as scheme://host[:port] only: its user and
 * password, its path (a webhook's token is there), its query and fragment
 * left out; a text that is not of that form prints as "(a URL not of the
 * form scheme://host)", none of it.  For every URL a message prints. */
void gp_util_redact_url(const char *url, char *out, size_t len);

/* Copies `url` into out[len] without its user, password, query and
 * fragment (scheme://host/path): what is stored of a URL that must be
 * reached again (a slurmrestd's, in slurm_tasks.via).  A text that is not
 * a URL is copied as it is. */
void gp_util_url_without_secrets(const char *url, char *out, size_t len);

/* Whether `name` is a campaign name granpack takes: 1 to
 * GP_LIMIT_NAME_CHARS letters, digits, '_', '.' or '-', not starting with
 * '.' or '-' (so never "..", "/" or a control character).  Names become
 * paths (DB.outputs/NAME, report's DIR/NAME): every such use checks the
 * name with this, whether it comes from a campaign file or a database. */
int gp_util_name_ok(const char *name);

/* An id as a user writes it on a command line (a job's, a campaign's): 1
 * to 19 decimal digits and nothing else (no sign, space, exponent or
 * suffix: "1e0", "1st-try", " 1" and "+1" are no ids), of a value from 1
 * to LLONG_MAX.  Returns 0 with *id set, or -1 (*id untouched).  The one
 * parser of ids: every command's selectors go through it. */
int gp_util_parse_id(const char *s, long long *id);

/* Seconds since the epoch, as a double (wall clock, for leases and logs). */
double gp_util_now(void);

/* Seconds on a monotonic clock (for durations and time limits). */
double gp_util_monotonic(void);

#endif
