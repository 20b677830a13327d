/* test_sched_provenance.c: the scheduler keeps what made every result.
 * Half a campaign is run by a second build of the solver under another
 * revision (GP_BUILD_DIR/tests/tools/granpack-solve-other: the same sources,
 * GP_REVISION_OVERRIDE, see the Makefile), the other half by this build's
 * solver.  Then every attempt records its revision, `status` counts the
 * stale jobs, `table` and `export` refuse to average the point's seeds
 * (exit 2, the database unchanged) unless --allow-mixed, which adds how many
 * revisions, and `retry --stale` requeues exactly the other build's jobs,
 * whose old attempts stay in the history. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include "provenance.h"
#include "test_sched_util.h"

#define SOLVER GP_BUILD_DIR "/granpack-solve"
#define OTHER_SOLVER GP_BUILD_DIR "/tests/tools/granpack-solve-other"

/* 30 spheres with drag jam in a few thousand steps: a fraction of a second. */
#define CAMPAIGN(seeds)                                                                                    \
    "{\"name\": \"prov\", \"n_particles\": 30, \"seeds\": " #seeds ", \"friction\": [0.2],"              \
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [1.0], \"stress\": [\"tri\"]},"                         \
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}], \"max_attempts\": 1}"

static const char *const this_env[] = {"GRANPACK_SOLVE=" SOLVER, NULL};
static const char *const other_env[] = {"GRANPACK_SOLVE=" OTHER_SOLVER, NULL};

static void run_ok(const char *db, const char *const *env, const char *a, const char *b, const char *c)
{
    char *out = NULL;
    int rc = sched_gp(db, env, &out, a, b, c, (char *)NULL);
    if (rc != 0)
        fail_msg("granpack %s: exit %d: %s", a, rc, out ? out : "");
    free(out);
}

