/* test_solve_job: granpack-solve's job mode end to end on small systems. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>
#include <cmocka.h>
#include "test_main.h"

#include "exit_codes.h"
#include "initial.h"
#include "lmp_compare.h"
#include "run_capture.h"
#include "solve_job.h"
#include "stress.h"

static char dir[256];

static int make_dir(void **state)
{
    (void)state;
    return gp_test_tempdir(dir, sizeof dir);
}

/* Runs a job given as JSON text; returns the exit code, result in *out. */
static int solve(const char *name, const char *job, cJSON **out)
{
    return gp_test_solve(dir, name, job, NULL, out, NULL, 0);
}

#define SMALL_JOB(seed, extra)                                                                        \
    "{\"n_particles\": 60, \"seed\": " #seed ", \"friction\": 0.2,"                                   \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.0, \"stress\": \"tri\"},"                          \
    " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}" extra "}"

static void test_same_job_twice_gives_identical_numbers(void **state)
{
    (void)state;
    cJSON *a, *b;
    assert_int_equal(solve("same_a", SMALL_JOB(5, ""), &a), 0);
    assert_int_equal(solve("same_b", SMALL_JOB(5, ""), &b), 0);
    assert_non_null(a);
    assert_non_null(b);
    gp_test_drop_timing(a);
    gp_test_drop_timing(b);
    char *ta = cJSON_PrintUnformatted(a), *tb = cJSON_PrintUnformatted(b);
    assert_string_equal(ta, tb);
    cJSON *st = cJSON_GetArrayItem(cJSON_GetObjectItem(a, "states"), 0);
    double phi = cJSON_GetNumberValue(cJSON_GetObjectItem(st, "phi"));
    double p = cJSON_GetNumberValue(cJSON_GetObjectItem(st, "pressure_measured"));
    double t_jam = cJSON_GetNumberValue(cJSON_GetObjectItem(st, "t_jam"));
    double t = cJSON_GetNumberValue(cJSON_GetObjectItem(st, "time"));
    printf("  phi %.4f, P %.4g, t_jam %.1f, t %.1f\n", phi, p, t_jam, t);
    /* A jammed packing: dense, at the applied pressure, run past 2 t_jam. */
    assert_true(phi > 0.55 && phi < 0.70);
    assert_true(fabs(p / 1e-2 - 1.0) < 0.02);
    assert_true(t >= 2.0 * t_jam);
    free(ta);
    free(tb);
    cJSON_Delete(a);
    cJSON_Delete(b);
}

static void test_different_seeds_differ(void **state)
{
    (void)state;
    cJSON *a, *b;
    assert_int_equal(solve("seed_a", SMALL_JOB(1, ""), &a), 0);
    assert_int_equal(solve("seed_b", SMALL_JOB(2, ""), &b), 0);
    double pa = cJSON_GetNumberValue(
        cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(a, "states"), 0), "phi"));
    double pb = cJSON_GetNumberValue(
        cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(b, "states"), 0), "phi"));
    assert_true(pa != pb);
    cJSON_Delete(a);
    cJSON_Delete(b);
}

static void test_job_that_cannot_jam_fails_with_error_state(void **state)
{
    (void)state;
    cJSON *r;
    int rc = solve("nojam", SMALL_JOB(1, ", \"jamming\": {\"max_time\": 40}"), &r);
    assert_int_equal(rc, GP_SOLVE_EXIT_DETERMINISTIC); /* every run fails so: exit 3, not 1 */
    assert_non_null(r);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(r, "status")), "error");
    assert_non_null(strstr(cJSON_GetStringValue(cJSON_GetObjectItem(r, "error")), "did not jam"));
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(r, "states")), 0);
    cJSON_Delete(r);
}

static void test_result_matches_schema(void **state)
{
    (void)state;
    char rp[320];
    snprintf(rp, sizeof rp, "%s/same_a.result.json", dir);
    char *argv[] = {"tests/validate-json.py", "schemas/result.schema.json", rp, NULL};
    char err[4096];
    int rc = gp_test_run_stderr(argv, err, sizeof err);
    if (rc != 0)
        printf("  %s", err);
    assert_int_equal(rc, 0);
}

