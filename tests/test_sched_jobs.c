/* test_sched_jobs.c: granpack jobs (issue 29, point 3): every job of a
 * finished campaign, slowest first with --sort wall (most steps first with
 * --sort steps), its varying axes, seed, state, attempts, wall time, steps,
 * t_jam and cost, as text and --json; the filters --campaign, --where and
 * --state; bad options exit 2. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>
#include <math.h>

#include "test_sched_util.h"

/* The job ids of `granpack jobs` text, in the order listed, as "5 4 3". */
static char *listed_ids(const char *out)
{
    char *ids = calloc(1, strlen(out) + 1);
    size_t at = 0;
    for (const char *line = strchr(out, '\n'); line && line[1]; line = strchr(line, '\n')) {
        line++; /* past the header, then each line */
        long long id;
        int end = 0;
        if (sscanf(line, "%lld%n", &id, &end) == 1 && strncmp(line + end, " job", 4) != 0)
            at += (size_t)sprintf(ids + at, "%s%lld", at ? " " : "", id);
    }
    return ids;
}

static void test_jobs_sort_wall_lists_every_job_slowest_first(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_submit_campaign(db, NULL, dir, "sweep", 3, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "run", "-j", "2", NULL), 0);
    /* Wall times known in advance: job 5 the slowest, then 4, 3, 2, 1, 6. */
    sched_sql_exec(db, "UPDATE attempts SET wall_seconds = job * 7 % 6 + 1;"
                       " UPDATE jobs SET result = json_set(result, '$.steps', id * 100)");

    assert_int_equal(sched_gp(db, NULL, &out, "jobs", "--sort", "wall", NULL), 0);
    char *ids = listed_ids(out);
    assert_string_equal(ids, "5 4 3 2 1 6");
    assert_non_null(strstr(out, "\n6 jobs\n"));
    assert_non_null(strstr(out, "wall (s)"));
    /* job 5: pressure 1e-3 varies (friction does not), seed 2, 1 attempt, 6 s, 500 steps */
    char *line5 = strstr(out, "\n     5  sweep p 0.001 ");
    assert_non_null(line5);
    assert_null(strstr(out, "mu 0.2"));
    char seed[8], st[16];
    int attempts;
    double wall;
    long long steps;
    assert_int_equal(sscanf(line5 + 23, "%7s %15s %d %lf %lld", seed, st, &attempts, &wall, &steps), 5);
    assert_string_equal(seed, "2");
    assert_string_equal(st, "done");
    assert_int_equal(attempts, 1);
    assert_true(wall == 6.0);
    assert_int_equal(steps, 500);
    free(ids);
    free(out);

    /* --sort steps: the most first; --sort id (the default) */
    assert_int_equal(sched_gp(db, NULL, &out, "jobs", "--campaign", "sweep", "--sort", "steps", NULL), 0);
    ids = listed_ids(out);
    assert_string_equal(ids, "6 5 4 3 2 1");
    free(ids), free(out);
    assert_int_equal(sched_gp(db, NULL, &out, "jobs", NULL), 0);
    ids = listed_ids(out);
    assert_string_equal(ids, "1 2 3 4 5 6");
    free(ids), free(out);

    /* --json: the same order and numbers as the database has */
    assert_int_equal(sched_gp(db, NULL, &out, "jobs", "--campaign", "sweep", "--sort", "wall", "--json", NULL), 0);
    cJSON *a = cJSON_Parse(out);
    assert_non_null(a);
    assert_int_equal(cJSON_GetArraySize(a), 6);
    cJSON *j = cJSON_GetArrayItem(a, 0);
    assert_int_equal(cJSON_GetObjectItem(j, "id")->valueint, 5);
    assert_string_equal(cJSON_GetObjectItem(j, "state")->valuestring, "done");
    assert_true(cJSON_GetObjectItem(j, "wall_seconds")->valuedouble == 6.0);
    assert_int_equal(cJSON_GetObjectItem(j, "steps")->valueint, 500);
    cJSON *axes = cJSON_GetObjectItem(j, "axes");
    assert_int_equal(cJSON_GetArraySize(axes), 1);
    assert_true(cJSON_GetObjectItem(axes, "pressure")->valuedouble == 1e-3);
    char *t_jam = sched_sql_text(db, "SELECT t_jam FROM states WHERE job = 5 ORDER BY idx DESC LIMIT 1");
    assert_true(fabs(cJSON_GetObjectItem(j, "t_jam")->valuedouble - strtod(t_jam, NULL)) < 1e-9);
    char *cost = sched_sql_text(db, "SELECT json_extract(result, '$.us_per_particle_step') FROM jobs WHERE id = 5");
    assert_true(fabs(cJSON_GetObjectItem(j, "us_per_particle_step")->valuedouble - strtod(cost, NULL)) < 1e-9);
    cJSON_Delete(a);
    free(out), free(t_jam), free(cost);

    /* filters: --where (with --campaign), --state */
    assert_int_equal(sched_gp(db, NULL, &out, "jobs", "--campaign", "sweep", "--where", "pressure=1e-3", NULL), 0);
    ids = listed_ids(out);
    assert_string_equal(ids, "4 5 6");
    free(ids), free(out);
    sched_gp_says(db, 0, "\n0 jobs\n", "jobs", "--state", "queued,failed", NULL);
    /* a rerun's job shows its current run: requeued, no attempt, no steps yet */
    assert_int_equal(sched_gp(db, NULL, NULL, "retry", "--done", "4", NULL), 0);
    assert_int_equal(sched_gp(db, NULL, &out, "jobs", "--state", "queued", "--json", NULL), 0);
    a = cJSON_Parse(out);
    assert_int_equal(cJSON_GetArraySize(a), 1);
    j = cJSON_GetArrayItem(a, 0);
    assert_int_equal(cJSON_GetObjectItem(j, "id")->valueint, 4);
    assert_int_equal(cJSON_GetObjectItem(j, "attempts")->valueint, 0);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "steps")));
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(j, "t_jam")));
    cJSON_Delete(a);
    free(out);

    /* bad options: one line, exit 2 */
    const char *bad[][3] = {{"--sort", "slow", "--sort takes id, wall or steps, not \"slow\""},
                            {"--state", "finished", "--state: no state \"finished\""},
                            {"--where", "pressure=1e-3", "--where and --campaign go together"},
                            {"--campaign", "nope", "no campaign"}};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        assert_int_equal(sched_gp(db, NULL, &out, "jobs", bad[k][0], bad[k][1], NULL), 2);
        if (!strstr(out, bad[k][2]) || strchr(out, '\n') != out + strlen(out) - 1)
            fail_msg("jobs %s %s: %s", bad[k][0], bad[k][1], out);
        free(out);
    }
    sched_done(dir, db, camp);
}

GP_TEST_MAIN("sched_jobs", NULL, NULL,
             cmocka_unit_test(test_jobs_sort_wall_lists_every_job_slowest_first))
