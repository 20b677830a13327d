/* test_sched_rest_deadline.c: every slurmrestd request has a deadline that
 * holds across requests (issue 28 item 8; gp_slurm_round in run/slurm.h).
 * A slurmrestd that drips one byte at a time made each request wait its
 * full 120 s, one after another: a cancel of 6 tasks took 12 minutes, and
 * so did a runner's step with 5 arrays to submit.  Now the requests of one
 * round share GRANPACK_SLURM_REST_SECONDS: once they have taken it, the
 * rest are not sent (and are sent again in a later round).  The fake
 * slurmrestd here counts the requests it is sent; nothing is timed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include "run/slurm.h"
#include "test_sched_util.h"

typedef struct {
    pid_t pid;
    int port;
    int counts; /* read end: one byte per request the server was sent */
} dripper;

/* Serves one connection: reads the request's head, says so on `count`,
 * then answers one byte every 50 ms, never finishing, until the client
 * hangs up. */
static void drip(int fd, int count)
{
    char buf[4096];
    size_t have = 0;
    while (have < sizeof buf - 1) {
        ssize_t k = read(fd, buf + have, sizeof buf - 1 - have);
        if (k <= 0)
            return;
        have += (size_t)k;
        buf[have] = '\0';
        if (strstr(buf, "\r\n\r\n"))
            break;
    }
    if (write(count, "r", 1) != 1)
        return;
    static const char head[] = "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: 100000\r\n\r\n{";
    for (size_t i = 0;; i++) {
        if (write(fd, i < sizeof head - 1 ? &head[i] : " ", 1) != 1)
            return;
        usleep(50 * 1000);
    }
}

static dripper start_dripper(void)
{
    int ls = socket(AF_INET, SOCK_STREAM, 0), p[2];
    assert_true(ls >= 0);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    socklen_t len = sizeof a;
    assert_int_equal(bind(ls, (struct sockaddr *)&a, sizeof a), 0);
    assert_int_equal(listen(ls, 16), 0);
    assert_int_equal(getsockname(ls, (struct sockaddr *)&a, &len), 0);
    assert_int_equal(pipe(p), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        signal(SIGPIPE, SIG_IGN);
        close(p[0]);
        for (;;) {
            int c = accept(ls, NULL, NULL);
            if (c < 0)
                _exit(1);
            drip(c, p[1]);
            close(c);
        }
    }
    close(ls);
    close(p[1]);
    assert_int_equal(fcntl(p[0], F_SETFL, O_NONBLOCK), 0);
    return (dripper){pid, ntohs(a.sin_port), p[0]};
}

/* The requests the server has been sent so far, once there are at least
 * `want` (its child may be slower to count them than the client to give up
 * on them, on a loaded machine): waits up to 20 s for them. */
static int sent(dripper *d, int *total, int want)
{
    char buf[64];
    for (int tries = 0; tries < 200; tries++) {
        ssize_t k;
        while ((k = read(d->counts, buf, sizeof buf)) > 0)
            *total += (int)k;
        if (*total >= want)
            break;
        usleep(100 * 1000);
    }
    return *total;
}

static void stop_dripper(dripper *d)
{
    kill(d->pid, SIGKILL);
    waitpid(d->pid, NULL, 0);
    close(d->counts);
}

static void test_requests_of_one_round_share_its_deadline(void **state)
{
    (void)state;
    alarm(60); /* before: 6 requests of 120 s each */
    setenv("GRANPACK_SLURM_REST_SECONDS", "1", 1);
    dripper d = start_dripper();
    char url[64], err[1024];
    snprintf(url, sizeof url, "http://127.0.0.1:%d", d.port);
    gp_slurm *c = gp_slurm_rest_new(url, "token", err, sizeof err);
    assert_non_null(c);
    int total = 0;
    /* a cancel of 6 tasks: the first request takes the round, the others are not sent */
    const char *tasks[] = {"7_0", "7_1", "7_2", "7_3", "7_4", "7_5"};
    assert_int_equal(gp_slurm_cancel(c, tasks, 6, err, sizeof err), -1);
    assert_int_equal(sent(&d, &total, 1), 1);
    assert_non_null(strstr(err, "5 more not sent (the round is spent)"));
    /* nothing more is sent in this round */
    gp_slurm_task_state *list = NULL;
    size_t n = 0;
    assert_int_equal(gp_slurm_list(c, &list, &n, err, sizeof err), -1);
    assert_non_null(strstr(err, "GET /slurm/v0.0.38/jobs: not sent: this round of requests has taken its 1 s"));
    /* the next round sends again (and its request ends at the round's end too) */
    gp_slurm_round(c);
    assert_int_equal(gp_slurm_list(c, &list, &n, err, sizeof err), -1);
    assert_null(strstr(err, "not sent"));
    assert_int_equal(sent(&d, &total, 2), 2); /* and no more: the cancels not sent were not sent late */
    gp_slurm_free(c);
    stop_dripper(&d);
    unsetenv("GRANPACK_SLURM_REST_SECONDS");
    alarm(0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_requests_of_one_round_share_its_deadline),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
