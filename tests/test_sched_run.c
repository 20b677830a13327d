/* test_sched_run.c: granpack run end to end with the fake solver
 * (build/tests/tools/fake_solve): kill -9 at random moments loses nothing,
 * two runners never run one job at once, crashes and hangs fail the job
 * without blocking the rest, signals checkpoint and requeue. */
#include <glob.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>

#include "test_sched_chain.h"
#include "test_sched_util.h"

static char *export_csv(const char *db, int per_job)
{
    char *out = NULL;
    int rc = per_job ? sched_gp(db, NULL, &out, "export", "--per-job", NULL)
                     : sched_gp(db, NULL, &out, "export", NULL);
    assert_int_equal(rc, 0);
    return out;
}

static long long count(const char *db, const char *sql)
{
    return sched_sql_int(db, sql);
}

/* Every job done, each with exactly one 'done' attempt. */
static void assert_all_done_once(const char *db, long long n)
{
    assert_int_equal(count(db, "SELECT count(*) FROM jobs"), n);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), n);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts WHERE outcome = 'done'"), n);
    assert_int_equal(count(db, "SELECT count(*) FROM (SELECT job FROM attempts"
                               " WHERE outcome = 'done' GROUP BY job HAVING count(*) > 1)"), 0);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE result IS NULL"), 0);
}

static void test_run_finishes_campaign_and_exports_summary(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "small", 3, "1e-2, 1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=50", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *out;
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "2", NULL), 0);
    assert_non_null(strstr(out, "6 of 6 jobs done"));
    free(out);
    assert_all_done_once(db, 6);
    char *csv = export_csv(db, 0);
    /* header + one row per point, RFC 4180 line ends */
    assert_non_null(strstr(csv, "campaign,method,friction,pressure,p_initial"));
    assert_non_null(strstr(csv, "phi_mean,phi_std,z_mean,z_std,z_all_mean,z_all_std,"
                                "rattler_fraction_mean,rattler_fraction_std,f_slide_mean,f_slide_std"));
    assert_non_null(strstr(csv, "\r\nsmall,I,0.2,0.01,,,,,2.25,0,tri,,20,final,0,3,3,"));
    assert_non_null(strstr(csv, "\r\nsmall,I,0.2,0.001,,,,,2.25,0,tri,,20,final,0,3,3,"));
    int rows = 0;
    for (char *p = csv; (p = strstr(p, "\r\n")); p += 2)
        rows++;
    assert_int_equal(rows, 3);
    free(csv);
    csv = export_csv(db, 1);
    rows = 0;
    for (char *p = csv; (p = strstr(p, "\r\n")); p += 2)
        rows++;
    assert_int_equal(rows, 7);
    free(csv);
    assert_int_equal(sched_gp(db, NULL, &out, "table", NULL), 0);
    assert_non_null(strstr(out, "3/3"));
    assert_non_null(strstr(out, " ± "));
    free(out);
    /* -o writes the same bytes to a file */
    char *file = sched_fmt("%s/out.csv", dir);
    assert_int_equal(sched_gp(db, NULL, NULL, "export", "-o", file, NULL), 0);
    char *a = sched_read(file, NULL), *b = export_csv(db, 0);
    assert_string_equal(a, b);
    free(a);
    free(b);
    sched_rm_rf(dir);
}

