/* test_protocols: methods II to V, the stress modes, initial kinetic energy
 * and checkpoint/restart, on small systems through granpack-solve. */
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>
#include "test_main.h"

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

#define JOB_DRAG(n, seed, drag, stress, protocol)                                                     \
    "{\"n_particles\": " #n ", \"seed\": " #seed ", \"friction\": 0.2,"                               \
    " \"barostat\": {\"pdamp\": 2.25, \"drag\": " #drag ", \"stress\": \"" stress "\"},"             \
    " \"protocol\": " protocol "}"
#define JOB(n, seed, stress, protocol) JOB_DRAG(n, seed, 0.0, stress, protocol)

static cJSON *solve_ok(const char *name, const char *job)
{
    cJSON *r;
    char err[4096];
    int rc = gp_test_solve(dir, name, job, NULL, &r, err, sizeof err);
    if (rc != 0)
        printf("  %s", err);
    assert_int_equal(rc, 0);
    assert_non_null(r);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(r, "status")), "ok");
    return r;
}

static void assert_valid_result(const char *name)
{
    char rp[512], err[4096];
    snprintf(rp, sizeof rp, "%s/%s.result.json", dir, name);
    char *argv[] = {"tests/validate-json.py", "schemas/result.schema.json", rp, NULL};
    int rc = gp_test_run_stderr(argv, err, sizeof err);
    if (rc != 0)
        printf("  %s", err);
    assert_int_equal(rc, 0);
}

static const char *label_of(const cJSON *st)
{
    return cJSON_GetStringValue(cJSON_GetObjectItem(st, "label"));
}

static double component(const cJSON *st, const char *key, int k)
{
    return cJSON_GetArrayItem(cJSON_GetObjectItem(st, key), k)->valuedouble;
}

/* A jammed pressure-controlled state: at its applied pressure within the
 * stress tolerance, and with the tri modes free of shear to 1e-3 P.  The
 * last needs drag: at drag 0 the cell's shear rocking is undamped, and a
 * packing measured at any moment carries a few % of P of it (the detector
 * holds its window mean below shear_tol P). */
static void assert_at_applied_pressure(const cJSON *st, int tri)
{
    double p = gp_test_number(st, "pressure_applied"), pm = gp_test_number(st, "pressure_measured");
    double worst_shear = 0.0;
    for (int k = 3; k < 6; k++)
        worst_shear = fmax(worst_shear, fabs(component(st, "pressure_tensor", k)));
    printf("  %-8s applied %.4g measured %.5g phi %.4f |P_ab|max/P %.2e angles %.3f %.3f %.3f\n", label_of(st), p,
           pm, gp_test_number(st, "phi"), worst_shear / p, component(st, "cell_angles", 0),
           component(st, "cell_angles", 1), component(st, "cell_angles", 2));
    assert_true(fabs(pm / p - 1.0) < 1e-2);
    for (int k = 0; k < 3; k++) {
        assert_true(fabs(component(st, "pressure_tensor", k) / p - 1.0) < 1e-2);
        double angle = component(st, "cell_angles", k);
        assert_true(angle > 0.0 && angle < 180.0);
    }
    if (tri)
        assert_true(worst_shear < 1e-3 * p);
}

static void test_method_II_ends_at_the_final_pressure(void **state)
{
    (void)state;
    cJSON *r = solve_ok("II", JOB_DRAG(100, 1, 1.0, "tri",
                                       "{\"method\": \"II\", \"p_initial\": 3e-2, \"pressure\": 1e-2}"));
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(r, "states")), 2);
    cJSON *first = gp_test_state(r, 0), *last = gp_test_state(r, 1);
    assert_string_equal(label_of(first), "initial");
    assert_string_equal(label_of(last), "final");
    /* Distinct indices: the scheduler keys a job's states by them. */
    assert_int_equal((int)gp_test_number(first, "index"), 0);
    assert_int_equal((int)gp_test_number(last, "index"), 1);
    assert_true(gp_test_number(first, "pressure_applied") == 3e-2);
    assert_true(gp_test_number(last, "pressure_applied") == 1e-2);
    assert_at_applied_pressure(first, 1);
    assert_at_applied_pressure(last, 1);
    /* Released to a lower pressure, the packing expands. */
    assert_true(gp_test_number(last, "phi") < gp_test_number(first, "phi"));
    assert_valid_result("II");
    cJSON_Delete(r);
}

