/* test_sched_axes.c: the axis table (scheduler/model/axes.c) and what loops over
 * it: the store's point JSON (schema version 6) and its migration, and the
 * point columns of `granpack export` and `granpack table`, with the fake
 * solver. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <string.h>

#include "axes.h"
#include "campaign.h"
#include "job_fields.h"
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
        assert_int_equal(gp_axis_find(gp_axes[a].at, gp_axis_key(a)), a);
        assert_int_equal(gp_axis_by_name(gp_axes[a].name), a);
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
    char *camp = sched_submit_campaign(db, fast, dir, "mig", 2, "1e-2, 0.30000000000000004",
                                       "\"initial_kinetic_energy\": [0, 1e-3]");
    assert_int_equal(sched_gp(db, fast, NULL, "run", "-j", "2", NULL), 0);
    char *csv, *table;
    assert_int_equal(sched_gp(db, NULL, &csv, "export", NULL), 0);
    assert_int_equal(sched_gp(db, NULL, &table, "table", NULL), 0);
    sched_sql_exec(db, "ALTER TABLE points DROP COLUMN axes; PRAGMA user_version = 5;");
    char *csv2, *table2;
    assert_int_equal(sched_gp(db, NULL, &csv2, "export", NULL), 0); /* migrates it */
    assert_int_equal(sched_sql_int(db, "PRAGMA user_version"), 11);
    assert_int_equal(sched_gp(db, NULL, &table2, "table", NULL), 0);
    assert_string_equal(csv2, csv);
    assert_string_equal(table2, table);
    /* the migrated JSON reads back every double exactly */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM points"
                                       " WHERE json_extract(axes, '$.pressure') = pressure"
                                       " AND json_extract(axes, '$.initial_kinetic_energy') ="
                                       " initial_kinetic_energy AND json_extract(axes, '$.cycles') IS NULL"),
                     4);
    sched_done(dir, db, camp, csv, table, csv2, table2);
}

static const char kn_campaign[] =
    "{\"name\": \"kn\", \"n_particles\": 20, \"seeds\": 2, \"friction\": [0.2],"
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2, 1e-3]}], \"kn\": %s}";

/* "kn": [1, 2] doubles the points; each job's kn is its point's; one value
 * (or a list of one) is the same fixed field as before: the same keys. */
static void test_kn_list_is_an_axis(void **state)
{
    (void)state;
    gp_campaign c, one, list1;
    char err[512];
    char *t12 = sched_fmt(kn_campaign, "[1, 2]"), *t1 = sched_fmt(kn_campaign, "1");
    char *tl1 = sched_fmt(kn_campaign, "[1]"), *tdup = sched_fmt(kn_campaign, "[1, 1]");
    char *t0 = sched_fmt(kn_campaign, "[0]");
    assert_int_equal(gp_campaign_parse(t12, "kn.json", &c, err, sizeof err), 0);
    assert_int_equal(c.n_points, 4);
    assert_int_equal(c.n_jobs, 8);
    static const double kn[] = {1, 1, 2, 2}, pressure[] = {1e-2, 1e-3, 1e-2, 1e-3};
    for (size_t i = 0; i < c.n_jobs; i++) {
        const gp_campaign_point *p = &c.points[c.jobs[i].point];
        assert_true(p->v.num[GP_AXIS_KN] == kn[c.jobs[i].point]);
        assert_true(p->v.num[GP_AXIS_PRESSURE] == pressure[c.jobs[i].point]);
        cJSON *job = cJSON_Parse(c.jobs[i].job_json);
        assert_true(cJSON_GetObjectItem(job, "kn")->valuedouble == kn[c.jobs[i].point]);
        assert_true(cJSON_GetObjectItem(cJSON_GetObjectItem(job, "protocol"), "pressure")->valuedouble ==
                    pressure[c.jobs[i].point]);
        cJSON_Delete(job);
    }
    assert_int_equal(gp_campaign_parse(t1, "kn.json", &one, err, sizeof err), 0);
    assert_int_equal(gp_campaign_parse(tl1, "kn.json", &list1, err, sizeof err), 0);
    assert_int_equal(one.n_points, 2);
    assert_true(isnan(one.points[0].v.num[GP_AXIS_KN]));
    for (size_t i = 0; i < 2; i++) {
        assert_string_equal(one.points[i].key, c.points[i].key);
        assert_string_equal(list1.points[i].key, c.points[i].key);
    }
    gp_campaign_free(&one);
    assert_int_equal(gp_campaign_parse(tdup, "kn.json", &one, err, sizeof err), -1);
    assert_string_equal(err, "kn.json: $.kn[1]: duplicate value 1 (also at index 0)");
    assert_int_equal(gp_campaign_parse(t0, "kn.json", &one, err, sizeof err), -1);
    assert_string_equal(err, "kn.json: $.kn[0]: must be > 0 (got 0)");
    gp_campaign_free(&c);
    gp_campaign_free(&list1);
    free(t12), free(t1), free(tl1), free(tdup), free(t0);
}