static void test_kill9_resume_loses_no_job(void **state)
{
    (void)state;
    char *dir = sched_tmpdir();
    char *db = sched_fmt("%s/killed.db", dir), *ref = sched_fmt("%s/ref.db", dir);
    char *log = sched_fmt("%s/solver.log", dir), *runlog = sched_fmt("%s/run.log", dir);
    char *camp = sched_campaign(dir, "k9", 6, "1e-2, 1e-3", NULL);
    char *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    const char *env[] = {"FAKE_SOLVE_MS=600", log_env, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(ref, NULL, NULL, "submit", camp, NULL), 0);

    unsigned seed = (unsigned)time(NULL);
    printf("kill -9 moments from seed %u\n", seed);
    srand(seed);
    int kills = 0;
    for (int round = 0; round < 12 && kills < 7; round++) {
        if (count(db, "SELECT count(*) FROM jobs WHERE state != 'done'") == 0)
            break;
        char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
        pid_t pid = sched_spawn(argv, env, runlog);
        if (round == 0) {
            /* The first kill comes once a solver has checkpointed, so that at
             * least one resume is certain (a slow build, the sanitized one,
             * can take the whole random delay to start its first solver). */
            char *pattern = sched_fmt("%s.d/*.ckpt", db);
            glob_t g = {0};
            for (int k = 0; k < 1000 && glob(pattern, 0, NULL, &g) != 0; k++) {
                globfree(&g);
                sched_sleep(0.01);
            }
            globfree(&g);
            free(pattern);
        }
        sched_sleep(0.05 + 0.45 * rand() / (double)RAND_MAX);
        /* alternately the whole process group, or the runner alone (its solvers must die too) */
        if (round % 2 == 0)
            killpg(pid, SIGKILL);
        else
            kill(pid, SIGKILL);
        int st = sched_wait(pid);
        if (st == 128 + SIGKILL)
            kills++;
    }
    assert_true(kills >= 5);
    assert_true(count(db, "SELECT count(*) FROM jobs WHERE state = 'done'") < 12);
    char *out;
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "2", NULL), 0);
    free(out);
    assert_int_equal(sched_gp(ref, env, NULL, "run", "-j", "2", NULL), 0);

    assert_all_done_once(db, 12);
    assert_all_done_once(ref, 12);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE owner_pid IS NOT NULL"), 0);
    char *a = export_csv(db, 0), *b = export_csv(ref, 0);
    assert_string_equal(a, b);
    free(a);
    free(b);
    a = export_csv(db, 1);
    b = export_csv(ref, 1);
    assert_string_equal(a, b);
    free(a);
    free(b);
    /* the interrupted jobs continued from their checkpoints, and never two solvers at once */
    assert_true(sched_count_in_file(log, "resume ") >= 1);
    assert_int_equal(sched_count_in_file(log, "OVERLAP"), 0);
    sched_rm_rf(dir);
}

