/* test_sched_slurm.c: granpack run --backend slurm on a real one-node Slurm
 * cluster (tests/slurm/start-cluster.sh: munged, slurmctld, slurmd and
 * slurmrestd on 127.0.0.1, MaxArraySize 5).  The cluster of .ci/run is used
 * when its environment is exported (SLURM_CONF, SLURM_JWT, GP_SLURM_REST);
 * otherwise these tests start their own and stop it at the end.  They skip
 * only when Slurm is not installed.
 *
 * sbatch and squeue are called through logging shims put first in PATH, so
 * the tests count submissions and polls. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "run/slurm.h"
#include "test_sched_chain.h"
#include "test_sched_util.h"

#define REAL_SOLVER GP_BUILD_DIR "/granpack-solve"
#define POLL "GRANPACK_SLURM_POLL_SECONDS=0.5"

static int have_slurm;
static char *own_cluster; /* the directory of the cluster these tests started, or NULL */
static char *shims;       /* directory of the sbatch and squeue shims */
static char *path_env;    /* "PATH=shims:..." */

/* Whether `cmd` is an executable in PATH or the sbin directories. */
static int installed(const char *cmd)
{
    char *p = sched_fmt("%s:/usr/sbin:/sbin", getenv("PATH") ? getenv("PATH") : "/usr/bin");
    int found = 0;
    for (char *d = strtok(p, ":"); d && !found; d = strtok(NULL, ":")) {
        char *f = sched_fmt("%s/%s", d, cmd);
        found = access(f, X_OK) == 0;
        free(f);
    }
    free(p);
    return found;
}

/* Exports the "export KEY=VALUE" lines of the cluster's env file. */
static int load_env(const char *file)
{
    char *text = sched_read(file, NULL);
    if (!text)
        return -1;
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
        char *eq = strchr(line, '=');
        if (strncmp(line, "export ", 7) != 0 || !eq)
            continue;
        *eq = '\0';
        setenv(line + 7, eq + 1, 1);
    }
    free(text);
    return 0;
}

/* A shim that logs its arguments to SHIMS/NAME.log, then runs the real one. */
static void write_shim(const char *name)
{
    char *real = NULL;
    char *p = strdup(getenv("PATH"));
    for (char *d = strtok(p, ":"); d && !real; d = strtok(NULL, ":")) {
        char *f = sched_fmt("%s/%s", d, name);
        if (strcmp(d, shims) != 0 && access(f, X_OK) == 0)
            real = f;
        else
            free(f);
    }
    free(p);
    assert_non_null(real);
    char *path = sched_fmt("%s/%s", shims, name);
    char *text = sched_fmt("#!/bin/sh\necho \"$*\" >>%s/%s.log\nexec %s \"$@\"\n", shims, name, real);
    sched_write(path, text);
    chmod(path, 0755);
    free(real);
    free(path);
    free(text);
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cluster_up(void)
{
    char *argv[] = {"/usr/bin/env", "squeue", "--me", "-h", NULL};
    return sched_run(argv, NULL, NULL) == 0;
}

static int setup(void **state)
{
    (void)state;
    if (!installed("sbatch") || !installed("slurmctld") || !installed("munged") ||
        !installed("slurmrestd")) {
        fprintf(stderr, "SKIPPED: Slurm is not installed (apt-get install slurm-wlm munge "
                        "slurmrestd slurm-wlm-jwt-plugin)\n");
        return 0;
    }
    have_slurm = 1;
    if (!getenv("SLURM_CONF") || !getenv("SLURM_JWT") || !getenv("GP_SLURM_REST") || !cluster_up()) {
        own_cluster = sched_tmpdir();
        char *argv[] = {"/bin/bash", "tests/slurm/start-cluster.sh", own_cluster, NULL};
        char *out = NULL;
        int rc = sched_run(argv, NULL, &out);
        char *env = sched_fmt("%s/env", own_cluster);
        if (rc != 0 || load_env(env) != 0) {
            fprintf(stderr, "cannot start a Slurm cluster (exit %d): %s\n", rc, out ? out : "");
            free(out);
            free(env);
            return -1;
        }
        free(out);
        free(env);
    }
    shims = sched_tmpdir();
    chmod(shims, 0755);
    path_env = sched_fmt("PATH=%s:%s", shims, getenv("PATH"));
    setenv("PATH", path_env + 5, 1);
    write_shim("sbatch");
    write_shim("squeue");
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    if (own_cluster) {
        char *argv[] = {"/bin/bash", "tests/slurm/stop-cluster.sh", own_cluster, NULL};
        sched_run(argv, NULL, NULL);
        sched_rm_rf(own_cluster);
    }
    if (shims)
        sched_rm_rf(shims);
    return 0;
}

/* After each test: whatever a failed test left in the cluster goes (it is
 * this user's test cluster), so that it cannot hold the next test's CPUs. */
static int cancel_leftovers(void **state)
{
    (void)state;
    if (!have_slurm)
        return 0;
    char *scancel[] = {"/usr/bin/env", "scancel", "--me", NULL};
    char *live[] = {"/usr/bin/env", "squeue", "--me", "-h", "-t", "pending,running,completing", NULL};
    sched_run(scancel, NULL, NULL);
    for (int t = 0; t < 300; t++) {
        char *out = NULL;
        sched_run(live, NULL, &out);
        int empty = !out || !out[0];
        free(out);
        if (empty)
            break;
        sched_sleep(0.1);
    }
    return 0;
}

#define SKIP_WITHOUT_SLURM()                                                                       \
    do {                                                                                           \
        if (!have_slurm) {                                                                         \
            fprintf(stderr, "SKIPPED: Slurm is not installed\n");                                 \
            skip();                                                                                \
        }                                                                                          \
    } while (0)

#define MAX_ARGS 24

/* build/granpack --db DB ARGS... (NULL-terminated) with env settings. */
static int gp(const char *db, const char *const *env, char **out, ...)
{
    char *argv[MAX_ARGS] = {SCHED_GRANPACK, "--db", (char *)db};
    va_list ap;
    va_start(ap, out);
    sched_add_args(argv, 3, MAX_ARGS, ap);
    va_end(ap);
    return sched_run(argv, env, out);
}

static char *export_csv(const char *db, const char *how)
{
    char *out = NULL;
    assert_int_equal(gp(db, NULL, &out, "export", how, NULL), 0);
    return out;
}

static long long sql(const char *db, const char *q)
{
    return sched_sql_int(db, q);
}

/* Lines in the shim log of `name` since the test truncated it, containing `needle`. */
static int shim_calls(const char *name, const char *needle)
{
    char *log = sched_fmt("%s/%s.log", shims, name);
    char *text = sched_read(log, NULL);
    int n = 0;
    for (char *line = text ? strtok(text, "\n") : NULL; line; line = strtok(NULL, "\n"))
        n += !needle || strstr(line, needle) != NULL;
    free(text);
    free(log);
    return n;
}

static void reset_shim_logs(void)
{
    const char *names[] = {"sbatch", "squeue"};
    for (int i = 0; i < 2; i++) {
        char *log = sched_fmt("%s/%s.log", shims, names[i]);
        unlink(log);
        free(log);
    }
}

/* Every job done once, each attempt with the Slurm ids of its task. */
static void assert_all_done_once_with_slurm_ids(const char *db, long long n)
{
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), n);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE outcome = 'done'"), n);
    assert_int_equal(sql(db, "SELECT count(DISTINCT job) FROM attempts WHERE outcome = 'done'"), n);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE slurm_job_id IS NULL"
                             " OR slurm_array_index IS NULL"), 0);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts a JOIN slurm_tasks t ON t.job = a.job"
                             " AND t.array_job_id = a.slurm_job_id"
                             " AND t.array_index = a.slurm_array_index WHERE a.outcome = 'done'"), n);
    assert_int_equal(sql(db, "SELECT count(*) FROM slurm_tasks WHERE ended IS NULL"), 0);
}

