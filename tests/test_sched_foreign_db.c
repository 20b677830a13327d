/* test_sched_foreign_db.c: what comes from a database is not trusted
 * (issue 28 item 6, its cheap parts): --db must be a regular file or a path
 * that does not exist yet (a FIFO hung status forever), a schema version
 * outside the known range is a one-line error (user_version -1 indexed
 * migrations[-1]), and no command writes granpack's schema into another
 * application's SQLite file (granpack's own carry its application_id). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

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

static void sql(const char *db, const char *text)
{
    sqlite3 *h;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    if (sqlite3_exec(h, text, NULL, NULL, NULL) != SQLITE_OK)
        fail_msg("%s: %s", text, sqlite3_errmsg(h));
    sqlite3_close(h);
}

static int lines(const char *text)
{
    int n = 0;
    for (const char *p = text; p && *p; p++)
        n += *p == '\n';
    return n;
}

static void test_a_fifo_or_a_directory_as_the_database_is_refused_at_once(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *fifo = sched_fmt("%s/fifo.db", dir), *out;
    assert_int_equal(mkfifo(fifo, 0644), 0);
    static const char *const cmds[] = {"status", "table", "run", "jobs"};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        assert_int_equal(gp_or_hang(fifo, cmds[i], &out), 1);
        if (lines(out) != 1 || !strstr(out, "fifo.db: not a regular file (a database is one; give --db FILE)"))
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
    char *camp = sched_campaign(dir, "v", 1, "1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, (char *)NULL), 0);
    sql(db, "PRAGMA user_version = -1");
    static const char *const cmds[] = {"status", "run", "export"};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        assert_int_equal(gp_or_hang(db, cmds[i], &out), 1);
        if (lines(out) != 1 || !strstr(out, "g.db: database schema version -1 is not one granpack knows (1 to "))
            fail_msg("%s: %s", cmds[i], out);
        free(out);
    }
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), -1); /* nothing migrated */
    sql(db, "PRAGMA user_version = 1000");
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
    sql(db, "CREATE TABLE notes (t TEXT); INSERT INTO notes VALUES ('mine')");
    size_t n0 = 0, n1 = 1;
    char *before = sched_read(db, &n0);
    static const char *const readers[] = {"status", "table", "export", "jobs"};
    for (size_t i = 0; i < sizeof readers / sizeof readers[0]; i++) {
        assert_int_equal(gp_or_hang(db, readers[i], &out), 1);
        if (lines(out) != 1 || !strstr(out, "other.db: not a granpack database (it has tables, but no granpack"
                                            " schema version)"))
            fail_msg("%s: %s", readers[i], out);
        free(out);
    }
    assert_int_equal(sched_gp(db, NULL, &out, "submit", camp, (char *)NULL), 1);
    assert_non_null(strstr(out, "not a granpack database"));
    free(out);
    char *after = sched_read(db, &n1);
    assert_true(n0 == n1 && memcmp(before, after, n0) == 0); /* byte for byte: no schema, no WAL mode */
    assert_false(sched_exists(sched_fmt("%s-wal", db)));
    /* One that says it is another application's, whatever its version. */
    sql(db, "PRAGMA application_id = 1234; PRAGMA user_version = 3");
    assert_int_equal(gp_or_hang(db, "status", &out), 1);
    assert_non_null(strstr(out, "not a granpack database (its application_id 0x000004d2 is another application's)"));
    free(out);
    sched_done(dir, db, camp, before, after);
}

static void test_granpacks_databases_carry_its_application_id(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir), *out;
    char *camp = sched_campaign(dir, "mine", 1, "1e-3", NULL);
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, (char *)NULL), 0);
    assert_int_equal(sched_sql_int(db, "PRAGMA application_id"), 0x4750414b);
    /* A database of an older granpack (no application_id) is still read. */
    sql(db, "PRAGMA application_id = 0");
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_fifo_or_a_directory_as_the_database_is_refused_at_once),
        cmocka_unit_test(test_a_schema_version_outside_the_known_range_is_one_line),
        cmocka_unit_test(test_no_command_writes_into_another_applications_database),
        cmocka_unit_test(test_granpacks_databases_carry_its_application_id),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