static void test_method_III_phi_does_not_decrease_over_cycles(void **state)
{
    (void)state;
    enum { SEEDS = 2, CYCLES = 4 };
    /* Barostat drag damps the breathing of the cell at p_initial, which
     * otherwise takes ~10^6 steps to settle (the test would take minutes). */
#define III_JOB(seed)                                                                                  \
    JOB_DRAG(200, seed, 1.0, "tri", "{\"method\": \"III\", \"p_initial\": 1e-1, \"pressure\": 1e-2, \"cycles\": 4}")
    const char *jobs[SEEDS] = {III_JOB(1), III_JOB(2)};
    double mean[CYCLES] = {0};
    for (int s = 0; s < SEEDS; s++) {
        char name[32];
        snprintf(name, sizeof name, "III_%d", s);
        cJSON *r = solve_ok(name, jobs[s]);
        assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(r, "states")), CYCLES);
        for (int k = 0; k < CYCLES; k++) {
            cJSON *st = gp_test_state(r, k);
            char want[32];
            snprintf(want, sizeof want, "cycle %d", k + 1);
            assert_string_equal(label_of(st), want);
            assert_int_equal((int)gp_test_number(st, "index"), k + 1);
            assert_at_applied_pressure(st, 1);
            mean[k] += gp_test_number(st, "phi") / SEEDS;
        }
        cJSON_Delete(r);
    }
    /* Over seeds, phi rises (or stays) from cycle to cycle: each cycle's
     * compression at p_initial can only consolidate the packing. */
    for (int k = 0; k < CYCLES; k++)
        printf("  cycle %d: mean phi %.5f\n", k + 1, mean[k]);
    for (int k = 1; k < CYCLES; k++)
        assert_true(mean[k] >= mean[k - 1]);
    assert_true(mean[CYCLES - 1] > mean[0] + 1e-3);
}

static void test_method_IV_reaches_pressure_in_steps_and_ortho_stays_rectilinear(void **state)
{
    (void)state;
    cJSON *r = solve_ok("IV", JOB(100, 1, "ortho",
                                  "{\"method\": \"IV\", \"p_initial\": 3e-2, \"pressure\": 1e-2, \"steps\": 2}"));
    assert_int_equal(cJSON_GetArraySize(cJSON_GetObjectItem(r, "states")), 3);
    const double applied[3] = {3e-2, 3e-2 - (3e-2 - 1e-2) / 2, 1e-2};
    for (int k = 0; k < 3; k++) {
        cJSON *st = gp_test_state(r, k);
        char want[32];
        snprintf(want, sizeof want, "step %d", k);
        assert_string_equal(label_of(st), want);
        assert_true(gp_test_number(st, "pressure_applied") == applied[k]);
        assert_at_applied_pressure(st, 0);
        for (int a = 0; a < 3; a++)
            assert_true(component(st, "cell_angles", a) == 90.0); /* exactly */
    }
    assert_valid_result("IV");
    cJSON_Delete(r);
}