/* A campaign of 20-particle method-I jobs for the fake solver. */
static char *small_campaign(const char *dir, const char *name, int seeds, const char *extra)
{
    return sched_campaign(dir, name, seeds, "1e-2, 1e-3", extra);
}

static void test_schema_v1_database_is_migrated_in_place(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = small_campaign(dir, "old", 1, NULL);
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    /* Take it back to what granpack wrote before the Slurm backend (schema 1),
     * before threads (schema 3), solver revisions (schema 4), chains of
     * tasks (schema 5) and points as JSON (schema 6), which had no view
     * `results` either (it reads the columns dropped here). */
    sched_sql_exec(db, "DROP VIEW results;"
                   "DROP INDEX slurm_tasks_active; DROP TABLE slurm_tasks;"
                   "ALTER TABLE attempts DROP COLUMN slurm_job_id;"
                   "ALTER TABLE attempts DROP COLUMN slurm_array_index;"
                   "ALTER TABLE attempts DROP COLUMN slurm_state;"
                   "ALTER TABLE campaigns DROP COLUMN threads;"
                   "ALTER TABLE campaigns DROP COLUMN task_time_limit;"
                   "ALTER TABLE attempts DROP COLUMN node;"
                   "ALTER TABLE attempts DROP COLUMN checkpoint_steps;"
                   "ALTER TABLE attempts DROP COLUMN solver_revision;"
                   "ALTER TABLE points DROP COLUMN axes;"
                   "PRAGMA user_version = 1;");
    assert_int_equal(sql(db, "SELECT count(*) FROM pragma_table_info('attempts')"
                             " WHERE name LIKE 'slurm%'"), 0);
    const char *env[] = {"FAKE_SOLVE_MS=20", NULL};
    char *out;
    assert_int_equal(gp(db, env, &out, "run", "-j", "2", NULL), 0);
    assert_non_null(strstr(out, "2 of 2 jobs done"));
    free(out);
    assert_int_equal(sql(db, "PRAGMA user_version"), 11);
    /* version 6: the point's JSON, from its columns */
    assert_int_equal(sql(db, "SELECT count(*) FROM points WHERE json_extract(axes, '$.method') = 'I'"
                             " AND json_extract(axes, '$.pressure') = pressure"), 2);
    assert_int_equal(sql(db, "SELECT threads FROM campaigns"), 1); /* version 3: one thread, as before */
    /* version 5: no task_time_limit (a task may take all of time_limit, as before) */
    assert_int_equal(sql(db, "SELECT task_time_limit IS NULL FROM campaigns"), 1);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE node IS NOT NULL"), 2);
    /* version 4: the revision fake_solve names */
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE solver_revision = 'fake-solve'"), 2);
    assert_int_equal(sql(db, "SELECT count(*) FROM pragma_table_info('attempts')"
                             " WHERE name LIKE 'slurm%'"), 3);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE slurm_job_id IS NULL"), 2);
    assert_int_equal(sql(db, "SELECT count(*) FROM slurm_tasks"), 0);
    sched_done(dir, db, camp);
}

/* A one-line error and exit 2. */
static void assert_usage_error(const char *db, const char *const *env, const char *needle, ...)
{
    char *argv[MAX_ARGS] = {SCHED_GRANPACK, "--db", (char *)db, "run"};
    va_list ap;
    va_start(ap, needle);
    sched_add_args(argv, 4, MAX_ARGS, ap);
    va_end(ap);
    char *out;
    int rc = sched_run(argv, env, &out);
    if (rc != 2 || !strstr(out, needle) || strchr(out, '\n') != out + strlen(out) - 1)
        fail_msg("%s ...: exit %d, wanted 2 and one line with \"%s\": %s", argv[4], rc, needle, out);
    free(out);
}

static void test_bad_slurm_options_are_one_line_usage_errors(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = small_campaign(dir, "opts", 1, NULL);
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    const char *no_token[] = {"SLURM_JWT=", NULL};
    assert_usage_error(db, NULL, "--backend wants local or slurm", "--backend", "pbs", NULL);
    assert_usage_error(db, NULL, "--max-array wants a whole number", "--backend", "slurm",
                       "--max-array", "0", NULL);
    assert_usage_error(db, NULL, "--throttle wants a whole number", "--backend", "slurm",
                       "--throttle", "two", NULL);
    assert_usage_error(db, NULL, "--partition wants a partition name", "--backend", "slurm",
                       "--partition", "", NULL);
    assert_usage_error(db, NULL, "--slurm-rest wants an http:// or https:// URL", "--slurm-rest",
                       "127.0.0.1:6820", NULL);
    assert_usage_error(db, no_token, "--slurm-rest needs a token in SLURM_JWT", "--slurm-rest",
                       "http://127.0.0.1:6820", NULL);
    assert_usage_error(db, NULL, "--partition is for --backend slurm", "--partition", "debug", NULL);
    assert_usage_error(db, NULL, "--throttle is for --backend slurm", "--backend", "local",
                       "--throttle", "2", NULL);
    assert_usage_error(db, NULL, "-j is for the local backend", "--backend", "slurm", "-j", "2", NULL);
    assert_usage_error(db, NULL, "--cores is for the local backend", "--backend", "slurm", "--cores", "2", NULL);
    assert_usage_error(db, NULL, "--notify wants an http:// or https:// URL", "--notify",
                       "mailto:me", NULL);
    /* nothing ran */
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 2);
    char *out;
    assert_int_equal(gp(db, NULL, &out, "run", "--help", NULL), 0);
    const char *opts[] = {"--backend", "--partition", "--max-array", "--throttle", "--workdir",
                          "--slurm-rest", "--notify", "SLURM_JWT"};
    for (size_t i = 0; i < sizeof opts / sizeof opts[0]; i++)
        if (!strstr(out, opts[i]))
            fail_msg("granpack run --help does not mention %s", opts[i]);
    sched_done(dir, out, db, camp);
}

