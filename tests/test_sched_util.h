/* test_sched_util.h: helpers of the scheduler tests (tests/test_sched_*.c):
 * temporary directories, running build/granpack and the fake solver without
 * a shell, and reading the database directly.  Header-only (static inline)
 * so each test binary stays one file plus this. */
#ifndef GP_TEST_SCHED_UTIL_H
#define GP_TEST_SCHED_UTIL_H

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "queue/store.h"

#define SCHED_GRANPACK GP_BUILD_DIR "/granpack"
#define SCHED_FAKE GP_BUILD_DIR "/tests/tools/fake_solve"

/* The strings the helpers below return (paths, formatted text, database
 * values) live until the test binary exits: each is also kept here, so that
 * LeakSanitizer (make sanitize) does not count the ones a test does not free
 * (which tests need not do, and cannot after a failed assertion).  A test may
 * still free one; it is never freed here. */
static inline char *sched_keep(char *s)
{
    static char **kept;
    static size_t n, cap;
    if (s && n == cap) {
        size_t c = cap ? 2 * cap : 256;
        char **k = realloc(kept, c * sizeof *k);
        if (!k)
            return s;
        kept = k;
        cap = c;
    }
    if (s)
        kept[n++] = s;
    return s;
}

/* A new empty directory under /tmp (malloc'd path). */
static inline char *sched_tmpdir(void)
{
    char *d = strdup("/tmp/gp-sched-XXXXXX");
    if (!d || !mkdtemp(d)) {
        perror("mkdtemp");
        exit(1);
    }
    return sched_keep(d);
}

static inline void sched_rm_rf(const char *dir)
{
    pid_t pid = fork();
    if (pid == 0) {
        execl("/bin/rm", "rm", "-rf", dir, (char *)NULL);
        _exit(127);
    }
    waitpid(pid, NULL, 0);
}

/* The end of a test's scratch directory: removes dir with all in it, then
 * frees it and the other allocations listed (any of them may be NULL). */
static inline void sched_done_list(char *dir, void *const *ptrs, size_t n)
{
    sched_rm_rf(dir);
    free(dir);
    for (size_t i = 0; i < n; i++)
        free(ptrs[i]);
}
#define sched_done(dir, ...)                                                                               \
    sched_done_list((dir), (void *const[]){__VA_ARGS__},                                                   \
                    sizeof((void *const[]){__VA_ARGS__}) / sizeof(void *))

/* snprintf into a malloc'd string. */
static inline char *sched_fmt(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static inline char *sched_fmt(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    char *s = NULL;
    if (vasprintf(&s, fmt, ap) < 0)
        s = NULL;
    va_end(ap);
    return sched_keep(s);
}

static inline void sched_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        perror(path);
        exit(1);
    }
    fputs(text, f);
    fclose(f);
}

