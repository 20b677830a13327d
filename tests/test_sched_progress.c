/* test_sched_progress.c: granpack run's ETA (scheduler/run/progress.h,
 * issue 29 item 8): it comes from the cost model, counts down between two
 * estimates (between job completions), and without a terminal a progress
 * line carrying it is printed every --progress seconds. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>
#include <math.h>

#include "run/progress.h"
#include "test_sched_util.h"

static void test_eta_counts_down_between_estimates(void **state)
{
    (void)state;
    gp_progress p;
    memset(&p, 0, sizeof p);
    gp_progress_totals t;
    memset(&t, 0, sizeof t);
    t.n[GP_JOB_QUEUED] = 3;
    t.n[GP_JOB_RUNNING] = 1;
    p.slots = 2;
    assert_true(gp_progress_eta_seconds(&p, &t, 1000) == -1); /* no estimate yet */
    p.estimated = 1;
    p.est_left = 100;
    p.est_longest = 10;
    p.est_pending = 4;
    p.est_at = 1000;
    assert_true(fabs(gp_progress_eta_seconds(&p, &t, 1000) - 50) < 1e-9); /* 100 s over 2 slots */
    assert_true(fabs(gp_progress_eta_seconds(&p, &t, 1010) - 40) < 1e-9); /* 10 s later, no completion */
    assert_true(gp_progress_eta_seconds(&p, &t, 1100) == 0);
    p.slots = 8; /* more slots than jobs: the 4 jobs run at once */
    assert_true(fabs(gp_progress_eta_seconds(&p, &t, 1000) - 25) < 1e-9);
    p.est_longest = 60; /* never less than the longest job */
    assert_true(fabs(gp_progress_eta_seconds(&p, &t, 1000) - 60) < 1e-9);
    memset(&t, 0, sizeof t); /* nothing left */
    assert_true(gp_progress_eta_seconds(&p, &t, 1000) == 0);
}

/* On a fresh database the estimate is the dry run's: the sum of its
 * estimated_seconds, made of every queued job. */
static void test_estimate_is_the_dry_runs_on_a_fresh_database(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_submit_campaign(db, NULL, dir, "eta", 3, "1e-2, 1e-3, 1e-4", NULL);
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--dry-run", "--json", camp, NULL), 0);
    cJSON *arr = cJSON_Parse(out);
    assert_non_null(arr);
    double want = 0, longest = 0;
    const cJSON *o;
    cJSON_ArrayForEach(o, arr) {
        double s = cJSON_GetNumberValue(cJSON_GetObjectItem(o, "estimated_seconds"));
        want += s;
        longest = s > longest ? s : longest;
    }
    cJSON_Delete(arr);
    free(out);
    gp_store *s;
    char err[512];
    assert_int_equal(gp_store_open(db, 0, &s, err, sizeof err), 0);
    gp_progress p;
    memset(&p, 0, sizeof p);
    p.store = s;
    p.slots = 1;
    gp_progress_totals t;
    gp_progress_count(&p, &t);
    gp_progress_estimate(&p, &t);
    assert_true(p.estimated);
    assert_int_equal(p.est_pending, 9);
    assert_true(want > 0 && fabs(p.est_left - want) < 1e-9 * want);
    assert_true(fabs(p.est_longest - longest) < 1e-9 * longest);
    double at = p.est_at;
    gp_progress_estimate(&p, &t); /* the counts did not change: the same estimate */
    assert_true(p.est_at == at);
    gp_store_close(s);
    sched_rm_rf(dir);
    free(dir), free(db), free(camp);
}

static void test_progress_lines_without_a_terminal(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "eta", 3, "1e-2", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=900", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "1", "--progress", "0.5", NULL), 0);
    const char *line = strstr(out, "granpack run: progress: [");
    if (!line)
        fail_msg("no progress line in:\n%s", out);
    const char *eta = strstr(line, ", ETA ");
    assert_non_null(eta);
    assert_true(eta[6] >= '0' && eta[6] <= '9'); /* an estimate, not "--" */
    free(out);
    /* --progress 0: none */
    assert_int_equal(sched_gp(db, NULL, NULL, "retry", "--done", "--campaign", "eta", NULL), 0);
    assert_int_equal(sched_gp(db, env, &out, "run", "-j", "1", "--progress", "0", NULL), 0);
    assert_null(strstr(out, "progress: ["));
    free(out);
    assert_int_equal(sched_gp(db, env, NULL, "run", "--progress", "-1", NULL), 2);
    sched_rm_rf(dir);
    free(dir), free(db), free(camp);
}

GP_TEST_MAIN("sched_progress", NULL, NULL,
             cmocka_unit_test(test_eta_counts_down_between_estimates),
             cmocka_unit_test(test_estimate_is_the_dry_runs_on_a_fresh_database),
             cmocka_unit_test(test_progress_lines_without_a_terminal))
