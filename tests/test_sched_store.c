/* test_sched_store.c: the queue's promises (scheduler/queue/), in process:
 * exclusive claims, lease reclaim, done-once, retries, cancel and retry,
 * and a cancel that fails half-way changes nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <math.h>
#include <sqlite3.h>

#include "campaign.h"
#include "queue/store.h"
#include "test_sched_util.h"

typedef struct {
    char *dir, *db;
    gp_store *s;
} fixture;

static const char campaign_text[] =
    "{\"name\": \"q\", \"n_particles\": 20, \"seeds\": 4, \"friction\": [0.2],"
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0], \"stress\": [\"tri\"]},"
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, 1e-3]}], \"max_attempts\": 2}";

static int setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    f->dir = sched_tmpdir();
    f->db = sched_fmt("%s/q.db", f->dir);
    char err[512];
    gp_campaign c;
    if (gp_campaign_parse(campaign_text, "q.json", &c, err, sizeof err) != 0 ||
        gp_store_open(f->db, GP_STORE_CREATE, &f->s, err, sizeof err) != 0)
        return -1;
    long long id;
    size_t n_new, n_total;
    int rc = gp_store_submit(f->s, &c, "q.json", &id, &n_new, &n_total);
    gp_campaign_free(&c);
    *state = f;
    return rc == 0 && n_new == 8 ? 0 : -1;
}

static int teardown(void **state)
{
    fixture *f = *state;
    gp_store_close(f->s);
    sched_rm_rf(f->dir);
    free(f->dir);
    free(f->db);
    free(f);
    return 0;
}

static gp_owner owner(const char *host, long pid)
{
    gp_owner o;
    gp_store_owner_of(&o, host, pid);
    return o;
}

static void test_claims_from_two_connections_never_share_a_job(void **state)
{
    fixture *f = *state;
    gp_store *other;
    char err[512];
    assert_int_equal(gp_store_open(f->db, 0, &other, err, sizeof err), 0);
    gp_owner a = owner("host-a", 100), b = owner("host-b", 200);
    long long seen[8];
    int n = 0;
    for (;;) {
        gp_claim c;
        int ra = gp_store_claim(f->s, 0, &a, 1000.0, 60, 0, &c);
        assert_true(ra >= 0);
        if (ra == 1) {
            seen[n++] = c.id;
            free(c.job_json);
        }
        int rb = gp_store_claim(other, 0, &b, 1000.0, 60, 0, &c);
        assert_true(rb >= 0);
        if (rb == 1) {
            seen[n++] = c.id;
            free(c.job_json);
        }
        if (ra == 0 && rb == 0)
            break;
    }
    assert_int_equal(n, 8);
    for (int i = 0; i < n; i++)
        for (int j = 0; j < i; j++)
            assert_true(seen[i] != seen[j]);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM jobs WHERE state = 'running'"), 8);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM jobs WHERE owner_host = 'host-a'"), 4);
    gp_store_close(other);
}

static void test_expired_lease_is_reclaimed_and_live_lease_is_not(void **state)
{
    fixture *f = *state;
    gp_owner remote = owner("elsewhere", 4242), me = owner("here", 1);
    gp_claim c;
    assert_int_equal(gp_store_claim(f->s, 0, &remote, 1000.0, 60, 0, &c), 1);
    long long first = c.id;
    free(c.job_json);
    /* Before expiry (t = 1059) the remote lease holds: nothing reclaimed. */
    assert_int_equal(gp_store_reclaim(f->s, &me, 1059.0), 0);
    /* After it (t = 1061) the job is queued again and goes to the next claimant. */
    assert_int_equal(gp_store_reclaim(f->s, &me, 1061.0), 1);
    assert_int_equal(gp_store_claim(f->s, 0, &me, 1061.0, 60, 0, &c), 1);
    assert_int_equal(c.id, first);
    free(c.job_json);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM attempts WHERE outcome = 'abandoned'"), 1);
    /* The remote owner's late result is refused: the job is no longer its. */
    gp_attempt a = {.outcome = GP_OUTCOME_DONE, .exit_code = 0};
    gp_job_state next;
    assert_int_equal(gp_store_finish(f->s, first, &remote, &a, &next), 0);
    assert_int_equal(gp_store_renew(f->s, first, &remote, 2000.0), 0);
    assert_int_equal(gp_store_renew(f->s, first, &me, 2000.0), 1);
}

