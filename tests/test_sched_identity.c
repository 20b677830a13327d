/* test_sched_identity.c: a job is what the solver runs (issue 27).  The
 * scheduler stores and keys the solver's echo of each job (every default
 * filled in, numbers exact), so a campaign's number reaches the job, `show
 * --json` and the result as the same double; the same physics spelt two ways
 * is one set of jobs; every output reads a job's parameters from its stored
 * job, never from the campaign's newest text; and a database of schema
 * version 7 (tests/migrate/v7.sql, made by an older granpack) migrates
 * keeping its results, its outputs unchanged but for those fixes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <cjson/cJSON.h>

#include "campaign.h"
#include "job.h"
#include "test_sched_util.h"

#define REAL_SOLVER GP_BUILD_DIR "/granpack-solve"
#define EXACT_PRESSURE 1.0000000000000002e-2 /* 0.01 plus one ulp: cJSON's %1.15g prints it 0.01 */
#define EXACT_FRICTION 0.30000000000000004   /* 0.1 + 0.2 */

static const char *const fast[] = {"FAKE_SOLVE_MS=10", NULL};
static const char *const real_env[] = {"GRANPACK_SOLVE=" REAL_SOLVER, NULL};

#define CAMPAIGN(name, n, extra)                                                                              \
    "{\"name\": \"" name "\", \"n_particles\": " n ", \"seeds\": 2, \"friction\": [0.30000000000000004]," \
    " \"initial_kinetic_energy\": [0.0], \"jamming\": {\"max_time\": 20000}," extra                           \
    " \"barostat\": {\"pdamp\": [2.25], \"drag\": [1.0], \"stress\": [\"tri\"]},"                             \
    " \"protocols\": [{\"method\": \"I\", \"pressure\": [1.0000000000000002e-2]}], \"time_limit\": 120}"

/* The number after the first `key` (a quoted key and its colon) in text. */
static double number_after(const char *text, const char *key)
{
    const char *p = text ? strstr(text, key) : NULL;
    if (!p)
        fail_msg("no %s in %s", key, text ? text : "(null)");
    return strtod(p + strlen(key), NULL);
}

static void test_campaign_number_reaches_job_show_and_result_exactly(void **state)
{
    (void)state;
    assert_int_equal(access(REAL_SOLVER, X_OK), 0);
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/x.db", dir), *camp = sched_fmt("%s/c.json", dir), *out;
    sched_write(camp, CAMPAIGN("exact", "20", ""));
    assert_int_equal(sched_gp(db, NULL, NULL, "submit", camp, NULL), 0);
    if (sched_gp(db, real_env, &out, "run", "-j", "2", NULL) != 0)
        fail_msg("granpack run: %s", out);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 2);
    const char *job = sched_sql_text(db, "SELECT job FROM jobs WHERE id = 1");
    assert_true(number_after(job, "\"pressure\":") == EXACT_PRESSURE);
    assert_true(number_after(job, "\"friction\":") == EXACT_FRICTION);
    const char *axes = sched_sql_text(db, "SELECT axes FROM points");
    assert_true(number_after(axes, "\"pressure\":") == EXACT_PRESSURE);
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--json", "1", NULL), 0);
    const char *params = strstr(out, "\"parameters\"");
    assert_true(number_after(params, "\"pressure\":") == EXACT_PRESSURE);
    assert_true(number_after(params, "\"friction\":") == EXACT_FRICTION);
    const char *result = strstr(sched_sql_text(db, "SELECT result FROM jobs WHERE id = 1"), "\"job\"");
    assert_true(number_after(result, "\"pressure\":") == EXACT_PRESSURE);
    assert_true(number_after(result, "\"friction\":") == EXACT_FRICTION);
    /* and the stored job is the solver's echo of itself, to the byte */
    assert_string_equal(sched_sql_text(db, "SELECT json(json_extract(result, '$.job')) FROM jobs WHERE id = 1"),
                        sched_sql_text(db, "SELECT json(job) FROM jobs WHERE id = 1"));
    sched_rm_rf(dir);
}

/* "kn": 1 and "dt": 0.02 are the defaults, -0 is 0: the same jobs, keys and
 * points, and a --extend with them adds none. */
