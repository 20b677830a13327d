/* test_sched_resubmit.c: granpack submit of a campaign name the database
 * holds (issue 14, points 3 and 4): changed content refused with exit 2,
 * what changed, and the database byte-identical; --extend adds only the new
 * jobs and every version stays listed by show --campaign; --dry-run lists
 * the jobs with their status in the database, and --json parses. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>

#include "test_sched_util.h"
#include "provenance.h"

/* A campaign with the given drag, seeds and pressures. */
static char *campaign(const char *dir, const char *file, const char *drag, int seeds, const char *pressures,
                      const char *extra)
{
    char *path = sched_fmt("%s/%s", dir, file);
    sched_write(path, sched_fmt("{\"name\": \"sweep\", \"n_particles\": 20, \"seeds\": %d, \"friction\": [0.2],"
                                " \"barostat\": {\"pdamp\": [2.25], \"drag\": [%s], \"stress\": [\"tri\"]},"
                                " \"protocols\": [{\"method\": \"I\", \"pressure\": [%s]}]%s%s}",
                                seeds, drag, pressures, extra ? ", " : "", extra ? extra : ""));
    return path;
}

static void test_changed_resubmission_is_refused_and_writes_nothing(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *a = campaign(dir, "a.json", "0.1", 2, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", a, NULL), 0);
    size_t len = 0;
    char *before = sched_read(db, &len);
    assert_non_null(before);

    char *b = campaign(dir, "b.json", "0.2", 3, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, &out, "submit", b, NULL), 2);
    assert_non_null(strstr(out, "b.json: campaign \"sweep\" exists with other content; nothing was written"
                                " (give --extend to add its new jobs). What changed:\n"));
    assert_non_null(strstr(out, "\n  $.barostat.drag: removed 0.1; added 0.2\n"));
    assert_non_null(strstr(out, "\n  $.seeds: was 2, now 3\n"));
    assert_null(strstr(out, "pressure")); /* only what changed */
    free(out);
    assert_true(sched_same_file(before, len, db));
    assert_false(sched_exists(sched_fmt("%s-wal", db)));

    /* a fixed field added, a protocol entry added */
    char *c = campaign(dir, "c.json", "0.1", 2, "1e-2, 1e-3", "\"kn\": 2");
    sched_gp_says(db, 2, "\n  $.kn: added 2\n", "submit", c, NULL);
    assert_true(sched_same_file(before, len, db));

    /* the same file again, and with only scheduler fields changed: accepted */
    sched_gp_says(db, 0, "0 new", "submit", a, NULL);
    char *d = campaign(dir, "d.json", "0.1", 2, "1e-2, 1e-3",
                       "\"threads\": 2, \"max_attempts\": 5, \"time_limit\": 100, \"task_time_limit\": 50,"
                       " \"output\": {\"final_data\": true}");
    sched_gp_says(db, 0, "0 new", "submit", d, NULL);
    assert_int_equal(sched_sql_int(db, "SELECT threads * 1000 + max_attempts FROM campaigns"), 2005);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 4);
    /* a, then d (a's identical resubmission adds no version) */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM campaign_versions"), 2);
    free(before);
    sched_rm_rf(dir);
}

static void test_extend_adds_only_new_jobs_and_keeps_every_version(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *a = campaign(dir, "a.json", "0.1", 2, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", a, NULL), 0);
    char *rows = "SELECT group_concat(id || ' ' || key || ' ' || state, ',') FROM (SELECT * FROM jobs ORDER BY id)";
    char *old = sched_sql_text(db, rows);
    char *b = campaign(dir, "b.json", "0.1", 3, "1e-2, 1e-3, 1e-4", NULL);
    sched_gp_says(db, 0, "9 jobs (3 points x 3 seeds), 5 new, 4 already queued or run; 9 jobs in the campaign",
                  "submit", "--extend", b, NULL);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 9);
    char *first4 = sched_sql_text(db, "SELECT group_concat(id || ' ' || key || ' ' || state, ',') FROM"
                                      " (SELECT * FROM jobs WHERE id <= 4 ORDER BY id)");
    assert_string_equal(old, first4);
    /* both versions listed, the old source too */
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--campaign", "sweep", NULL), 0);
    assert_non_null(strstr(out, "version submitted (UTC)"));
    char *v1 = sched_fmt("        4        4  %s\n", a), *v2 = sched_fmt("        9        5  %s\n", b);
    char *p1 = strstr(out, v1), *p2 = strstr(out, v2);
    assert_non_null(p1);
    assert_non_null(p2);
    assert_true(p1 < p2);
    assert_true(strncmp(p1 - 28, "1       ", 8) == 0);
    assert_true(strncmp(p2 - 28, "2       ", 8) == 0);
    assert_non_null(strstr(out, "campaign 1 \"sweep\": 9 jobs\n  queued     9\n  running    0\n"));
    free(out);
    /* by id too; an unknown campaign is a usage error */
    assert_int_equal(sched_gp(db, NULL, NULL, "show", "--campaign", "1", NULL), 0);
    assert_int_equal(sched_gp(db, NULL, NULL, "show", "--campaign", "nope", NULL), 2);
    sched_rm_rf(dir);
}