/* Both runners at once, on one database: each job runs exactly once. */
static void test_two_runners_never_run_the_same_job(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *log = sched_fmt("%s/solver.log", dir);
    char *camp = sched_campaign(dir, "two", 8, "1e-2, 1e-3", NULL);
    char *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    const char *env[] = {"FAKE_SOLVE_MS=150", log_env, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
    pid_t a = sched_spawn(argv, env, NULL), b = sched_spawn(argv, env, NULL);
    assert_int_equal(sched_wait(a), 0);
    assert_int_equal(sched_wait(b), 0);
    assert_all_done_once(db, 16);
    /* one "start" per job in the solver log: nothing ran twice */
    assert_int_equal(sched_count_in_file(log, "start "), 16);
    assert_int_equal(sched_count_in_file(log, "OVERLAP"), 0);
    /* and both took part */
    assert_int_equal(count(db, "SELECT count(DISTINCT pid) FROM attempts"), 2);
    sched_rm_rf(dir);
}

/* A runner killed -9 while a second one keeps running: the second reclaims its jobs. */
static void test_dead_runner_jobs_are_reclaimed_by_a_live_one(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "reclaim", 4, "1e-2, 1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=400", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
    pid_t a = sched_spawn(argv, env, NULL);
    /* The kill once the first runner holds a job (a sanitized build on a
     * busy machine may take longer than a fixed delay to claim one, and a
     * runner killed holding nothing leaves nothing to reclaim). */
    char *held = sched_fmt("SELECT count(*) FROM jobs WHERE state = 'running' AND owner_pid = %d", (int)a);
    for (int w = 0; w < 3000 && count(db, held) < 1; w++)
        sched_sleep(0.01);
    assert_true(count(db, held) >= 1);
    pid_t b = sched_spawn(argv, env, NULL);
    sched_sleep(0.1);
    killpg(a, SIGKILL);
    assert_int_equal(sched_wait(a), 128 + SIGKILL);
    assert_int_equal(sched_wait_for(b, 30), 0);
    assert_all_done_once(db, 8);
    /* the dead runner's leases were taken back (not waited out: the lease is 60 s) */
    assert_true(count(db, "SELECT count(*) FROM attempts WHERE outcome = 'abandoned'"
                          " AND error = 'runner process is gone'") >= 1);
    sched_rm_rf(dir);
}

static void test_crashing_or_hanging_job_fails_with_stderr_tail_and_does_not_block(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "bad", 6, "1e-3",
                                "\"max_attempts\": 2, \"time_limit\": 60, \"task_time_limit\": 1.5");
    const char *env[] = {"FAKE_SOLVE_MS=100", "FAKE_SOLVE_CRASH_SEEDS=2", "FAKE_SOLVE_HANG_SEEDS=3",
                         "FAKE_SOLVE_FAIL_SEEDS=4", "FAKE_SOLVE_CRASH_ONCE_SEEDS=5",
                         "FAKE_SOLVE_REJECT_SEEDS=6", "GRANPACK_KILL_GRACE=0.3", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *out;
    /* one worker: the hang must not hold up the jobs behind it */
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "1", NULL), 1);
    free(out);
    char *s;
    /* seed 1 and the crash-once seed 5 are done */
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_int_equal(count(db, "SELECT state = 'done' FROM jobs WHERE seed = 5"), 1);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts a JOIN jobs j ON j.id = a.job"
                               " WHERE j.seed = 5"), 2);
    /* crash: failed after two attempts, signal and stderr tail kept */
    assert_int_equal(count(db, "SELECT failures FROM jobs WHERE seed = 2 AND state = 'failed'"), 2);
    assert_int_equal(count(db, "SELECT signal FROM jobs WHERE seed = 2"), SIGABRT);
    s = sched_sql_text(db, "SELECT stderr_tail FROM jobs WHERE seed = 2");
    assert_non_null(strstr(s, "crashing on purpose"));
    free(s);
    s = sched_sql_text(db, "SELECT error FROM jobs WHERE seed = 2");
    assert_non_null(strstr(s, "crashed: killed by signal 6"));
    free(s);
    /* hang (ignores SIGTERM, no checkpoint progress): stopped at the task's
     * time limit, twice, each a failed attempt */
    assert_int_equal(count(db, "SELECT failures FROM jobs WHERE seed = 3 AND state = 'failed'"), 2);
    s = sched_sql_text(db, "SELECT error FROM jobs WHERE seed = 3");
    assert_non_null(strstr(s, "time limit of 1.5 s exceeded"));
    assert_non_null(strstr(s, "without a newer checkpoint"));
    free(s);
    /* exit 1 with a result of status "error": its message is the job's error */
    s = sched_sql_text(db, "SELECT error FROM jobs WHERE seed = 4 AND state = 'failed'");
    assert_non_null(s);
    assert_non_null(strstr(s, "did not jam within max_time"));
    free(s);
    /* exit 2 (bad job): failed at once, no retry */
    assert_int_equal(count(db, "SELECT failures FROM jobs WHERE seed = 6 AND state = 'failed'"), 1);
    sched_gp_says(db, 0, "failed: job", "status", NULL);
    sched_gp_says(db, 0, "\"failed\":\t4", "status", "--json", NULL);
    /* retry requeues the four failed jobs with a fresh count */
    sched_gp_says(db, 0, "requeued 4 jobs", "retry", NULL);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE state = 'queued' AND failures = 0"), 4);
    sched_rm_rf(dir);
}

static void test_sigterm_checkpoints_running_solvers_and_requeues(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *log = sched_fmt("%s/solver.log", dir), *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    char *camp = sched_campaign(dir, "term", 2, "1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=4000", log_env, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
    pid_t pid = sched_spawn(argv, env, NULL);
    sched_sleep(1.0);
    kill(pid, SIGTERM);
    assert_int_equal(sched_wait_for(pid, 5), 128 + SIGTERM);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 2);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts WHERE outcome = 'interrupted'"), 2);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE failures > 0"), 0);
    assert_int_equal(sched_count_in_file(log, "interrupted "), 2);
    /* resumed: continues from the checkpoint, finishes well under the full 4 s */
    const char *fast[] = {"FAKE_SOLVE_MS=4000", log_env, NULL};
    assert_int_equal(sched_gp(db, fast, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_count_in_file(log, "resume "), 2);
    assert_all_done_once(db, 2);
    sched_rm_rf(dir);
}