static void test_final_packing_is_a_data_file_lmp_reads(void **state)
{
    (void)state;
    char job[1024], data[320], input[320], log[320];
    snprintf(data, sizeof data, "%s/final.data", dir);
    snprintf(job, sizeof job, SMALL_JOB(4, ", \"output\": {\"final_data\": \"%s\"}"), data);
    cJSON *r;
    assert_int_equal(solve("final", job, &r), 0);
    cJSON_Delete(r);
    assert_int_equal(access(data, R_OK), 0);
    if (!gp_test_have_lmp()) {
        printf("SKIPPED LOUDLY: lmp is not installed; the data file was not read back by LAMMPS\n");
        skip();
    }
    snprintf(input, sizeof input, "%s/read.lmp", dir);
    snprintf(log, sizeof log, "%s/read.log", dir);
    char text[1024];
    snprintf(text, sizeof text,
             "units lj\natom_style sphere\nboundary p p p\ncomm_modify vel yes\nread_data %s\n"
             "pair_style gran/hooke/history 1.0 1.0 0.5 0.5 0.2 1\npair_coeff * *\nrun 0\n", data);
    gp_test_write_text(input, text);
    char *argv[] = {"lmp", "-in", input, "-log", "none", NULL};
    assert_int_equal(gp_test_run_program(argv, log), 0);
    char *out = gp_test_slurp(log);
    assert_non_null(strstr(out, "60 atoms"));
    free(out);
}

static void expect_rejected(const char *name, const char *job, const char *path_in_message)
{
    gp_test_expect_rejected(dir, name, job, path_in_message);
}

static void test_malformed_jobs_are_rejected_without_result(void **state)
{
    (void)state;
    expect_rejected("notjson", "{\"n_particles\": 60,", "JSON");
    expect_rejected("wrongtype", "{\"n_particles\": \"sixty\", \"seed\": 1, \"friction\": 0.2,"
                                 " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"},"
                                 " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}}", "$.n_particles");
    expect_rejected("negative", "{\"n_particles\": 60, \"seed\": 1, \"friction\": 0.2,"
                                " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"},"
                                " \"protocol\": {\"method\": \"I\", \"pressure\": -1e-2}}", "$.protocol.pressure");
    expect_rejected("method", "{\"n_particles\": 60, \"seed\": 1, \"friction\": 0.2,"
                              " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"},"
                              " \"protocol\": {\"method\": \"VI\", \"pressure\": 1e-2}}", "$.protocol.method");
    expect_rejected("tiny", "{\"n_particles\": 1, \"seed\": 1, \"friction\": 0.2,"
                            " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"},"
                            " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}}", "$.n_particles");
    expect_rejected("nan", "{\"n_particles\": 60, \"seed\": 1, \"friction\": NaN,"
                           " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"},"
                           " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}}", "NaN");
}

/* A job that stops after 40 tau (it cannot jam by then): a result in a
 * few milliseconds, status "error", with its thread count. */
#define QUICK_JOB(extra) SMALL_JOB(1, ", \"jamming\": {\"max_time\": 40}" extra)

/* The "threads" of the result of QUICK_JOB(job_extra) run with the extra
 * arguments (or NULL) and $GRANPACK_THREADS = env (or unset). */
static int threads_used(const char *name, const char *job_extra, const char *const *args, const char *env)
{
    char job[1024], err[4096];
    snprintf(job, sizeof job, QUICK_JOB("%s"), job_extra);
    if (env)
        setenv("GRANPACK_THREADS", env, 1);
    else
        unsetenv("GRANPACK_THREADS");
    cJSON *r;
    int rc = gp_test_solve(dir, name, job, args, &r, err, sizeof err);
    unsetenv("GRANPACK_THREADS");
    if (rc != GP_SOLVE_EXIT_DETERMINISTIC)
        printf("  %s: exit %d: %s", name, rc, err);
    assert_int_equal(rc, GP_SOLVE_EXIT_DETERMINISTIC); /* a quick job that does not jam: a result all the same */
    assert_non_null(r);
    /* never in the job echo, whoever set it */
    assert_null(cJSON_GetObjectItem(cJSON_GetObjectItem(r, "job"), "threads"));
    int threads = (int)gp_test_number(r, "threads");
    cJSON_Delete(r);
    return threads;
}

static void test_threads_from_option_over_job_over_environment(void **state)
{
    (void)state;
    const char *three[] = {"--threads", "3", NULL};
    assert_int_equal(threads_used("thr_none", "", NULL, NULL), 1);
    assert_int_equal(threads_used("thr_env", "", NULL, "4"), 4);
    assert_int_equal(threads_used("thr_job", ", \"threads\": 2", NULL, "4"), 2);
    assert_int_equal(threads_used("thr_opt", ", \"threads\": 2", three, "4"), 3);
    assert_int_equal(threads_used("thr_opt_only", "", three, NULL), 3);
    assert_int_equal(threads_used("thr_empty_env", "", NULL, ""), 1); /* set but empty: not set */
    /* "auto" at each level: a job this small (below GP_PARALLEL_MIN) gets
     * one thread (test_governor has the rule's other side). */
    const char *automatic[] = {"--threads", "auto", NULL};
    assert_int_equal(threads_used("thr_auto_job", ", \"threads\": \"auto\"", NULL, "4"), 1);
    assert_int_equal(threads_used("thr_auto_opt", ", \"threads\": 2", automatic, NULL), 1);
    assert_int_equal(threads_used("thr_auto_env", "", NULL, "auto"), 1);
}