/* granpack run ARGS... on campaigns/demo.json's database with the real solver. */
static int run_demo(const char *db, char **out, ...)
{
    const char *env[] = {"GRANPACK_SOLVE=" REAL_SOLVER, POLL, NULL};
    char *argv[MAX_ARGS] = {SCHED_GRANPACK, "--db", (char *)db, "run"};
    va_list ap;
    va_start(ap, out);
    sched_add_args(argv, 4, MAX_ARGS, ap);
    va_end(ap);
    return sched_run(argv, env, out);
}

static void test_demo_campaign_through_sbatch_and_slurmrestd_matches_local(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    if (access(REAL_SOLVER, X_OK) != 0)
        fail_msg("%s is not built", REAL_SOLVER);
    char *dir = sched_tmpdir();
    char *local = sched_fmt("%s/local.db", dir), *sb = sched_fmt("%s/sbatch.db", dir);
    char *rest = sched_fmt("%s/rest.db", dir), *out;
    const char *dbs[] = {local, sb, rest};
    for (int i = 0; i < 3; i++)
        assert_int_equal(gp(dbs[i], NULL, NULL, "submit", "campaigns/demo.json", NULL), 0);
    long long n = sql(local, "SELECT count(*) FROM jobs");
    assert_int_equal(n, 12);

    if (run_demo(local, &out, "-j", "2", NULL) != 0)
        fail_msg("local run: %s", out);
    free(out);

    reset_shim_logs();
    double t0 = now_seconds();
    if (run_demo(sb, &out, "--backend", "slurm", NULL) != 0)
        fail_msg("sbatch run: %s", out);
    double wall = now_seconds() - t0;
    free(out);
    assert_all_done_once_with_slurm_ids(sb, n);
    /* split by the cluster's MaxArraySize (5): 12 jobs in arrays of 5, 5, 2 */
    assert_int_equal(shim_calls("sbatch", NULL), 3);
    assert_int_equal(shim_calls("sbatch", "--array=0-4 "), 2);
    assert_int_equal(shim_calls("sbatch", "--array=0-1 "), 1);
    assert_int_equal(sql(sb, "SELECT count(DISTINCT array_job_id) FROM slurm_tasks"), 3);
    /* one squeue of all tasks per poll (0.5 s), never one per job */
    int polls = shim_calls("squeue", NULL);
    if (polls != shim_calls("squeue", "--me --array") || shim_calls("squeue", "-j") > 0 ||
        polls > (int)(wall / 0.5) + 3)
        fail_msg("%d squeue calls in %.1f s", polls, wall);

    reset_shim_logs();
    if (run_demo(rest, &out, "--backend", "slurm", "--slurm-rest", getenv("GP_SLURM_REST"),
                 "--max-array", "4", "--throttle", "2", NULL) != 0)
        fail_msg("slurmrestd run: %s", out);
    free(out);
    assert_all_done_once_with_slurm_ids(rest, n);
    assert_int_equal(shim_calls("sbatch", NULL) + shim_calls("squeue", NULL), 0);
    assert_int_equal(sql(rest, "SELECT count(DISTINCT array_job_id) FROM slurm_tasks"), 3);
    char *via = sched_sql_text(rest, "SELECT DISTINCT via FROM slurm_tasks");
    assert_string_equal(via, getenv("GP_SLURM_REST"));
    free(via);
    /* the throttle reached Slurm */
    long long first = sql(rest, "SELECT min(array_job_id) FROM slurm_tasks");
    char *id = sched_fmt("%lld", first);
    char *show[] = {"/usr/bin/env", "scontrol", "show", "job", id, NULL};
    assert_int_equal(sched_run(show, NULL, &out), 0);
    assert_non_null(strstr(out, "ArrayTaskThrottle=2"));
    free(out);
    free(id);

    const char *how[] = {"--per-job", "--campaign=demo"}; /* per job, then per point */
    for (int k = 0; k < 2; k++) {
        char *a = export_csv(local, how[k]), *b = export_csv(sb, how[k]);
        char *c = export_csv(rest, how[k]);
        assert_true(strlen(a) > 200);
        assert_string_equal(a, b);
        assert_string_equal(a, c);
        free(a);
        free(b);
        free(c);
    }
    sched_done(dir, local, sb, rest);
}

/* scontrol show job ID (the array's tasks), malloc'd. */
static char *show_job(long long id)
{
    char *job = sched_fmt("%lld", id);
    char *argv[] = {"/usr/bin/env", "scontrol", "show", "job", job, NULL};
    char *out = NULL;
    assert_int_equal(sched_run(argv, NULL, &out), 0);
    free(job);
    return out;
}

/* A campaign's threads reach Slurm as --cpus-per-task (sbatch's argv, and
 * slurmrestd's cpus_per_task) and the solver as --threads; campaigns of
 * different threads go into different arrays. */
