/* test_sched_notify.c: granpack run --notify URL: a webhook server that the
 * test starts on 127.0.0.1 (a forked child, bounded in requests and time)
 * receives one JSON message {"text": ...} per job failed for good and one
 * when the campaign finishes; with no server listening, or one answering
 * 500, the campaign still completes and the failure is logged. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <arpa/inet.h>
#include <cjson/cJSON.h>
#include <netinet/in.h>
#include <strings.h>
#include <sys/socket.h>

#include "test_sched_util.h"

#define HOOK_MAX_REQUESTS 20 /* the server stops by itself after this many, */
#define HOOK_MAX_SECONDS 60 /* or this long */

static pid_t server_pid; /* the running server, killed after each test */

typedef struct {
    pid_t pid;
    int port;
    char *bodies;  /* one request body per line */
    char *headers; /* the request headers, one request after the other */
} hook;

/* A socket bound to 127.0.0.1 on a free port; *port gets it. */
static int bound_socket(int *port)
{
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = 0};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd < 0 || bind(fd, (struct sockaddr *)&a, sizeof a) != 0 ||
        getsockname(fd, (struct sockaddr *)&a, &len) != 0) {
        perror("bind 127.0.0.1");
        exit(1);
    }
    *port = ntohs(a.sin_port);
    return fd;
}

static void append(const char *path, const char *data, size_t n)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
        ssize_t w = write(fd, data, n);
        (void)w;
        close(fd);
    }
}

/* Reads one HTTP request, records its headers and body, answers `status`. */
static void serve_one(int c, const hook *h, int status)
{
    char buf[65536];
    size_t n = 0;
    char *end = NULL;
    buf[0] = '\0';
    while (n < sizeof buf - 1 && !(end = strstr(buf, "\r\n\r\n"))) {
        ssize_t r = read(c, buf + n, sizeof buf - 1 - n);
        if (r <= 0)
            return;
        n += (size_t)r;
        buf[n] = '\0';
    }
    if (!end)
        return;
    size_t head = (size_t)(end - buf) + 4, want = 0;
    for (char *p = buf; p < end; p = strstr(p, "\r\n") + 2)
        if (strncasecmp(p, "Content-Length:", 15) == 0)
            want = strtoul(p + 15, NULL, 10);
    if (strcasestr(buf, "Expect: 100-continue")) {
        static const char go[] = "HTTP/1.1 100 Continue\r\n\r\n";
        ssize_t w = write(c, go, sizeof go - 1);
        (void)w;
    }
    while (n < head + want && n < sizeof buf - 1) {
        ssize_t r = read(c, buf + n, sizeof buf - 1 - n);
        if (r <= 0)
            break;
        n += (size_t)r;
    }
    append(h->headers, buf, head);
    append(h->bodies, buf + head, n - head);
    append(h->bodies, "\n", 1);
    char reply[128];
    int len = snprintf(reply, sizeof reply, "HTTP/1.1 %d %s\r\nContent-Length: 2\r\nConnection: close"
                       "\r\n\r\nok", status, status == 200 ? "OK" : "Internal Server Error");
    ssize_t w = write(c, reply, (size_t)len);
    (void)w;
}

/* Starts a webhook server on 127.0.0.1 that answers every request `status`. */
static hook hook_start(const char *dir, int status)
{
    hook h = {.bodies = sched_fmt("%s/bodies", dir), .headers = sched_fmt("%s/headers", dir)};
    int fd = bound_socket(&h.port);
    if (listen(fd, 8) != 0) {
        perror("listen");
        exit(1);
    }
    h.pid = fork();
    if (h.pid == 0) {
        alarm(HOOK_MAX_SECONDS);
        int null = open("/dev/null", O_WRONLY); /* never hold the test's output open */
        dup2(null, 1);
        dup2(null, 2);
        for (int i = 0; i < HOOK_MAX_REQUESTS; i++) {
            int c = accept(fd, NULL, NULL);
            if (c < 0)
                continue;
            serve_one(c, &h, status);
            close(c);
        }
        _exit(0);
    }
    close(fd);
    server_pid = h.pid;
    return h;
}

static void hook_stop(hook *h)
{
    kill(h->pid, SIGTERM);
    waitpid(h->pid, NULL, 0);
    server_pid = 0;
    free(h->bodies);
    free(h->headers);
}

/* The "text" of every message received, in order (NULL-terminated, malloc'd). */
static char **received_texts(const hook *h, int *n)
{
    char *all = sched_read(h->bodies, NULL);
    char **v = calloc(HOOK_MAX_REQUESTS + 1, sizeof *v);
    *n = 0;
    for (char *line = all ? strtok(all, "\n") : NULL; line && *n < HOOK_MAX_REQUESTS;
         line = strtok(NULL, "\n")) {
        cJSON *doc = cJSON_Parse(line);
        const cJSON *t = cJSON_GetObjectItemCaseSensitive(doc, "text");
        if (!cJSON_IsString(t))
            fail_msg("a message is not JSON with a \"text\" string: %s", line);
        v[(*n)++] = strdup(t->valuestring);
        cJSON_Delete(doc);
    }
    free(all);
    return v;
}