static void test_method_V_steps_volume_down_and_stops_when_unjammed(void **state)
{
    (void)state;
    cJSON *r = solve_ok("V", JOB_DRAG(100, 1, 1.0, "tri", "{\"method\": \"V\", \"p_initial\": 1e-2}"));
    const char *end = cJSON_GetStringValue(cJSON_GetObjectItem(r, "protocol_end"));
    assert_non_null(end);
    printf("  %s\n", end);
    assert_non_null(strstr(end, "unjammed"));
    int n = cJSON_GetArraySize(cJSON_GetObjectItem(r, "states"));
    assert_true(n >= 2);
    cJSON *first = gp_test_state(r, 0);
    assert_string_equal(label_of(first), "step 0");
    assert_at_applied_pressure(first, 1);
    double phi0 = gp_test_number(first, "phi"), p_prev = gp_test_number(first, "pressure_measured");
    for (int k = 1; k < n; k++) {
        cJSON *st = gp_test_state(r, k);
        double phi = gp_test_number(st, "phi"), pm = gp_test_number(st, "pressure_measured");
        printf("  %s: phi %.5f P %.4g Z %.3f\n", label_of(st), phi, pm, gp_test_number(st, "z"));
        assert_true(cJSON_IsNull(cJSON_GetObjectItem(st, "pressure_applied")));
        assert_true(fabs(phi - (phi0 - 0.01 * k)) < 1e-12); /* affine steps of dphi */
        assert_true(pm < p_prev && pm > 1e-5);                 /* carries less, but still above p_unjam */
        p_prev = pm;
    }
    assert_valid_result("V");
    cJSON_Delete(r);
}

static void check_initial_kinetic(const char *initial, double ke_want, double pkin_want)
{
    char text[1024];
    snprintf(text, sizeof text,
             "{\"n_particles\": 400, \"seed\": 9, \"friction\": 0.2,"
             " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.0, \"stress\": \"tri\"},"
             " \"protocol\": {\"method\": \"I\", \"pressure\": 1e-2}, \"initial\": %s}",
             initial);
    gp_job job;
    char err[512];
    if (gp_job_parse(text, "inline", &job, err, sizeof err))
        printf("  %s\n", err);
    assert_int_equal(gp_job_parse(text, "inline", &job, err, sizeof err), 0);
    gp_sim s;
    memset(&s, 0, sizeof s);
    gsl_rng *rng = gp_initial_rng(job.seed);
    assert_int_equal(gp_initial_state(&s, &job, rng, err, sizeof err), 0);
    double ke = gp_stress_translational_ke(&s.p), mom[3];
    gp_particles_momentum(&s.p, mom);
    double pkin = 2.0 * ke / (3.0 * gp_box_volume(&s.box));
    printf("  %s: KE per particle %.17g, P_kin %.17g, momentum %.1e %.1e %.1e\n", initial, ke / s.p.n, pkin,
           mom[0], mom[1], mom[2]);
    if (ke_want > 0)
        assert_true(fabs(ke / s.p.n / ke_want - 1.0) < 1e-12);
    if (pkin_want > 0)
        assert_true(fabs(pkin / pkin_want - 1.0) < 1e-12);
    for (int k = 0; k < 3; k++)
        assert_true(fabs(mom[k]) < 1e-12);
    gsl_rng_free(rng);
    gp_sim_free(&s);
    gp_job_free(&job);
}

static void test_initial_kinetic_energy_or_pressure_is_exact_on_either_placement(void **state)
{
    (void)state;
    check_initial_kinetic("{\"placement\": \"nonoverlapping\", \"kinetic_energy\": 7.5e-4}", 7.5e-4, 0);
    check_initial_kinetic("{\"placement\": \"overlapping\", \"kinetic_energy\": 7.5e-4}", 7.5e-4, 0);
    check_initial_kinetic("{\"placement\": \"nonoverlapping\", \"kinetic_pressure\": 1e-5}", 0, 1e-5);
    check_initial_kinetic("{\"placement\": \"overlapping\", \"kinetic_pressure\": 1e-5}", 0, 1e-5);
}