static void test_explicit_defaults_are_the_same_jobs(void **state)
{
    (void)state;
    static const char plain[] = CAMPAIGN("same", "64", "");
    static const char spelt[] = CAMPAIGN("same", "64", " \"kn\": 1, \"dt\": 0.02, \"rattlers\": {},");
    gp_campaign a, b, m, z;
    char why[512];
    assert_int_equal(gp_campaign_parse(plain, "p.json", &a, why, sizeof why), 0);
    assert_int_equal(gp_campaign_parse(spelt, "s.json", &b, why, sizeof why), 0);
    sched_assert_same_jobs(&a, &b);
    for (size_t i = 0; i < a.n_jobs; i++) {
        gp_job job;
        char err[256];
        assert_int_equal(gp_job_parse(a.jobs[i].job_json, "job", &job, err, sizeof err), 0);
        assert_true(job.kn == 1 && job.dt == 0.02 && job.protocol.pressure == EXACT_PRESSURE);
        gp_job_free(&job);
    }
    assert_string_equal(a.points[0].key, b.points[0].key);
    gp_campaign_free(&b);
    /* -0 is 0 */
    static const char minus[] = "{\"name\": \"z\", \"n_particles\": 64, \"seeds\": 1, \"friction\": [-0.0],"
                                " \"barostat\": {\"pdamp\": [2.25], \"drag\": [0], \"stress\": [\"tri\"]},"
                                " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}]}";
    static const char zero[] = "{\"name\": \"z\", \"n_particles\": 64, \"seeds\": 1, \"friction\": [0],"
                               " \"barostat\": {\"pdamp\": [2.25], \"drag\": [-0.0], \"stress\": [\"tri\"]},"
                               " \"protocols\": [{\"method\": \"I\", \"pressure\": [1e-2]}]}";
    assert_int_equal(gp_campaign_parse(minus, "m.json", &m, why, sizeof why), 0);
    assert_int_equal(gp_campaign_parse(zero, "z.json", &z, why, sizeof why), 0);
    assert_string_equal(m.jobs[0].key, z.jobs[0].key);
    assert_null(strstr(m.jobs[0].job_json, "-0"));
    assert_null(strstr(m.spec, "-0"));
    gp_campaign_free(&m);
    gp_campaign_free(&z);

    char *dir = sched_tmpdir(), *db = sched_fmt("%s/s.db", dir), *p = sched_fmt("%s/p.json", dir),
         *s = sched_fmt("%s/s.json", dir), *out;
    sched_write(p, plain);
    sched_write(s, spelt);
    assert_int_equal(sched_gp(db, fast, NULL, "submit", p, NULL), 0);
    assert_int_equal(sched_gp(db, fast, &out, "submit", "--extend", s, NULL), 0);
    assert_non_null(strstr(out, "0 new"));
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs"), (long long)a.n_jobs);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM points"), 1);
    gp_campaign_free(&a);
    sched_rm_rf(dir);
}

/* The index of column `name` in a CSV header line, or -1. */
static int csv_column(const char *header, const char *name)
{
    int k = 0;
    size_t n = strlen(name);
    for (const char *p = header; p; p = strchr(p, ','), p = p ? p + 1 : NULL, k++)
        if (strncmp(p, name, n) == 0 && (p[n] == ',' || p[n] == '\n' || p[n] == '\r' || !p[n]))
            return k;
    return -1;
}

/* Field k of a CSV line (no quoted fields), into buf. */
static const char *csv_field(const char *line, int k, char *buf, size_t len)
{
    for (; k > 0 && line; k--)
        line = strchr(line, ',') ? strchr(line, ',') + 1 : NULL;
    size_t n = line ? strcspn(line, ",\r\n") : 0;
    snprintf(buf, len, "%.*s", (int)n, line ? line : "");
    return buf;
}

/* Every row of a CSV text whose `id_col` is a job id has n_particles equal
 * to that job's stored one; returns the number of rows checked. */