static void test_results_differ_only_in_threads(void **state)
{
    (void)state;
    const char *one[] = {"--threads", "1", NULL}, *three[] = {"--threads", "3", NULL};
    cJSON *a, *b;
    assert_int_equal(gp_test_solve(dir, "thr_1", QUICK_JOB(""), one, &a, NULL, 0), GP_SOLVE_EXIT_DETERMINISTIC);
    assert_int_equal(gp_test_solve(dir, "thr_3", QUICK_JOB(", \"threads\": 7"), three, &b, NULL, 0), GP_SOLVE_EXIT_DETERMINISTIC);
    assert_int_equal((int)gp_test_number(a, "threads"), 1);
    assert_int_equal((int)gp_test_number(b, "threads"), 3);
    gp_test_drop_timing(a);
    gp_test_drop_timing(b);
    char *ta = cJSON_PrintUnformatted(a), *tb = cJSON_PrintUnformatted(b);
    assert_string_equal(ta, tb); /* the job echo included: threads is not part of the job */
    free(ta);
    free(tb);
    cJSON_Delete(a);
    cJSON_Delete(b);
}

/* A bad --threads or $GRANPACK_THREADS: one line naming it, exit 2, no result. */
static void expect_bad_threads(const char *name, const char *option, const char *env, const char *must_contain)
{
    const char *args[] = {"--threads", option, NULL};
    char err[4096];
    cJSON *r;
    if (env)
        setenv("GRANPACK_THREADS", env, 1);
    int rc = gp_test_solve(dir, name, QUICK_JOB(""), option ? args : NULL, &r, err, sizeof err);
    unsetenv("GRANPACK_THREADS");
    printf("  %s", err);
    assert_int_equal(rc, 2);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, must_contain));
    assert_null(r);
}

static void test_bad_threads_option_or_environment_is_a_usage_error(void **state)
{
    (void)state;
    expect_bad_threads("thr_zero", "0", NULL, "--threads: expected a whole number from 1 to 256 or auto, got '0'");
    expect_bad_threads("thr_big", "257", NULL, "--threads: expected a whole number from 1 to 256 or auto, got '257'");
    expect_bad_threads("thr_word", "two", NULL, "--threads: expected a whole number");
    expect_bad_threads("thr_frac", "1.5", NULL, "--threads: expected a whole number");
    expect_bad_threads("thr_blank", "", NULL, "--threads: expected a whole number");
    expect_bad_threads("thr_env_zero", NULL, "0", "GRANPACK_THREADS: expected a whole number from 1 to 256 or auto, got '0'");
    expect_bad_threads("thr_env_word", NULL, "many", "GRANPACK_THREADS: expected a whole number");
    /* checked even where --threads would win */
    expect_bad_threads("thr_env_overridden", "2", "300", "GRANPACK_THREADS: expected a whole number");
}

static void test_initial_kinetic_energy_is_exact_with_zero_momentum(void **state)
{
    (void)state;
    const char *text = "{\"n_particles\": 500, \"seed\": 9, \"friction\": 0.2,"
                       " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0, \"stress\": \"tri\"},"
                       " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2},"
                       " \"initial\": {\"placement\": \"overlapping\", \"kinetic_energy\": 7.5e-4}}";
    gp_job job;
    char err[512];
    assert_int_equal(gp_job_parse(text, "inline", &job, err, sizeof err), 0);
    gp_sim s;
    memset(&s, 0, sizeof s);
    gsl_rng *rng = gp_initial_rng(job.seed);
    assert_int_equal(gp_initial_state(&s, &job, rng, err, sizeof err), 0);
    double ke = gp_stress_translational_ke(&s.p) / s.p.n;
    double mom[3];
    gp_particles_momentum(&s.p, mom);
    printf("  KE per particle %.17g (asked 7.5e-4), momentum %.1e %.1e %.1e\n", ke, mom[0], mom[1], mom[2]);
    assert_true(fabs(ke / 7.5e-4 - 1.0) < 1e-12);
    for (int k = 0; k < 3; k++)
        assert_true(fabs(mom[k]) < 1e-12);
    gsl_rng_free(rng);
    gp_sim_free(&s);
    gp_job_free(&job);
}

/* A method I job of N = 100 at P = 1e-2 that jams at about 490 tau. */
#define HOLD_JOB(jamming)                                                                             \
    "{\"n_particles\": 100, \"seed\": 1, \"friction\": 0.2,"                                         \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 1.0, \"stress\": \"tri\"},"                         \
    " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}" jamming "}"