static void test_invalid_protocol_parameters_are_rejected(void **state)
{
    (void)state;
    static const struct {
        const char *name, *protocol, *path;
    } bad[] = {
        {"II_low", "{\"method\": \"II\", \"p_initial\": 1e-3, \"pressure\": 1e-2}", "$.protocol.p_initial"},
        {"III_low", "{\"method\": \"III\", \"p_initial\": 1e-2, \"pressure\": 1e-2, \"cycles\": 2}",
         "$.protocol.p_initial"},
        {"IV_low", "{\"method\": \"IV\", \"p_initial\": 1e-3, \"pressure\": 1e-2, \"steps\": 2}",
         "$.protocol.p_initial"},
        {"III_cycles", "{\"method\": \"III\", \"p_initial\": 1e-1, \"pressure\": 1e-2, \"cycles\": 0}",
         "$.protocol.cycles"},
        {"IV_steps", "{\"method\": \"IV\", \"p_initial\": 1e-1, \"pressure\": 1e-2, \"steps\": 0}",
         "$.protocol.steps"},
        {"V_dphi0", "{\"method\": \"V\", \"p_initial\": 1e-2, \"dphi\": 0}", "$.protocol.dphi"},
        {"V_dphineg", "{\"method\": \"V\", \"p_initial\": 1e-2, \"dphi\": -0.01}", "$.protocol.dphi"},
        {"V_unjam", "{\"method\": \"V\", \"p_initial\": 1e-2, \"p_unjam\": 1e-2}", "$.protocol.p_unjam"},
        {"V_pressure", "{\"method\": \"V\", \"p_initial\": 1e-2, \"pressure\": 1e-3}", "$.protocol.pressure"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char job[1024];
        snprintf(job, sizeof job,
                 "{\"n_particles\": 60, \"seed\": 1, \"friction\": 0.2,"
                 " \"barostat\": {\"pdamp\": 2.25, \"drag\": 0.0, \"stress\": \"tri\"}, \"protocol\": %s}",
                 bad[k].protocol);
        gp_test_expect_rejected(dir, bad[k].name, job, bad[k].path);
    }
}

/* --- checkpoints --------------------------------------------------------- */

static char *result_text_without_timing(const char *name)
{
    char rp[512];
    snprintf(rp, sizeof rp, "%s/%s.result.json", dir, name);
    cJSON *r = gp_test_read_json(rp);
    gp_test_drop_timing(r);
    char *out = cJSON_PrintUnformatted(r);
    cJSON_Delete(r);
    return out;
}

/* Starts granpack-solve with a checkpoint (and --threads THREADS unless it is
 * NULL); its stderr is appended to CKPT.stderr. */
static pid_t start_solver_threads(const char *job_path, const char *result_path, const char *ckpt,
                                  const char *interval, const char *threads)
{
    char log[600];
    snprintf(log, sizeof log, "%s.stderr", ckpt);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        freopen(log, "a", stderr);
        execl(GP_BUILD_DIR "/granpack-solve", GP_BUILD_DIR "/granpack-solve", job_path, "-o", result_path,
              "--checkpoint", ckpt, "--checkpoint-interval", interval, threads ? "--threads" : (char *)NULL, threads,
              (char *)NULL);
        _exit(127);
    }
    return pid;
}

static pid_t start_solver(const char *job_path, const char *result_path, const char *ckpt, const char *interval)
{
    return start_solver_threads(job_path, result_path, ckpt, interval, NULL);
}

/* How many restarts the solver's stderr log says continued from a checkpoint. */
static int count_resumed(const char *log)
{
    char *err = gp_test_slurp(log);
    int n = 0;
    for (const char *q = err; q && (q = strstr(q, "continuing from step")); q++)
        n++;
    free(err);
    return n;
}

/* Runs the job uninterrupted, then again under SIGKILL at random moments
 * (restarting each time from its checkpoint, with `threads[attempt % 3]`
 * threads when threads is given) until it finishes; the two results must be
 * the same bit for bit. */