static void test_threads_become_cpus_per_task_and_the_solvers_threads(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *rest = sched_fmt("%s/rest.db", dir);
    char *log = sched_fmt("%s/s.log", dir), *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    char *two = sched_campaign(dir, "cpus2", 2, "1e-2", "\"threads\": 2");
    char *one = sched_campaign(dir, "cpus1", 1, "1e-2", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=200", POLL, log_env, NULL};
    assert_int_equal(gp(db, NULL, NULL, "submit", two, NULL), 0);
    assert_int_equal(gp(db, NULL, NULL, "submit", one, NULL), 0);
    assert_int_equal(gp(rest, NULL, NULL, "submit", two, NULL), 0);
    reset_shim_logs();
    char *out;
    if (gp(db, env, &out, "run", "--backend", "slurm", NULL) != 0)
        fail_msg("sbatch run: %s", out);
    free(out);
    assert_all_done_once_with_slurm_ids(db, 3);
    /* one array per thread count, each asking for as many CPUs per task */
    assert_int_equal(shim_calls("sbatch", NULL), 2);
    assert_int_equal(shim_calls("sbatch", "--cpus-per-task=2"), 1);
    assert_int_equal(shim_calls("sbatch", "--cpus-per-task=1"), 1);
    assert_int_equal(shim_calls("sbatch", "--array=0-1 "), 1);
    /* Slurm gave each task its CPUs, and the solver ran with that many threads */
    assert_int_equal(sched_count_in_file(log, "threads 2 cpus 2"), 2);
    assert_int_equal(sched_count_in_file(log, "threads 1 cpus 1"), 1);
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE json_extract(result, '$.threads') ="
                             " (SELECT threads FROM campaigns c WHERE c.id = jobs.campaign)"), 3);
    long long array = sql(db, "SELECT t.array_job_id FROM slurm_tasks t JOIN jobs j ON j.id = t.job"
                              " JOIN campaigns c ON c.id = j.campaign WHERE c.name = 'cpus2' LIMIT 1");
    char *shown = show_job(array);
    assert_non_null(strstr(shown, "CPUs/Task=2"));
    free(shown);

    unlink(log);
    reset_shim_logs();
    if (gp(rest, env, &out, "run", "--backend", "slurm", "--slurm-rest", getenv("GP_SLURM_REST"), NULL) != 0)
        fail_msg("slurmrestd run: %s", out);
    free(out);
    assert_all_done_once_with_slurm_ids(rest, 2);
    assert_int_equal(shim_calls("sbatch", NULL), 0);
    /* (the task's environment is the one granpack sent: no SLURM_CPUS_PER_TASK) */
    assert_int_equal(sched_count_in_file(log, "threads 2 cpus "), 2);
    shown = show_job(sql(rest, "SELECT array_job_id FROM slurm_tasks LIMIT 1"));
    assert_non_null(strstr(shown, "CPUs/Task=2"));
    free(shown);
    sched_rm_rf(dir);
    free(dir), free(db), free(rest), free(log), free(log_env), free(two), free(one);
}

/* threads "auto": a task's --cpus-per-task by its job's size, the rule of
 * the local runner (gp_threads_auto): 20 spheres one, 3000 two. */
static void test_threads_auto_sets_cpus_per_task_by_size(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *camp = sched_fmt("%s/auto.json", dir);
    char *log = sched_fmt("%s/s.log", dir), *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    sched_write(camp, "{\"name\": \"auto\", \"n_particles\": [20, 3000], \"seeds\": 1, \"friction\": [0.2],"
                      " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                      " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}], \"threads\": \"auto\"}");
    const char *env[] = {"FAKE_SOLVE_MS=200", POLL, log_env, NULL};
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    reset_shim_logs();
    char *out;
    if (gp(db, env, &out, "run", "--backend", "slurm", NULL) != 0)
        fail_msg("sbatch run: %s", out);
    free(out);
    assert_all_done_once_with_slurm_ids(db, 2);
    assert_int_equal(shim_calls("sbatch", NULL), 2); /* one array per thread count */
    assert_int_equal(shim_calls("sbatch", "--cpus-per-task=1"), 1);
    assert_int_equal(shim_calls("sbatch", "--cpus-per-task=2"), 1);
    assert_int_equal(sched_count_in_file(log, "threads 1 cpus 1"), 1);
    assert_int_equal(sched_count_in_file(log, "threads 2 cpus 2"), 1);
    sched_rm_rf(dir);
    free(dir), free(db), free(camp), free(log), free(log_env);
}

/* Waits up to `seconds` for `q` to count at least `want`. */
static int wait_sql(const char *db, const char *q, long long want, double seconds)
{
    for (double t = 0; t < seconds; t += 0.1) {
        if (sql(db, q) >= want)
            return 1;
        sched_sleep(0.1);
    }
    return 0;
}

/* Number of PREFIX.end.json files in the work directory. */
static int end_records(const char *work)
{
    char *argv[] = {"/usr/bin/find", (char *)work, "-maxdepth", "1", "-name", "*.end.json", NULL};
    char *out;
    sched_run(argv, NULL, &out);
    int n = 0;
    for (char *p = out; p && (p = strchr(p, '\n')); p++)
        n++;
    free(out);
    return n;
}

static void test_kill9_of_scheduler_reattaches_without_submitting_twice(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *ref = sched_fmt("%s/ref.db", dir);
    char *work = sched_fmt("%s/g.db.d", dir), *log = sched_fmt("%s/solves.log", dir);
    char *camp = small_campaign(dir, "crash", 5, NULL); /* 10 jobs: arrays of 5 and 5 */
    char *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    const char *env[] = {"FAKE_SOLVE_MS=2500", POLL, log_env, NULL};
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    assert_int_equal(gp(ref, NULL, NULL, "submit", camp, NULL), 0);
    assert_int_equal(gp(ref, env, NULL, "run", "-j", "2", NULL), 0);
    unlink(log);
    reset_shim_logs();

    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "--backend", "slurm", NULL};
    char *run_log = sched_fmt("%s/run1.log", dir);
    pid_t pid = sched_spawn(argv, env, run_log);
    /* both arrays submitted and recorded, and solvers running */
    int started = wait_sql(db, "SELECT count(*) FROM slurm_tasks WHERE array_job_id > 0", 10, 30);
    for (int t = 0; started && t < 300 && sched_count_in_file(log, "start") < 1; t++)
        sched_sleep(0.1);
    if (!started || sched_count_in_file(log, "start") < 1) {
        kill(pid, SIGKILL);
        fail_msg("the arrays did not start: %s", sched_read(run_log, NULL));
    }
    kill(pid, SIGKILL);
    assert_int_equal(sched_wait(pid), 128 + SIGKILL);
    long long done_before = sql(db, "SELECT count(*) FROM jobs WHERE state = 'done'");
    assert_true(done_before < 10);
    /* results land while no scheduler runs (a done job's end record is removed) */
    for (int t = 0; t < 100 && end_records(work) < 1; t++)
        sched_sleep(0.1);
    assert_true(end_records(work) >= 1);

    char *out;
    if (gp(db, env, &out, "run", "--backend", "slurm", NULL) != 0)
        fail_msg("rerun: %s", out);
    assert_non_null(strstr(out, "re-attached to"));
    free(out);
    /* nothing submitted twice: two arrays in all, one task per job, one solver start each */
    assert_int_equal(shim_calls("sbatch", NULL), 2);
    assert_int_equal(sql(db, "SELECT count(*) FROM slurm_tasks"), 10);
    assert_int_equal(sql(db, "SELECT count(DISTINCT array_job_id) FROM slurm_tasks"), 2);
    assert_int_equal(sched_count_in_file(log, "start "), 10);
    assert_int_equal(sched_count_in_file(log, "OVERLAP"), 0);
    assert_all_done_once_with_slurm_ids(db, 10);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts"), 10);
    char *a = export_csv(db, "--per-job"), *b = export_csv(ref, "--per-job");
    assert_string_equal(a, b);
    free(a);
    free(b);
    a = export_csv(db, "--campaign=crash");
    b = export_csv(ref, "--campaign=crash");
    assert_string_equal(a, b);
    free(a);
    free(b);
    sched_rm_rf(dir);
    free(dir), free(db), free(ref), free(work), free(log), free(camp), free(log_env), free(run_log);
}

