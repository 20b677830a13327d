/* test_sched_axes.c: the axis table (scheduler/axes.c) and what loops over
 * it: the store's point JSON (schema version 6) and its migration, and the
 * point columns of `granpack export` and `granpack table`, with the fake
 * solver. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <cjson/cJSON.h>
#include <math.h>
#include <string.h>

#include "axes.h"
#include "campaign.h"
#include "test_sched_util.h"

static const char *const fast[] = {"FAKE_SOLVE_MS=10", NULL};

/* Every axis has a distinct name, job path and ranks, and a text axis its choices. */
static void test_axis_table_is_consistent(void **state)
{
    (void)state;
    int exp[GP_N_AXES], col[GP_N_AXES];
    gp_axes_by_expansion(exp);
    gp_axes_by_column(col);
    for (int k = 1; k < GP_N_AXES; k++) {
        assert_true(gp_axes[exp[k - 1]].expand_rank < gp_axes[exp[k]].expand_rank);
        assert_true(gp_axes[col[k - 1]].column_rank < gp_axes[col[k]].column_rank);
    }
    for (int a = 0; a < GP_N_AXES; a++) {
        assert_non_null(gp_axes[a].name);
        assert_non_null(gp_axes[a].job_path);
        assert_non_null(gp_axes[a].table_head);
        assert_non_null(gp_axes[a].dim_title);
        assert_true(gp_axes[a].kind != GP_AXIS_TEXT || gp_axes[a].choices);
        assert_int_equal(gp_axis_find(gp_axes[a].at, gp_axes[a].name), a);
        for (int b = 0; b < a; b++) {
            assert_string_not_equal(gp_axes[a].name, gp_axes[b].name);
            assert_string_not_equal(gp_axes[a].job_path, gp_axes[b].job_path);
        }
    }
}

/* A database of schema version 5 (no points.axes) is migrated in place and
 * reads as before: the export and the table of its campaign are the same. */
static void test_schema_v5_points_get_their_json(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_campaign(dir, "mig", 2, "1e-2, 0.30000000000000004",
                                "\"initial_kinetic_energy\": [0, 1e-3]");
    assert_int_equal(sched_gp(db, fast, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, fast, NULL, "run", "-j", "2", NULL), 0);
    char *csv, *table;
    assert_int_equal(sched_gp(db, NULL, &csv, "export", NULL), 0);
    assert_int_equal(sched_gp(db, NULL, &table, "table", NULL), 0);
    sqlite3 *h;
    assert_int_equal(sqlite3_open(db, &h), SQLITE_OK);
    assert_int_equal(sqlite3_exec(h, "ALTER TABLE points DROP COLUMN axes; PRAGMA user_version = 5;",
                                  NULL, NULL, NULL), SQLITE_OK);
    sqlite3_close(h);
    char *csv2, *table2;
    assert_int_equal(sched_gp(db, NULL, &csv2, "export", NULL), 0); /* migrates it */
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), 6);
    assert_int_equal(sched_gp(db, NULL, &table2, "table", NULL), 0);
    assert_string_equal(csv2, csv);
    assert_string_equal(table2, table);
    /* the migrated JSON reads back every double exactly */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM points"
                                       " WHERE json_extract(axes, '$.pressure') = pressure"
                                       " AND json_extract(axes, '$.initial_kinetic_energy') ="
                                       " initial_kinetic_energy AND json_extract(axes, '$.cycles') IS NULL"),
                     4);
    sched_rm_rf(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_axis_table_is_consistent),
        cmocka_unit_test(test_schema_v5_points_get_their_json),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