/* The pid of a child that has exited and been waited for: one that no
 * process here has now. */
static pid_t exited_pid(void)
{
    pid_t child = fork();
    if (child == 0)
        _exit(0);
    waitpid(child, NULL, 0);
    return child;
}

static void test_lease_of_dead_local_process_is_reclaimed_at_once(void **state)
{
    fixture *f = *state;
    gp_owner me;
    gp_store_owner_self(&me);
    pid_t child = exited_pid(); /* a pid that no longer exists on this host */
    gp_owner dead = owner(me.host, child), live = owner(me.host, 1); /* pid 1 lives */
    gp_claim c, d;
    double now = 1000.0;
    assert_int_equal(gp_store_claim(f->s, 0, &live, now, 3600, 0, &d), 1);
    free(d.job_json);
    /* dead's own claim does not reclaim anything: live's pid 1 is alive */
    assert_int_equal(gp_store_claim(f->s, 0, &dead, now, 3600, 0, &c), 1);
    free(c.job_json);
    /* An hour-long lease, but its owner is gone: back to the queue at once. */
    assert_int_equal(gp_store_reclaim(f->s, &me, now + 1), 1);
    char *sql = sched_fmt("SELECT state FROM jobs WHERE id = %lld", c.id);
    char *st = sched_sql_text(f->db, sql);
    assert_string_equal(st, "queued");
    free(st);
    free(sql);
    sql = sched_fmt("SELECT state FROM jobs WHERE id = %lld", d.id);
    st = sched_sql_text(f->db, sql);
    assert_string_equal(st, "running");
    free(st);
    free(sql);
}

/* The owner `o` with the instance "BOOT PIDNS START" of which `part` (0 boot,
 * 1 PID namespace, 2 start time) is replaced by `value`. */
static gp_owner with_instance_part(gp_owner o, int part, const char *value)
{
    char f[3][64];
    assert_int_equal(sscanf(o.instance, "%63s %63s %63s", f[0], f[1], f[2]), 3);
    snprintf(f[part], sizeof f[part], "%s", value);
    snprintf(o.instance, sizeof o.instance, "%s %s %s", f[0], f[1], f[2]);
    return o;
}

static const char *job_state(fixture *f, long long id)
{
    static char buf[32];
    char *sql = sched_fmt("SELECT state FROM jobs WHERE id = %lld", id);
    char *st = sched_sql_text(f->db, sql);
    snprintf(buf, sizeof buf, "%s", st);
    free(st);
    free(sql);
    return buf;
}

/* Issue 28 item 9: runners with one host name in two containers (PID
 * namespaces) reclaimed each other's live jobs, by a PID that means another
 * process, or none, here.  Only a PID of this boot and PID namespace is
 * judged here, and one that now is another process (another start time) is
 * gone. */
static void test_a_runner_of_another_pid_namespace_or_boot_keeps_its_lease(void **state)
{
    fixture *f = *state;
    gp_owner me;
    gp_store_owner_self(&me);
    pid_t child = exited_pid(); /* no such PID here; in another namespace, a live runner */
    gp_owner other_ns = with_instance_part(owner(me.host, child), 1, "pid:[1]");
    gp_owner other_boot = with_instance_part(owner(me.host, child), 0, "00000000-0000-0000-0000-000000000000");
    gp_owner reused = with_instance_part(owner(me.host, 1), 2, "1"); /* pid 1 lives, but started later */
    gp_owner live = owner(me.host, 1);
    /* (reused last: a claim reclaims first, and live's would reclaim its job) */
    gp_owner who[] = {other_ns, other_boot, live, reused};
    long long id[4];
    double now = 1000.0;
    for (int i = 0; i < 4; i++) {
        gp_claim c;
        assert_int_equal(gp_store_claim(f->s, 0, &who[i], now, 3600, 0, &c), 1);
        id[i] = c.id;
        free(c.job_json);
    }
    assert_int_equal(gp_store_reclaim(f->s, &me, now + 1), 1);
    assert_string_equal(job_state(f, id[0]), "running");
    assert_string_equal(job_state(f, id[1]), "running");
    assert_string_equal(job_state(f, id[2]), "running");
    assert_string_equal(job_state(f, id[3]), "queued");
    char *why = sched_sql_text(f->db, sched_fmt("SELECT error FROM attempts WHERE job = %lld", id[3]));
    assert_string_equal(why, "runner process is gone (its PID is another process's now)");
    free(why);
    /* A runner with the same host and PID in another namespace is not the
     * owner: it cannot renew or finish the job. */
    gp_owner twin = with_instance_part(live, 1, "pid:[1]");
    assert_int_equal(gp_store_renew(f->s, id[2], &twin, 5000.0), 0);
    assert_int_equal(gp_store_renew(f->s, id[2], &live, 5000.0), 1);
    /* Their leases still expire. */
    assert_int_equal(gp_store_reclaim(f->s, &me, now + 3601), 2);
}

