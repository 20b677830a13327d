/* test_sched_foreign_db.c: what comes from a database is not trusted
 * (issue 28 item 6, its cheap parts): --db must be a regular file or a path
 * that does not exist yet (a FIFO hung status forever), a schema version
 * outside the known range is a one-line error (user_version -1 indexed
 * migrations[-1]), and no command writes granpack's schema into another
 * application's SQLite file (granpack's own carry its application_id); a
 * campaign name edited into the database ("../x") never becomes a path
 * (gp_util_name_ok at every use), and an output path in a stored job is
 * not the solver's. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <limits.h>

#include "test_sched_util.h"

/* Runs build/granpack --db DB CMD, killed and failed after 30 s (a hang). */
static int gp_or_hang(const char *db, const char *cmd, char **out)
{
    char *argv[] = {SCHED_GRANPACK, "--db", (char *)db, (char *)cmd, NULL};
    char log[] = "/tmp/gp-foreign-out-XXXXXX";
    int fd = mkstemp(log);
    assert_true(fd >= 0);
    close(fd);
    pid_t pid = sched_spawn(argv, NULL, log);
    int rc = sched_wait_for(pid, 30);
    if (rc < 0) {
        kill(-pid, SIGKILL);
        sched_wait(pid);
    }
    *out = sched_read(log, NULL);
    unlink(log);
    if (rc < 0)
        fail_msg("granpack %s on %s ran for more than 30 s", cmd, db);
    return rc;
}

static void test_a_fifo_or_a_directory_as_the_database_is_refused_at_once(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *fifo = sched_fmt("%s/fifo.db", dir), *out;
    assert_int_equal(mkfifo(fifo, 0644), 0);
    static const char *const cmds[] = {"status", "table", "run", "jobs"};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        assert_int_equal(gp_or_hang(fifo, cmds[i], &out), 1);
        if (sched_lines(out) != 1 || !strstr(out, "fifo.db: not a regular file (a database is one; give --db FILE)"))
            fail_msg("%s: %s", cmds[i], out);
        free(out);
    }
    assert_int_equal(gp_or_hang(dir, "status", &out), 1);
    assert_non_null(strstr(out, "not a regular file"));
    free(out);
    sched_done(dir, fifo);
}

static void test_a_schema_version_outside_the_known_range_is_one_line(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_submit_campaign(db, NULL, dir, "v", 1, "1e-3", NULL);
    sched_sql_exec(db, "PRAGMA user_version = -1");
    static const char *const cmds[] = {"status", "run", "export"};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        assert_int_equal(gp_or_hang(db, cmds[i], &out), 1);
        if (sched_lines(out) != 1 || !strstr(out, "g.db: database schema version -1 is not one granpack knows (1 to "))
            fail_msg("%s: %s", cmds[i], out);
        free(out);
    }
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), -1); /* nothing migrated */
    sched_sql_exec(db, "PRAGMA user_version = 1000");
    assert_int_equal(gp_or_hang(db, "status", &out), 1);
    assert_non_null(strstr(out, "database schema version 1000 is newer than this granpack"));
    free(out);
    sched_done(dir, db, camp);
}

static void test_no_command_writes_into_another_applications_database(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/other.db", dir), *out;
    char *camp = sched_campaign(dir, "o", 1, "1e-3", NULL);
    /* Another application's file, in rollback-journal mode, without granpack's tables. */
    sched_sql_exec(db, "CREATE TABLE notes (t TEXT); INSERT INTO notes VALUES ('mine')");
    size_t n0 = 0, n1 = 1;
    char *before = sched_read(db, &n0);
    static const char *const readers[] = {"status", "table", "export", "jobs"};
    for (size_t i = 0; i < sizeof readers / sizeof readers[0]; i++) {
        assert_int_equal(gp_or_hang(db, readers[i], &out), 1);
        if (sched_lines(out) != 1 || !strstr(out, "other.db: not a granpack database (it has tables, but no granpack"
                                            " schema version)"))
            fail_msg("%s: %s", readers[i], out);
        free(out);
    }
    sched_gp_says(db, 1, "not a granpack database", "submit", camp, (char *)NULL);
    char *after = sched_read(db, &n1);
    assert_true(n0 == n1 && memcmp(before, after, n0) == 0); /* byte for byte: no schema, no WAL mode */
    assert_false(sched_exists(sched_fmt("%s-wal", db)));
    /* One that says it is another application's, whatever its version. */
    sched_sql_exec(db, "PRAGMA application_id = 1234; PRAGMA user_version = 3");
    assert_int_equal(gp_or_hang(db, "status", &out), 1);
    assert_non_null(strstr(out, "not a granpack database (its application_id 0x000004d2 is another application's)"));
    free(out);
    sched_done(dir, db, camp, before, after);
}