static void test_failing_task_is_resubmitted_up_to_max_attempts_with_slurm_ids(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "flaky", 3, "1e-2", "\"max_attempts\": 3");
    const char *env[] = {"FAKE_SOLVE_MS=200", "FAKE_SOLVE_FAIL_SEEDS=2", POLL, NULL};
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    reset_shim_logs();
    char *out;
    int rc = gp(db, env, &out, "run", "--backend", "slurm", NULL);
    if (rc != 1 || !strstr(out, "(no attempts left)"))
        fail_msg("exit %d: %s", rc, out);
    free(out);
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_int_equal(sql(db, "SELECT state = 'failed' AND failures = 3 FROM jobs WHERE seed = 2"), 1);
    /* three attempts, each its own submission, each with its Slurm ids and exit 1 */
    const char *q[] = {
        "SELECT count(*) FROM attempts a JOIN jobs j ON j.id = a.job WHERE j.seed = 2"
        " AND a.outcome = 'failed' AND a.exit_code = 1 AND a.slurm_state = 'FAILED'",
        "SELECT count(DISTINCT a.slurm_job_id) FROM attempts a JOIN jobs j ON j.id = a.job"
        " WHERE j.seed = 2 AND a.slurm_array_index IS NOT NULL",
        "SELECT count(*) FROM slurm_tasks t JOIN jobs j ON j.id = t.job WHERE j.seed = 2",
    };
    for (int i = 0; i < 3; i++)
        assert_int_equal(sql(db, q[i]), 3);
    assert_int_equal(shim_calls("sbatch", NULL), 3); /* all three jobs, then seed 2 twice more */
    char *err = sched_sql_text(db, "SELECT error FROM jobs WHERE seed = 2");
    assert_non_null(strstr(err, "exit 1"));
    sched_done(dir, err, db, camp);
}

/* The Slurm state of one task ("ARRAYID_INDEX"), malloc'd ("" when not listed). */
static char *task_state(const char *task)
{
    char *argv[] = {"/usr/bin/env", "squeue", "-h", "-t", "all", "-j", (char *)task, "-o", "%T", NULL};
    char *out = NULL;
    sched_run(argv, NULL, &out);
    if (out && strchr(out, '\n'))
        *strchr(out, '\n') = '\0';
    return out;
}

static void test_requeued_task_resumes_from_its_checkpoint(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *log = sched_fmt("%s/s.log", dir);
    char *camp = sched_campaign(dir, "requeue", 1, "1e-2", NULL);
    char *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    const char *env[] = {"FAKE_SOLVE_MS=5000", POLL, log_env, NULL};
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "--backend", "slurm", NULL};
    pid_t pid = sched_spawn(argv, env, NULL);
    assert_true(wait_sql(db, "SELECT count(*) FROM slurm_tasks WHERE array_job_id > 0", 1, 30));
    long long array = sql(db, "SELECT array_job_id FROM slurm_tasks");
    char *id = sched_fmt("%lld_0", array);
    for (int t = 0; t < 300 && sched_count_in_file(log, "start") < 1; t++)
        sched_sleep(0.1);
    assert_int_equal(sched_count_in_file(log, "start"), 1);
    sched_sleep(1.5); /* a few chunks checkpointed */
    char *requeue[] = {"/usr/bin/env", "scontrol", "requeue", id, NULL};
    assert_int_equal(sched_run(requeue, NULL, NULL), 0);
    /* Once it is pending again, Slurm holds it back (BeginTime): let it go at once. */
    char *st = NULL;
    for (int t = 0; t < 100 && (!st || strcmp(st, "PENDING") != 0); t++) {
        free(st);
        st = task_state(id);
        sched_sleep(0.1);
    }
    assert_string_equal(st, "PENDING");
    free(st);
    /* slurmd refuses a relaunch in the second of the requeue ("Job
     * credential revoked": the task then fails for real). */
    sched_sleep(2.0);
    char *when = sched_fmt("jobid=%s", id);
    char *now[] = {"/usr/bin/env", "scontrol", "update", when, "StartTime=now", NULL};
    assert_int_equal(sched_run(now, NULL, NULL), 0);
    assert_int_equal(sched_wait_for(pid, 60), 0);
    /* interrupted, then resumed from the checkpoint under the same submission */
    assert_int_equal(sched_count_in_file(log, "resume"), 1);
    assert_int_equal(sched_count_in_file(log, "end "), 1);
    if (sql(db, "SELECT count(*) FROM attempts") != 1) {
        char *rows = sched_sql_text(db, "SELECT group_concat(outcome || ' slurm ' || ifnull(slurm_job_id, '-')"
                                        " || '_' || ifnull(slurm_array_index, '-') || ' state '"
                                        " || ifnull(slurm_state, '-') || ': ' || ifnull(error, ''), ' | ')"
                                        " FROM attempts");
        fail_msg("attempts: %s", rows ? rows : "?");
    }
    assert_all_done_once_with_slurm_ids(db, 1);
    assert_int_equal(sql(db, "SELECT count(*) FROM slurm_tasks"), 1);
    char *sid = sched_fmt("SELECT slurm_job_id = %lld AND slurm_array_index = 0 FROM attempts", array);
    assert_int_equal(sql(db, sid), 1);
    sched_rm_rf(dir);
    free(dir), free(db), free(log), free(camp), free(log_env), free(id), free(when), free(sid);
}

/* The states of the array's tasks that may still run (squeue -t pending,running). */
static char *live_tasks(long long array_id)
{
    char *job = sched_fmt("%lld", array_id);
    char *argv[] = {"/usr/bin/env", "squeue", "-h", "-r", "-t", "pending,running,completing", "-j",
                    job, "-o", "%K %T", NULL};
    char *out = NULL;
    sched_run(argv, NULL, &out);
    free(job);
    return out;
}