static void kill_and_resume_threads(const char *name, const char *job, unsigned seed, const char *const *threads)
{
    cJSON *r = solve_ok(name, job);
    cJSON_Delete(r);
    char *want = result_text_without_timing(name);
    char jp[512], rp[512], ckpt[512], killed_name[64];
    snprintf(killed_name, sizeof killed_name, "%s_killed", name);
    snprintf(jp, sizeof jp, "%s/%s.json", dir, name);
    snprintf(rp, sizeof rp, "%s/%s.result.json", dir, killed_name);
    snprintf(ckpt, sizeof ckpt, "%s/%s.ckpt", dir, name);
    char log[600];
    snprintf(log, sizeof log, "%s.stderr", ckpt);
    unlink(rp);
    unlink(ckpt);
    unlink(log);
    srand(seed);
    int kills = 0, status = 0;
    for (int attempt = 0; attempt < 200; attempt++) {
        pid_t pid = start_solver_threads(jp, rp, ckpt, "0.05", threads ? threads[attempt % 3] : NULL);
        /* Each kill once this run has something to continue from, then
         * between 0.1 and 0.7 s: several checkpoints, then a kill mid-step.
         * The first run waits for its first checkpoint, every later one
         * until it has said that it continues from one (a sanitized build
         * on a busy machine can take longer than the delay to get there,
         * and a kill before it proves nothing). */
        int ended = 0, before = count_resumed(log);
        struct timespec poll = {0, 10000000L};
        for (int w = 0; w < 6000 && !ended; w++) {
            if (attempt == 0 ? access(ckpt, F_OK) == 0 : count_resumed(log) > before)
                break;
            ended = waitpid(pid, &status, WNOHANG) == pid;
            if (!ended)
                nanosleep(&poll, NULL);
        }
        struct timespec t = {0, 100000000L + (long)(rand() % 600) * 1000000L};
        if (!ended)
            nanosleep(&t, NULL);
        if (!ended && kills < 6 && kill(pid, SIGKILL) == 0)
            kills++;
        if (!ended)
            assert_int_equal(waitpid(pid, &status, 0), pid);
        if (WIFEXITED(status)) {
            assert_int_equal(WEXITSTATUS(status), 0);
            break;
        }
        assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
        /* A killed run leaves no result, or (killed after renaming it into
         * place, before exiting) the whole result; the next run redoes it. */
        if (access(rp, F_OK) == 0) {
            char *early = result_text_without_timing(killed_name);
            assert_string_equal(early, want);
            free(early);
        }
    }
    /* Each restart continued from a checkpoint rather than from the start
     * (which would give the same result too, and prove nothing). */
    int resumed = count_resumed(log);
    printf("  %s: %d kills, %d restarts continued from the checkpoint, then finished\n", name, kills, resumed);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    assert_true(kills >= 3);
    assert_true(resumed >= kills - 1);
    char *got = result_text_without_timing(killed_name);
    assert_string_equal(got, want);
    assert_int_equal(access(ckpt, F_OK), -1); /* removed once the result is written */
    free(want);
    free(got);
}

static void kill_and_resume(const char *name, const char *job, unsigned seed)
{
    kill_and_resume_threads(name, job, seed, NULL);
}

static void test_sigkill_and_resume_is_bit_identical_method_I(void **state)
{
    (void)state;
    /* Sized to run about 2 s, so that six kills land before it ends. */
    kill_and_resume("ckpt_I", JOB(220, 3, "tri", "{\"method\": \"I\", \"pressure\": 1e-2}"), 11);
}

static void test_sigkill_and_resume_is_bit_identical_method_III(void **state)
{
    (void)state;
    kill_and_resume("ckpt_III",
                    JOB_DRAG(100, 4, 1.0, "tri",
                             "{\"method\": \"III\", \"p_initial\": 1e-1, \"pressure\": 1e-2, \"cycles\": 12}"),
                    12);
}