/* "RUNNING MOST" of the fake solvers' FAKE_SOLVE_THREADS_FILE: the threads
 * running at the end (0) and the most that ever ran at once. */
static void threads_counted(const char *file, long *running, long *most)
{
    char *t = sched_read(file, NULL);
    assert_non_null(t);
    assert_int_equal(sscanf(t, "%ld %ld", running, most), 2);
    free(t);
}

/* Attempts whose [started, finished] overlap another's. */
static long long overlapping_attempts(const char *db)
{
    return count(db, "SELECT count(*) FROM attempts a JOIN attempts b ON a.id < b.id"
                     " WHERE a.started < b.finished AND b.started < a.finished");
}

static void test_cores_bound_the_threads_running_at_once(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *wide = sched_fmt("%s/w.db", dir);
    char *ref = sched_fmt("%s/ref.db", dir), *file = sched_fmt("%s/threads", dir);
    char *log = sched_fmt("%s/solver.log", dir), *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    char *file_env = sched_fmt("FAKE_SOLVE_THREADS_FILE=%s", file);
    const char *env[] = {"FAKE_SOLVE_MS=300", log_env, file_env, NULL};
    char *camp = sched_submit_campaign(db, NULL, dir, "wide", 2, "1e-2, 1e-3", "\"threads\": 2");
    assert_int_equal(sched_gp(wide, NULL, NULL, "submit", camp, NULL), 0);
    char *out;
    /* two cores, jobs of two threads: one at a time (-j defaults to cores / threads) */
    assert_int_equal(sched_gp(db, env, &out, "run", "--cores", "2", NULL), 0);
    assert_non_null(strstr(out, "4 of 4 jobs done"));
    free(out);
    assert_all_done_once(db, 4);
    long running, most;
    threads_counted(file, &running, &most);
    assert_int_equal(running, 0);
    assert_int_equal(most, 2);
    assert_int_equal(overlapping_attempts(db), 0);
    assert_int_equal(sched_count_in_file(log, "threads 2 "), 4); /* each solver got --threads 2 */
    assert_int_equal(sched_count_in_file(log, "threads 1 "), 0);
    /* four cores: two at once */
    unlink(file);
    assert_int_equal(sched_gp(wide, env, NULL, "run", "--cores", "4", NULL), 0);
    assert_all_done_once(wide, 4);
    threads_counted(file, &running, &most);
    assert_int_equal(most, 4);
    assert_true(overlapping_attempts(wide) > 0);
    /* the thread count is in no table or CSV: the same campaign at one thread exports the same */
    char *one = sched_campaign(dir, "wide", 2, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(ref, NULL, NULL, "submit", one, NULL), 0);
    const char *plain[] = {"FAKE_SOLVE_MS=20", NULL};
    assert_int_equal(sched_gp(ref, plain, NULL, "run", NULL), 0);
    for (int per_job = 0; per_job < 2; per_job++) {
        char *a = export_csv(db, per_job), *b = export_csv(ref, per_job);
        assert_string_equal(a, b);
        free(a);
        free(b);
    }
    char *ta, *tb;
    assert_int_equal(sched_gp(db, NULL, &ta, "table", NULL), 0);
    assert_int_equal(sched_gp(ref, NULL, &tb, "table", NULL), 0);
    assert_string_equal(ta, tb);
    free(ta);
    free(tb);
    /* while the results record the threads each run used */
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE json_extract(result, '$.threads') = 2"), 4);
    sched_rm_rf(dir);
    free(dir), free(db), free(wide), free(ref), free(file), free(log), free(log_env), free(file_env);
    free(camp), free(one);
}