static int per_job_n_is_the_jobs(const char *db, const char *csv, const char *id_col)
{
    int nk = csv_column(csv, "n_particles"), jk = csv_column(csv, id_col), rows = 0;
    assert_true(nk >= 0 && jk >= 0);
    for (const char *line = strchr(csv, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
        char n[32], id[32];
        csv_field(line + 1, nk, n, sizeof n);
        csv_field(line + 1, jk, id, sizeof id);
        long long want = sched_sql_int(db, sched_fmt("SELECT json_extract(job, '$.n_particles') FROM jobs"
                                                     " WHERE id = %lld", atoll(id)));
        if (atoll(n) != want)
            fail_msg("job %s: n_particles %s, its job's %lld: %s", id, n, want, line + 1);
        rows++;
    }
    return rows;
}

/* The N column of every data row of `granpack table` (header "N"), counted
 * by value. */
static void table_ns(const char *table, int *n64, int *n80, int *other)
{
    *n64 = *n80 = *other = 0;
    const char *head = strstr(table, "method ");
    assert_non_null(head);
    int col = -1, k = 0;
    for (const char *p = head; *p && *p != '\n'; k++) {
        p += strspn(p, " ");
        size_t w = strcspn(p, " \n");
        if (w == 1 && *p == 'N')
            col = k;
        p += w;
    }
    assert_true(col >= 0);
    for (const char *line = strchr(head, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
        const char *p = line + 1;
        if (*p == '\n' || strncmp(p, "campaign", 8) == 0)
            continue;
        for (int c = 0; c < col; c++) {
            p += strspn(p, " ");
            p += strcspn(p, " \n");
        }
        long n = strtol(p, NULL, 10);
        *(n == 64 ? n64 : n == 80 ? n80 : other) += 1;
    }
}

/* n_particles 64, run; --extend to [64, 80], run: the old point keeps N = 64
 * in the table, export, export --per-job, show --where, the view and the
 * report's CSV (it read the campaign's newest text: [64, 80], printed 0). */
static void test_extended_n_particles_every_output_shows_each_jobs_own_n(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/n.db", dir), *c1 = sched_fmt("%s/c1.json", dir),
         *c2 = sched_fmt("%s/c2.json", dir), *out;
    sched_write(c1, CAMPAIGN("grow", "64", ""));
    sched_write(c2, CAMPAIGN("grow", "[64, 80]", ""));
    assert_int_equal(sched_gp(db, fast, NULL, "submit", c1, NULL), 0);
    assert_int_equal(sched_gp(db, fast, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_gp(db, fast, &out, "submit", "--extend", c2, NULL), 0);
    assert_non_null(strstr(out, "2 new"));
    assert_int_equal(sched_gp(db, fast, NULL, "run", "-j", "2", NULL), 0);
    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'"), 4);

    int n64, n80, other;
    assert_int_equal(sched_gp(db, NULL, &out, "table", NULL), 0);
    table_ns(out, &n64, &n80, &other);
    assert_int_equal(n64, 1);
    assert_int_equal(n80, 1);
    assert_int_equal(other, 0);

    assert_int_equal(sched_gp(db, NULL, &out, "export", NULL), 0);
    int nk = csv_column(out, "n_particles");
    char buf[32];
    const char *row1 = strchr(out, '\n') + 1, *row2 = strchr(row1, '\n') + 1;
    assert_string_equal(csv_field(row1, nk, buf, sizeof buf), "64");
    assert_string_equal(csv_field(row2, nk, buf, sizeof buf), "80");

    assert_int_equal(sched_gp(db, NULL, &out, "export", "--per-job", NULL), 0);
    assert_int_equal(per_job_n_is_the_jobs(db, out, "job"), 4);

    assert_int_equal(sched_gp(db, NULL, &out, "show", "--campaign", "grow", "--where", "n_particles=64,seed=1",
                              NULL), 0);
    assert_non_null(strstr(out, "\"n_particles\": 64") ? out : strstr(out, "n_particles\":64"));
    assert_int_equal(sched_gp(db, NULL, &out, "show", "--json", "--campaign", "grow", "--where",
                              "n_particles=80,seed=2", NULL), 0);
    assert_true(number_after(strstr(out, "\"parameters\""), "\"n_particles\":") == 80);

    assert_int_equal(sched_sql_int(db, "SELECT count(*) FROM results r JOIN jobs j ON j.id = r.job"
                                       " WHERE r.n_particles = json_extract(j.job, '$.n_particles')"), 4);

    char *rep = sched_fmt("%s/rep", dir);
    assert_int_equal(sched_gp(db, NULL, &out, "report", "--campaign", "grow", "-o", rep, NULL), 0);
    char *csv = sched_read(sched_fmt("%s/phi_pressure.csv", rep), NULL);
    assert_non_null(csv);
    assert_non_null(strstr(csv, "N = 64,"));
    assert_non_null(strstr(csv, "N = 80,"));
    assert_null(strstr(csv, "N = 0,"));
    free(csv);
    sched_rm_rf(dir);
}

/* Loads tests/migrate/v7.sql into a new database at db. */
static void load_v7(const char *db)
{
    char *sql = sched_read("tests/migrate/v7.sql", NULL);
    assert_non_null(sql);
    sched_sql_exec(db, sql);
    free(sql);
}

/* Splits line in place at sep into f[64]: every field for ',' (empty ones
 * too), the words for ' ' (runs of blanks); returns the count. */
static int split(char *line, char sep, char *f[64])
{
    int n = 0;
    for (char *p = line; p && n < 64;) {
        if (sep == ' ')
            p += strspn(p, " ");
        if (sep == ' ' && !*p)
            break;
        f[n++] = p;
        p = strchr(p, sep);
        if (p)
            *p++ = '\0';
    }
    return n;
}

/* `got` equals the older granpack's `want` line by line, except in the
 * column whose header is `col` (split at `sep`), where the older one printed
 * the campaign's newest n_particles ("0": a list) and this one the job's
 * (`fixed`) on the rows of the campaign `fix_campaign`; and in the column
 * `fill_col` (NULL: none), where the older one printed a point whose JSON
 * lacks the axis as absent ("-", or empty in a CSV) and this one its job's
 * value `fill` (issue 29: a field that differs between points, or that
 * another point sets, is the job's wherever it comes from). */
static void same_but_n_fill(const char *want, const char *got, char sep, const char *col, const char *fixed,
                            const char *fill_col, const char *fill)
{
    const char *w = want, *g = got;
    int k = -1, kf = -1;
    while (*w || *g) {
        size_t wl = strcspn(w, "\n"), gl = strcspn(g, "\n");
        char wline[4096], gline[4096];
        snprintf(wline, sizeof wline, "%.*s", (int)wl, w);
        snprintf(gline, sizeof gline, "%.*s", (int)gl, g);
        /* the header gives the column: fields split at sep (runs of blanks for the table) */
        char *wf[64], *gf[64];
        int nw = split(wline, sep, wf), ng = split(gline, sep, gf);
        if (k < 0)
            for (int i = 0; i < nw; i++) {
                if (strcmp(wf[i], col) == 0)
                    k = i;
                else if (fill_col && strcmp(wf[i], fill_col) == 0)
                    kf = i;
            }
        assert_int_equal(nw, ng);
        for (int i = 0; i < nw; i++) {
            if (fixed && i == k && strcmp(wf[i], "0") == 0) {
                assert_string_equal(gf[i], fixed);
                continue;
            }
            if (i == kf && (strcmp(wf[i], "-") == 0 || !*wf[i])) {
                assert_string_equal(gf[i], fill);
                continue;
            }
            if (fixed && strcmp(wf[i], "N = 0") == 0) { /* a report's series label names N too */
                assert_string_equal(gf[i], sched_fmt("N = %s", fixed));
                continue;
            }
            if (strcmp(wf[i], gf[i]) != 0)
                fail_msg("field %d: %s, was %s (line \"%.*s\")", i, gf[i], wf[i], (int)gl, g);
        }
        w += wl + (w[wl] == '\n');
        g += gl + (g[gl] == '\n');
    }
}

static void same_but_n(const char *want, const char *got, char sep, const char *col, const char *fixed)
{
    same_but_n_fill(want, got, sep, col, fixed, NULL, NULL);
}

static void test_v7_database_migrates_keeping_results(void **state)
{
    (void)state;
    char *dir = sched_tmpdir(), *db = sched_fmt("%s/old.db", dir), *out;
    load_v7(db);
    long long attempts = sched_sql_int(db, "SELECT count(*) FROM attempts"),
              states = sched_sql_int(db, "SELECT count(*) FROM states"),
              done = sched_sql_int(db, "SELECT count(*) FROM jobs WHERE state = 'done'");
    assert_true(attempts == 10 && done == 10 && states > 0);
    assert_int_equal(sched_gp(db, NULL, NULL, "status", NULL), 0); /* migrates it */
    const struct {
        const char *sql;
        long long want;
    } after[] = {
        {"PRAGMA user_version", 11},
        {"SELECT count(*) FROM attempts", attempts},
        {"SELECT count(*) FROM states", states},
        {"SELECT count(*) FROM jobs WHERE state = 'done'", done},
        /* every job's text is the solver's echo of it */
        {"SELECT count(*) FROM jobs WHERE job NOT LIKE '{\"n_particles\":%'"
         " OR job NOT LIKE '%\"histogram_bins\":20}'", 0},
        /* "queued-twice": the never-run second spelling is gone; "twice": both ran, both stay */
        {"SELECT count(*) FROM jobs WHERE campaign = 3", 1},
        {"SELECT count(*) FROM points WHERE campaign = 3", 1},
        {"SELECT count(*) FROM jobs WHERE campaign = 2", 2},
        {"SELECT count(*) FROM points WHERE campaign = 2", 2},
        {"SELECT count(*) FROM jobs WHERE key = (SELECT key FROM jobs WHERE id = 9) || '-10'", 1},
    };
    for (size_t i = 0; i < sizeof after / sizeof after[0]; i++)
        if (sched_sql_int(db, after[i].sql) != after[i].want)
            fail_msg("%s: %lld, not %lld", after[i].sql, sched_sql_int(db, after[i].sql), after[i].want);

    static const char *const names[] = {"ident", "twice"};
    for (int c = 0; c < 2; c++) {
        const char *fix = c == 0 ? "64" : NULL;
        /* "twice": its two points are one job spelt two ways, dphi left to
         * its default and dphi 0.01; the first's job says 0.01 too */
        const char *fill_col = c == 1 ? "dphi" : NULL;
        static const struct {
            const char *cmd, *file, *col;
            char sep;
        } outputs[] = {{"table", "table", "N", ' '}, {"export", "export", "n_particles", ','},
                       {"--per-job", "perjob", "n_particles", ','}};
        for (int k = 0; k < 3; k++) {
            if (k < 2)
                assert_int_equal(sched_gp(db, NULL, &out, outputs[k].cmd, "--campaign", names[c], NULL), 0);
            else
                assert_int_equal(sched_gp(db, NULL, &out, "export", "--per-job", "--campaign", names[c], NULL), 0);
            char *want_text = sched_read(sched_fmt("tests/migrate/v7-%s-%s.%s", outputs[k].file, names[c],
                                                   k == 0 ? "txt" : "csv"), NULL);
            same_but_n_fill(want_text, out, outputs[k].sep, outputs[k].col, fix, fill_col, "0.01");
            free(want_text);
            free(out);
            out = NULL;
        }
    }
    char *rep = sched_fmt("%s/rep", dir);
    assert_int_equal(sched_gp(db, NULL, &out, "report", "--campaign", "ident", "-o", rep, NULL), 0);
    char *want = sched_read("tests/migrate/v7-report-ident-phi_pressure.csv", NULL);
    char *got = sched_read(sched_fmt("%s/phi_pressure.csv", rep), NULL);
    assert_non_null(got);
    same_but_n(want, got, ',', "n_particles", "64");
    free(want);
    free(got);

    /* the stored campaign submitted again expands to exactly the migrated jobs */
    char *again = sched_fmt("%s/again.json", dir);
    sched_write(again, sched_sql_text(db, "SELECT spec FROM campaigns WHERE name = 'ident'"));
    assert_int_equal(sched_gp(db, NULL, &out, "submit", "--extend", again, NULL), 0);
    assert_non_null(strstr(out, "0 new"));
    sched_rm_rf(dir);
}

GP_TEST_MAIN("sched_identity", NULL, NULL,
             cmocka_unit_test(test_campaign_number_reaches_job_show_and_result_exactly),
             cmocka_unit_test(test_explicit_defaults_are_the_same_jobs),
             cmocka_unit_test(test_extended_n_particles_every_output_shows_each_jobs_own_n),
             cmocka_unit_test(test_v7_database_migrates_keeping_results))
