/* test_sched_checksum.c: each stored result carries a checksum, verified on
 * read (issue 28 item 6; queue/sums.c).  SQLite keeps none of its pages: one
 * flipped bit in the `states` table changed a Z in the export unnoticed.
 * Now a damaged row is named (job id and what failed), left out of every
 * aggregate (table, export, report, show), and the command exits 1; an
 * intact database reads exactly as before, and one of schema version 10
 * (tests/migrate/v10.sql, made by granpack at ae8f73f) is sealed when it is
 * migrated and reads as that granpack read it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <stdint.h>

#include "test_sched_util.h"

/* A campaign of 2 points x 2 seeds, run with the fake solver. */
static char *run_campaign(const char *dir)
{
    char *db = sched_fmt("%s/g.db", dir), *camp = sched_campaign(dir, "sums", 2, "1e-2, 1e-3", NULL);
    const char *env[] = {"FAKE_SOLVE_MS=10", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, env, NULL, "run", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);
    free(camp);
    return db;
}

/* Flips the lowest bit of the one REAL in db's file that holds `value`
 * (SQLite stores it as 8 big-endian bytes), as a disk would: under SQLite,
 * not through it.  The database must be closed, its WAL checkpointed. */
static void flip_bit_of(const char *db, double value)
{
    struct stat wal;
    assert_false(stat(sched_fmt("%s-wal", db), &wal) == 0 && wal.st_size > 0);
    size_t len = 0;
    char *bytes = sched_read(db, &len);
    assert_non_null(bytes);
    uint64_t u;
    memcpy(&u, &value, 8);
    unsigned char be[8];
    for (int i = 0; i < 8; i++)
        be[i] = (unsigned char)(u >> (56 - 8 * i));
    size_t at = 0;
    int found = 0;
    for (size_t i = 0; i + 8 <= len; i++)
        if (memcmp(bytes + i, be, 8) == 0) {
            at = i;
            found++;
        }
    assert_int_equal(found, 1);
    bytes[at + 7] ^= 1;
    FILE *f = fopen(db, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, (long)(at + 7), SEEK_SET), 0);
    assert_int_equal(fputc((unsigned char)bytes[at + 7], f), (unsigned char)bytes[at + 7]);
    assert_int_equal(fclose(f), 0);
    free(bytes);
}

/* The lines of text that do not contain `needle`, as a new string. */
static char *without_lines(const char *text, const char *needle)
{
    char *o = calloc(1, strlen(text) + 1);
    assert_non_null(o);
    for (const char *p = text; *p;) {
        size_t n = strcspn(p, "\n") + (p[strcspn(p, "\n")] == '\n');
        char line[8192];
        snprintf(line, sizeof line, "%.*s", (int)n, p);
        if (!strstr(line, needle))
            strcat(o, line);
        p += n;
    }
    return sched_keep(o);
}

static void test_every_done_job_is_stored_with_its_checksums(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = run_campaign(dir);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"
                                       " AND length(result_sum) = 64 AND length(states_sum) = 64"), 4);
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), 11);
    /* an intact database: no message, exit 0 */
    char *out;
    assert_int_equal(sched_gp(db, NULL, &out, "table", NULL), 0);
    assert_null(strstr(out, "checksum"));
    sched_done(dir, db, out);
}

static void test_a_flipped_bit_in_a_states_row_is_named_and_left_out(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = run_campaign(dir), *before, *after, *table;
    assert_int_equal(sched_gp(db, NULL, &before, "export", "--per-job", NULL), 0);
    assert_int_equal(sched_gp(db, NULL, &table, "table", NULL), 0);
    assert_non_null(strstr(table, "2/2"));
    char *z = sched_sql_text(db, "SELECT printf('%!.17g', z) FROM states WHERE job = 3");
    flip_bit_of(db, strtod(z, NULL));
    /* the row is changed (one ulp of Z), and SQLite reads it without a word */
    assert_int_equal(sched_sql_int(db, sched_fmt("SELECT z = %s FROM states WHERE job = 3", z)), 0);

    const char *line = "granpack export: %s: job 3: its states rows do not match their checksum";
    assert_int_equal(sched_gp(db, NULL, &after, "export", "--per-job", NULL), 1);
    assert_non_null(strstr(after, sched_fmt(line, db)));
    /* every other row as before; job 3's in none */
    char *kept = without_lines(after, "granpack export:");
    int rows_before = 0, rows_after = 0;
    for (const char *p = before; (p = strchr(p, '\n')); p++)
        rows_before++;
    for (const char *p = kept; (p = strchr(p, '\n')); p++)
        rows_after++;
    assert_int_equal(rows_after, rows_before - 1);
    for (const char *p = kept; *p;) { /* each row kept is a row of before */
        size_t n = strcspn(p, "\n") + 1;
        char *row = sched_fmt("%.*s", (int)n, p);
        assert_non_null(strstr(before, row));
        p += n;
    }
    /* the summary: the point has one seed of two, its mean is the other's */
    free(after);
    assert_int_equal(sched_gp(db, NULL, &after, "table", NULL), 1);
    assert_non_null(strstr(after, sched_fmt("granpack table: %s: job 3: its states rows do not match", db)));
    assert_non_null(strstr(after, "1/2"));
    free(after);
    assert_int_equal(sched_gp(db, NULL, &after, "export", NULL), 1);
    assert_non_null(strstr(after, ",final,0,1,2,"));
    /* show names it too, and shows what is stored */
    free(after);
    assert_int_equal(sched_gp(db, NULL, &after, "show", "3", NULL), 1);
    assert_non_null(strstr(after, sched_fmt("granpack show: %s: job 3: its states rows do not match", db)));
    free(after);
    assert_int_equal(sched_gp(db, NULL, &after, "show", "4", NULL), 0);
    /* a campaign's report leaves it out of its CSV */
    char *rep = sched_fmt("%s/rep", dir);
    free(after);
    assert_int_equal(sched_gp(db, NULL, &after, "report", "-o", rep, NULL), 1);
    assert_non_null(strstr(after, sched_fmt("granpack report: %s: job 3: its states rows do not match", db)));
    sched_done(dir, db, before, table, kept, after);
}

