/* test_sched_outputs.c: a campaign's `output` (scheduler/model/outputs.h) with the
 * real solver, build/granpack-solve.  The files a campaign asks for land at
 * DB.outputs/CAMPAIGN/POINT/seed-N.{data,series.txt,lammpstrj}, survive the
 * cleaning of the job's work files, are listed by `export --files` and
 * removed by `clean --outputs` (the jobs stay done); a run stopped part way
 * and resumed writes the same bytes there as an uninterrupted one; and
 * `output` is in no job: the keys of a campaign are those it had before
 * `output` existed, with or without it.  The real-solver tests skip, loudly,
 * while the solver is missing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <glob.h>

#include "campaign.h"
#include "outputs.h"
#include "test_sched_util.h"

#define REAL_SOLVER GP_BUILD_DIR "/granpack-solve"

#define CAMPAIGN_HEAD                                                                            \
    "{\"name\": \"outs\", \"n_particles\": 20, \"seeds\": 2, \"friction\": [0.2],"             \
    " \"initial_kinetic_energy\": [0.0], \"jamming\": {\"max_time\": 20000},"                 \
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [1.0], \"stress\": [\"tri\"]},"             \
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}],"                            \
    " \"time_limit\": 120, \"max_attempts\": 2"

static const char plain[] = CAMPAIGN_HEAD "}";
static const char with_output[] =
    CAMPAIGN_HEAD ", \"output\": {\"final_data\": true, \"time_series\": 10, \"trajectory\": 50}}";

/* The keys of `plain`: a campaign without `output` and one with it must
 * both have them.  Those of the solver's echo of each job (issue 27: a job is
 * what the solver runs), computed when the keys became the echo's; before,
 * keys were of cJSON's text of the campaign's fields (b1bf542's
 * ea3be269... and 5df7db56...), which the schema's version 8 migrates. */
static const char *const plain_keys[] = {
    "5032cabe238713af7a71f2b683af4296618268b9bbd2828941b9c688fc2d1ace",
    "a91644e3c7f0d9a1601e2fbaf3daa7d4609e8bf9891599092a95a2daa4612529",
};
static const char plain_point[] = "eea13d8c53fa95f27e13332829cbcbd9bbe2ee06e9db3e66227243876fb09d10";

static const char *const real_env[] = {"GRANPACK_SOLVE=" REAL_SOLVER, NULL};
static const char *const quiet[] = {"PYTHONWARNINGS=ignore", NULL};

/* sched_run, keeping what it captured (sched_keep: no leak to report). */
static int run_kept(char *const argv[], const char *const *env, char **out)
{
    int rc = sched_run(argv, env, out);
    if (out)
        sched_keep(*out);
    return rc;
}

/* sched_read, kept likewise. */
static char *read_kept(const char *path)
{
    return sched_keep(sched_read(path, NULL));
}

static void skip_without_solver(void)
{
    if (access(REAL_SOLVER, X_OK) != 0) {
        fprintf(stderr, "SKIPPED: %s is not built\n", REAL_SOLVER);
        skip();
    }
}

static void parse(const char *text, gp_campaign *c)
{
    char err[512];
    if (gp_campaign_parse(text, "test", c, err, sizeof err) != 0)
        fail_msg("%s", err);
}