/* The CSV of export and the table get a kn column where kn is swept, and
 * none where it is not. */
static void test_kn_column_in_export_and_table(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_fmt("%s/kn.json", dir), *text = sched_fmt(kn_campaign, "[1, 2.5]");
    sched_write(camp, text);
    assert_int_equal(sched_gp(db, fast, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_gp(db, fast, NULL, "run", "-j", "2", NULL), 0);
    char *csv, *table;
    assert_int_equal(sched_gp(db, NULL, &csv, "export", NULL), 0);
    assert_non_null(strstr(csv, "campaign,method,friction,pressure,p_initial,cycles,steps,dphi,pdamp,drag,"
                                "stress,initial_kinetic_energy,kn,n_particles,state,state_index,n,seeds,"));
    assert_non_null(strstr(csv, "\r\nkn,I,0.2,0.01,,,,,2.25,0,tri,,1,20,final,0,2,2,"));
    assert_non_null(strstr(csv, "\r\nkn,I,0.2,0.001,,,,,2.25,0,tri,,2.5,20,final,0,2,2,"));
    assert_int_equal(sched_gp(db, NULL, &table, "table", NULL), 0);
    assert_non_null(strstr(table, "init_ke       kn  state"));
    assert_non_null(strstr(table, "       -      2.5  final"));
    free(csv);
    free(table);
    assert_int_equal(sched_gp(db, NULL, &csv, "export", "--per-job", NULL), 0);
    assert_non_null(strstr(csv, ",initial_kinetic_energy,kn,n_particles,job,seed,"));
    free(csv);
    /* a campaign of one kn: no column */
    char *fixed = sched_campaign(dir, "fixed", 1, "1e-2", "\"kn\": 1");
    assert_int_equal(sched_gp(db, fast, NULL, "submit", fixed, NULL), 0);
    assert_int_equal(sched_gp(db, fast, NULL, "run", NULL), 0);
    assert_int_equal(sched_gp(db, NULL, &csv, "export", "--campaign", "fixed", NULL), 0);
    assert_null(strstr(csv, "kn"));
    assert_int_equal(sched_gp(db, NULL, &table, "table", "--campaign", "fixed", NULL), 0);
    assert_null(strstr(table, " kn "));
    sched_done(dir, db, camp, text, fixed, csv, table);
}

/* "n_particles": [60, 80] and "kn": [1, 2]: four points, run with the fake
 * solver; the export has both columns with each point's values. */
static void test_n_particles_and_kn_swept_in_export(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_fmt("%s/nk.json", dir);
    sched_write(camp, "{\"name\": \"nk\", \"n_particles\": [60, 80], \"seeds\": 2, \"friction\": [0.2],"
                      " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]},"
                      " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}], \"kn\": [1, 2]}");
    const char *const env[] = {"FAKE_SOLVE_MS=0", NULL};
    assert_int_equal(sched_gp(db, env, NULL, "submit", camp, NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM points"), 4);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), 8);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE json_extract(job, '$.n_particles') = 80"
                                       " AND json_extract(job, '$.kn') = 2"), 2);
    assert_int_equal(sched_gp(db, env, NULL, "run", "-j", "2", NULL), 0);
    char *csv;
    assert_int_equal(sched_gp(db, NULL, &csv, "export", NULL), 0);
    assert_non_null(strstr(csv, "campaign,method,friction,pressure,p_initial,cycles,steps,dphi,pdamp,drag,"
                                "stress,initial_kinetic_energy,kn,n_particles,state,"));
    static const char *const rows[] = {"\r\nnk,I,0.2,0.001,,,,,2.25,0,tri,,1,60,final,0,2,2,",
                                       "\r\nnk,I,0.2,0.001,,,,,2.25,0,tri,,2,60,final,0,2,2,",
                                       "\r\nnk,I,0.2,0.001,,,,,2.25,0,tri,,1,80,final,0,2,2,",
                                       "\r\nnk,I,0.2,0.001,,,,,2.25,0,tri,,2,80,final,0,2,2,"};
    for (size_t i = 0; i < 4; i++)
        if (!strstr(csv, rows[i]))
            fail_msg("no row %s in\n%s", rows[i] + 2, csv);
    free(csv);
    char *table;
    assert_int_equal(sched_gp(db, NULL, &table, "table", NULL), 0);
    assert_non_null(strstr(table, "     N"));
    free(table);
    sched_done(dir, db, camp);
}

/* Two valid values of job field f, in the base campaign below. */
static void two_values(const gp_job_field *f, cJSON **v1, cJSON **v2)
{
    if (f->type == GP_FIELD_ENUM) {
        *v1 = cJSON_CreateString(f->names[0]);
        *v2 = cJSON_CreateString(f->names[1]);
        return;
    }
    double a, b;
    if (f->default_kind == GP_FIELD_DEFAULT_VALUE && f->default_value != 0) {
        a = f->default_value;
        b = f->type == GP_FIELD_INTEGER ? a + 1 : a / 2;
    } else if (f->type == GP_FIELD_INTEGER) {
        a = f->min + 1;
        b = f->min + 2;
    } else { /* below the base's p_initial (1e-2), above its pressure (1e-5) */
        a = 1e-4;
        b = 2e-4;
    }
    *v1 = cJSON_CreateNumber(a);
    *v2 = cJSON_CreateNumber(b);
}

static const char base_campaign[] =
    "{\"name\": \"walk\", \"n_particles\": 20, \"seeds\": 1, \"friction\": [0.2],"
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0.0], \"stress\": [\"tri\"]}, \"protocols\": []}";