static void test_cancel_scancels_tasks_even_without_a_scheduler(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "stop", 2, "1e-2", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=60000", POLL, "GRANPACK_LEASE_SECONDS=5", NULL};
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "run", "--backend", "slurm", NULL};
    pid_t pid = sched_spawn(argv, env, NULL);
    assert_true(wait_sql(db, "SELECT count(*) FROM slurm_tasks WHERE array_job_id > 0", 2, 30));
    long long array = sql(db, "SELECT array_job_id FROM slurm_tasks LIMIT 1");
    /* seed 1 while its scheduler runs; seed 2 after it died */
    char *out;
    assert_int_equal(gp(db, NULL, &out, "cancel", "1", NULL), 0);
    assert_non_null(strstr(out, "asked Slurm to cancel 1 task"));
    free(out);
    kill(pid, SIGKILL);
    sched_wait(pid);
    assert_int_equal(gp(db, NULL, &out, "cancel", "--campaign", "stop", NULL), 0);
    assert_non_null(strstr(out, "asked Slurm to cancel 1 task"));
    free(out);
    char *live = NULL;
    for (int t = 0; t < 150 && (!live || live[0]); t++) {
        free(live);
        live = live_tasks(array);
        sched_sleep(0.1);
    }
    assert_string_equal(live, ""); /* Slurm runs none of them any more */
    free(live);
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE state = 'cancelled'"), 2);
    assert_int_equal(sql(db, "SELECT count(*) FROM slurm_tasks WHERE ended IS NULL"), 0);
    /* a scheduler started now has nothing to watch */
    assert_int_equal(gp(db, env, &out, "run", "--backend", "slurm", NULL), 0);
    assert_null(strstr(out, "re-attached"));
    sched_done(dir, out, db, camp);
}

static void test_refused_submission_stops_the_run_and_requeues_its_jobs(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "nopart", 2, "1e-2", NULL);
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    const char *env[] = {POLL, NULL};
    char *out;
    int rc = gp(db, env, &out, "run", "--backend", "slurm", "--partition", "nosuchpartition", NULL);
    if (rc != 1 || !strstr(out, "cannot submit to Slurm: sbatch: error:"))
        fail_msg("exit %d: %s", rc, out);
    free(out);
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE state = 'queued' AND failures = 0"), 2);
    assert_int_equal(sql(db, "SELECT count(*) FROM slurm_tasks"), 0);
    sched_done(dir, db, camp);
}

/* Acceptance (issue 15): a job that needs about 2.8 times its
 * task_time_limit runs on the cluster as a chain of 3 or 4 tasks, each in a
 * new array (a task stopped at its deadline with a newer checkpoint is
 * requeued, not failed), with the numbers of an uninterrupted local run bit
 * for bit.  The limits are seconds (Slurm's --time is then 1 minute): the
 * task tells the solver its deadline to the second. */
static void test_job_longer_than_its_task_time_limit_is_a_chain_of_tasks(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *ref = sched_fmt("%s/ref.db", dir), *db = sched_fmt("%s/g.db", dir);
    double wall = sched_chain_reference(dir, ref);
    char *limits = sched_chain_limits(wall);
    char *camp = sched_chain_campaign(dir, "chain", limits);
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    reset_shim_logs();
    char *out;
    if (run_demo(db, &out, "--backend", "slurm", NULL) != 0)
        fail_msg("run: %s", out);
    free(out);
    printf("  reference %.2f s, %s\n", wall, limits);
    int tasks = sched_chain_assert(db, ref);
    /* every task its own submission, with its Slurm ids and node */
    assert_int_equal(shim_calls("sbatch", "--time=1 "), tasks);
    assert_int_equal(sql(db, "SELECT count(DISTINCT slurm_job_id) FROM attempts"), tasks);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE slurm_job_id IS NULL OR node IS NULL"), 0);
    assert_int_equal(sql(db, "SELECT count(*) FROM slurm_tasks WHERE ended IS NULL"), 0);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE slurm_state != 'COMPLETED'"),
                     tasks - 1); /* a continued task exits 75: FAILED to Slurm */
    assert_int_equal(gp(db, NULL, &out, "show", "1", NULL), 0);
    char *id = sched_fmt("%lld_0", sql(db, "SELECT max(slurm_job_id) FROM attempts"));
    assert_non_null(strstr(out, id));
    assert_non_null(strstr(out, "continued"));
    free(out);
    free(id);
    sched_rm_rf(dir);
    free(dir), free(ref), free(db), free(limits), free(camp);
}

/* A task whose solver neither stops at its deadline nor on SIGTERM (the
 * fake solver's hang, which leaves no checkpoint progress) is killed at its
 * limit by its task (SIGTERM, then SIGKILL): a failed attempt each time,
 * until max_attempts. */
static void test_task_killed_at_its_limit_before_a_checkpoint_is_a_failed_attempt(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "hang", 1, "1e-2",
                                "\"max_attempts\": 2, \"time_limit\": 600, \"task_time_limit\": 1");
    const char *env[] = {"FAKE_SOLVE_HANG_SEEDS=1", "GRANPACK_KILL_GRACE=0.3", POLL, NULL};
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    char *out;
    int rc = gp(db, env, &out, "run", "--backend", "slurm", NULL);
    if (rc != 1 || !strstr(out, "(no attempts left)"))
        fail_msg("exit %d: %s", rc, out);
    free(out);
    assert_int_equal(sql(db, "SELECT state = 'failed' AND failures = 2 FROM jobs"), 1);
    assert_int_equal(sql(db, "SELECT count(*) FROM attempts WHERE outcome = 'failed' AND signal = 9"
                             " AND slurm_job_id > 0 AND wall_seconds < 30"), 2);
    assert_int_equal(sql(db, "SELECT count(DISTINCT slurm_job_id) FROM attempts"), 2);
    char *err = sched_sql_text(db, "SELECT error FROM jobs");
    assert_non_null(strstr(err, "time limit of 1 s exceeded"));
    assert_non_null(strstr(err, "without a newer checkpoint"));
    free(err);
    sched_rm_rf(dir);
    free(dir), free(db), free(camp);
}