static void test_done_is_recorded_once_with_its_states(void **state)
{
    fixture *f = *state;
    gp_owner me = owner("here", 7);
    gp_claim c;
    assert_int_equal(gp_store_claim(f->s, 0, &me, 1000.0, 60, 0, &c), 1);
    free(c.job_json);
    gp_state_row rows[2] = {
        {.idx = 0, .label = "jam at p_initial", .pressure_applied = 0.1, .phi = 0.62, .z = 5.1},
        {.idx = 1, .label = "final", .pressure_applied = NAN, .phi = 0.63, .z = 5.0},
    };
    gp_attempt a = {.outcome = GP_OUTCOME_DONE, .result = "{\"status\":\"ok\"}", .states = rows,
                    .n_states = 2};
    gp_job_state next;
    assert_int_equal(gp_store_finish(f->s, c.id, &me, &a, &next), 1);
    assert_int_equal(next, GP_JOB_DONE);
    assert_int_equal(gp_store_finish(f->s, c.id, &me, &a, &next), 0); /* not running any more */
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM attempts WHERE outcome = 'done'"), 1);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM states"), 2);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM states WHERE pressure_applied IS NULL"), 1);
}

static void test_failures_requeue_until_max_attempts_then_fail(void **state)
{
    fixture *f = *state;
    gp_owner me = owner("here", 7);
    gp_attempt fail = {.outcome = GP_OUTCOME_FAILED, .exit_code = -1, .signal = 11,
                       .error = "crashed", .stderr_tail = "boom\n"};
    gp_claim c;
    gp_job_state next;
    assert_int_equal(gp_store_claim(f->s, 0, &me, 1000.0, 60, 0, &c), 1);
    long long id = c.id;
    free(c.job_json);
    assert_int_equal(gp_store_finish(f->s, id, &me, &fail, &next), 1);
    assert_int_equal(next, GP_JOB_QUEUED);
    /* A failed job goes behind the others: the next claim is a fresh job. */
    assert_int_equal(gp_store_claim(f->s, 0, &me, 1000.0, 60, 0, &c), 1);
    assert_true(c.id != id);
    free(c.job_json);
    for (int i = 0; i < 7; i++) { /* drain until the failed one comes back */
        assert_int_equal(gp_store_claim(f->s, 0, &me, 1000.0, 60, 0, &c), 1);
        free(c.job_json);
        if (c.id == id)
            break;
    }
    assert_int_equal(c.id, id);
    assert_int_equal(c.failures, 1);
    assert_int_equal(gp_store_finish(f->s, id, &me, &fail, &next), 1);
    assert_int_equal(next, GP_JOB_FAILED); /* max_attempts = 2 */
    char *sql = sched_fmt("SELECT stderr_tail FROM jobs WHERE id = %lld", id);
    char *tail = sched_sql_text(f->db, sql);
    assert_string_equal(tail, "boom\n");
    free(tail);
    free(sql);
    /* An interruption (checkpointed) is not a failure. */
    gp_attempt intr = {.outcome = GP_OUTCOME_INTERRUPTED, .exit_code = 75};
    assert_int_equal(gp_store_claim(f->s, 0, &me, 1000.0, 60, 0, &c), 0); /* all 8 are taken */
    assert_int_equal(gp_store_finish(f->s, 1 + (id == 1), &me, &intr, &next), 1);
    assert_int_equal(next, GP_JOB_QUEUED);
    assert_int_equal(sched_sql_int(f->db, "SELECT failures FROM jobs WHERE id = 2 OR id = 1"
                                          " ORDER BY failures LIMIT 1"), 0);
}