/* The whole file (malloc'd), or NULL. */
static inline char *sched_read(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 4096, n = 0;
    char *b = malloc(cap);
    size_t got;
    while (b && (got = fread(b + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (n + 1 == cap)
            b = realloc(b, cap *= 2);
    }
    fclose(f);
    if (b)
        b[n] = '\0';
    if (len)
        *len = n;
    return b;
}

/* Whether the file at path holds exactly the len_a bytes at a. */
static inline int sched_same_file(const char *a, size_t len_a, const char *path)
{
    size_t len = 0;
    char *b = sched_read(path, &len);
    int same = b && len == len_a && memcmp(a, b, len) == 0;
    free(b);
    return same;
}

static inline int sched_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* In a child: applies "KEY=VALUE" settings (NULL-terminated, may be NULL). */
static inline void sched_apply_env(const char *const *env)
{
    setenv("GRANPACK_SOLVE", SCHED_FAKE, 0);
    for (; env && *env; env++) {
        char *kv = strdup(*env), *eq = strchr(kv, '=');
        if (eq) {
            *eq = '\0';
            setenv(kv, eq + 1, 1);
        }
    }
}

/* Waits for pid; returns its exit status or 128 + signal. */
static inline int sched_wait(pid_t pid)
{
    int status;
    if (waitpid(pid, &status, 0) != pid)
        return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/* Runs argv (no shell) with stdout and stderr captured together into *out
 * (malloc'd) when out is non-NULL; in the child, before the exec and with
 * its output already redirected, calls child(arg) when child is non-NULL
 * (a nonzero return makes the child exit 126).  With argv NULL the child
 * only calls child(arg) and exits with what it returns.  Returns the exit
 * status, or 128 + signal. */
static inline int sched_run_with(char *const argv[], int (*child)(const void *arg), const void *arg, char **out)
{
    char log[] = "/tmp/gp-sched-out-XXXXXX";
    int fd = mkstemp(log);
    assert_true(fd >= 0);
    pid_t pid = fork();
    if (pid == 0) {
        dup2(fd, 1);
        dup2(fd, 2);
        close(fd);
        int rc = child ? child(arg) : 0;
        if (!argv || rc != 0)
            _exit(argv ? 126 : rc);
        execv(argv[0], argv);
        _exit(127);
    }
    close(fd);
    int rc = sched_wait(pid);
    if (out)
        *out = sched_read(log, NULL);
    unlink(log);
    return rc;
}

static inline int sched_child_env(const void *env)
{
    sched_apply_env(env);
    return 0;
}

/* Runs argv (no shell) with env settings ("KEY=VALUE", NULL-terminated, may
 * be NULL) as sched_run_with does. */
static inline int sched_run(char *const argv[], const char *const *env, char **out)
{
    return sched_run_with(argv, sched_child_env, env, out);
}

/* Puts the NULL-terminated ARGS of ap into argv from argv[n] on, as many
 * as fit in cap entries with the NULL that ends them: the one argv builder
 * of the scheduler tests. */
static inline void sched_add_args(char **argv, int n, int cap, va_list ap)
{
    for (char *a; n < cap - 1 && (a = va_arg(ap, char *));)
        argv[n++] = a;
    argv[n] = NULL;
}

/* argv[16] = build/granpack --db DB, then the NULL-terminated ARGS of ap
 * (at most 12), then NULL. */
static inline void sched_argv(char *argv[16], const char *db, va_list ap)
{
    argv[0] = SCHED_GRANPACK;
    argv[1] = "--db";
    argv[2] = (char *)db;
    sched_add_args(argv, 3, 16, ap);
}

/* In a function whose arguments end in `last, ...` (granpack's ARGS,
 * NULL-terminated): declares char *argv[16], filled as sched_argv does. */
#define SCHED_GP_ARGV(argv, db, last)                                                                       \
    char *argv[16];                                                                                         \
    do {                                                                                                    \
        va_list ap_;                                                                                        \
        va_start(ap_, last);                                                                                \
        sched_argv(argv, db, ap_);                                                                          \
        va_end(ap_);                                                                                        \
    } while (0)

/* Runs build/granpack --db DB ARGS... (NULL-terminated, at most 12) as
 * sched_run does. */
static inline int sched_gp(const char *db, const char *const *env, char **out, ...)
{
    SCHED_GP_ARGV(argv, db, out);
    return sched_run(argv, env, out);
}

/* Runs build/granpack --db DB ARGS... (NULL-terminated) and fails the test
 * unless it exits with `status` and `want` is in its output. */
static inline void sched_gp_says(const char *db, int status, const char *want, ...)
{
    SCHED_GP_ARGV(argv, db, want);
    char *out = NULL;
    int rc = sched_run(argv, NULL, &out);
    if (rc != status || !strstr(out, want))
        fail_msg("granpack %s %s: exit %d (want %d), output:\n%s(want \"%s\")", argv[3], argv[4] ? argv[4] : "",
                 rc, status, out, want);
    free(out);
}

/* Starts argv in its own process group with output appended to log_path;
 * returns its pid (= its process group id). */
static inline pid_t sched_spawn(char *const argv[], const char *const *env, const char *log_path)
{
    pid_t pid = fork();
    if (pid == 0) {
        setpgid(0, 0);
        sched_apply_env(env);
        int fd = open(log_path ? log_path : "/dev/null", O_WRONLY | O_CREAT | O_APPEND, 0644);
        dup2(fd, 1);
        dup2(fd, 2);
        execv(argv[0], argv);
        _exit(127);
    }
    setpgid(pid, pid);
    return pid;
}

/* Waits up to `seconds` for pid; returns its status, or -1 if still running. */
static inline int sched_wait_for(pid_t pid, double seconds)
{
    for (double t = 0; t < seconds; t += 0.02) {
        int status;
        pid_t r = waitpid(pid, &status, WNOHANG);
        if (r == pid)
            return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        usleep(20000);
    }
    return -1;
}

static inline void sched_sleep(double seconds)
{
    struct timespec ts = {(time_t)seconds, (long)((seconds - (time_t)seconds) * 1e9)};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
        ;
}

/* The first column of the first row of a query, as an integer (-1 on error). */
static inline long long sched_sql_int(const char *db, const char *sql)
{
    sqlite3 *h;
    if (sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL) != SQLITE_OK)
        return -1;
    sqlite3_busy_timeout(h, 10000);
    sqlite3_stmt *st;
    long long v = -1;
    if (sqlite3_prepare_v2(h, sql, -1, &st, NULL) == SQLITE_OK) {
        if (sqlite3_step(st) == SQLITE_ROW)
            v = sqlite3_column_int64(st, 0);
        sqlite3_finalize(st);
    } else {
        fprintf(stderr, "sql: %s: %s\n", sql, sqlite3_errmsg(h));
    }
    sqlite3_close(h);
    return v;
}

/* The first column of the first row as a string (malloc'd), or NULL. */
static inline char *sched_sql_text(const char *db, const char *sql)
{
    sqlite3 *h;
    if (sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL) != SQLITE_OK)
        return NULL;
    sqlite3_busy_timeout(h, 10000);
    sqlite3_stmt *st;
    char *v = NULL;
    if (sqlite3_prepare_v2(h, sql, -1, &st, NULL) == SQLITE_OK) {
        if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0))
            v = strdup((const char *)sqlite3_column_text(st, 0));
        sqlite3_finalize(st);
    }
    sqlite3_close(h);
    return sched_keep(v);
}