/* -j 3 of two-thread jobs on two cores: said at the start, and the cores win. */
static void test_jobs_times_threads_beyond_cores_runs_what_fits_and_says_so(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *file = sched_fmt("%s/threads", dir);
    char *file_env = sched_fmt("FAKE_SOLVE_THREADS_FILE=%s", file);
    const char *env[] = {"FAKE_SOLVE_MS=200", file_env, NULL};
    char *wide = sched_campaign(dir, "two", 2, "1e-2", "\"threads\": 2");
    char *narrow = sched_campaign(dir, "one", 3, "1e-2", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", wide, NULL), 0);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", narrow, NULL), 0);
    char *out;
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "3", "--cores", "3", NULL), 0);
    if (!strstr(out, "-j 3 x 2 threads (campaign two) is more than --cores 3: at most 1 such solvers at once"))
        fail_msg("no note: %s", out);
    free(out);
    assert_all_done_once(db, 5);
    long running, most;
    threads_counted(file, &running, &most);
    assert_int_equal(running, 0);
    assert_true(most <= 3); /* a two-thread job and a one-thread job at most */
    assert_true(most >= 2);
    sched_rm_rf(dir);
    free(dir), free(db), free(file), free(file_env), free(wide), free(narrow);
}

static void assert_run_refused(const char *db, const char *needle, ...);

/* threads "auto": each job's threads by its size (gp_threads_auto), at
 * most the runner's cores; run --threads overrides any campaign's. */
static void test_threads_auto_by_size_and_run_threads_override(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *db2 = sched_fmt("%s/h.db", dir);
    char *log = sched_fmt("%s/solver.log", dir), *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    char *file = sched_fmt("%s/threads", dir), *file_env = sched_fmt("FAKE_SOLVE_THREADS_FILE=%s", file);
    char *camp = sched_fmt("%s/auto.json", dir);
    /* 20 spheres: one thread; 3000: 3000 / 1024 = 2; 9000: 8, at most the 4 cores */
    sched_write(camp, "{\"name\": \"auto\", \"n_particles\": [20, 3000, 9000], \"seeds\": 1,"
                      " \"friction\": [0.2], \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0],"
                      " \"stress\": [\"tri\"]}, \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}],"
                      " \"threads\": \"auto\"}");
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db2, NULL, NULL, "submit", camp, NULL), 0);
    sched_gp_says(db, 0, "threads auto", "show", "1", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=200", log_env, file_env, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "run", "--cores", "4", "-j", "1", NULL), 0);
    assert_all_done_once(db, 3);
    assert_int_equal(sched_count_in_file(log, "threads 1 "), 1);
    assert_int_equal(sched_count_in_file(log, "threads 2 "), 1);
    assert_int_equal(sched_count_in_file(log, "threads 4 "), 1);
    long running, most;
    threads_counted(file, &running, &most);
    assert_true(most <= 4);
    /* run --threads 3: every job on 3, the campaign's auto notwithstanding */
    unlink(log);
    assert_int_equal(sched_gp(db2, env, NULL, "run", "--cores", "4", "--threads", "3", NULL), 0);
    assert_all_done_once(db2, 3);
    assert_int_equal(sched_count_in_file(log, "threads 3 "), 3);
    threads_counted(file, &running, &most);
    assert_true(most <= 4); /* one three-thread job at a time on four cores */
    /* more than the cores, or not a count: refused before anything runs */
    assert_run_refused(db2, "granpack run: --threads 5 is more than --cores 4", "--cores", "4", "--threads", "5",
                       NULL);
    assert_run_refused(db2, "--threads wants a whole number from 1 to 256 or auto", "--threads", "two", NULL);
    sched_rm_rf(dir);
    free(dir), free(db), free(db2), free(log), free(log_env), free(file), free(file_env), free(camp);
}

/* A one-line error, exit 2. */
static void assert_run_refused(const char *db, const char *needle, ...)
{
    char *argv[16] = {SCHED_GRANPACK, "--db", (char *)db, "run"};
    va_list ap;
    va_start(ap, needle);
    sched_add_args(argv, 4, 16, ap);
    va_end(ap);
    char *out;
    int rc = sched_run(argv, NULL, &out);
    if (rc != 2 || !strstr(out, needle) || strchr(out, '\n') != out + strlen(out) - 1)
        fail_msg("exit %d, wanted 2 and one line with \"%s\": %s", rc, needle, out);
    free(out);
}