/* The numbers of the state without the keys a hold adds. */
static char *state_without_hold(const cJSON *st)
{
    cJSON *c = cJSON_Duplicate(st, 1);
    cJSON_DeleteItemFromObject(c, "time_jammed");
    cJSON_DeleteItemFromObject(c, "phi_jammed");
    char *text = cJSON_PrintUnformatted(c);
    cJSON_Delete(c);
    return text;
}

/* A stage held to hold_pressure_time / P = 5 / 1e-2 = 500 tau: it jams
 * first where the same job without a hold ends (that run's time and phi are
 * its time_jammed and phi_jammed, bit for bit), runs on at the target and
 * ends at the first jammed check at or after 500 tau, at the pressure.  A
 * hold_time of 500 holds it the same: the same state.  Without a hold the
 * result has neither the new keys nor the holds in its echo. */
static void test_held_stage_runs_to_its_hold_and_reports_its_first_jamming(void **state)
{
    (void)state;
    cJSON *plain, *scaled, *timed;
    assert_int_equal(solve("hold_plain", HOLD_JOB(""), &plain), 0);
    assert_int_equal(solve("hold_scaled", HOLD_JOB(", \"jamming\": {\"hold_pressure_time\": 5}"), &scaled), 0);
    assert_int_equal(solve("hold_timed", HOLD_JOB(", \"jamming\": {\"hold_time\": 500}"), &timed), 0);
    cJSON *p = gp_test_state(plain, 0), *s = gp_test_state(scaled, 0), *t = gp_test_state(timed, 0);
    double t_plain = gp_test_number(p, "time"), t_jam = gp_test_number(s, "t_jam");
    double t_first = gp_test_number(s, "time_jammed"), t_end = gp_test_number(s, "time");
    printf("  no hold: ends at %g tau (t_jam %g), phi %.9f; held to 500 tau: first jammed at %g, ends at %g, "
           "phi %.9f -> %.9f\n", t_plain, gp_test_number(p, "t_jam"), gp_test_number(p, "phi"), t_first, t_end,
           gp_test_number(s, "phi_jammed"), gp_test_number(s, "phi"));
    assert_true(t_plain < 500.0); /* so that the hold holds it */
    assert_true(t_first == t_plain);
    assert_true(gp_test_number(s, "phi_jammed") == gp_test_number(p, "phi"));
    assert_true(gp_test_number(s, "t_jam") == gp_test_number(p, "t_jam"));
    assert_true(t_first >= 2.0 * t_jam && t_first < 500.0);
    assert_true(t_end >= 500.0 && t_end < 500.0 + 10.0 + 1e-9); /* settled: the first check at or after the hold */
    assert_true(fabs(gp_test_number(s, "pressure_measured") / 1e-2 - 1.0) < 1e-2);
    assert_true(gp_test_number(s, "steps") == t_end / 0.02);
    /* the same hold, given as a time */
    char *a = state_without_hold(s), *b = state_without_hold(t);
    assert_string_equal(a, b);
    assert_true(gp_test_number(t, "time_jammed") == t_first);
    free(a);
    free(b);
    /* no hold: no hold keys, in the state or in the echo */
    assert_null(cJSON_GetObjectItem(p, "time_jammed"));
    assert_null(cJSON_GetObjectItem(p, "phi_jammed"));
    cJSON *jm = cJSON_GetObjectItem(cJSON_GetObjectItem(plain, "job"), "jamming");
    assert_null(cJSON_GetObjectItem(jm, "hold_time"));
    jm = cJSON_GetObjectItem(cJSON_GetObjectItem(scaled, "job"), "jamming");
    assert_true(gp_test_number(jm, "hold_pressure_time") == 5 && gp_test_number(jm, "hold_time") == 0);
    char rp[320], err[4096];
    snprintf(rp, sizeof rp, "%s/hold_scaled.result.json", dir);
    char *argv[] = {"tests/validate-json.py", "schemas/result.schema.json", rp, NULL};
    int rc = gp_test_run_stderr(argv, err, sizeof err);
    if (rc != 0)
        printf("  %s", err);
    assert_int_equal(rc, 0);
    cJSON_Delete(plain);
    cJSON_Delete(scaled);
    cJSON_Delete(timed);
}

/* A hold longer than max_time could never end: refused in one line naming
 * both fields, exit 2, no result. */