static void test_results_of_two_solver_revisions_are_never_averaged_unnoticed(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *half = sched_fmt("%s/half.json", dir), *all = sched_fmt("%s/all.json", dir);
    const char *ours = gp_provenance_revision();
    char *other = sched_fmt("%s-other", ours);
    sched_write(half, CAMPAIGN(2));
    sched_write(all, CAMPAIGN(4));

    /* Seeds 1-2 by the other build, then 3-4 by this one. */
    run_ok(db, other_env, "submit", half, NULL);
    run_ok(db, other_env, "run", "-j", "2");
    run_ok(db, this_env, "submit", "--extend", all);
    run_ok(db, this_env, "run", "-j", "2");
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);
    /* Every attempt names the revision that ran it, and that is the result's. */
    char *q = sched_fmt("SELECT count(*) FROM attempts a JOIN jobs j ON j.id = a.job WHERE"
                        " a.solver_revision = '%s' AND j.seed <= 2 AND"
                        " json_extract(j.result, '$.provenance.revision') = '%s'", other, other);
    assert_int_equal(sched_sql_int(db, q), 2);
    q = sched_fmt("SELECT count(*) FROM attempts a JOIN jobs j ON j.id = a.job WHERE"
                  " a.solver_revision = '%s' AND j.seed > 2 AND"
                  " json_extract(j.result, '$.provenance.revision') = '%s'", ours, ours);
    assert_int_equal(sched_sql_int(db, q), 2);

    /* status: two stale jobs against this build's solver, none against the other. */
    char *out = NULL;
    assert_int_equal(sched_gp(db, this_env, &out, "status", (char *)NULL), 0);
    printf("%s", out);
    assert_non_null(strstr(out, "stale: 2 done jobs of prov made by another solver revision"));
    free(out);
    assert_int_equal(sched_gp(db, this_env, &out, "status", "--json", (char *)NULL), 0);
    assert_non_null(strstr(out, "\"stale\":\t2"));
    free(out);
    assert_int_equal(sched_gp(db, other_env, &out, "status", "--json", (char *)NULL), 0);
    assert_non_null(strstr(out, "\"stale\":\t2")); /* its own two are current, ours stale */
    free(out);

    /* table and export refuse, in one line naming the point, and change nothing. */
    size_t before_len, after_len;
    char *before = sched_read(db, &before_len);
    char *report_dir = sched_fmt("%s/report", dir);
    const char *refusing[][3] = {{"table", NULL, NULL}, {"export", NULL, NULL}, {"report", "-o", report_dir}};
    for (size_t k = 0; k < sizeof refusing / sizeof refusing[0]; k++) {
        int rc = sched_gp(db, this_env, &out, refusing[k][0], refusing[k][1], refusing[k][2], (char *)NULL);
        printf("  %s: exit %d: %s", refusing[k][0], rc, out);
        assert_int_equal(rc, 2);
        assert_non_null(strstr(out, "1 point averages seeds made by different solver revisions"));
        assert_non_null(strstr(out, "campaign prov, method I, friction 0.2, pressure 0.01: 2 revisions"));
        assert_non_null(strchr(out, '\n'));
        assert_null(strchr(strchr(out, '\n') + 1, '\n')); /* one line */
        free(out);
    }
    assert_false(sched_exists(sched_fmt("%s/prov/index.html", report_dir)));
    assert_false(sched_exists(sched_fmt("%s/index.html", report_dir)));
    char *after = sched_read(db, &after_len);
    assert_int_equal(before_len, after_len);
    assert_memory_equal(before, after, before_len);
    free(before);
    free(after);

    /* --allow-mixed aggregates the four seeds and says how many revisions. */
    assert_int_equal(sched_gp(db, this_env, &out, "table", "--allow-mixed", (char *)NULL), 0);
    assert_non_null(strstr(out, " revs"));
    assert_non_null(strstr(out, "4/4"));
    free(out);
    assert_int_equal(sched_gp(db, this_env, &out, "export", "--allow-mixed", (char *)NULL), 0);
    char *eol = strstr(out, "\r\n");
    assert_non_null(eol);
    assert_true(eol - out > 17 && strncmp(eol - 17, ",solver_revisions", 17) == 0);
    assert_non_null(strstr(eol + 2, ",4,4,"));   /* n and seeds */
    assert_non_null(strstr(eol + 2, ",2\r\n")); /* the last column */
    free(out);
    /* The report with --allow-mixed: drawn, its page naming both revisions. */
    assert_int_equal(sched_gp(db, this_env, &out, "report", "--allow-mixed", "--paper-only", "-o", report_dir,
                              (char *)NULL), 0);
    free(out);
    char *page = sched_read(sched_fmt("%s/prov/index.html", report_dir), NULL);
    assert_non_null(page);
    assert_non_null(strstr(page, sched_fmt("<td class=\"t\">%s</td>", ours)));
    assert_non_null(strstr(page, sched_fmt("<td class=\"t\">%s</td>", other)));
    free(page);
    /* The per-job export averages nothing: never refused. */
    assert_int_equal(sched_gp(db, this_env, &out, "export", "--per-job", (char *)NULL), 0);
    free(out);

    /* retry --stale requeues exactly the other build's two jobs. */
    assert_int_equal(sched_gp(db, this_env, &out, "retry", "--stale", (char *)NULL), 0);
    assert_non_null(strstr(out, "requeued 2 jobs"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'queued' AND seed <= 2"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done' AND seed > 2"), 2);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM states s JOIN jobs j ON j.id = s.job"
                                       " WHERE j.seed <= 2"), 0);
    /* Their old attempts stay, as 'stale', with the results they made. */
    q = sched_fmt("SELECT count(*) FROM attempts WHERE outcome = 'stale' AND solver_revision = '%s'"
                  " AND json_extract(result, '$.provenance.revision') = '%s'", other, other);
    assert_int_equal(sched_sql_int(db, q), 2);
    /* Nothing stale is left to requeue: exit 1, as when retry finds no failed job. */
    assert_int_equal(sched_gp(db, this_env, &out, "retry", "--stale", (char *)NULL), 1);
    assert_non_null(strstr(out, "requeued 0 jobs"));
    assert_non_null(strstr(out, "no stale job to retry"));
    free(out);

    /* Rerun by this build: one revision, the table aggregates again. */
    run_ok(db, this_env, "run", "-j", "2");
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'done'"), 4);
    assert_int_equal(sched_gp(db, this_env, &out, "table", (char *)NULL), 0);
    assert_non_null(strstr(out, "4/4"));
    free(out);
    assert_int_equal(sched_gp(db, this_env, &out, "status", (char *)NULL), 0);
    assert_null(strstr(out, "stale:"));
    free(out);
    sched_rm_rf(dir);
}

GP_TEST_MAIN("sched_provenance", NULL, NULL,
             cmocka_unit_test(test_results_of_two_solver_revisions_are_never_averaged_unnoticed))
