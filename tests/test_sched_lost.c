/* test_sched_lost.c: dead runners are seen (issue 29, point 4): after kill -9
 * of a runner, granpack status shows its jobs as lost, will be reclaimed, not
 * running, until a run reclaims them (attempt outcome 'abandoned'); a runner
 * elsewhere is lost once its lease expires, not before; so is one of
 * another container with this host name (issue 28 item 9), and a leftover
 * child of a wrapper solver does not hold its job's lock. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>
#include <fcntl.h>
#include <glob.h>
#include <limits.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>

#include "test_sched_util.h"

/* status --json: campaign 0's count of `key`. */
static int status_count(const char *db, const char *key)
{
    char *out;
    assert_int_equal(sched_gp(db, NULL, &out, "status", "--json", NULL), 0);
    cJSON *root = cJSON_Parse(out);
    assert_non_null(root);
    cJSON *c = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "campaigns"), 0);
    int n = cJSON_GetObjectItem(c, key)->valueint;
    cJSON_Delete(root);
    free(out);
    return n;
}

static void test_jobs_of_a_killed_runner_are_lost_until_reclaimed(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *log = sched_fmt("%s/run.log", dir), *out;
    char *camp = sched_campaign(dir, "lost", 2, "1e-3", NULL);
    const char *slow[] = {"FAKE_SOLVE_MS=20000", "GRANPACK_LEASE_SECONDS=60", NULL};
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
    pid_t pid = sched_spawn(argv, slow, log);
    for (int i = 0; i < 500 && sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'") != 2; i++)
        sched_sleep(0.02);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'"), 2);
    /* alive: running, none lost */
    assert_int_equal(status_count(db, "running"), 2);
    assert_int_equal(status_count(db, "lost"), 0);
    kill(pid, SIGKILL);
    sched_wait(pid);
    kill(-pid, SIGKILL); /* its solvers, should any outlive it */

    /* its rows still say running; status says lost */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'"), 2);
    assert_int_equal(sched_gp(db, NULL, &out, "status", NULL), 0);
    assert_non_null(strstr(out, "  lost, will be reclaimed: job 1 (lost): its runner is gone (runner process is gone)"));
    assert_non_null(strstr(out, "  lost, will be reclaimed: job 2 (lost)"));
    assert_non_null(strstr(out, "lost                            2        0        0        0        0         0\n"));
    free(out);
    assert_int_equal(status_count(db, "running"), 0);
    assert_int_equal(status_count(db, "lost"), 2);

    /* the next run reclaims them: done, the lost attempts kept as abandoned */
    assert_int_equal(sched_gp(db, NULL, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'abandoned'"), 2);
    /* the lost attempts' time is theirs (from the claim to the reclaim, the
     * killed solvers ran for some of it) and in their job's wall time */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'abandoned'"
                                       " AND wall_seconds > 0 AND abs(wall_seconds - (finished - started)) < 1e-6"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs j WHERE abs(j.wall_seconds - (SELECT"
                                       " total(wall_seconds) FROM attempts a WHERE a.job = j.id)) < 1e-6"
                                       " AND j.wall_seconds > (SELECT wall_seconds FROM attempts a"
                                       " WHERE a.job = j.id AND a.outcome = 'done')"), 2);
    assert_int_equal(sched_gp(db, NULL, &out, "status", NULL), 0);
    assert_null(strstr(out, "lost,"));
    free(out);
    assert_int_equal(status_count(db, "lost"), 0);
    sched_done(dir, db, log, camp);
}

static void test_a_runner_elsewhere_is_lost_once_its_lease_expired(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_submit_campaign(db, NULL, dir, "far", 2, "1e-3", NULL);
    /* job 1 held by a runner of another host, its lease good for long */
    sched_sql_exec(db, "UPDATE jobs SET state = 'running', owner_host = 'elsewhere.invalid', owner_pid = 1,"
                       " started = CAST(strftime('%s', 'now') AS REAL),"
                       " lease_expires = CAST(strftime('%s', 'now') AS REAL) + 3600 WHERE id = 1");
    assert_int_equal(status_count(db, "running"), 1);
    assert_int_equal(status_count(db, "lost"), 0);
    sched_sql_exec(db, "UPDATE jobs SET lease_expires = CAST(strftime('%s', 'now') AS REAL) - 5 WHERE id = 1");
    assert_int_equal(status_count(db, "running"), 0);
    assert_int_equal(status_count(db, "lost"), 1);
    sched_gp_says(db, 0, "\"why\":\t\"lease expired\"", "status", "--json", NULL);
    sched_gp_says(db, 0, "lost, will be reclaimed: job 1 (far): its runner is gone (lease expired)", "status", NULL);
    sched_done(dir, db, camp);
}

/* Issue 28 item 9: a runner in another container (PID namespace) with this
 * host name, by a PID that is no process here, was lost at once, and its
 * live jobs were computed twice. */
static void test_a_runner_of_another_container_with_this_host_name_is_not_lost(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_submit_campaign(db, NULL, dir, "twin", 2, "1e-3", NULL);
    char host[256] = "";
    assert_int_equal(gethostname(host, sizeof host - 1), 0);
    char *boot = sched_read("/proc/sys/kernel/random/boot_id", NULL);
    boot[strcspn(boot, "\n")] = '\0';
    pid_t child = fork();
    if (child == 0)
        _exit(0);
    waitpid(child, NULL, 0); /* no such PID here */
    char *sql = sqlite3_mprintf("UPDATE jobs SET state = 'running', owner_host = %Q, owner_pid = %d,"
                                " owner_instance = '%q pid:[1] 4242',"
                                " started = CAST(strftime('%%s', 'now') AS REAL),"
                                " lease_expires = CAST(strftime('%%s', 'now') AS REAL) + 3600 WHERE id = 1",
                                host, (int)child, boot);
    sched_sql_exec(db, sql);
    sqlite3_free(sql);
    assert_int_equal(status_count(db, "running"), 1);
    assert_int_equal(status_count(db, "lost"), 0);
    /* a run here leaves it to its runner: it computes only job 2 */
    const char *fast[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, fast, NULL, "run", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running' AND id = 1"), 1);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE job = 1"), 0);
    free(boot);
    sched_done(dir, db, camp);
}

/* Whether someone holds a lock on `path`, of either kind. */
static int locked(const char *path)
{
    int fd = open(path, O_RDWR | O_CLOEXEC);
    assert_true(fd >= 0);
    struct flock probe = {.l_type = F_WRLCK, .l_whence = SEEK_SET};
    assert_int_equal(fcntl(fd, F_GETLK, &probe), 0);
    int held = probe.l_type != F_UNLCK;
    if (flock(fd, LOCK_EX | LOCK_NB) != 0)
        held = 1;
    close(fd);
    return held;
}

/* Issue 28 item 9: a wrapper solver that leaves a child behind (here a
 * `sleep 300 &`) held the job's lock through it, and the retry waited for
 * the child. */
static void test_a_leftover_child_of_a_wrapper_solver_does_not_hold_the_jobs_lock(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_submit_campaign(db, NULL, dir, "left", 1, "1e-3", "\"max_attempts\": 1");
    char *fake = sched_fake_path(), *pid_file = sched_fmt("%s/child.pid", dir);
    char *wrapper = sched_script(dir, "wrapper-solve",
                                 sched_fmt("#!/bin/sh\n"
                                           "case \" $* \" in *' -o '*) ;; *) exec '%s' \"$@\";; esac\n"
                                           "if [ ! -e '%s' ]; then\n"
                                           "  sleep 300 </dev/null >/dev/null 2>&1 &\n"
                                           "  echo $! >'%s'\n"
                                           "  exit 1\n"
                                           "fi\n"
                                           "exec '%s' \"$@\"\n",
                                           fake, pid_file, pid_file, fake));
    const char *env[] = {"FAKE_SOLVE_MS=10", sched_fmt("GRANPACK_SOLVE=%s", wrapper), NULL};
    sched_gp(db, env, NULL, "run", NULL); /* fails the job, leaving the child */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'failed'"), 1);
    char *text = sched_read(pid_file, NULL);
    pid_t child = (pid_t)atol(text);
    free(text);
    assert_true(child > 0 && kill(child, 0) == 0); /* the child lives on */
    glob_t g;
    assert_int_equal(glob(sched_fmt("%s.d/*.lock", db), 0, NULL, &g), 0);
    assert_int_equal(g.gl_pathc, 1);
    int held = locked(g.gl_pathv[0]);
    globfree(&g);
    if (held) {
        kill(child, SIGKILL);
        fail_msg("the solver has ended, and its leftover child holds the job's lock");
    }
    /* the retry runs at once, while the child still lives */
    assert_int_equal(sched_gp(db, NULL, NULL, "retry", "--campaign", "left", NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 1);
    assert_int_equal(kill(child, 0), 0);
    kill(child, SIGKILL);
    sched_done(dir, db, camp);
}

GP_TEST_MAIN("sched_lost", NULL, NULL,
             cmocka_unit_test(test_jobs_of_a_killed_runner_are_lost_until_reclaimed),
             cmocka_unit_test(test_a_runner_elsewhere_is_lost_once_its_lease_expired),
             cmocka_unit_test(test_a_runner_of_another_container_with_this_host_name_is_not_lost),
             cmocka_unit_test(test_a_leftover_child_of_a_wrapper_solver_does_not_hold_the_jobs_lock))
