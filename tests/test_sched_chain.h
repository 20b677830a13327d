/* test_sched_chain.h: the job of the chain tests (a job longer than one
 * task: test_sched_run.c with the local backend, test_sched_slurm.c on the
 * test cluster).  One real-solver job of some 4 s (600 particles, method I)
 * is run uninterrupted as the reference; then, in another database, with a
 * task_time_limit of 1/2.8 of the reference's wall time.  Each task is told
 * its deadline and stops 10 % before it (granpack-solve --deadline), so it
 * works about a third of the job: the chain is 3 or 4 tasks while the
 * machine runs the chain at 0.8 to 1.25 times the reference's speed
 * (measured just before, on the same machine).  A virtual machine's speed
 * can drift by a factor of two within minutes; when the chain's tasks
 * summed took outside those bounds of the reference's time, the count is
 * the machine's, not the code's, and 2 to SCHED_CHAIN_MAX_TASKS tasks are
 * taken (each still continued, further each time, to the same numbers). */
#ifndef GP_TEST_SCHED_CHAIN_H
#define GP_TEST_SCHED_CHAIN_H

#include "test_sched_util.h"

#define SCHED_CHAIN_SOLVER GP_BUILD_DIR "/granpack-solve"
#define SCHED_CHAIN_SHARE 2.8 /* the reference's wall time over a task's limit */
#define SCHED_CHAIN_MAX_TASKS 8 /* at half the reference's speed: about 6 */

/* DIR/NAME.json: campaign "chain" of the one job, with `extra` fields. */
static inline char *sched_chain_campaign(const char *dir, const char *name, const char *extra)
{
    char *path = sched_fmt("%s/%s.json", dir, name);
    char *text = sched_fmt("{\"name\": \"chain\", \"n_particles\": 600, \"seeds\": 1,"
                           " \"friction\": [0.2], \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0],"
                           " \"stress\": [\"tri\"]}, \"protocols\": [{\"method\": \"I\","
                           " \"pressure\": [1e-2]}], \"max_attempts\": 1%s%s}",
                           extra ? ", " : "", extra ? extra : "");
    sched_write(path, text);
    free(text);
    return path;
}

/* Runs the job uninterrupted into `db` (local backend); returns its wall
 * seconds.  Fails the test when the solver is not built. */
static inline double sched_chain_reference(const char *dir, const char *db)
{
    if (access(SCHED_CHAIN_SOLVER, X_OK) != 0)
        fail_msg("%s is not built", SCHED_CHAIN_SOLVER);
    const char *env[] = {"GRANPACK_SOLVE=" SCHED_CHAIN_SOLVER, NULL};
    char *camp = sched_chain_campaign(dir, "reference", NULL), *out = NULL;
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    if (sched_gp(db, env, &out, "run", NULL) != 0)
        fail_msg("reference run: %s", out);
    free(out);
    free(camp);
    char *wall = sched_sql_text(db, "SELECT wall_seconds FROM attempts WHERE outcome = 'done'");
    assert_non_null(wall);
    double w = strtod(wall, NULL);
    free(wall);
    return w;
}

/* The campaign's extra fields for a chain: task_time_limit = wall / share. */
static inline char *sched_chain_limits(double reference_wall)
{
    return sched_fmt("\"time_limit\": 600, \"task_time_limit\": %.3f",
                     reference_wall / SCHED_CHAIN_SHARE);
}

/* Asserts that the job of `db` was done as a chain of 3 or 4 tasks (2 to
 * SCHED_CHAIN_MAX_TASKS when the machine's speed changed), each one
 * before the last continued (not a failure) with a checkpoint of more steps
 * than the one before, and that its numbers are those of `ref` bit for bit
 * (the result's states, and the per-job CSV).  Returns the number of tasks. */
static inline int sched_chain_assert(const char *db, const char *ref)
{
    long long tasks = sched_sql_int(db, "SELECT count(*) FROM attempts");
    long long continued = sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'continued'");
    char *rows = sched_sql_text(db, "SELECT group_concat(outcome || ' ' || printf('%.2f', wall_seconds)"
                                    " || ' s, step ' || ifnull(checkpoint_steps, '-'), '; ') FROM"
                                    " (SELECT * FROM attempts ORDER BY id)");
    printf("  chain of %lld tasks: %s\n", tasks, rows ? rows : "?");
    /* the chain's time over the reference's: 1 on a steady machine */
    static const char wall_q[] = "SELECT sum(wall_seconds) FROM attempts";
    char *chain_wall = sched_sql_text(db, wall_q), *ref_wall = sched_sql_text(ref, wall_q);
    assert_non_null(chain_wall);
    assert_non_null(ref_wall);
    double slowdown = strtod(chain_wall, NULL) / strtod(ref_wall, NULL);
    free(chain_wall);
    free(ref_wall);
    int steady = slowdown >= 0.8 && slowdown <= 1.25;
    int least = steady ? 3 : 2, most = steady ? 4 : SCHED_CHAIN_MAX_TASKS;
    if (!steady)
        printf("  the machine ran the chain at 1/%.2f of the reference's speed: 2 to %d tasks taken\n",
               slowdown, SCHED_CHAIN_MAX_TASKS);
    if (tasks < least || tasks > most || continued != tasks - 1)
        fail_msg("expected %d to %d tasks, all but the last continued: %s", least, most, rows ? rows : "?");
    free(rows);
    assert_int_equal(sched_sql_int(db, "SELECT state = 'done' AND failures = 0 FROM jobs"), 1);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'done'"
                                       " AND id = (SELECT max(id) FROM attempts)"), 1);
    /* each continued task got further than the one before */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts a JOIN attempts b"
                                       " ON b.id = (SELECT max(id) FROM attempts WHERE id < a.id)"
                                       " WHERE a.outcome = 'continued'"
                                       " AND ifnull(a.checkpoint_steps, 0) <= ifnull(b.checkpoint_steps, 0)"),
                     0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'continued'"
                                       " AND ifnull(checkpoint_steps, 0) = 0"), 0);
    static const char q[] = "SELECT json_extract(result, '$.states') FROM jobs";
    char *a = sched_sql_text(db, q), *b = sched_sql_text(ref, q);
    assert_non_null(a);
    assert_non_null(b);
    assert_true(strlen(a) > 100);
    assert_string_equal(a, b);
    free(a);
    free(b);
    char *ca = NULL, *cb = NULL;
    assert_int_equal(sched_gp(db, NULL, &ca, "export", "--per-job", NULL), 0);
    assert_int_equal(sched_gp(ref, NULL, &cb, "export", "--per-job", NULL), 0);
    assert_string_equal(ca, cb);
    free(ca);
    free(cb);
    return (int)tasks;
}

#endif