static void test_output_changes_no_job_key(void **state)
{
    (void)state;
    gp_campaign a, b;
    parse(plain, &a);
    parse(with_output, &b);
    assert_int_equal(a.n_jobs, 2);
    assert_int_equal(b.n_jobs, 2);
    for (size_t i = 0; i < 2; i++) {
        assert_string_equal(a.jobs[i].key, plain_keys[i]);
        assert_string_equal(b.jobs[i].key, plain_keys[i]);
        assert_string_equal(a.jobs[i].job_json, b.jobs[i].job_json);
        assert_null(strstr(b.jobs[i].job_json, "output"));
    }
    assert_string_equal(a.points[0].key, plain_point);
    assert_string_equal(b.points[0].key, plain_point);
    assert_false(gp_outputs_any(&a.output));
    assert_true(b.output.want[GP_OUTPUT_FINAL_DATA]);
    assert_true(b.output.want[GP_OUTPUT_TIME_SERIES]);
    assert_true(b.output.want[GP_OUTPUT_TRAJECTORY]);
    assert_true(b.output.interval[GP_OUTPUT_TIME_SERIES] == 10);
    assert_true(b.output.interval[GP_OUTPUT_TRAJECTORY] == 50);
    /* the layout's point is the point key's head, derived from the job alone */
    char pt[GP_OUTPUTS_POINT_CHARS + 1];
    assert_int_equal(gp_outputs_point(b.jobs[1].job_json, pt), 0);
    assert_int_equal(strncmp(pt, plain_point, GP_OUTPUTS_POINT_CHARS), 0);
    gp_campaign_free(&a);
    gp_campaign_free(&b);
}

/* Malformed `output`s: refused by granpack (naming the path) and by the schema. */
static void test_bad_output_is_refused_by_c_and_schema(void **state)
{
    (void)state;
    static const struct {
        const char *output, *path;
    } bad[] = {
        {"\"yes\"", "$.output"},
        {"{\"final_data\": 1}", "$.output.final_data"},
        {"{\"time_series\": 0}", "$.output.time_series"},
        {"{\"trajectory\": -5}", "$.output.trajectory"},
        {"{\"trajectory\": \"a.lammpstrj\"}", "$.output.trajectory"},
        {"{\"final_data\": true, \"dump\": true}", "$.output.dump"},
    };
    char *dir = sched_tmpdir();
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char *text = sched_fmt(CAMPAIGN_HEAD ", \"output\": %s}", bad[i].output);
        gp_campaign c;
        char err[512];
        if (gp_campaign_parse(text, "bad", &c, err, sizeof err) == 0)
            fail_msg("accepted output %s", bad[i].output);
        char *want = sched_fmt("bad: %s: ", bad[i].path);
        if (strncmp(err, want, strlen(want)) != 0)
            fail_msg("output %s: \"%s\", want it to start \"%s\"", bad[i].output, err, want);
        char *path = sched_fmt("%s/bad%zu.json", dir, i), *out;
        sched_write(path, text);
        char *argv[] = {"/usr/bin/python3", "tests/validate-json.py", "schemas/campaign.schema.json",
                        path, NULL};
        if (run_kept(argv, quiet, &out) != 1)
            fail_msg("the schema does not refuse output %s: %s", bad[i].output, out);
    }
    char *good = sched_fmt("%s/good.json", dir), *out;
    sched_write(good, with_output);
    char *argv[] = {"/usr/bin/python3", "tests/validate-json.py", "schemas/campaign.schema.json",
                    good, NULL};
    if (run_kept(argv, quiet, &out) != 0)
        fail_msg("the schema refuses a good output: %s", out);
    sched_rm_rf(dir);
}

static int gp(const char *db, char **out, const char *a, const char *b, const char *c, const char *d)
{
    char *argv[] = {SCHED_GRANPACK, "--db", (char *)db, (char *)a, (char *)b, (char *)c, (char *)d, NULL};
    return run_kept(argv, real_env, out);
}

static const char *const exts[GP_N_OUTPUTS] = {"data", "series.txt", "lammpstrj"};

/* DB.outputs/outs/POINT/seed-N.EXT, as docs/guide.md documents it. */
static char *expected_path(const char *db, int seed, int k)
{
    return sched_fmt("%s.outputs/outs/%.16s/seed-%d.%s", db, plain_point, seed, exts[k]);
}

static int starts_with(const char *s, const char *head)
{
    return s && strncmp(s, head, strlen(head)) == 0;
}