/* Both stages held, at 60 / P: 2000 tau at p_initial and 6000 at pressure,
 * each jammed within its first 500 tau, so that nearly every kill lands in
 * a hold, after the detector's first jamming (which the checkpoint carries). */
static void test_sigkill_and_resume_during_a_hold_is_bit_identical(void **state)
{
    (void)state;
    static const char job[] = JOB_DRAG(100, 1, 1.0, "tri", "{\"method\": \"II\", \"p_initial\": 3e-2, "
                                       "\"pressure\": 1e-2}, \"jamming\": {\"hold_pressure_time\": 60}");
    kill_and_resume("ckpt_hold", job, 14);
    char rp[512];
    snprintf(rp, sizeof rp, "%s/ckpt_hold.result.json", dir); /* of the uninterrupted run */
    cJSON *r = gp_test_read_json(rp);
    const double hold[2] = {2000.0, 6000.0};
    for (int k = 0; k < 2; k++) {
        cJSON *st = gp_test_state(r, k);
        printf("  %s: first jammed at %g tau, phi %.7f; held to %g tau, phi %.7f\n", label_of(st),
               gp_test_number(st, "time_jammed"), gp_test_number(st, "phi_jammed"), gp_test_number(st, "time"),
               gp_test_number(st, "phi"));
        assert_true(gp_test_number(st, "time_jammed") < 500.0);
        assert_true(gp_test_number(st, "time") >= hold[k]);
        assert_at_applied_pressure(st, 1);
    }
    assert_valid_result("ckpt_hold");
    cJSON_Delete(r);
}

/* Method V: its stage at p_initial is held to max(hold_time,
 * hold_pressure_time / p_initial) = max(300, 6 / 1e-2) = 600 tau, its
 * volume steps (no target pressure) to hold_time = 300 tau.  Unheld, they
 * end at 490 and 220 tau. */
static void test_method_V_holds_its_volume_steps_by_hold_time(void **state)
{
    (void)state;
    cJSON *r = solve_ok("V_hold", JOB_DRAG(100, 1, 1.0, "tri", "{\"method\": \"V\", \"p_initial\": 1e-2}, "
                                           "\"jamming\": {\"hold_time\": 300, \"hold_pressure_time\": 6}"));
    int n = cJSON_GetArraySize(cJSON_GetObjectItem(r, "states"));
    assert_true(n >= 2);
    for (int k = 0; k < n; k++) {
        cJSON *st = gp_test_state(r, k);
        double t = gp_test_number(st, "time"), t_first = gp_test_number(st, "time_jammed"), hold = k ? 300 : 600;
        printf("  %s: first jammed at %g tau, held to %g\n", label_of(st), t_first, t);
        assert_true(t >= hold && t < hold + 10.0 + 1e-9);
        assert_true(t_first < hold);
    }
    assert_valid_result("V_hold");
    cJSON_Delete(r);
}

/* The uninterrupted run has one thread; the restarts take 2, 3, 1, 2, ...
 * threads.  2100 particles: enough that the passes really run threaded. */
static void test_sigkill_and_resume_on_other_thread_counts_is_bit_identical(void **state)
{
    (void)state;
    static const char *const threads[] = {"2", "3", "1"};
    kill_and_resume_threads("ckpt_threads",
                            JOB_DRAG(2100, 6, 1.0, "tri", "{\"method\": \"I\", \"pressure\": 1e-2}"), 13,
                            threads);
}

static void test_sigterm_checkpoints_and_exits_75(void **state)
{
    (void)state;
    char jp[512], rp[512], ckpt[512];
    snprintf(jp, sizeof jp, "%s/ckpt_I.json", dir); /* written by the method I test */
    snprintf(rp, sizeof rp, "%s/term.result.json", dir);
    snprintf(ckpt, sizeof ckpt, "%s/term.ckpt", dir);
    unlink(ckpt);
    /* The interval never comes: only SIGTERM writes the checkpoint. */
    pid_t pid = start_solver(jp, rp, ckpt, "3600");
    struct timespec t = {0, 300000000L};
    nanosleep(&t, NULL);
    kill(pid, SIGTERM);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 75);
    assert_int_equal(access(ckpt, F_OK), 0);
    assert_int_equal(access(rp, F_OK), -1);
}

