/* test_sched_submit.c: granpack submit through the command line: idempotent
 * keyed inserts, and malformed campaigns refused with one line, exit 2 and
 * the database untouched. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include "test_sched_util.h"

static int submit(const char *db, const char *campaign, char **out)
{
    char *argv[] = {SCHED_GRANPACK, "--db", (char *)db, "submit", (char *)campaign, NULL};
    return sched_run(argv, NULL, out);
}

static void test_submit_is_idempotent_and_extension_adds_only_new_jobs(void **state)
{
    (void)state;
    char *dir = sched_tmpdir();
    char *db = sched_fmt("%s/g.db", dir);
    char *c1 = sched_campaign(dir, "sweep", 3, "1e-2, 1e-3", NULL);
    char *out;
    assert_int_equal(submit(db, c1, &out), 0);
    assert_non_null(strstr(out, "6 new"));
    free(out);
    char *keys = sched_sql_text(db, "SELECT group_concat(key, ',') FROM (SELECT key FROM jobs ORDER BY id)");
    assert_non_null(keys);

    assert_int_equal(submit(db, c1, &out), 0);
    assert_non_null(strstr(out, "0 new"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 6);

    /* Same name, one more pressure and one more seed: 3 x 4 = 12 jobs, 6 of them new. */
    char *c2 = sched_campaign(dir, "sweep", 4, "1e-2, 1e-3, 1e-4", NULL);
    char *extend[] = {SCHED_GRANPACK, "--db", db, "submit", "--extend", c2, NULL};
    assert_int_equal(sched_run(extend, NULL, &out), 0);
    assert_non_null(strstr(out, "12 jobs (3 points x 4 seeds), 6 new"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 12);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM campaigns"), 1);
    assert_int_equal(sched_sql_int(db, "SELECT count(DISTINCT key) FROM jobs"), 12);
    char *keys_after = sched_sql_text(db, "SELECT group_concat(key, ',') FROM"
                                          " (SELECT key FROM jobs WHERE id <= 6 ORDER BY id)");
    assert_string_equal(keys, keys_after); /* the first six are the same rows, untouched */
    char *mode = sched_sql_text(db, "PRAGMA journal_mode");
    assert_string_equal(mode, "wal");
    free(mode);
    free(keys);
    free(keys_after);
    sched_rm_rf(dir);
}

/* Every row of the campaign's jobs and points, as text (threads is in none). */
static char *job_and_point_rows(const char *db)
{
    char *jobs = sched_sql_text(db, "SELECT group_concat(id || ' ' || point || ' ' || seed || ' ' || key || ' '"
                                    " || job || ' ' || state || ' ' || failures || ' ' || runs, char(10))"
                                    " FROM (SELECT * FROM jobs ORDER BY id)");
    char *points = sched_sql_text(db, "SELECT group_concat(id || ' ' || key || ' ' || method || ' '"
                                      " || ifnull(pressure, '-'), char(10)) FROM (SELECT * FROM points ORDER BY id)");
    char *all = sched_fmt("%s\n--\n%s", jobs, points);
    free(jobs);
    free(points);
    return all;
}

static void test_resubmission_with_only_threads_changed_adds_and_changes_no_job(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *c1 = sched_submit_campaign(db, NULL, dir, "sweep", 3, "1e-2, 1e-3", NULL);
    assert_int_equal(sched_sql_int(db, "SELECT threads FROM campaigns"), 1);
    /* one job done, one failed: resubmitting must not requeue either */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 6);
    sched_sql_exec(db, "UPDATE jobs SET state = 'done' WHERE id = 1;"
                   "UPDATE jobs SET state = 'failed', failures = 3 WHERE id = 2;");
    char *before = job_and_point_rows(db);
    char *c2 = sched_campaign(dir, "sweep", 3, "1e-2, 1e-3", "\"threads\": 4");
    assert_int_equal(submit(db, c2, &out), 0);
    assert_non_null(strstr(out, "6 jobs (2 points x 3 seeds), 0 new"));
    free(out);
    char *after = job_and_point_rows(db);
    assert_string_equal(before, after);
    assert_null(strstr(after, "threads"));
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM campaigns"), 1);
    assert_int_equal(sched_sql_int(db, "SELECT threads FROM campaigns"), 4); /* the new setting */
    /* and back (the same file, rewritten without threads) */
    free(c1);
    c1 = sched_campaign(dir, "sweep", 3, "1e-2, 1e-3", NULL);
    assert_int_equal(submit(db, c1, &out), 0);
    assert_non_null(strstr(out, "0 new"));
    free(out);
    free(after);
    after = job_and_point_rows(db);
    assert_string_equal(before, after);
    assert_int_equal(sched_sql_int(db, "SELECT threads FROM campaigns"), 1);
    free(before);
    free(after);
    sched_rm_rf(dir);
    free(dir), free(db), free(c1), free(c2);
}