static void test_outputs_land_are_listed_and_cleaned(void **state)
{
    (void)state;
    skip_without_solver();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/o.db", dir), *camp = sched_fmt("%s/c.json", dir);
    sched_write(camp, with_output);
    char *out;
    assert_int_equal(gp(db, NULL, "submit", camp, NULL, NULL), 0);
    if (gp(db, &out, "run", "-j", "2", NULL) != 0)
        fail_msg("granpack run: %s", out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_string_equal(sched_sql_text(db, "SELECT group_concat(key, ' ') FROM (SELECT key FROM jobs"
                                           " ORDER BY seed)"),
                        sched_fmt("%s %s", plain_keys[0], plain_keys[1]));
    /* the stored jobs hold no path */
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE job LIKE '%output%'"), 0);
    /* the work files are gone, the outputs are where documented */
    char *work = sched_fmt("%s.d", db);
    char *ls[] = {"/bin/ls", "-A", work, NULL};
    assert_int_equal(run_kept(ls, NULL, &out), 0);
    assert_string_equal(out, "");
    char *csv = sched_fmt("job,seed,kind,path\r\n");
    static const char *const kinds[] = {"final_data", "time_series", "trajectory"};
    for (int seed = 1; seed <= 2; seed++) {
        for (int k = 0; k < GP_N_OUTPUTS; k++) {
            char *p = expected_path(db, seed, k);
            if (!sched_exists(p))
                fail_msg("missing %s", p);
            csv = sched_fmt("%s%d,%d,%s,%s\r\n", csv, seed, seed, kinds[k], p);
        }
        /* the result echoes the same paths the solver wrote */
        char *q = sched_fmt("SELECT json_extract(result, '$.job.output.final_data') FROM jobs"
                            " WHERE seed = %d", seed);
        char *echo = sched_sql_text(db, q);
        assert_non_null(echo);
        assert_non_null(strstr(echo, sched_fmt("%.16s/seed-%d.data", plain_point, seed)));
        /* a LAMMPS data file of N = 20 atoms */
        char *data = read_kept(expected_path(db, seed, GP_OUTPUT_FINAL_DATA));
        assert_true(starts_with(data, "LAMMPS data file"));
        assert_non_null(strstr(data, "\n20 atoms\n"));
        assert_non_null(strstr(data, "\nAtoms"));
        char *series = read_kept(expected_path(db, seed, GP_OUTPUT_TIME_SERIES));
        assert_true(starts_with(series, "#"));
        assert_true(sched_count_in_file(expected_path(db, seed, GP_OUTPUT_TIME_SERIES), "\n") >= 2);
        char *traj = read_kept(expected_path(db, seed, GP_OUTPUT_TRAJECTORY));
        assert_true(starts_with(traj, "ITEM: TIMESTEP"));
        assert_non_null(strstr(traj, "ITEM: NUMBER OF ATOMS\n20\n"));
    }
    assert_int_equal(gp(db, &out, "export", "--files", NULL, NULL), 0);
    assert_string_equal(out, csv);
    assert_int_equal(gp(db, &out, "export", "--files", "--campaign", "outs"), 0);
    assert_string_equal(out, csv);

    /* clean: refused without a campaign or --all; then removes them all */
    assert_int_equal(gp(db, &out, "clean", "--outputs", NULL, NULL), 2);
    assert_int_equal(gp(db, &out, "clean", "--campaign", "outs", NULL), 2);
    assert_int_equal(gp(db, &out, "clean", "--help", NULL, NULL), 0);
    assert_true(starts_with(out, "usage: granpack clean"));
    assert_int_equal(gp(db, &out, "clean", "--outputs", "--campaign", "outs"), 0);
    for (int seed = 1; seed <= 2; seed++)
        for (int k = 0; k < GP_N_OUTPUTS; k++) {
            char *p = expected_path(db, seed, k);
            assert_non_null(strstr(out, sched_fmt("removed %s\n", p)));
            assert_false(sched_exists(p));
        }
    assert_non_null(strstr(out, "removed 6 output files of campaign outs"));
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_int_equal(gp(db, &out, "status", NULL, NULL, NULL), 0);
    assert_int_equal(gp(db, &out, "export", "--files", NULL, NULL), 0);
    assert_string_equal(out, "job,seed,kind,path\r\n");
    assert_int_equal(gp(db, &out, "clean", "--outputs", "--all", NULL), 0);
    assert_non_null(strstr(out, "removed 0 output files"));
    sched_rm_rf(dir);
}

/* Writing files changes no result: a campaign with output and one without
 * export the same per-job CSV. */
static void test_output_changes_no_result(void **state)
{
    (void)state;
    skip_without_solver();
    char *dir = sched_tmpdir(), *a = sched_fmt("%s/a.db", dir), *b = sched_fmt("%s/b.db", dir);
    char *ca = sched_fmt("%s/a.json", dir), *cb = sched_fmt("%s/b.json", dir), *x, *y;
    sched_write(ca, plain);
    sched_write(cb, with_output);
    assert_int_equal(gp(a, NULL, "submit", ca, NULL, NULL), 0);
    assert_int_equal(gp(b, NULL, "submit", cb, NULL, NULL), 0);
    assert_int_equal(gp(a, NULL, "run", NULL, NULL, NULL), 0);
    assert_int_equal(gp(b, NULL, "run", NULL, NULL, NULL), 0);
    assert_int_equal(gp(a, &x, "export", "--per-job", NULL, NULL), 0);
    assert_int_equal(gp(b, &y, "export", "--per-job", NULL, NULL), 0);
    assert_string_equal(x, y);
    assert_string_equal(sched_sql_text(a, "SELECT group_concat(key) FROM jobs"),
                        sched_sql_text(b, "SELECT group_concat(key) FROM jobs"));
    sched_rm_rf(dir);
}

/* Slow enough to stop part way (as in test_sched_real_solver.c): N = 100. */
static const char slow[] =
    "{\"name\": \"outs\", \"n_particles\": 100, \"seeds\": 2, \"friction\": [0.2],"
    " \"initial_kinetic_energy\": [0.0], \"jamming\": {\"max_time\": 20000},"
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [1.0], \"stress\": [\"tri\"]},"
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-3]}],"
    " \"time_limit\": 120, \"max_attempts\": 1,"
    " \"output\": {\"final_data\": true, \"time_series\": 5, \"trajectory\": 100}}";