/* Runs `sql` (one or more statements) on db, read-write, and fails the test
 * with SQLite's message when it does not succeed: how a test edits the
 * database behind granpack's back. */
static inline void sched_sql_exec(const char *db, const char *sql)
{
    sqlite3 *h;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    if (sqlite3_exec(h, sql, NULL, NULL, NULL) != SQLITE_OK)
        fail_msg("%s: %s", sql, sqlite3_errmsg(h));
    sqlite3_close(h);
}

/* The number of lines of a text ("a\n" is one; NULL has none). */
static inline int sched_lines(const char *text)
{
    int n = 0;
    for (const char *p = text; p && *p; p++)
        n += *p == '\n';
    return n;
}

/* Seals the stored results of db's done jobs as they are now
 * (gp_store_seal): after a test edits one on purpose (as an older granpack
 * stored it), which would else read as damaged and be left out. */
static inline void sched_reseal(const char *db)
{
    gp_store *s;
    char err[512];
    if (gp_store_open(db, 0, &s, err, sizeof err) != 0 || gp_store_seal(s, 0) != 0) {
        fprintf(stderr, "reseal %s: %s\n", db, s ? gp_store_errmsg(s) : err);
        exit(1);
    }
    gp_store_close(s);
}

/* Asserts that two expanded campaigns have the same jobs: as many, and
 * each with the same key and job text, in order. */
static inline void sched_assert_same_jobs(const gp_campaign *a, const gp_campaign *b)
{
    assert_int_equal(a->n_jobs, b->n_jobs);
    for (size_t i = 0; i < a->n_jobs; i++) {
        assert_string_equal(a->jobs[i].key, b->jobs[i].key);
        assert_string_equal(a->jobs[i].job_json, b->jobs[i].job_json);
    }
}

/* Counts occurrences of `needle` in the file (0 when it does not exist). */
static inline int sched_count_in_file(const char *path, const char *needle)
{
    char *t = sched_read(path, NULL);
    int n = 0;
    for (char *p = t; p && (p = strstr(p, needle)); p += strlen(needle))
        n++;
    free(t);
    return n;
}

/* A small campaign for the run tests: one method-I point per pressure. */
static inline char *sched_campaign(const char *dir, const char *name, int seeds,
                                   const char *pressures, const char *extra)
{
    char *path = sched_fmt("%s/%s.json", dir, name);
    char *text = sched_fmt("{\"name\": \"%s\", \"n_particles\": 20, \"seeds\": %d,"
                           " \"friction\": [0.2], \"barostat\": {\"pdamp\": [2.25],"
                           " \"drag\": [0.0], \"stress\": [\"tri\"]},"
                           " \"protocols\": [{\"method\": \"I\", \"pressure\": [%s]}]%s%s}",
                           name, seeds, pressures, extra ? ", " : "", extra ? extra : "");
    sched_write(path, text);
    free(text);
    return path;
}

/* The fake solver's absolute path, for wrapper scripts that run it from
 * anywhere (a cmocka assertion that it exists). */
static inline char *sched_fake_path(void)
{
    char *fake = realpath(SCHED_FAKE, NULL);
    assert_non_null(fake);
    return sched_keep(fake);
}

/* Writes `text` to the executable file DIR/NAME (a wrapper solver's
 * script); returns its path. */
static inline char *sched_script(const char *dir, const char *name, const char *text)
{
    char *path = sched_fmt("%s/%s", dir, name);
    sched_write(path, text);
    assert_int_equal(chmod(path, 0755), 0);
    return path;
}

/* sched_campaign, then granpack submit of it into db (with env, or NULL),
 * which must exit 0 (a cmocka assertion: include <cmocka.h> first).
 * Returns the campaign's path. */