/* --extend only adds (issue 29, point 2): a file that leaves out points or
 * seeds is refused, exit 2, with what changed and the database
 * byte-identical; the stored text is the newest file accepted. */
static void test_extend_that_would_drop_jobs_is_refused_and_writes_nothing(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *a = campaign(dir, "a.json", "0.1", 6, "1e-2, 1e-3, 1e-4", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", a, NULL), 0);
    assert_int_equal(sched_gp(db, NULL, NULL, "run", "-j", "2", NULL), 0);
    size_t len = 0;
    char *before = sched_read(db, &len);
    assert_non_null(before);

    /* 3 seeds instead of 6 */
    char *b = campaign(dir, "b.json", "0.1", 3, "1e-2, 1e-3, 1e-4", NULL);
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--extend", b, NULL), 2);
    assert_non_null(strstr(out, "b.json: --extend only adds jobs, and this file leaves out 9 of the jobs campaign"
                                " \"sweep\" has; nothing was written"));
    assert_non_null(strstr(out, "\n  $.seeds: was 6, now 3\n"));
    free(out);
    assert_true(sched_same_file(before, len, db));
    /* one pressure fewer, one new: the new one does not make up for it */
    char *c = campaign(dir, "c.json", "0.1", 6, "1e-2, 1e-3, 1e-5", NULL);
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--extend", c, NULL), 2);
    assert_non_null(strstr(out, "leaves out 6 of the jobs"));
    assert_non_null(strstr(out, "\n  $.protocols[0].pressure: removed 0.0001; added 1e-05\n"));
    free(out);
    assert_true(sched_same_file(before, len, db));
    /* a fixed field changed: every job another */
    char *k = campaign(dir, "k.json", "0.1", 6, "1e-2, 1e-3, 1e-4", "\"kn\": 2");
    sched_gp_says(db, 2, "leaves out 18 of the jobs", "submit", "--extend", k, NULL);
    assert_true(sched_same_file(before, len, db));
    assert_false(sched_exists(sched_fmt("%s-wal", db)));
    free(before);

    /* a superset is accepted, and its text is the one stored */
    char *d = campaign(dir, "d.json", "0.1", 7, "1e-2, 1e-3, 1e-4, 1e-5", NULL);
    sched_gp_says(db, 0, "28 jobs (4 points x 7 seeds), 10 new", "submit", "--extend", d, NULL);
    assert_int_equal(sched_sql_int(db, "SELECT json_extract(spec, '$.seeds') FROM campaigns"), 7);
    char *src = sched_sql_text(db, "SELECT source FROM campaigns");
    assert_string_equal(src, d);
    free(src);
    /* the older, smaller file is now refused too, and the stored text stays */
    sched_gp_says(db, 2, "leaves out 10 of the jobs", "submit", "--extend", a, NULL);
    assert_int_equal(sched_sql_int(db, "SELECT json_extract(spec, '$.seeds') FROM campaigns"), 7);
    /* only a scheduler field changed: accepted, stored as the newest text */
    char *e = campaign(dir, "e.json", "0.1", 7, "1e-2, 1e-3, 1e-4, 1e-5", "\"max_attempts\": 5");
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", e, NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT max_attempts FROM campaigns"), 5);
    assert_int_equal(sched_sql_int(db, "SELECT json_extract(spec, '$.max_attempts') FROM campaigns"), 5);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 28);
    sched_done(dir, db, a, b, c, k, d, e);
}

/* The dry-run line of job i: "#, seed, status" as printed. */
static char *job_line(int i, int seed, const char *status)
{
    return sched_fmt("\n%-6d %-5d %-10s ", i, seed, status);
}