static void test_submit_malformed_prints_one_line_exits_2_and_leaves_db_unchanged(void **state)
{
    (void)state;
    char *dir = sched_tmpdir();
    char *db = sched_fmt("%s/g.db", dir);
    char *fresh = sched_fmt("%s/never.db", dir);
    char *good = sched_campaign(dir, "good", 2, "1e-3", NULL);
    assert_int_equal(submit(db, good, NULL), 0);
    size_t len0;
    char *before = sched_read(db, &len0);
    assert_non_null(before);

    size_t n;
    const sched_bad_campaign *bad = sched_bad_campaigns(&n);
    for (size_t i = 0; i < n; i++) {
        char *path = sched_write_bad_campaign(dir, &bad[i]);
        char *out;
        int rc = submit(db, path, &out);
        if (rc != 2)
            fail_msg("%s: exit %d, want 2 (%s)", bad[i].name, rc, out);
        char *want = sched_fmt("%s: %s: ", path, bad[i].path);
        if (strncmp(out, want, strlen(want)) != 0)
            fail_msg("%s: \"%s\" does not start with \"%s\"", bad[i].name, out, want);
        char *nl = strchr(out, '\n');
        assert_non_null(nl);
        assert_int_equal(nl[1], '\0'); /* exactly one line */
        size_t len1;
        char *after = sched_read(db, &len1);
        assert_int_equal(len0, len1);
        assert_memory_equal(before, after, len0);
        assert_false(sched_exists(sched_fmt("%s-wal", db)));
        free(after);
        /* and a database that did not exist is not created */
        assert_int_equal(submit(fresh, path, NULL), 2);
        assert_false(sched_exists(fresh));
        free(out);
        free(want);
        free(path);
    }
    /* A missing file is bad input too. */
    char *out;
    char *missing = sched_fmt("%s/nope.json", dir);
    assert_int_equal(submit(db, missing, &out), 2);
    assert_non_null(strstr(out, "nope.json: cannot read"));
    free(out);
    free(before);
    sched_rm_rf(dir);
}

static void test_help_of_every_command(void **state)
{
    (void)state;
    const char *cmds[] = {"submit", "run", "status", "table", "export", "cancel", "retry", "jobs"};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        char *argv[] = {SCHED_GRANPACK, (char *)cmds[i], "--help", NULL};
        char *out;
        assert_int_equal(sched_run(argv, NULL, &out), 0);
        char *want = sched_fmt("usage: granpack %s", cmds[i]);
        assert_non_null(strstr(out, want));
        free(want);
        free(out);
    }
    char *argv[] = {SCHED_GRANPACK, "frobnicate", NULL};
    assert_int_equal(sched_run(argv, NULL, NULL), 2);
}

GP_TEST_MAIN("sched_submit", NULL, NULL,
             cmocka_unit_test(test_submit_is_idempotent_and_extension_adds_only_new_jobs),
             cmocka_unit_test(test_resubmission_with_only_threads_changed_adds_and_changes_no_job),
             cmocka_unit_test(test_submit_malformed_prints_one_line_exits_2_and_leaves_db_unchanged),
             cmocka_unit_test(test_help_of_every_command))