/* Every number under a and b (objects and arrays of the same shape) is the
 * same double, bit for bit. */
static void assert_numbers_identical(const cJSON *a, const cJSON *b, const char *where)
{
    if (cJSON_IsNumber(a) || cJSON_IsNumber(b)) {
        double x = cJSON_GetNumberValue(a), y = cJSON_GetNumberValue(b);
        if (!cJSON_IsNumber(a) || !cJSON_IsNumber(b) || memcmp(&x, &y, sizeof x) != 0)
            fail_msg("%s: %.17g against %.17g", where, x, y);
        return;
    }
    assert_int_equal(cJSON_GetArraySize(a), cJSON_GetArraySize(b));
    const cJSON *y = b ? b->child : NULL;
    for (const cJSON *x = a ? a->child : NULL; x; x = x->next, y = y->next) {
        char here[256];
        snprintf(here, sizeof here, "%s.%s", where, x->string ? x->string : "[]");
        if (x->string)
            assert_string_equal(x->string, y->string);
        assert_numbers_identical(x, y, here);
    }
}

/* threads is not part of the job: a checkpoint written by a run of 1 thread
 * (SIGTERM) resumes under 3, and every state comes out as in the
 * uninterrupted run (method I test), bit for bit. */
static void test_checkpoint_of_one_thread_resumes_under_three_bit_identical(void **state)
{
    (void)state;
    char jp[512], rp[512], ckpt[512], log[600], want_path[512];
    snprintf(jp, sizeof jp, "%s/ckpt_I.json", dir); /* written by the method I test */
    snprintf(want_path, sizeof want_path, "%s/ckpt_I.result.json", dir);
    snprintf(rp, sizeof rp, "%s/threads.result.json", dir);
    snprintf(ckpt, sizeof ckpt, "%s/threads.ckpt", dir);
    snprintf(log, sizeof log, "%s.stderr", ckpt);
    unlink(ckpt);
    unlink(log);
    pid_t pid = start_solver_threads(jp, rp, ckpt, "3600", "1");
    struct timespec t = {0, 300000000L};
    nanosleep(&t, NULL);
    kill(pid, SIGTERM);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 75);
    assert_int_equal(access(ckpt, F_OK), 0);
    pid = start_solver_threads(jp, rp, ckpt, "3600", "3");
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    char *err = gp_test_slurp(log);
    const char *resumed = strstr(err, "continuing from step"); /* resumed, not refused nor started afresh */
    assert_non_null(resumed);
    printf("  under 3 threads: %.*s\n", (int)strcspn(resumed, "\n"), resumed);
    assert_null(strstr(err, "another job"));
    free(err);
    char *got_text = gp_test_slurp(rp), *want_text = gp_test_slurp(want_path);
    cJSON *got = cJSON_Parse(got_text), *want = cJSON_Parse(want_text);
    assert_int_equal((int)gp_test_number(got, "threads"), 3);
    assert_true(cJSON_GetArraySize(cJSON_GetObjectItem(want, "states")) >= 1);
    assert_numbers_identical(cJSON_GetObjectItem(got, "states"), cJSON_GetObjectItem(want, "states"), "$.states");
    free(got_text);
    free(want_text);
    cJSON_Delete(got);
    cJSON_Delete(want);
    /* and the rest of the result too, job echo included, but for timing and threads */
    char *a = result_text_without_timing("threads"), *b = result_text_without_timing("ckpt_I");
    assert_string_equal(a, b);
    free(a);
    free(b);
    assert_int_equal(access(ckpt, F_OK), -1);
}

/* Not read, reported in one line, and the job starts afresh: refusing it
 * would fail the job again on every retry while the file stays. */