static void test_job_of_more_threads_than_cores_is_refused_before_anything_runs(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *log = sched_fmt("%s/solver.log", dir);
    char *camp = sched_submit_campaign(db, NULL, dir, "big", 2, "1e-2", "\"threads\": 4");
    setenv("FAKE_SOLVE_LOG", log, 1);
    assert_run_refused(db, "granpack run: campaign big runs 4 threads per job, more than --cores 2",
                       "--cores", "2", NULL);
    assert_run_refused(db, "--cores wants a whole number", "--cores", "0", NULL);
    assert_run_refused(db, "--cores wants a whole number", "--cores", "many", NULL);
    assert_run_refused(db, "--cores is for the local backend", "--backend", "slurm", "--cores", "4", NULL);
    unsetenv("FAKE_SOLVE_LOG");
    assert_false(sched_exists(log)); /* no solver started */
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 2);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts"), 0);
    /* with the cores it asks for, it runs */
    const char *env[] = {"FAKE_SOLVE_MS=20", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "run", "--cores", "4", NULL), 0);
    assert_all_done_once(db, 2);
    sched_rm_rf(dir);
    free(dir), free(db), free(log), free(camp);
}

static void test_cancel_stops_running_jobs_at_the_next_heartbeat(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "cancel", 4, "1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=20000", "GRANPACK_LEASE_SECONDS=2", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "-j", "2", NULL};
    pid_t pid = sched_spawn(argv, env, NULL);
    sched_sleep(0.5);
    sched_gp_says(db, 0, "cancelled 4 jobs", "cancel", "--campaign", "cancel", NULL);
    /* heartbeat every lease/4 = 0.5 s: the runner stops its solvers and ends */
    assert_int_equal(sched_wait_for(pid, 5), 0);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE state = 'cancelled'"), 4);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts"), 0);
    assert_int_equal(sched_gp(db, NULL, NULL, "cancel", NULL), 2); /* says which jobs, or refuses */
    sched_rm_rf(dir);
}

/* A job needing about 2.8 times its task_time_limit, on the local backend:
 * each attempt stops at its deadline with a checkpoint (exit 75), is
 * continued (not a failure), and the chain of 3 or 4 ends with the numbers
 * of the uninterrupted run bit for bit. */