static void test_dry_run_lists_statuses_of_a_half_run_campaign(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *a = campaign(dir, "a.json", "0.1", 3, "1e-2, 1e-3", "\"max_attempts\": 1");
    /* no database yet: all new, none created */
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--dry-run", a, NULL), 0);
    assert_non_null(strstr(out, "in the database: 6 new, 0 queued"));
    assert_non_null(strstr(out, "steps: method I built-in\n  speed: built-in (measured at "));
    free(out);
    assert_false(sched_exists(db));
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", a, NULL), 0);
    const char *env[] = {"FAKE_SOLVE_MS=10", "FAKE_SOLVE_FAIL_SEEDS=2", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "run", "-j", "2", NULL), 1); /* two failed */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);
    /* a third pressure (jobs 7-9): one cancelled, one running (as a runner elsewhere), one queued */
    char *b = campaign(dir, "b.json", "0.1", 3, "1e-2, 1e-3, 1e-4", "\"max_attempts\": 1");
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", "--extend", b, NULL), 0);
    assert_int_equal(sched_gp(db, NULL, NULL, "cancel", "7", NULL), 0);
    sched_sql_exec(db, "UPDATE jobs SET state = 'running' WHERE id = 8");

    /* the plan of a fourth pressure (not submitted) */
    char *c = campaign(dir, "c.json", "0.1", 3, "1e-2, 1e-3, 1e-4, 1e-5", "\"max_attempts\": 1");
    size_t len = 0;
    char *before = sched_read(db, &len);
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--dry-run", "-j", "2", c, NULL), 0);
    const char *want[] = {"done", "failed", "done", "done", "failed", "done",
                          "cancelled", "running", "queued", "new", "new", "new"};
    for (int i = 0; i < 12; i++) {
        char *line = job_line(i + 1, i % 3 + 1, want[i]);
        if (!strstr(out, line))
            fail_msg("no \"%s\" in:\n%s", line + 1, out);
    }
    assert_non_null(strstr(out, "campaign \"sweep\": 12 jobs (4 points x 3 seeds)\n"));
    assert_non_null(strstr(out, "pressure=1e-05 friction=0.2 pdamp=2.25 drag=0.1 stress=tri\n"));
    assert_non_null(strstr(out, "in the database: 3 new, 1 queued, 1 running, 4 done, 2 failed, 1 cancelled\n"));
    assert_non_null(strstr(out, "estimate: 5 jobs to run (new, queued or running): "));
    /* the fake solver's 4 done jobs (host "fake") fit the steps, not the speed */
    assert_non_null(strstr(out, "\n  model: per job, the stages of its protocol (docs/guide.md, \"Planning\"); "
                                "steps: method I x "));
    assert_non_null(strstr(out, " fitted to 4 done jobs\n  speed: built-in (measured at "));
    assert_non_null(strstr(out, "1 cancelled\nestimate: 5 jobs"));
    assert_non_null(strstr(out, "note: campaign \"sweep\" exists with other content; submit refuses it "
                                "without --extend:\n  $.protocols[0].pressure: added 1e-05\n"));
    free(out);
    assert_true(sched_same_file(before, len, db)); /* a dry run writes nothing */

    /* --json: one object per job, with its status */
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--dry-run", "--json", c, NULL), 0);
    cJSON *arr = cJSON_Parse(out);
    assert_non_null(arr);
    assert_true(cJSON_IsArray(arr));
    assert_int_equal(cJSON_GetArraySize(arr), 12);
    for (int i = 0; i < 12; i++) {
        cJSON *o = cJSON_GetArrayItem(arr, i);
        assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(o, "status")), want[i]);
        assert_int_equal((int)cJSON_GetNumberValue(cJSON_GetObjectItem(o, "seed")), i % 3 + 1);
        assert_int_equal(strlen(cJSON_GetStringValue(cJSON_GetObjectItem(o, "key"))), 64);
        assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(cJSON_GetObjectItem(o, "axes"), "method")), "I");
    }
    char *k1 = sched_sql_text(db, "SELECT key FROM jobs WHERE id = 1");
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(cJSON_GetArrayItem(arr, 0), "key")), k1);
    cJSON_Delete(arr);
    free(out);
    /* done jobs of this build (the solver run would run: the fake one, whose
     * --version says "fake-solve") on this host give the speed too */
    char host[256], *sql;
    gp_provenance_host(host, sizeof host);
    sql = sched_fmt("UPDATE jobs SET result = json_set(result, '$.provenance.host', '%s',"
                    " '$.provenance.revision', 'fake-solve') WHERE state = 'done'", host);
    sched_sql_exec(db, sql);
    sched_reseal(db);
    free(sql);
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--dry-run", c, NULL), 0);
    assert_non_null(strstr(out, " fitted to 4 done jobs\n  speed: built-in x "));
    assert_non_null(strstr(out, " fitted to 4 done jobs of this build (fake-solve) on this host\n"));
    free(out);
    free(before);
    before = sched_read(db, &len);
    /* --json and -j belong to --dry-run */
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", "--json", c, NULL), 2);
    assert_true(sched_same_file(before, len, db));
    free(before);
    sched_rm_rf(dir);
}

/* A database of schema version 6 gets each campaign's stored text as its version 1. */
static void test_schema_v6_campaign_gets_its_text_as_version_1(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *a = campaign(dir, "a.json", "0.1", 2, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", a, NULL), 0);
    sched_sql_exec(db, "DROP TABLE campaign_versions; PRAGMA user_version = 6;");
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--campaign", "sweep", NULL), 0); /* migrates it */
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), 11);
    char *v1 = sched_fmt("        4        4  %s\n", a);
    assert_non_null(strstr(out, v1));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM campaign_versions"), 1);
    char *same = sched_sql_text(db, "SELECT v.spec = c.spec FROM campaign_versions v JOIN campaigns c"
                                    " ON c.id = v.campaign");
    assert_string_equal(same, "1");
    sched_rm_rf(dir);
}

GP_TEST_MAIN("sched_resubmit", NULL, NULL,
             cmocka_unit_test(test_changed_resubmission_is_refused_and_writes_nothing),
             cmocka_unit_test(test_extend_adds_only_new_jobs_and_keeps_every_version),
             cmocka_unit_test(test_extend_that_would_drop_jobs_is_refused_and_writes_nothing),
             cmocka_unit_test(test_dry_run_lists_statuses_of_a_half_run_campaign),
             cmocka_unit_test(test_schema_v6_campaign_gets_its_text_as_version_1))
