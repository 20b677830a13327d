/* test_sched_selectors.c: which campaign and which jobs a command acts on
 * (issue 28 item 3).  --campaign takes a name exactly, or an id written in
 * digits only (gp_util_parse_id); job ids are range-checked; what matches
 * nothing is an error that changes nothing, and a command that acted on
 * nothing exits non-zero. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <limits.h>

#include "util.h"
#include "test_sched_util.h"

static void test_an_id_is_digits_only_and_fits(void **state)
{
    (void)state;
    static const struct {
        const char *text;
        long long id; /* 0: no id */
    } cases[] = {
        {"1", 1}, {"42", 42}, {"007", 7}, {"9223372036854775807", LLONG_MAX},
        {"9223372036854775808", 0}, {"99999999999999999999", 0}, {"0", 0}, {"", 0},
        {"1e0", 0}, {"1st-try", 0}, {"1 OR 1=1", 0}, {"+1", 0}, {"-1", 0}, {" 1", 0},
        {"1 ", 0}, {"0x1", 0}, {"1.0", 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        long long id = -5;
        int rc = gp_util_parse_id(cases[i].text, &id);
        if (cases[i].id ? rc != 0 || id != cases[i].id : rc != -1 || id != -5)
            fail_msg("\"%s\": rc %d, id %lld", cases[i].text, rc, id);
    }
}

/* A database with campaigns alpha (id 1) and beta (id 2), two queued jobs
 * each; *dir and *db are new. */
static void two_campaigns(char **dir, char **db)
{
    *dir = sched_tmpdir();
    *db = sched_fmt("%s/g.db", *dir);
    char *a = sched_campaign(*dir, "alpha", 2, "1e-3", NULL), *b = sched_campaign(*dir, "beta", 2, "1e-3", NULL);
    assert_int_equal(sched_gp(*db, NULL, NULL, "submit", a, (char *)NULL), 0);
    assert_int_equal(sched_gp(*db, NULL, NULL, "submit", b, (char *)NULL), 0);
    assert_int_equal(sched_sql_int(*db, "SELECT id FROM campaigns WHERE name = 'alpha'"), 1);
}

static void test_campaign_that_only_starts_with_an_id_selects_nothing(void **state)
{
    (void)state;
    char *dir, *db, *out;
    two_campaigns(&dir, &db);
    /* Each of these was read as campaign 1 (SQLite's CAST of "1st-try" is 1). */
    static const char *const not_ids[] = {"1st-try", "1e0", "1 OR 1=1", " 1", "+1"};
    for (size_t i = 0; i < sizeof not_ids / sizeof not_ids[0]; i++) {
        assert_int_equal(sched_gp(db, NULL, &out, "cancel", "--campaign", not_ids[i], (char *)NULL), 2);
        if (!strstr(out, sched_fmt("no campaign named \"%s\"", not_ids[i])))
            fail_msg("cancel --campaign \"%s\": %s", not_ids[i], out);
        free(out);
        assert_int_equal(sched_gp(db, NULL, NULL, "status", "--campaign", not_ids[i], (char *)NULL), 2);
    }
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 4);
    /* clean --outputs --campaign 1st-try removed campaign 1's outputs. */
    char *files = sched_fmt("%s.outputs/alpha", db), *kept = sched_fmt("%s/final.data", files);
    assert_int_equal(mkdir(sched_fmt("%s.outputs", db), 0755), 0);
    assert_int_equal(mkdir(files, 0755), 0);
    sched_write(kept, "data\n");
    assert_int_equal(sched_gp(db, NULL, NULL, "clean", "--outputs", "--campaign", "1st-try", (char *)NULL), 2);
    assert_true(sched_exists(kept));
    /* A name exactly, and an id in digits, still select. */
    sched_gp_says(db, 0, "cancelled 2 jobs", "cancel", "--campaign", "1", (char *)NULL);
    sched_gp_says(db, 0, "cancelled 2 jobs", "cancel", "--campaign", "beta", (char *)NULL);
    sched_done(dir, db);
}

static void test_job_ids_past_the_range_are_refused(void **state)
{
    (void)state;
    char *dir, *db, *out;
    two_campaigns(&dir, &db);
    /* strtoll made 99999999999999999999 LLONG_MAX, a job id like any other. */
    static const char *const cmds[] = {"cancel", "retry", "show"};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        assert_int_equal(sched_gp(db, NULL, &out, cmds[i], "99999999999999999999", (char *)NULL), 2);
        if (!strstr(out, "\"99999999999999999999\" is not a job id (a whole number from 1 to "
                         "9223372036854775807, in digits)"))
            fail_msg("%s: %s", cmds[i], out);
        free(out);
        assert_int_equal(sched_gp(db, NULL, NULL, cmds[i], "1e0", (char *)NULL), 2);
    }
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 4);
    sched_done(dir, db);
}

static void test_a_command_that_acted_on_nothing_exits_non_zero(void **state)
{
    (void)state;
    char *dir, *db;
    two_campaigns(&dir, &db);
    assert_int_equal(sched_gp(db, NULL, NULL, "cancel", "--campaign", "alpha", (char *)NULL), 0);
    /* Again: nothing left to cancel in alpha; beta is untouched. */
    sched_gp_says(db, 1, "no job to cancel", "cancel", "--campaign", "alpha", (char *)NULL);
    /* A job id that names no job, and a --where that matches none: usage errors. */
    sched_gp_says(db, 2, "no job 9", "cancel", "9", (char *)NULL);
    sched_gp_says(db, 2, "no job of campaign beta matches --where seed=99", "cancel", "--campaign", "beta",
                  "--where", "seed=99", (char *)NULL);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued'"), 2);
    sched_done(dir, db);
}

GP_TEST_MAIN("sched_selectors", NULL, NULL,
             cmocka_unit_test(test_an_id_is_digits_only_and_fits),
             cmocka_unit_test(test_campaign_that_only_starts_with_an_id_selects_nothing),
             cmocka_unit_test(test_job_ids_past_the_range_are_refused),
             cmocka_unit_test(test_a_command_that_acted_on_nothing_exits_non_zero))