static void test_hold_longer_than_max_time_is_refused(void **state)
{
    (void)state;
    expect_rejected("hold_long", HOLD_JOB(", \"jamming\": {\"max_time\": 400, \"hold_time\": 400}"),
                    "$.jamming.hold_time: must be < jamming.max_time (400), got 400");
    expect_rejected("hold_p_long", HOLD_JOB(", \"jamming\": {\"max_time\": 400, \"hold_pressure_time\": 5}"),
                    "$.jamming.hold_pressure_time: holds the stage at protocol.pressure 0.01 for 500 tau");
    expect_rejected("hold_negative", HOLD_JOB(", \"jamming\": {\"hold_pressure_time\": -5}"),
                    "$.jamming.hold_pressure_time: must be a number >= 0");
}

/* A stage that jammed during its hold and not once after it, within
 * max_time, fails as one that never jammed, saying so (exit 3). */
static void test_held_stage_that_does_not_jam_again_fails(void **state)
{
    (void)state;
    cJSON *r;
    /* Checks every 10 tau: after a hold of 500.5, max_time 505 leaves none. */
    int rc = solve("hold_nojam", HOLD_JOB(", \"jamming\": {\"hold_time\": 500.5, \"max_time\": 505}"), &r);
    assert_int_equal(rc, GP_SOLVE_EXIT_DETERMINISTIC);
    const char *e = cJSON_GetStringValue(cJSON_GetObjectItem(r, "error"));
    printf("  %s\n", e);
    assert_non_null(strstr(e, "did not jam again after its hold of 500.5 tau (it jammed at 490 tau)"));
    cJSON_Delete(r);
}

/* --deadline: each run checkpoints and exits 75 shortly before its deadline
 * (here a fifth of the uninterrupted run's wall time, measured just before:
 * the margin is then a tenth of it; about four stops on a steady machine,
 * two or more unless it got more than twice as fast), each next run goes on
 * from the checkpoint (the steps of CKPT.progress grow), and the chain ends
 * with the result of an uninterrupted run bit for bit.  One link of the
 * chain is given its deadline by $GRANPACK_DEADLINE (a Unix time) instead. */
static void test_deadline_checkpoints_exits_75_and_the_chain_gives_the_same_result(void **state)
{
    (void)state;
    const char *job = "{\"n_particles\": 220, \"seed\": 3, \"friction\": 0.2,"
                      " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.0, \"stress\": \"tri\"},"
                      " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}}";
    cJSON *want, *got = NULL;
    assert_int_equal(solve("deadline_ref", job, &want), 0);
    const double wall = cJSON_GetNumberValue(cJSON_GetObjectItem(want, "wall_seconds"));
    assert_true(wall > 0.0);
    char ckpt[512], err[4096], seconds[32];
    snprintf(ckpt, sizeof ckpt, "%s/deadline.ckpt", dir);
    snprintf(seconds, sizeof seconds, "%.3f", wall / 5.0);
    unlink(ckpt);
    const char *extra[] = {"--checkpoint", ckpt, "--checkpoint-interval", "3600", "--deadline", seconds, NULL};
    const char *by_env[] = {"--checkpoint", ckpt, "--checkpoint-interval", "3600", NULL};
    int stops = 0, rc = 75;
    long before = -1;
    for (int run = 0; run < 100 && rc == 75; run++) {
        if (run == 1) {
            char at[64];
            struct timespec now;
            clock_gettime(CLOCK_REALTIME, &now);
            snprintf(at, sizeof at, "%.3f", (double)now.tv_sec + 1e-9 * (double)now.tv_nsec + wall / 5.0);
            setenv("GRANPACK_DEADLINE", at, 1);
        }
        rc = gp_test_solve(dir, "deadline", job, run == 1 ? by_env : extra, &got, err, sizeof err);
        unsetenv("GRANPACK_DEADLINE");
        if (rc != 75)
            break;
        stops++;
        assert_null(got); /* stopped: no result */
        got = NULL;
        assert_non_null(strstr(err, "checkpointed at step"));
        long steps = gp_test_progress_steps(ckpt);
        if (!(steps > before))
            fail_msg("run %d stopped at step %ld after one that stopped at %ld: %s", run, steps, before, err);
        before = steps;
    }
    printf("  %d runs stopped at their deadline of %s s, then one finished\n", stops, seconds);
    assert_int_equal(rc, 0);
    assert_true(stops >= 2);
    assert_non_null(got);
    assert_int_equal(access(ckpt, F_OK), -1); /* the checkpoint and its progress file served */
    assert_int_equal(gp_test_progress_steps(ckpt), -1);
    gp_test_drop_timing(want);
    gp_test_drop_timing(got);
    /* The coarse series too, sampled across the stops as without them. */
    const cJSON *series = cJSON_GetObjectItem(gp_test_state(got, 0), "coarse_series");
    assert_true(cJSON_GetArraySize(cJSON_GetObjectItem(series, "t")) > 50);
    char *ta = cJSON_PrintUnformatted(want), *tb = cJSON_PrintUnformatted(got);
    assert_string_equal(ta, tb);
    free(ta);
    free(tb);
    cJSON_Delete(want);
    cJSON_Delete(got);
}