/* Walks the solver's job field table: every number, integer and enum field
 * but seed, threads and output.* is an axis, and a campaign sweeping it over
 * two values expands to two points whose jobs hold them. */
static void test_every_job_field_is_an_axis(void **state)
{
    (void)state;
    static const char *const entries[] = {
        "{\"method\": \"I\", \"pressure\": [1e-5]}",
        "{\"method\": \"II\", \"p_initial\": [1e-2], \"pressure\": [1e-5]}",
        "{\"method\": \"III\", \"p_initial\": [1e-2], \"pressure\": [1e-5], \"cycles\": [1]}",
        "{\"method\": \"IV\", \"p_initial\": [1e-2], \"pressure\": [1e-5], \"steps\": [1]}",
        "{\"method\": \"V\", \"p_initial\": [1e-2]}"};
    size_t n, swept = 0;
    const gp_job_field *fields = gp_job_fields(&n);
    for (size_t i = 0; i < n; i++) {
        const gp_job_field *f = &fields[i];
        if (f->type == GP_FIELD_OBJECT || f->type == GP_FIELD_PATH || strcmp(f->path, "seed") == 0 ||
            strcmp(f->path, "threads") == 0 || strncmp(f->path, "output.", 7) == 0)
            continue;
        int a = -1;
        for (int b = 0; b < GP_N_AXES; b++)
            if (strcmp(gp_axes[b].job_path, f->path) == 0)
                a = b;
        if (a < 0)
            fail_msg("job field %s is no axis", f->path);
        assert_int_equal(gp_axes[a].kind, f->type == GP_FIELD_ENUM      ? GP_AXIS_TEXT
                                          : f->type == GP_FIELD_INTEGER ? GP_AXIS_INTEGER
                                                                        : GP_AXIS_NUMBER);
        if (gp_axes[a].single) /* the method: one per protocol entry */
            continue;
        cJSON *root = cJSON_Parse(base_campaign), *v1, *v2, *list = cJSON_CreateArray();
        int method = 0;
        while (f->methods && !(f->methods & GP_METHOD_BIT(method)))
            method++;
        cJSON *entry = cJSON_Parse(entries[method]);
        cJSON_AddItemToArray(cJSON_GetObjectItem(root, "protocols"), entry);
        two_values(f, &v1, &v2);
        cJSON_AddItemToArray(list, v1);
        cJSON_AddItemToArray(list, v2);
        static const char *const object_of[] = {[GP_AXIS_AT_BAROSTAT] = "barostat",
                                                [GP_AXIS_AT_INITIAL] = "initial",
                                                [GP_AXIS_AT_JAMMING] = "jamming",
                                                [GP_AXIS_AT_RATTLERS] = "rattlers"};
        cJSON *in = root;
        if (gp_axes[a].at == GP_AXIS_AT_ENTRY)
            in = entry;
        else if (gp_axes[a].at != GP_AXIS_AT_TOP) {
            in = cJSON_GetObjectItem(root, object_of[gp_axes[a].at]);
            if (!in)
                in = cJSON_AddObjectToObject(root, object_of[gp_axes[a].at]);
        }
        cJSON_DeleteItemFromObject(in, gp_axis_key(a));
        cJSON_AddItemToObject(in, gp_axis_key(a), list);
        char *text = cJSON_PrintUnformatted(root), err[512];
        gp_campaign c;
        if (gp_campaign_parse(text, "walk.json", &c, err, sizeof err) != 0)
            fail_msg("%s: %s\n%s", f->path, err, text);
        assert_int_equal(c.n_points, 2);
        for (size_t j = 0; j < 2; j++) {
            cJSON *job = cJSON_Parse(c.jobs[j].job_json), *x = job;
            char path[64];
            snprintf(path, sizeof path, "%s", f->path);
            for (char *tok = strtok(path, "."); tok && x; tok = strtok(NULL, "."))
                x = cJSON_GetObjectItem(x, tok);
            const cJSON *want = cJSON_GetArrayItem(list, (int)c.jobs[j].point);
            if (!x || !cJSON_Compare(x, want, 1))
                fail_msg("%s: job %zu lacks its value: %s", f->path, j, c.jobs[j].job_json);
            cJSON_Delete(job);
        }
        gp_campaign_free(&c);
        free(text);
        cJSON_Delete(root);
        swept++;
    }
    assert_true(swept >= 30);
}