static void test_granpacks_databases_carry_its_application_id(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_submit_campaign(db, NULL, dir, "mine", 1, "1e-3", NULL);
    assert_int_equal(sched_sql_int(db, "PRAGMA application_id"), 0x4750414b);
    /* A database of an older granpack (no application_id) is still read. */
    sched_sql_exec(db, "PRAGMA application_id = 0");
    assert_int_equal(gp_or_hang(db, "status", &out), 0);
    free(out);
    /* An empty file is a new database to a writer, nothing to a reader. */
    char *empty = sched_fmt("%s/empty.db", dir);
    sched_write(empty, "");
    assert_int_equal(gp_or_hang(empty, "status", &out), 1);
    assert_non_null(strstr(out, "empty.db: an empty database (granpack submit makes one)"));
    free(out);
    assert_int_equal(sched_gp(empty, NULL, NULL, "submit", camp, (char *)NULL), 0);
    sched_done(dir, db, camp, empty);
}

/* A solver that keeps a copy of the job file it was given, then runs the fake one. */
static char *copying_solver(const char *dir, const char *copy)
{
    return sched_script(dir, "copying-solve",
                        sched_fmt("#!/bin/sh\n[ -f \"$1\" ] && cp \"$1\" '%s'\nexec '%s' \"$@\"\n", copy,
                                  sched_fake_path()));
}

static void test_names_and_paths_from_the_database_stay_in_the_layout(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_submit_campaign(db, NULL, dir, "esc", 1, "1e-3", "\"output\": {\"final_data\": true}");
    /* A name edited by hand: DB.outputs/../escaped is DIR/escaped. */
    sched_sql_exec(db, "UPDATE campaigns SET name = '../escaped'");
    char *outside = sched_fmt("%s/escaped", dir), *kept = sched_fmt("%s/keep", outside);
    assert_int_equal(mkdir(outside, 0755), 0);
    sched_write(kept, "not granpack's\n");
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, env, &out, "run", (char *)NULL), 1);
    assert_non_null(strstr(out, "campaign name \"../escaped\" is no campaign name"));
    free(out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 0);
    assert_int_equal(sched_gp(db, env, &out, "clean", "--outputs", "--campaign", "../escaped", (char *)NULL), 2);
    assert_non_null(strstr(out, "\"../escaped\" is no campaign name"));
    free(out);
    assert_true(sched_exists(kept));
    assert_int_equal(sched_gp(db, env, &out, "report", "-o", sched_fmt("%s/rep", dir), (char *)NULL), 2);
    assert_non_null(strstr(out, "\"../escaped\" is no campaign name"));
    free(out);
    assert_int_equal(sched_gp(db, env, &out, "report", "--campaign", "1", "-o", sched_fmt("%s/rep1", dir),
                              (char *)NULL), 2);
    free(out);
    assert_false(sched_exists(sched_fmt("%s/rep1/../escaped_paper.csv", dir)));
    assert_false(sched_exists(sched_fmt("%s/index.html", outside)));

    /* An output path in a stored job, of a campaign that asks for none:
     * the solver is not told to write there. */
    char *plain = sched_campaign(dir, "plain", 1, "1e-3", NULL), *sent = sched_fmt("%s/sent.json", dir);
    assert_int_equal(sched_gp(db, env, NULL, "submit", plain, (char *)NULL), 0);
    sched_sql_exec(db, sched_fmt("UPDATE jobs SET job = json_set(job, '$.output',"
                                 " json_object('final_data', '%s/stolen.data'))"
                                 " WHERE campaign = (SELECT id FROM campaigns WHERE name = 'plain')", dir));
    char *solve = sched_fmt("GRANPACK_SOLVE=%s", copying_solver(dir, sent));
    const char *copying[] = {"FAKE_SOLVE_MS=10", solve, NULL};
    assert_int_equal(sched_gp(db, copying, &out, "run", "--campaign", "plain", (char *)NULL), 0);
    free(out);
    char *job = sched_read(sent, NULL);
    assert_non_null(job);
    if (strstr(job, "stolen") || strstr(job, "output"))
        fail_msg("the job file holds the stored output path: %s", job);
    free(job);
    sched_done(dir, db, camp, outside, kept, plain, sent);
}

GP_TEST_MAIN("sched_foreign_db", NULL, NULL,
             cmocka_unit_test(test_a_fifo_or_a_directory_as_the_database_is_refused_at_once),
             cmocka_unit_test(test_a_schema_version_outside_the_known_range_is_one_line),
             cmocka_unit_test(test_no_command_writes_into_another_applications_database),
             cmocka_unit_test(test_granpacks_databases_carry_its_application_id),
             cmocka_unit_test(test_names_and_paths_from_the_database_stay_in_the_layout))