/* The CSV of export --files, every file's path and bytes after it. */
static char *files_and_bytes(const char *db)
{
    char *out;
    assert_int_equal(gp(db, &out, "export", "--files", NULL, NULL), 0);
    char *all = sched_fmt("%s", ""), *line = out;
    int rows = 0;
    for (char *eol; (eol = strstr(line, "\r\n")); line = eol + 2) {
        *eol = '\0';
        char *path = strrchr(line, ',');
        if (rows++ > 0) {
            char *text = read_kept(path + 1);
            assert_non_null(text);
            /* the path below the outputs directory, and the bytes */
            all = sched_fmt("%s%s\n%s", all, strstr(path + 1, ".outputs/"), text);
        }
    }
    assert_int_equal(rows, 1 + 2 * GP_N_OUTPUTS);
    return all;
}

/* Runs the campaign of db and stops it (SIGTERM: the solvers checkpoint)
 * some 0.3 s after both its jobs started. */
static void stop_part_way(const char *db)
{
    char *argv[] = {SCHED_GRANPACK, "--db", (char *)db, "run", "-j", "2", NULL};
    pid_t pid = sched_spawn(argv, real_env, NULL);
    for (int i = 0; i < 600 && sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'running'") < 2;
         i++)
        sched_sleep(0.05);
    sched_sleep(0.3);
    kill(pid, SIGTERM);
    int st = sched_wait_for(pid, 60);
    assert_true(st == 128 + SIGTERM || st == 0);
}

/* A job stopped part way resumes into the same files, which end as those of
 * an uninterrupted run, byte for byte. */