static void test_job_longer_than_its_task_time_limit_finishes_as_a_chain(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *ref = sched_fmt("%s/ref.db", dir), *db = sched_fmt("%s/g.db", dir);
    double wall = sched_chain_reference(dir, ref);
    char *limits = sched_chain_limits(wall);
    char *camp = sched_chain_campaign(dir, "chain", limits);
    const char *env[] = {"GRANPACK_SOLVE=" SCHED_CHAIN_SOLVER, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *out;
    int rc = sched_gp(db, env, &out, "run", NULL);
    if (rc != 0 || !strstr(out, "continued"))
        fail_msg("exit %d: %s", rc, out);
    free(out);
    printf("  reference %.2f s, %s\n", wall, limits);
    sched_chain_assert(db, ref);
    /* the solver was told its deadline and said it stopped there */
    char *tail = sched_sql_text(db, "SELECT stderr_tail FROM attempts WHERE outcome = 'continued'");
    assert_non_null(strstr(tail, "before the deadline"));
    free(tail);
    /* granpack show lists the chain */
    assert_int_equal(sched_gp(db, NULL, &out, "show", "1", NULL), 0);
    assert_non_null(strstr(out, "continued"));
    assert_non_null(strstr(out, "\"n_particles\""));
    free(out);
    sched_rm_rf(dir);
    free(dir), free(ref), free(db), free(limits), free(camp);
}

/* A job's attempts share its time_limit: a hanging solver (it ignores its
 * deadline and SIGTERM and leaves no checkpoint progress) is killed at its
 * task limit, a failed attempt; the next attempt gets only what is left of
 * the job's time, is killed at that too, and the job fails for good (out of
 * time) with attempts to spare.  Retried without a larger time_limit, it
 * fails again at once, without starting a solver. */
static void test_job_that_used_its_time_limit_fails_out_of_time(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *log = sched_fmt("%s/s.log", dir);
    char *camp = sched_campaign(dir, "slow", 1, "1e-3",
                                "\"max_attempts\": 5, \"time_limit\": 1.5, \"task_time_limit\": 1");
    char *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    const char *env[] = {"FAKE_SOLVE_HANG_SEEDS=1", "GRANPACK_KILL_GRACE=0.2", log_env, NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    char *out;
    assert_int_equal(sched_gp(db, env, &out, "run", NULL), 1);
    free(out);
    assert_int_equal(count(db, "SELECT state = 'failed' AND failures = 2 FROM jobs"), 1);
    char *s = sched_sql_text(db, "SELECT group_concat(outcome, ' ') FROM (SELECT outcome FROM attempts"
                                 " ORDER BY id)");
    assert_string_equal(s, "failed out_of_time");
    free(s);
    s = sched_sql_text(db, "SELECT error FROM jobs");
    assert_non_null(strstr(s, "job time limit of 1.5 s reached"));
    free(s);
    /* the solver was given its deadline: the task's limit, then what was left */
    assert_int_equal(sched_count_in_file(log, "deadline 1.000"), 1);
    assert_int_equal(sched_count_in_file(log, "start"), 2);
    assert_int_equal(sched_gp(db, NULL, NULL, "retry", NULL), 0);
    assert_int_equal(sched_gp(db, env, &out, "run", NULL), 1);
    assert_non_null(strstr(out, "job time limit of 1.5 s reached"));
    free(out);
    assert_int_equal(sched_count_in_file(log, "start"), 2);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts WHERE outcome = 'out_of_time'"), 2);
    sched_rm_rf(dir);
    free(dir), free(db), free(log), free(camp), free(log_env);
}

/* task_time_limit is an execution setting: submitting the campaign again
 * with only it changed adds, changes and requeues no job; more than
 * time_limit is a one-line error naming it (exit 2, nothing changed).
 * granpack show says the limits, and refuses a bad or unknown job id. */
static void test_task_time_limit_is_an_execution_setting_shown_by_show(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *c1 = sched_campaign(dir, "sweep", 2, "1e-2", NULL), *out;
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", c1, NULL), 0);
    static const char rows[] = "SELECT group_concat(id || ' ' || key || ' ' || job || ' ' || state, char(10))"
                               " FROM (SELECT * FROM jobs ORDER BY id)";
    char *before = sched_sql_text(db, rows);
    char *c2 = sched_campaign(dir, "sweep", 2, "1e-2", "\"time_limit\": 1000, \"task_time_limit\": 100");
    sched_gp_says(db, 0, "0 new", "submit", c2, NULL);
    char *after = sched_sql_text(db, rows);
    assert_string_equal(before, after);
    assert_null(strstr(after, "task_time_limit"));
    assert_int_equal(count(db, "SELECT task_time_limit = 100 AND time_limit = 1000 FROM campaigns"), 1);
    char *c3 = sched_campaign(dir, "sweep", 2, "1e-2", "\"time_limit\": 10, \"task_time_limit\": 100");
    assert_int_equal(sched_gp(db, NULL, &out, "submit", c3, NULL), 2);
    assert_non_null(strstr(out, "$.task_time_limit: must not exceed time_limit"));
    assert_true(strchr(out, '\n') == out + strlen(out) - 1);
    free(out);
    assert_int_equal(count(db, "SELECT task_time_limit = 100 AND time_limit = 1000 FROM campaigns"), 1);
    assert_int_equal(sched_gp(db, NULL, &out, "show", "2", NULL), 0);
    assert_non_null(strstr(out, "time_limit 1000 s (the job), task_time_limit 100 s"));
    assert_non_null(strstr(out, "seed 2, queued"));
    assert_non_null(strstr(out, "0 attempts"));
    free(out);
    const char *bad[] = {"99", "0", "x", "2x", NULL};
    for (int k = 0; bad[k]; k++) {
        assert_int_equal(sched_gp(db, NULL, &out, "show", bad[k], NULL), 2);
        assert_true(strchr(out, '\n') == out + strlen(out) - 1); /* one line */
        free(out);
    }
    assert_int_equal(sched_gp(db, NULL, &out, "show", "1", "2", NULL), 2);
    free(out);
    sched_rm_rf(dir);
    free(dir), free(db), free(c1), free(c2), free(c3), free(before), free(after);
}

/* Issue 14: a solver killed by SIGKILL (the OOM killer, a node going
 * away) may do better next time: retried, and done on its second attempt. */
static void test_solver_killed_by_sigkill_is_retried(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "oom", 2, "1e-3", "\"max_attempts\": 3");
    const char *env[] = {"FAKE_SOLVE_MS=50", "FAKE_SOLVE_CRASH_ONCE_SEEDS=2", "FAKE_SOLVE_CRASH_SIGNAL=9", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    assert_int_equal(count(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts a JOIN jobs j ON j.id = a.job WHERE j.seed = 2"
                               " AND a.outcome = 'failed' AND a.signal = 9"), 1);
    assert_int_equal(count(db, "SELECT count(*) FROM attempts a JOIN jobs j ON j.id = a.job WHERE j.seed = 2"), 2);
    sched_done(dir, camp, db);
}

static int occurrences(const char *text, const char *needle)
{
    int n = 0;
    for (const char *p = text; (p = strstr(p, needle)); p += strlen(needle))
        n++;
    return n;
}

/* Issue 14: show JOB prints every attempt with the end of its stderr, the
 * states of the result and (with --json) all of it as one object. */
static void test_show_prints_attempts_stderr_and_states(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "look", 2, "1e-3", "\"max_attempts\": 2");
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_FAIL_SEEDS=2", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    sched_gp(db, env, NULL, "run", NULL);
    char *out;
    long long failed = count(db, "SELECT id FROM jobs WHERE seed = 2"), done = count(db, "SELECT id FROM jobs WHERE seed = 1");
    char *id = sched_fmt("%lld", failed);
    assert_int_equal(sched_gp(db, NULL, &out, "show", id, NULL), 0);
    assert_int_equal(occurrences(out, "     stderr: fake_solve: failing on purpose"), 2);
    free(out);
    free(id);
    id = sched_fmt("%lld", done);
    assert_int_equal(sched_gp(db, NULL, &out, "show", id, NULL), 0);
    assert_non_null(strstr(out, "\nstate "));
    assert_non_null(strstr(out, "\nfinal "));
    free(out);
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--json", id, NULL), 0);
    cJSON *o = cJSON_Parse(out);
    assert_non_null(o);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(o, "attempts")), 1);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(o, "states")),
                     count(db, "SELECT count(*) FROM states s JOIN jobs j ON j.id = s.job WHERE j.seed = 1"));
    assert_string_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(o, "job"), "state")->valuestring, "done");
    assert_int_equal((int)cJSON_GetObjectItem(cJSON_GetObjectItem(o, "parameters"), "seed")->valuedouble, 1);
    cJSON_Delete(o);
    sched_done(dir, out, id, db, camp);
}