/* A deadline without a checkpoint, or one that is not a number, is a usage
 * error in one line; $GRANPACK_DEADLINE without --checkpoint is not looked at. */
static void test_bad_deadline_is_a_usage_error(void **state)
{
    (void)state;
    char ckpt[512], err[4096];
    snprintf(ckpt, sizeof ckpt, "%s/bad_deadline.ckpt", dir);
    const char *no_ckpt[] = {"--deadline", "10", NULL};
    const char *negative[] = {"--checkpoint", ckpt, "--deadline", "-3", NULL};
    const char *const *bad[] = {no_ckpt, negative};
    cJSON *r;
    for (int k = 0; k < 2; k++) {
        assert_int_equal(gp_test_solve(dir, "bad_deadline", SMALL_JOB(1, ""), bad[k], &r, err, sizeof err), 2);
        assert_null(r);
        assert_int_equal(gp_test_count_lines(err), 1);
        assert_non_null(strstr(err, "--deadline"));
    }
    const char *with_ckpt[] = {"--checkpoint", ckpt, NULL};
    setenv("GRANPACK_DEADLINE", "soon", 1);
    assert_int_equal(gp_test_solve(dir, "bad_deadline", SMALL_JOB(1, ""), with_ckpt, &r, err, sizeof err), 2);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, "GRANPACK_DEADLINE"));
    assert_int_equal(gp_test_solve(dir, "bad_deadline", SMALL_JOB(1, ""), NULL, &r, err, sizeof err), 0);
    unsetenv("GRANPACK_DEADLINE");
    assert_non_null(r);
    cJSON_Delete(r);
}

/* The solver writes only its own files.  Each case of the hardening
 * round failed on the code before it: `--checkpoint notes.txt` (a file that is
 * no checkpoint) said "starting afresh", exited 0 and deleted notes.txt when
 * the result was written; `--checkpoint JOB.json` deleted the job; `-o X
 * --checkpoint X` exited 0 with no result; `-o` into a missing directory and a
 * directory at the checkpoint path were found only after the run.  Now each is
 * one line naming the file, exit 2, before anything runs, and the files are
 * as they were. */
static void expect_refused_files(const char *what, const char *o, const char *ckpt, const char *needle)
{
    char job[512], err[4096];
    snprintf(job, sizeof job, "%s/own.json", dir);
    gp_test_write_text(job, QUICK_JOB(""));
    char *argv[8] = {GP_BUILD_DIR "/granpack-solve", job};
    int n = 2;
    if (o)
        argv[n++] = "-o", argv[n++] = (char *)o;
    if (ckpt)
        argv[n++] = "--checkpoint", argv[n++] = (char *)ckpt;
    argv[n] = NULL;
    int rc = gp_test_run_stderr(argv, err, sizeof err);
    if (rc != GP_SOLVE_EXIT_BAD_JOB || gp_test_count_lines(err) != 1 || !strstr(err, needle))
        fail_msg("%s: exit %d, wanted 2 and one line with \"%s\": %s", what, rc, needle, err);
    char *text = gp_test_slurp(job);
    assert_non_null(text);
    assert_string_equal(text, QUICK_JOB("")); /* the job file is untouched */
    free(text);
}

static void test_the_solver_writes_only_its_own_files(void **state)
{
    (void)state;
    char notes[512], job[512], x[512], x_again[512], missing[512], subdir[512], fine[512];
    snprintf(notes, sizeof notes, "%s/notes.txt", dir);
    snprintf(job, sizeof job, "%s/own.json", dir);
    snprintf(x, sizeof x, "%s/X", dir);
    snprintf(x_again, sizeof x_again, "%s/./X", dir);
    snprintf(missing, sizeof missing, "%s/no-such-dir/result.json", dir);
    snprintf(subdir, sizeof subdir, "%s/a-directory", dir);
    snprintf(fine, sizeof fine, "%s/own.result.json", dir);
    gp_test_write_text(notes, "my notes\n");
    expect_refused_files("a text file as the checkpoint", fine, notes, "is not a granpack checkpoint; left alone");
    char *text = gp_test_slurp(notes);
    assert_string_equal(text, "my notes\n");
    free(text);
    expect_refused_files("the job as the checkpoint", fine, job, "the job and --checkpoint are one file");
    expect_refused_files("the job as the result", job, NULL, "the job and -o are one file");
    expect_refused_files("the result as the checkpoint", x, x_again, "-o and --checkpoint are one file");
    expect_refused_files("a result in a missing directory", missing, NULL, "no directory");
    assert_int_equal(mkdir(subdir, 0700), 0);
    expect_refused_files("a directory as the checkpoint", fine, subdir, "is a directory");
    expect_refused_files("a directory as the result", subdir, NULL, "is a directory");
    assert_int_equal(rmdir(subdir), 0);
    assert_int_equal(access(fine, F_OK), -1);
    assert_int_equal(access(x, F_OK), -1);
}