static void test_resumed_job_writes_the_same_files(void **state)
{
    (void)state;
    skip_without_solver();
    char *dir = sched_tmpdir(), *camp = sched_fmt("%s/slow.json", dir);
    char *db = sched_fmt("%s/stopped.db", dir), *ref = sched_fmt("%s/ref.db", dir);
    sched_write(camp, slow);
    assert_int_equal(gp(db, NULL, "submit", camp, NULL, NULL), 0);
    assert_int_equal(gp(ref, NULL, "submit", camp, NULL, NULL), 0);
    assert_int_equal(gp(ref, NULL, "run", "-j", "2", NULL), 0);
    for (int k = 0; k < 2; k++)
        stop_part_way(db);
    assert_int_equal(gp(db, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_true(sched_sql_int(db, "SELECT count(*) FROM attempts WHERE outcome = 'interrupted'") >= 1);
    char *want = files_and_bytes(ref);
    assert_string_equal(files_and_bytes(db), want);
    /* stopped part way, its outputs removed: it starts afresh (its checkpoint
     * cannot resume into files that are gone) and ends with the same files */
    char *cleaned = sched_fmt("%s/cleaned.db", dir), *out;
    assert_int_equal(gp(cleaned, NULL, "submit", camp, NULL, NULL), 0);
    stop_part_way(cleaned);
    glob_t g;
    int checkpoints = glob(sched_fmt("%s.d/*.ckpt", cleaned), 0, NULL, &g) == 0 ? (int)g.gl_pathc : 0;
    globfree(&g);
    assert_int_equal(gp(cleaned, &out, "clean", "--outputs", "--all", NULL), 0);
    if (gp(cleaned, &out, "run", "-j", "2", NULL) != 0)
        fail_msg("granpack run after clean: %s", out);
    if (checkpoints > 0)
        assert_non_null(strstr(out, "starts afresh"));
    else
        printf("NOTE: no checkpoint was left to drop (the solvers did not start in time)\n");
    assert_int_equal(sched_sql_int(cleaned, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    assert_string_equal(files_and_bytes(cleaned), want);
    sched_rm_rf(dir);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

/* The job's output files as granpack show --json lists them: "kind path\n" each. */
static char *shown_files(const char *db, const char *job)
{
    char *out;
    assert_int_equal(gp(db, &out, "show", job, "--json", NULL), 0);
    cJSON *j = cJSON_Parse(out);
    assert_non_null(j);
    char *list = sched_fmt("%s", "");
    const cJSON *f;
    cJSON_ArrayForEach(f, cJSON_GetObjectItemCaseSensitive(j, "files"))
        list = sched_fmt("%s%s %s\n", list, cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(f, "kind")),
                         cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(f, "path")));
    cJSON_Delete(j);
    return list;
}

/* run --outputs DIR (or $GRANPACK_OUTPUTS) puts the files under DIR, beside
 * the point's point.json; the data file's title names the job; export
 * --files and show print the same absolute paths; clean --dir (or the
 * variable) removes them. */
static void test_outputs_go_to_the_outputs_dir_with_their_parameters(void **state)
{
    (void)state;
    skip_without_solver();
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/o.db", dir), *camp = sched_fmt("%s/c.json", dir);
    char *elsewhere = sched_fmt("%s/shared", dir), *out;
    sched_write(camp, with_output);
    assert_int_equal(gp(db, NULL, "submit", camp, NULL, NULL), 0);
    if (gp(db, &out, "run", "-j", "2", "--outputs") != 2) /* --outputs wants a DIR */
        fail_msg("run --outputs without DIR: %s", out);
    if (gp(db, &out, "run", "--outputs", elsewhere, NULL) != 0)
        fail_msg("granpack run: %s", out);
    assert_false(sched_exists(sched_fmt("%s.outputs", db)));
    char *folder = sched_fmt("%s/outs/%.16s", elsewhere, plain_point);
    char *data = read_kept(sched_fmt("%s/seed-2.data", folder));
    assert_true(starts_with(data, "LAMMPS data file: granpack-solve final packing: n_particles=20 seed=2"
                                  " friction=0.2 method=I pressure=0.01 pdamp=2.25 drag=1 stress=tri\n"));
    /* point.json: the job without seed and output */
    char *text = read_kept(sched_fmt("%s/point.json", folder));
    cJSON *pt = cJSON_Parse(text);
    assert_non_null(pt);
    assert_int_equal((int)cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(pt, "n_particles")), 20);
    assert_true(cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(pt, "friction")) == 0.2);
    assert_string_equal(cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(
                            cJSON_GetObjectItemCaseSensitive(pt, "protocol"), "method")), "I");
    assert_null(cJSON_GetObjectItemCaseSensitive(pt, "seed"));
    assert_null(cJSON_GetObjectItemCaseSensitive(pt, "output"));
    cJSON_Delete(pt);
    /* one way of printing paths: export --files as show */
    assert_int_equal(gp(db, &out, "export", "--files", NULL, NULL), 0);
    char *listed = sched_fmt("%s", "");
    for (char *line = strstr(out, "\r\n") + 2, *eol; (eol = strstr(line, "\r\n")); line = eol + 2) {
        *eol = '\0';
        char *kind = strchr(strchr(line, ',') + 1, ',') + 1, *path = strchr(kind, ',');
        *path++ = '\0';
        if (strncmp(line, "1,", 2) == 0)
            listed = sched_fmt("%s%s %s\n", listed, kind, path);
        assert_true(strncmp(path, elsewhere, strlen(elsewhere)) == 0);
    }
    char *shown = sched_keep(shown_files(db, "1"));
    assert_string_equal(listed, shown);
    assert_int_equal(count_lines(shown), GP_N_OUTPUTS);
    /* clean: beside the database nothing; in the outputs directory all */
    assert_int_equal(gp(db, &out, "clean", "--outputs", "--all", NULL), 0);
    assert_non_null(strstr(out, "removed 0 output files"));
    assert_int_equal(gp(db, &out, "clean", "--outputs", "--all", "--dir"), 2);
    char *argv[] = {SCHED_GRANPACK, "--db", db, "clean", "--outputs", "--all", NULL};
    char *env_var = sched_fmt("GRANPACK_OUTPUTS=%s", elsewhere);
    const char *env[] = {env_var, NULL};
    assert_int_equal(run_kept(argv, env, &out), 0);
    assert_non_null(strstr(out, "removed 6 output files of all campaigns"));
    assert_false(sched_exists(sched_fmt("%s/point.json", folder)));
    /* $GRANPACK_OUTPUTS for run too */
    char *db2 = sched_fmt("%s/p.db", dir);
    assert_int_equal(gp(db2, NULL, "submit", camp, NULL, NULL), 0);
    char *run2[] = {SCHED_GRANPACK, "--db", db2, "run", NULL};
    const char *env2[] = {"GRANPACK_SOLVE=" REAL_SOLVER, env_var, NULL};
    assert_int_equal(run_kept(run2, env2, &out), 0);
    assert_true(sched_exists(sched_fmt("%s/seed-1.data", folder)));
    assert_true(sched_exists(sched_fmt("%s/point.json", folder)));
    assert_false(sched_exists(sched_fmt("%s.outputs", db2)));
    sched_rm_rf(dir);
}

GP_TEST_MAIN("sched_outputs", NULL, NULL,
             cmocka_unit_test(test_output_changes_no_job_key),
             cmocka_unit_test(test_bad_output_is_refused_by_c_and_schema),
             cmocka_unit_test(test_outputs_land_are_listed_and_cleaned),
             cmocka_unit_test(test_output_changes_no_result),
             cmocka_unit_test(test_resumed_job_writes_the_same_files),
             cmocka_unit_test(test_outputs_go_to_the_outputs_dir_with_their_parameters))