static inline char *sched_submit_campaign(const char *db, const char *const *env, const char *dir,
                                          const char *name, int seeds, const char *pressures,
                                          const char *extra)
{
    char *camp = sched_campaign(dir, name, seeds, pressures, extra);
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, (char *)NULL), 0);
    return camp;
}

/* Malformed campaigns of acceptance item 4: each must be refused by the C
 * validator (naming `path`) and by schemas/campaign.schema.json. */
typedef struct {
    const char *name;
    const char *text;
    const char *path; /* the JSON path the C message must name */
} sched_bad_campaign;

#define SCHED_GOOD_HEAD "{\"name\": \"bad\", \"n_particles\": 20, "
#define SCHED_GOOD_BARO "\"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]}, "

static inline const sched_bad_campaign *sched_bad_campaigns(size_t *n)
{
    static const sched_bad_campaign v[] = {
        {"bad_json", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2],", "$"},
        {"unknown_key", SCHED_GOOD_HEAD "\"seeds\": 2, \"frction\": [0.2], \"friction\": [0.2], "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.frction"},
        {"unknown_nested_key", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], "
         "\"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"], \"mass\": [1]}, "
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.barostat.mass"},
        {"wrong_type", "{\"name\": \"bad\", \"n_particles\": \"20\", \"seeds\": 2, \"friction\": [0.2], "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.n_particles"},
        {"wrong_type_in_axis", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3, \"high\"]}]}",
         "$.protocols[0].pressure[1]"},
        {"scalar_axis", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": 0.2, " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.friction"},
        {"empty_axis", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.friction"},
        {"empty_protocols", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": []}", "$.protocols"},
        {"negative_pressure", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, -1e-3]}]}",
         "$.protocols[0].pressure[1]"},
        {"unknown_method", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"VI\", \"pressure\": [1e-3]}]}", "$.protocols[0].method"},
        {"unknown_stress", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], "
         "\"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"cube\"]}, "
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.barostat.stress[0]"},
        {"missing_p_initial", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"II\", \"pressure\": [1e-3]}]}", "$.protocols[0]"},
        {"parameter_of_other_method", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3], \"cycles\": [3]}]}",
         "$.protocols[0].cycles"},
        {"seeds_zero", SCHED_GOOD_HEAD "\"seeds\": 0, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.seeds"},
        {"seeds_fraction", SCHED_GOOD_HEAD "\"seeds\": 1.5, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.seeds"},
        {"duplicate_axis_value", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2, 0.2], "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.friction[1]"},
        {"bad_job_field", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], \"dt\": 0, "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.dt"},
        {"unknown_jamming_key", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], "
         "\"jamming\": {\"ke_tolerance\": 1e-4}, " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.jamming.ke_tolerance"},
        {"threads_zero", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], \"threads\": 0, "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.threads"},
        {"threads_too_many", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], \"threads\": 257, "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.threads"},
        {"threads_a_word_not_auto", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], \"threads\": \"many\", "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.threads"},
        {"threads_an_axis", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], \"threads\": [1, 2], "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.threads"},
        /* past the limits of solver/gp_limits.h (issue 17) */
        {"seeds_past_limit", SCHED_GOOD_HEAD "\"seeds\": 10001, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.seeds"},
        {"max_attempts_past_limit", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], \"max_attempts\": 101, "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.max_attempts"},
        {"time_limit_past_limit", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], \"time_limit\": 1e308, "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.time_limit"},
        {"n_particles_past_limit", "{\"name\": \"bad\", \"n_particles\": 1000001, \"seeds\": 2, \"friction\": [0.2], "
         SCHED_GOOD_BARO "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.n_particles"},
        {"cycles_past_limit", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"III\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"cycles\": [10001]}]}",
         "$.protocols[0].cycles[0]"},
        {"steps_past_limit", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"IV\", \"p_initial\": [1e-1], \"pressure\": [1e-3], \"steps\": [10001]}]}",
         "$.protocols[0].steps[0]"},
        {"max_time_past_limit", SCHED_GOOD_HEAD "\"seeds\": 2, \"friction\": [0.2], "
         "\"jamming\": {\"max_time\": 1e10}, " SCHED_GOOD_BARO
         "\"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}]}", "$.jamming.max_time"},
    };
    *n = sizeof v / sizeof v[0];
    return v;
}

/* Writes the bad campaign b to DIR/NAME.json; returns that path. */
static inline char *sched_write_bad_campaign(const char *dir, const sched_bad_campaign *b)
{
    char *path = sched_fmt("%s/%s.json", dir, b->name);
    sched_write(path, b->text);
    return path;
}

#endif