/* The default partition's name (sinfo marks it with '*'), malloc'd. */
static char *default_partition(void)
{
    char *argv[] = {"/usr/bin/env", "sinfo", "-h", "-o", "%P", NULL};
    char *out = NULL;
    assert_int_equal(sched_run(argv, NULL, &out), 0);
    char *star = strchr(out, '*');
    assert_non_null(star);
    *star = '\0';
    char *line = strrchr(out, '\n');
    char *name = strdup(line ? line + 1 : out);
    free(out);
    return name;
}

static void set_max_time(const char *value)
{
    char *part = default_partition();
    char *p = sched_fmt("PartitionName=%s", part), *t = sched_fmt("MaxTime=%s", value);
    char *argv[] = {"/usr/bin/env", "scontrol", "update", p, t, NULL};
    assert_int_equal(sched_run(argv, NULL, NULL), 0);
    free(part), free(p), free(t);
}

static int restore_max_time(void **state)
{
    if (have_slurm)
        set_max_time("UNLIMITED");
    return cancel_leftovers(state);
}

/* A task gets at most its partition's MaxTime, read by scontrol (sbatch) or
 * from slurmrestd: with MaxTime 1 minute, a task_time_limit of 10 minutes
 * becomes --time=1 and a solver deadline of 60 s. */
static void test_task_time_limit_is_cut_to_the_partitions_max_time(void **state)
{
    (void)state;
    SKIP_WITHOUT_SLURM();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *rest = sched_fmt("%s/r.db", dir);
    char *log = sched_fmt("%s/s.log", dir), *log_env = sched_fmt("FAKE_SOLVE_LOG=%s", log);
    char *camp = sched_campaign(dir, "capped", 1, "1e-2", "\"time_limit\": 3600, \"task_time_limit\": 600");
    const char *env[] = {POLL, log_env, NULL};
    set_max_time("1");
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    assert_int_equal(gp(rest, NULL, NULL, "submit", camp, NULL), 0);
    reset_shim_logs();
    char *out;
    if (gp(db, env, &out, "run", "--backend", "slurm", NULL) != 0)
        fail_msg("sbatch run: %s", out);
    free(out);
    assert_int_equal(shim_calls("sbatch", "--time=1 "), 1);
    if (gp(rest, env, &out, "run", "--backend", "slurm", "--slurm-rest", getenv("GP_SLURM_REST"), NULL) != 0)
        fail_msg("slurmrestd run: %s", out);
    free(out);
    /* both solvers were told the minute (less the moment the task took to start it) */
    assert_int_equal(sched_count_in_file(log, "deadline 59.") + sched_count_in_file(log, "deadline 60.000"), 2);
    char *q = "SELECT count(*) FROM attempts WHERE outcome = 'done'";
    assert_int_equal(sql(db, q) + sql(rest, q), 2);
    set_max_time("UNLIMITED");
    sched_rm_rf(dir);
    free(dir), free(db), free(rest), free(log), free(log_env), free(camp);
}

/* Slurm's time format, as scontrol prints MaxTime. */
static void test_slurm_times_are_read_in_every_format(void **state)
{
    (void)state;
    static const struct {
        const char *text;
        double seconds;
    } v[] = {{"UNLIMITED", 0}, {"INFINITE", 0}, {"5", 300}, {"5:30", 330}, {"01:02:03", 3723},
             {"2-00:00:00", 172800}, {"1-02", 93600}, {"1-02:05", 93900}, {"", -1}, {"5:", -1},
             {"1-", -1}, {"abc", -1}, {"1:2:3:4", -1}, {"-5", -1}, {"9999999999", -1}};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        if (gp_slurm_parse_time(v[i].text) != v[i].seconds)
            fail_msg("\"%s\": %g, not %g", v[i].text, gp_slurm_parse_time(v[i].text), v[i].seconds);
}

/* --sbatch-option: the dry run prints each as an #SBATCH line of the
 * script it would submit (nothing claimed or submitted); a submitted array
 * honours them (Slurm's own record of the job); they are refused with
 * slurmrestd and for what granpack sets itself. */
static void test_sbatch_options_reach_the_script_and_the_array(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "opts", 2, "1e-2", NULL);
    assert_int_equal(gp(db, NULL, NULL, "submit", camp, NULL), 0);
    size_t len = 0;
    char *before = sched_read(db, &len), *out;
    reset_shim_logs();
    assert_int_equal(gp(db, NULL, &out, "run", "--backend", "slurm", "--dry-run", "--max-array", "5",
                        "--sbatch-option=--comment=gp-sbatch-test", "--sbatch-option", "--nice=7", NULL), 0);
    assert_non_null(strstr(out, "\n#SBATCH --comment=gp-sbatch-test\n#SBATCH --nice=7\n"));
    assert_non_null(strstr(out, "# array 1: 2 tasks; sbatch --parsable --requeue"));
    assert_non_null(strstr(out, "# 1 array of 2 tasks; nothing was submitted\n"));
    free(out);
    assert_int_equal(shim_calls("sbatch", NULL), 0);
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 2);
    size_t len2 = 0;
    char *after = sched_read(db, &len2);
    assert_true(len == len2 && memcmp(before, after, len) == 0);
    free(before);
    free(after);
    /* usage errors: exit 2 */
    assert_int_equal(gp(db, NULL, NULL, "run", "--backend", "slurm", "--sbatch-option", "--time=5", NULL), 2);
    assert_int_equal(gp(db, NULL, NULL, "run", "--backend", "slurm", "--sbatch-option", "account=x", NULL), 2);
    assert_int_equal(gp(db, NULL, NULL, "run", "--sbatch-option", "--nice=7", NULL), 2);
    assert_int_equal(gp(db, NULL, NULL, "run", "--dry-run", NULL), 2);
    assert_int_equal(gp(db, NULL, NULL, "run", "--backend", "slurm", "--slurm-rest", "http://127.0.0.1:1",
                        "--sbatch-option", "--nice=7", NULL), 2);
    SKIP_WITHOUT_SLURM();
    const char *env[] = {"FAKE_SOLVE_MS=200", POLL, NULL};
    if (gp(db, env, &out, "run", "--backend", "slurm", "--sbatch-option=--comment=gp-sbatch-test",
           "--sbatch-option", "--nice=7", NULL) != 0)
        fail_msg("sbatch run: %s", out);
    free(out);
    assert_all_done_once_with_slurm_ids(db, 2);
    assert_int_equal(shim_calls("sbatch", NULL), 1);
    char *shown = show_job(sql(db, "SELECT array_job_id FROM slurm_tasks LIMIT 1"));
    assert_non_null(strstr(shown, "Comment=gp-sbatch-test"));
    assert_non_null(strstr(shown, "Nice=7"));
    free(shown);
    sched_rm_rf(dir);
    free(dir), free(db), free(camp);
}