static void test_cancel_and_retry_move_the_right_jobs(void **state)
{
    fixture *f = *state;
    gp_owner me = owner("here", 7);
    gp_claim c;
    gp_job_state next;
    assert_int_equal(gp_store_claim(f->s, 0, &me, 1000.0, 60, 0, &c), 1);
    free(c.job_json);
    gp_attempt rej = {.outcome = GP_OUTCOME_REJECTED, .exit_code = 2, .error = "bad job"};
    assert_int_equal(gp_store_finish(f->s, c.id, &me, &rej, &next), 1);
    assert_int_equal(next, GP_JOB_FAILED); /* rejected: no retry */
    long long changed;
    long long ids[] = {3, 4};
    assert_int_equal(gp_store_cancel(f->s, 0, ids, 2, &changed), 0);
    assert_int_equal(changed, 2);
    gp_campaign_counts *v;
    size_t n;
    assert_int_equal(gp_store_counts(f->s, 0, &v, &n), 0);
    assert_int_equal(n, 1);
    assert_int_equal(v[0].total, 8);
    assert_int_equal(v[0].n[GP_JOB_FAILED], 1);
    assert_int_equal(v[0].n[GP_JOB_CANCELLED], 2);
    assert_int_equal(v[0].n[GP_JOB_QUEUED], 5);
    free(v);
    assert_int_equal(gp_store_retry(f->s, 0, NULL, 0, &changed), 0);
    assert_int_equal(changed, 3);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM jobs WHERE state = 'queued' AND failures = 0"), 8);
}

/* Cancel marks jobs cancelled and ends their Slurm tasks in one transaction:
 * when ending the tasks fails (an injected error: the moment a crash would
 * come between the two), the jobs are not cancelled either, and no task is
 * left open under a cancelled job (whose open task would block resubmitting
 * it: the slurm_tasks_active index). */
static void test_cancel_is_one_transaction(void **state)
{
    fixture *f = *state;
    gp_owner me = owner("here", 7);
    long long jobs[2];
    for (int i = 0; i < 2; i++) {
        gp_claim c;
        assert_int_equal(gp_store_claim(f->s, 0, &me, 1000.0, 60, 0, &c), 1);
        jobs[i] = c.id;
        free(c.job_json);
    }
    assert_int_equal(gp_store_slurm_submitting(f->s, "arr", "sbatch", f->dir, jobs, 2, 1000.0), 0);
    assert_int_equal(gp_store_slurm_submitted(f->s, "arr", 4242), 0);
    sched_sql_exec(f->db, "CREATE TRIGGER injected BEFORE UPDATE OF ended ON slurm_tasks"
                          " BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
    long long changed = -1;
    assert_int_equal(gp_store_cancel(f->s, 0, jobs, 2, &changed), -1);
    assert_non_null(strstr(gp_store_errmsg(f->s), "injected failure"));
    assert_int_equal(changed, 0);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM jobs WHERE state = 'cancelled'"), 0);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM jobs WHERE state = 'running'"), 2);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM slurm_tasks WHERE ended IS NULL"), 2);
    sched_sql_exec(f->db, "DROP TRIGGER injected");
    assert_int_equal(gp_store_cancel(f->s, 0, jobs, 2, &changed), 0);
    assert_int_equal(changed, 2);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM jobs WHERE state = 'cancelled'"), 2);
    assert_int_equal(sched_sql_int(f->db, "SELECT count(*) FROM slurm_tasks WHERE ended IS NULL"), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_claims_from_two_connections_never_share_a_job, setup, teardown),
        cmocka_unit_test_setup_teardown(test_expired_lease_is_reclaimed_and_live_lease_is_not, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lease_of_dead_local_process_is_reclaimed_at_once, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_runner_of_another_pid_namespace_or_boot_keeps_its_lease, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(test_done_is_recorded_once_with_its_states, setup, teardown),
        cmocka_unit_test_setup_teardown(test_failures_requeue_until_max_attempts_then_fail, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cancel_and_retry_move_the_right_jobs, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cancel_is_one_transaction, setup, teardown),
    };
    return cmocka_run_group_tests_name("sched_store", tests, NULL, NULL);
}