static int gp(const char *db, const char *const *env, char **out, const char *a, const char *b,
              const char *c, const char *d, const char *e)
{
    char *argv[] = {SCHED_GRANPACK, "--db", (char *)db, (char *)a, (char *)b, (char *)c, (char *)d,
                    (char *)e, NULL};
    return sched_run(argv, env, out);
}

static void test_webhook_receives_failure_and_completion_messages(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "hooked", 3, "1e-2", "\"max_attempts\": 1");
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL, NULL, NULL), 0);
    hook h = hook_start(dir, 200);
    char *url = sched_fmt("http://127.0.0.1:%d/hooks/granpack", h.port);
    const char *env[] = {"FAKE_SOLVE_MS=50", "FAKE_SOLVE_FAIL_SEEDS=3", NULL};
    char *out;
    int rc = gp(db, env, &out, "run", "-j", "2", "--notify", url);
    if (rc != 1 || strstr(out, "notification"))
        fail_msg("exit %d (want 1: seed 3 fails): %s", rc, out);
    free(out);
    int n;
    char **texts = received_texts(&h, &n);
    assert_int_equal(n, 2);
    assert_non_null(strstr(texts[0], "(hooked seed 3) failed for good"));
    assert_non_null(strstr(texts[0], "exit 1"));
    assert_non_null(strstr(texts[1], "campaign hooked finished: 2 of 3 jobs done, 1 failed"));
    assert_int_equal(sched_count_in_file(h.headers, "POST /hooks/granpack HTTP/1.1"), 2);
    assert_int_equal(sched_count_in_file(h.headers, "Content-Type: application/json"), 2);
    /* a run with nothing left to do says nothing (and exits 0: no job failed in it) */
    assert_int_equal(gp(db, env, NULL, "run", "--notify", url, NULL, NULL), 0);
    char **again = received_texts(&h, &n);
    assert_int_equal(n, 2);
    for (int i = 0; again[i] || texts[i]; i++) {
        free(again[i]);
        free(texts[i]);
    }
    free(again);
    free(texts);
    hook_stop(&h);
    sched_done(dir, db, camp, url);
}

static void test_undeliverable_notification_is_logged_and_campaign_completes(void **state)
{
    (void)state;
    char *dir = sched_tmpdir();
    /* no server: a port that was free a moment ago, with nothing listening */
    int port, fd = bound_socket(&port);
    close(fd);
    hook broken = hook_start(dir, 500);
    char *urls[] = {sched_fmt("http://127.0.0.1:%d/hook", port),
                    sched_fmt("http://127.0.0.1:%d/hook", broken.port)};
    const char *why[] = {"failed: ", "failed: the server answered HTTP 500"};
    for (int k = 0; k < 2; k++) {
        char *db = sched_fmt("%s/g%d.db", dir, k);
        char *camp = sched_campaign(dir, "unheard", 2, "1e-2", NULL);
        assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL, NULL, NULL), 0);
        const char *env[] = {"FAKE_SOLVE_MS=50", NULL};
        char *out;
        int rc = gp(db, env, &out, "run", "-j", "2", "--notify", urls[k]);
        /* shown as scheme://host only: a webhook's path may be its token */
        char *logged = sched_fmt("notification to http://127.0.0.1:%d %s", k ? broken.port : port, why[k]);
        if (rc != 0 || !strstr(out, logged) || !strstr(out, "(the run goes on)") ||
            !strstr(out, "2 of 2 jobs done"))
            fail_msg("exit %d, wanted 0 and \"%s\": %s", rc, logged, out);
        assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
        free(out);
        free(logged);
        free(db);
        free(camp);
        free(urls[k]);
    }
    assert_int_equal(sched_count_in_file(broken.headers, "POST /hook HTTP/1.1"), 1);
    hook_stop(&broken);
    sched_rm_rf(dir);
    free(dir);
}

/* A test that failed midway leaves its server: stop it. */
static int stop_server(void **state)
{
    (void)state;
    if (server_pid > 0) {
        kill(server_pid, SIGTERM);
        waitpid(server_pid, NULL, 0);
        server_pid = 0;
    }
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_webhook_receives_failure_and_completion_messages, stop_server),
        cmocka_unit_test_teardown(test_undeliverable_notification_is_logged_and_campaign_completes,
                                  stop_server),
    };
    return cmocka_run_group_tests_name("sched_notify", tests, NULL, NULL);
}