/* ---- the coarse series (coarse.h, output.coarse_series) ------------------ */

#define TWO_STAGE_JOB(extra)                                                                          \
    "{\"n_particles\": 60, \"seed\": 4, \"friction\": 0.2,"                                           \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.1, \"stress\": \"tri\"},"                          \
    " \"protocol\": {\"method\": \"II\", \"p_initial\": 1e-2, \"pressure\": 1e-3}" extra "}"

static const cJSON *column(const cJSON *series, const char *key)
{
    const cJSON *c = cJSON_GetObjectItem(series, key);
    assert_true(cJSON_IsArray(c));
    return c;
}

static double at(const cJSON *col, int i)
{
    return cJSON_GetNumberValue(cJSON_GetArrayItem(col, i));
}

/* The series of a state: the schedule's steps round(10^(j/20)) up to the
 * stage's last step, every one of them, then that last step with the
 * state's own numbers, and t_jam; 20 samples in each whole decade. */
static void check_coarse_series(const cJSON *st, double dt)
{
    const cJSON *c = cJSON_GetObjectItem(st, "coarse_series");
    assert_non_null(c);
    const cJSON *t = column(c, "t"), *phi = column(c, "phi"), *p = column(c, "pressure"),
                *ke = column(c, "kinetic_energy");
    int n = cJSON_GetArraySize(t);
    assert_int_equal(cJSON_GetArraySize(phi), n);
    assert_int_equal(cJSON_GetArraySize(p), n);
    assert_int_equal(cJSON_GetArraySize(ke), n);
    double t_jam = gp_test_number(st, "t_jam"), end = gp_test_number(st, "time");
    long last = lround(end / dt);
    /* The scheduled steps, in order, as the samples other than t_jam's. */
    long want = 1, j = 0;
    int i = 0, found_t_jam = 0, per_decade = 0;
    for (; i < n; i++) {
        double ti = at(t, i);
        if (i > 0)
            assert_true(ti > at(t, i - 1));
        if (ti == t_jam) {
            found_t_jam = 1;
            continue;
        }
        if (want > last)
            break;
        assert_true(ti == want * dt);
        per_decade += want >= 100 && want < 1000;
        while (lround(pow(10.0, j / 20.0)) <= want)
            j++;
        want = lround(pow(10.0, j / 20.0));
    }
    assert_true(want > last); /* no scheduled step left out */
    if (last >= 1000)
        assert_int_equal(per_decade, 20);
    /* The last sample is the state itself. */
    assert_true(at(t, n - 1) == end || (at(t, n - 1) == t_jam && at(t, n - 2) == end));
    int e = at(t, n - 1) == end ? n - 1 : n - 2;
    assert_true(at(phi, e) == gp_test_number(st, "phi"));
    assert_true(at(p, e) == gp_test_number(st, "pressure_measured"));
    assert_true(at(ke, e) == gp_test_number(st, "kinetic_energy"));
    assert_true(isfinite(t_jam));
    assert_true(found_t_jam || at(t, n - 1) == t_jam);
    printf("  %s: %d samples to %g tau, t_jam %.1f\n", cJSON_GetStringValue(cJSON_GetObjectItem(st, "label")), n,
           end, t_jam);
}

static void test_every_state_keeps_a_log_spaced_coarse_series_with_its_end_and_t_jam(void **state)
{
    (void)state;
    cJSON *r;
    assert_int_equal(solve("coarse_on", TWO_STAGE_JOB(""), &r), 0);
    const double dt = 0.02;
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(r, "states")), 2);
    check_coarse_series(gp_test_state(r, 0), dt);
    check_coarse_series(gp_test_state(r, 1), dt);
    /* The default is not echoed: jobs keep the identity they had. */
    assert_null(cJSON_GetObjectItem(cJSON_GetObjectItem(r, "job"), "output"));
    cJSON_Delete(r);
}

/* output.coarse_series false: no series, echoed as false, and every other
 * number of the result the same (sampling only reads the state). */