GP_TEST_MAIN("sched_run", NULL, NULL,
             cmocka_unit_test(test_run_finishes_campaign_and_exports_summary),
             cmocka_unit_test(test_kill9_resume_loses_no_job),
             cmocka_unit_test(test_two_runners_never_run_the_same_job),
             cmocka_unit_test(test_dead_runner_jobs_are_reclaimed_by_a_live_one),
             cmocka_unit_test(test_crashing_or_hanging_job_fails_with_stderr_tail_and_does_not_block),
             cmocka_unit_test(test_sigterm_checkpoints_running_solvers_and_requeues),
             cmocka_unit_test(test_cancel_stops_running_jobs_at_the_next_heartbeat),
             cmocka_unit_test(test_cores_bound_the_threads_running_at_once),
             cmocka_unit_test(test_jobs_times_threads_beyond_cores_runs_what_fits_and_says_so),
             cmocka_unit_test(test_job_of_more_threads_than_cores_is_refused_before_anything_runs),
             cmocka_unit_test(test_threads_auto_by_size_and_run_threads_override),
             cmocka_unit_test(test_job_longer_than_its_task_time_limit_finishes_as_a_chain),
             cmocka_unit_test(test_job_that_used_its_time_limit_fails_out_of_time),
             cmocka_unit_test(test_task_time_limit_is_an_execution_setting_shown_by_show),
             cmocka_unit_test(test_solver_killed_by_sigkill_is_retried),
             cmocka_unit_test(test_show_prints_attempts_stderr_and_states))