static void test_a_changed_result_text_is_named_and_left_out(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = run_campaign(dir), *out, *files;
    assert_int_equal(sched_gp(db, NULL, &files, "export", "--files", NULL), 0);
    /* an edit of the text by hand (a disk's flip in a digit reads the same) */
    sched_sql_exec(db, "UPDATE jobs SET result = replace(result, '\"seed\":', '\"seed\": ') WHERE id = 2");
    assert_int_equal(sched_gp(db, NULL, &out, "export", "--files", NULL), 1);
    assert_non_null(strstr(out, sched_fmt("granpack export: %s: job 2: its result text does not match its "
                                          "checksum", db)));
    assert_int_equal(sched_gp(db, NULL, &out, "show", "2", "--plot", "-o", sched_fmt("%s/p", dir), NULL), 1);
    assert_false(sched_exists(sched_fmt("%s/p.png", dir)));
    /* a states row deleted: the job's rows no longer match either */
    sched_sql_exec(db, "DELETE FROM states WHERE job = 1");
    assert_int_equal(sched_gp(db, NULL, &out, "table", NULL), 1);
    assert_non_null(strstr(out, "job 1: its states rows do not match their checksum"));
    assert_non_null(strstr(out, "job 2: its result text does not match its checksum"));
    /* a checksum of a result edited on purpose, sealed again: intact */
    gp_store *s;
    char err[512];
    assert_int_equal(gp_store_open(db, 0, &s, err, sizeof err), 0);
    assert_int_equal(gp_store_seal(s, 2), 0);
    assert_int_equal(gp_store_each_damaged(s, 0, 0, NULL, NULL), 1);
    gp_store_close(s);
    sched_done(dir, db, out, files);
}

/* Loads tests/migrate/v10.sql into a new database at db. */
static void load_v10(const char *db)
{
    char *text = sched_read("tests/migrate/v10.sql", NULL);
    assert_non_null(text);
    sched_sql_exec(db, text);
    free(text);
}

static void test_v10_database_is_sealed_when_migrated_and_reads_as_before(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/old.db", dir), *out;
    load_v10(db);
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), 10);
    assert_int_equal(sched_gp(db, NULL, &out, "table", NULL), 0); /* migrates it */
    assert_string_equal(out, sched_read("tests/migrate/v10-table.txt", NULL));
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), 11);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"
                                       " AND length(result_sum) = 64 AND length(states_sum) = 64"), 4);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state <> 'done'"
                                       " AND result_sum IS NULL"), 1);
    assert_int_equal(sched_gp(db, NULL, &out, "export", NULL), 0);
    assert_string_equal(out, sched_read("tests/migrate/v10-export.csv", NULL));
    assert_int_equal(sched_gp(db, NULL, &out, "export", "--per-job", NULL), 0);
    assert_string_equal(out, sched_read("tests/migrate/v10-perjob.csv", NULL));
    /* and a row damaged after the migration is found */
    sched_sql_exec(db, "UPDATE states SET phi = phi + 1e-12 WHERE job = 1");
    assert_int_equal(sched_gp(db, NULL, &out, "table", NULL), 1);
    assert_non_null(strstr(out, "job 1: its states rows do not match their checksum"));
    sched_done(dir, db, out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_done_job_is_stored_with_its_checksums),
        cmocka_unit_test(test_a_flipped_bit_in_a_states_row_is_named_and_left_out),
        cmocka_unit_test(test_a_changed_result_text_is_named_and_left_out),
        cmocka_unit_test(test_v10_database_is_sealed_when_migrated_and_reads_as_before),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