static void test_coarse_series_turned_off_keeps_none_and_changes_no_number(void **state)
{
    (void)state;
    cJSON *on, *off;
    assert_int_equal(solve("coarse_ref", TWO_STAGE_JOB(""), &on), 0);
    assert_int_equal(solve("coarse_off", TWO_STAGE_JOB(", \"output\": {\"coarse_series\": false}"), &off), 0);
    const cJSON *out = cJSON_GetObjectItem(cJSON_GetObjectItem(off, "job"), "output");
    assert_true(cJSON_IsFalse(cJSON_GetObjectItem(out, "coarse_series")));
    cJSON *st;
    cJSON_ArrayForEach(st, cJSON_GetObjectItem(off, "states"))
        assert_null(cJSON_GetObjectItem(st, "coarse_series"));
    cJSON_ArrayForEach(st, cJSON_GetObjectItem(on, "states"))
        cJSON_DeleteItemFromObject(st, "coarse_series");
    cJSON_DeleteItemFromObject(cJSON_GetObjectItem(off, "job"), "output");
    gp_test_drop_timing(on);
    gp_test_drop_timing(off);
    char *a = cJSON_PrintUnformatted(on), *b = cJSON_PrintUnformatted(off);
    assert_string_equal(a, b);
    free(a);
    free(b);
    cJSON_Delete(on);
    cJSON_Delete(off);
}

/* The series is the same bit for bit under any thread count. */
static void test_coarse_series_is_the_same_under_any_thread_count(void **state)
{
    (void)state;
    const char *one[] = {"--threads", "1", NULL}, *three[] = {"--threads", "3", NULL};
    cJSON *a, *b;
    assert_int_equal(gp_test_solve(dir, "coarse_t1", TWO_STAGE_JOB(""), one, &a, NULL, 0), 0);
    assert_int_equal(gp_test_solve(dir, "coarse_t3", TWO_STAGE_JOB(""), three, &b, NULL, 0), 0);
    for (int k = 0; k < 2; k++) {
        const cJSON *ca = cJSON_GetObjectItem(gp_test_state(a, k), "coarse_series");
        const cJSON *cb = cJSON_GetObjectItem(gp_test_state(b, k), "coarse_series");
        assert_non_null(ca);
        char *ta = cJSON_PrintUnformatted(ca), *tb = cJSON_PrintUnformatted(cb);
        assert_string_equal(ta, tb);
        free(ta);
        free(tb);
    }
    cJSON_Delete(a);
    cJSON_Delete(b);
}

/* A bad value, and a series asked for where it cannot fit the result: one
 * line naming $.output.coarse_series, exit 2. */
static void test_bad_coarse_series_is_refused(void **state)
{
    (void)state;
    gp_test_expect_rejected(dir, "coarse_bad", TWO_STAGE_JOB(", \"output\": {\"coarse_series\": 1}"),
                            "$.output.coarse_series: must be true or false, got 1");
    gp_test_expect_rejected(dir, "coarse_big",
                            "{\"n_particles\": 60, \"seed\": 4, \"friction\": 0.2,"
                            " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.1, \"stress\": \"tri\"},"
                            " \"protocol\": {\"method\": \"III\", \"p_initial\": 1e-2, \"pressure\": 1e-3,"
                            " \"cycles\": 10000}, \"output\": {\"coarse_series\": true}}",
                            "$.output.coarse_series: the series could take the result to");
}

GP_TEST_MAIN("solve_job", make_dir, NULL,
             cmocka_unit_test(test_same_job_twice_gives_identical_numbers),
             cmocka_unit_test(test_different_seeds_differ),
             cmocka_unit_test(test_job_that_cannot_jam_fails_with_error_state),
             cmocka_unit_test(test_result_matches_schema),
             cmocka_unit_test(test_final_packing_is_a_data_file_lmp_reads),
             cmocka_unit_test(test_malformed_jobs_are_rejected_without_result),
             cmocka_unit_test(test_threads_from_option_over_job_over_environment),
             cmocka_unit_test(test_results_differ_only_in_threads),
             cmocka_unit_test(test_bad_threads_option_or_environment_is_a_usage_error),
             cmocka_unit_test(test_initial_kinetic_energy_is_exact_with_zero_momentum),
             cmocka_unit_test(test_deadline_checkpoints_exits_75_and_the_chain_gives_the_same_result),
             cmocka_unit_test(test_bad_deadline_is_a_usage_error),
             cmocka_unit_test(test_the_solver_writes_only_its_own_files),
             cmocka_unit_test(test_held_stage_runs_to_its_hold_and_reports_its_first_jamming),
             cmocka_unit_test(test_hold_longer_than_max_time_is_refused),
             cmocka_unit_test(test_held_stage_that_does_not_jam_again_fails),
             cmocka_unit_test(test_every_state_keeps_a_log_spaced_coarse_series_with_its_end_and_t_jam),
             cmocka_unit_test(test_coarse_series_turned_off_keeps_none_and_changes_no_number),
             cmocka_unit_test(test_coarse_series_is_the_same_under_any_thread_count),
             cmocka_unit_test(test_bad_coarse_series_is_refused))