static void test_checkpoint_of_another_job_is_reported_and_the_job_starts_afresh(void **state)
{
    (void)state;
    char ckpt[512], err[4096];
    snprintf(ckpt, sizeof ckpt, "%s/term.ckpt", dir); /* method I, seed 3: from the SIGTERM test */
    assert_int_equal(access(ckpt, F_OK), 0);
    /* Kept for the next test under a second name: this run removes the
     * file once done (it only ever renames and unlinks it). */
    char copy[600];
    snprintf(copy, sizeof copy, "%s.copy", ckpt);
    unlink(copy);
    assert_int_equal(link(ckpt, copy), 0);
    const char *extra[] = {"--checkpoint", ckpt, NULL};
    cJSON *r;
    int rc = gp_test_solve(dir, "other", JOB(100, 4, "tri", "{\"method\": \"I\", \"pressure\": 1e-2}"), extra, &r,
                           err, sizeof err);
    printf("  %s", err);
    assert_int_equal(rc, 0);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, "another job"));
    assert_non_null(strstr(err, "afresh"));
    assert_non_null(r);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItem(r, "status")), "ok");
    cJSON_Delete(r);
    assert_int_equal(rename(copy, ckpt), 0);
}

static void test_damaged_checkpoint_starts_afresh_with_the_same_result(void **state)
{
    (void)state;
    char ckpt[512], err[4096];
    snprintf(ckpt, sizeof ckpt, "%s/term.ckpt", dir);
    FILE *f = fopen(ckpt, "r+");
    assert_non_null(f);
    assert_int_equal(ftruncate(fileno(f), 1000), 0);
    fclose(f);
    char jp[512];
    snprintf(jp, sizeof jp, "%s/ckpt_I.json", dir);
    char *job = gp_test_slurp(jp);
    assert_non_null(job);
    const char *extra[] = {"--checkpoint", ckpt, NULL};
    cJSON *r;
    int rc = gp_test_solve(dir, "damaged", job, extra, &r, err, sizeof err);
    printf("  %s", err);
    assert_int_equal(rc, 0);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, "damaged"));
    cJSON_Delete(r);
    char *got = result_text_without_timing("damaged"), *want = result_text_without_timing("ckpt_I");
    /* The echoed job is the same, so the whole result must be. */
    assert_string_equal(got, want);
    free(got);
    free(want);
    free(job);
}

GP_TEST_MAIN("protocols", make_dir, NULL,
             cmocka_unit_test(test_method_II_ends_at_the_final_pressure),
             cmocka_unit_test(test_method_III_phi_does_not_decrease_over_cycles),
             cmocka_unit_test(test_method_IV_reaches_pressure_in_steps_and_ortho_stays_rectilinear),
             cmocka_unit_test(test_method_V_steps_volume_down_and_stops_when_unjammed),
             cmocka_unit_test(test_initial_kinetic_energy_or_pressure_is_exact_on_either_placement),
             cmocka_unit_test(test_invalid_protocol_parameters_are_rejected),
             cmocka_unit_test(test_sigkill_and_resume_is_bit_identical_method_I),
             cmocka_unit_test(test_sigkill_and_resume_is_bit_identical_method_III),
             cmocka_unit_test(test_sigkill_and_resume_on_other_thread_counts_is_bit_identical),
             cmocka_unit_test(test_sigkill_and_resume_during_a_hold_is_bit_identical),
             cmocka_unit_test(test_method_V_holds_its_volume_steps_by_hold_time),
             cmocka_unit_test(test_sigterm_checkpoints_and_exits_75),
             cmocka_unit_test(test_checkpoint_of_one_thread_resumes_under_three_bit_identical),
             cmocka_unit_test(test_checkpoint_of_another_job_is_reported_and_the_job_starts_afresh),
             cmocka_unit_test(test_damaged_checkpoint_starts_afresh_with_the_same_result))