/* granpack show --campaign NAME --where AXIS=VALUE,...: the one job of
 * those values (numbers as numbers), else exit 2 naming how many match. */
static void test_show_where_finds_one_job(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/g.db", dir);
    char *camp = sched_submit_campaign(db, fast, dir, "w", 5, "1e-2, 1e-3", "\"kn\": [1, 2]");
    char *out;
    long long want = sched_sql_int(db, "SELECT j.id FROM jobs j WHERE j.seed = 4"
                                       " AND json_extract(j.job, '$.protocol.pressure') = 0.001"
                                       " AND json_extract(j.job, '$.kn') = 2");
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--campaign", "w", "--where",
                              "friction=0.2,pressure=1e-3,kn=2.0,seed=4", NULL), 0);
    char *head = sched_fmt("job %lld: campaign w (1), seed 4,", want);
    if (strncmp(out, head, strlen(head)) != 0)
        fail_msg("want %s, got %s", head, out);
    free(out);
    /* n_particles, fixed, is matched by the campaign's value too */
    sched_gp_says(db, 0, head, "show", "--campaign", "w", "--where", "n_particles=20,pressure=0.001,kn=2,seed=4", NULL);
    sched_gp_says(db, 2, "5 jobs of campaign w match --where pressure=1e-3,kn=2: jobs ", "show", "--campaign", "w",
                  "--where", "pressure=1e-3,kn=2", NULL);
    sched_gp_says(db, 2, "0 jobs of campaign w match", "show", "--campaign", "w", "--where", "pressure=0.5", NULL);
    sched_gp_says(db, 2, "no axis \"mu\"", "show", "--campaign", "w", "--where", "mu=0.2", NULL);
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--campaign", "w", "--where", "pressure=x", NULL), 2);
    free(out);
    sched_done(dir, db, camp, head);
}

GP_TEST_MAIN("sched_axes", NULL, NULL,
             cmocka_unit_test(test_axis_table_is_consistent),
             cmocka_unit_test(test_schema_v5_points_get_their_json),
             cmocka_unit_test(test_kn_list_is_an_axis),
             cmocka_unit_test(test_kn_column_in_export_and_table),
             cmocka_unit_test(test_n_particles_and_kn_swept_in_export),
             cmocka_unit_test(test_every_job_field_is_an_axis),
             cmocka_unit_test(test_show_where_finds_one_job))