/* A campaign's slurm block: checked at submit (exit 2, naming the key, and
 * the schema agrees), in no job's key, and its options are #SBATCH lines of
 * its own arrays, after those of --sbatch-option; a submitted array honours
 * them. */
static void test_campaign_slurm_block_reaches_its_arrays(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *with = sched_campaign(dir, "blocked", 2, "1e-2",
                                "\"slurm\": {\"constraint\": \"x|y\", \"mem\": \"1M\", \"qos\": \"normal\"}");
    char *without = sched_campaign(dir, "plain", 1, "1e-2", NULL);
    assert_int_equal(gp(db, NULL, NULL, "submit", with, NULL), 0);
    assert_int_equal(gp(db, NULL, NULL, "submit", without, NULL), 0);
    /* the block is in no job: the same jobs, the same keys */
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs a JOIN jobs b ON a.key = b.key AND a.campaign <> b.campaign"), 2);
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE job LIKE '%slurm%' OR job LIKE '%qos%'"), 0);
    assert_int_equal(gp(db, NULL, &out, "run", "--backend", "slurm", "--dry-run", "--sbatch-option", "--nice=3", NULL), 0);
    assert_non_null(strstr(out, "#SBATCH --nice=3\n#SBATCH --qos=normal\n#SBATCH --mem=1M\n#SBATCH --constraint=x|y\n"));
    assert_non_null(strstr(out, "# array 2: 1 task;"));
    assert_non_null(strstr(out, "# 2 arrays of 3 tasks; nothing was submitted\n"));
    char *second = strstr(out, "# array 2:");
    assert_null(strstr(second, "--qos")); /* the plain campaign's array has no block's options */
    free(out);
    /* bad blocks: refused by granpack (exit 2, naming the key) and by the schema */
    static const struct {
        const char *block, *path;
    } bad[] = {
        {"\"slurm\": {\"mem\": \"lots\"}", "$.slurm.mem"},
        {"\"slurm\": {\"partition\": \"gpu\"}", "$.slurm.partition"},
        {"\"slurm\": {\"account\": 7}", "$.slurm.account"},
        {"\"slurm\": {\"account\": \"a b\"}", "$.slurm.account"},
        {"\"slurm\": [\"--qos=x\"]", "$.slurm"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char *name = sched_fmt("bad%zu", i);
        char *path = sched_campaign(dir, name, 1, "1e-2", bad[i].block);
        assert_int_equal(gp(db, NULL, &out, "submit", path, NULL), 2);
        char *want = sched_fmt("%s: %s: ", path, bad[i].path);
        if (!strstr(out, want))
            fail_msg("%s: \"%s\" has no \"%s\"", bad[i].block, out, want);
        free(out);
        char *argv[] = {"/usr/bin/python3", "tests/validate-json.py", "schemas/campaign.schema.json", path, NULL};
        const char *quiet[] = {"PYTHONWARNINGS=ignore", NULL};
        if (sched_run(argv, quiet, &out) != 1)
            fail_msg("the schema does not refuse %s: %s", bad[i].block, out);
        free(out);
        free(name), free(path), free(want);
    }
    char *argv[] = {"/usr/bin/python3", "tests/validate-json.py", "schemas/campaign.schema.json", with, NULL};
    if (sched_run(argv, NULL, &out) != 0)
        fail_msg("the schema refuses a good slurm block: %s", out);
    free(out);
    SKIP_WITHOUT_SLURM();
    assert_int_equal(gp(db, NULL, NULL, "cancel", "--campaign", "plain", NULL), 0);
    char *mem = sched_campaign(dir, "blocked", 2, "1e-2", "\"slurm\": {\"mem\": \"1M\"}");
    assert_int_equal(gp(db, NULL, NULL, "submit", mem, NULL), 0); /* only the block changed: no --extend */
    const char *env[] = {"FAKE_SOLVE_MS=200", POLL, NULL};
    if (gp(db, env, &out, "run", "--backend", "slurm", "--campaign", "blocked", NULL) != 0)
        fail_msg("sbatch run: %s", out);
    free(out);
    assert_int_equal(sql(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    char *shown = show_job(sql(db, "SELECT array_job_id FROM slurm_tasks LIMIT 1"));
    if (!strstr(shown, "MinMemoryNode=1M"))
        fail_msg("no MinMemoryNode=1M in: %s", shown);
    free(shown);
    sched_rm_rf(dir);
    free(dir), free(db), free(with), free(without), free(mem);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_schema_v1_database_is_migrated_in_place, cancel_leftovers),
        cmocka_unit_test_teardown(test_bad_slurm_options_are_one_line_usage_errors, cancel_leftovers),
        cmocka_unit_test_teardown(test_demo_campaign_through_sbatch_and_slurmrestd_matches_local, cancel_leftovers),
        cmocka_unit_test_teardown(test_threads_become_cpus_per_task_and_the_solvers_threads, cancel_leftovers),
        cmocka_unit_test_teardown(test_threads_auto_sets_cpus_per_task_by_size, cancel_leftovers),
        cmocka_unit_test_teardown(test_kill9_of_scheduler_reattaches_without_submitting_twice, cancel_leftovers),
        cmocka_unit_test_teardown(test_failing_task_is_resubmitted_up_to_max_attempts_with_slurm_ids, cancel_leftovers),
        cmocka_unit_test_teardown(test_requeued_task_resumes_from_its_checkpoint, cancel_leftovers),
        cmocka_unit_test_teardown(test_cancel_scancels_tasks_even_without_a_scheduler, cancel_leftovers),
        cmocka_unit_test_teardown(test_refused_submission_stops_the_run_and_requeues_its_jobs, cancel_leftovers),
        cmocka_unit_test_teardown(test_job_longer_than_its_task_time_limit_is_a_chain_of_tasks, cancel_leftovers),
        cmocka_unit_test_teardown(test_task_killed_at_its_limit_before_a_checkpoint_is_a_failed_attempt,
                                  cancel_leftovers),
        cmocka_unit_test_teardown(test_task_time_limit_is_cut_to_the_partitions_max_time, restore_max_time),
        cmocka_unit_test(test_slurm_times_are_read_in_every_format),
        cmocka_unit_test_teardown(test_sbatch_options_reach_the_script_and_the_array, cancel_leftovers),
        cmocka_unit_test_teardown(test_campaign_slurm_block_reaches_its_arrays, cancel_leftovers),
    };
    return cmocka_run_group_tests_name("sched_slurm", tests, setup, teardown);
}
