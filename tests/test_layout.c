/* test_layout.c: the architecture the folders promise (README "Layout"):
 * SQLite is the queue's business, so no source outside scheduler/queue/
 * includes sqlite3.h, and every statement the scheduler runs is in one
 * folder; every layer (common/, the solver's API and engine, the scheduler's
 * model, queue/, report/, run/, cli/) includes only the layers below it, and
 * the Makefile compiles each with those include paths only; the engine does
 * not see cJSON.  Reads the sources and the Makefile from the repository
 * root (the tests' working directory). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include "test_main.h"

#include <dirent.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Whether the C file at path has an #include line naming sqlite3.h. */
static int includes_sqlite(const char *path)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[4096];
    int found = 0;
    while (!found && fgets(line, sizeof line, f)) {
        const char *p = line + strspn(line, " \t");
        if (*p++ != '#')
            continue;
        p += strspn(p, " \t");
        found = strncmp(p, "include", 7) == 0 && strstr(p, "sqlite3.h") != NULL;
    }
    fclose(f);
    return found;
}

static int is_c_source(const char *name)
{
    size_t n = strlen(name);
    return n > 2 && name[n - 2] == '.' && (name[n - 1] == 'c' || name[n - 1] == 'h');
}

static int sqlite_inside; /* the queue's includes of sqlite3.h seen */

/* 1 (and a line on stderr) when the C file at path includes sqlite3.h
 * outside scheduler/queue/; one inside is counted in sqlite_inside. */
static int sqlite_outside_queue(const char *path)
{
    if (!includes_sqlite(path))
        return 0;
    if (strncmp(path, "scheduler/queue/", 16) == 0) {
        sqlite_inside++;
        return 0;
    }
    fprintf(stderr, "%s includes sqlite3.h outside scheduler/queue/\n", path);
    return 1;
}

static int each_source(const char *dir, int (*fn)(const char *), int *files);

static void test_only_the_queue_includes_sqlite(void **state)
{
    (void)state;
    int files = 0;
    int outside = each_source("scheduler", sqlite_outside_queue, &files) +
                  each_source("solver", sqlite_outside_queue, &files);
    assert_true(files > 50);         /* the walk saw the sources */
    assert_true(sqlite_inside >= 1); /* and would have seen an include */
    assert_int_equal(outside, 0);
}

/* Writes (mode "w") or appends ("a") text to the file at path. */
static void probe(const char *path, const char *mode, const char *text)
{
    FILE *f = fopen(path, mode);
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* The check itself tells an include from a mention. */
static void test_the_check_sees_an_include(void **state)
{
    (void)state;
    char path[] = "/tmp/granpack-layout-XXXXXX";
    assert_int_equal(close(mkstemp(path)), 0);
    probe(path, "w", "/* sqlite3.h is the queue's */\n#include <stdio.h>\n");
    assert_false(includes_sqlite(path));
    probe(path, "a", "  #  include <sqlite3.h>\n");
    assert_true(includes_sqlite(path));
    remove(path);
}

/* ---- the layers: each includes only what is below it ----------------- */

/* The layers (README "Layout"), and what each may include: its own headers
 * and those of the layers it stands on.  common/ is the contract of the two
 * programs (headers only); solver/include/ the solver library's API, which
 * the scheduler links; solver/ the engine, which only the solver sees; then
 * the scheduler's model, queue/, report/, run/ and cli/, and over them all
 * granpack's main, which dispatches to the commands.  `make_inc` names the
 * Makefile's INC_ list of the layer (NULL: headers only, never compiled
 * alone), which test_the_makefile_compiles_each_layer_with_its_own_paths
 * holds equal to `may`. */
enum { L_COMMON, L_API, L_ENGINE, L_MODEL, L_QUEUE, L_REPORT, L_RUN, L_CLI, L_MAIN, N_LAYERS };
#define BIT(l) (1u << (l))
static const struct {
    const char *name;
    const char *dir;      /* its folder, from the repository root, with the '/' */
    const char *make_inc; /* the Makefile's INC_<this> */
    unsigned may;         /* the layers it may include */
} layers[N_LAYERS] = {
    [L_COMMON] = {"common (the contract)", "common/", "common", BIT(L_COMMON)},
    [L_API] = {"the solver's API (solver/include)", "solver/include/", NULL, BIT(L_COMMON) | BIT(L_API)},
    [L_ENGINE] = {"the solver's engine (solver)", "solver/", "solver",
                  BIT(L_COMMON) | BIT(L_API) | BIT(L_ENGINE)},
    [L_MODEL] = {"the scheduler's model (scheduler/model)", "scheduler/model/", "model",
                 BIT(L_COMMON) | BIT(L_API) | BIT(L_MODEL)},
    [L_QUEUE] = {"scheduler/queue", "scheduler/queue/", "queue",
                 BIT(L_COMMON) | BIT(L_API) | BIT(L_MODEL) | BIT(L_QUEUE)},
    [L_REPORT] = {"scheduler/report", "scheduler/report/", "report",
                  BIT(L_COMMON) | BIT(L_API) | BIT(L_MODEL) | BIT(L_QUEUE) | BIT(L_REPORT)},
    [L_RUN] = {"scheduler/run", "scheduler/run/", "run",
               BIT(L_COMMON) | BIT(L_API) | BIT(L_MODEL) | BIT(L_QUEUE) | BIT(L_REPORT) | BIT(L_RUN)},
    [L_CLI] = {"scheduler/cli", "scheduler/cli/", "cli",
               BIT(L_COMMON) | BIT(L_API) | BIT(L_MODEL) | BIT(L_QUEUE) | BIT(L_REPORT) | BIT(L_RUN) |
                   BIT(L_CLI)},
    [L_MAIN] = {"granpack's main (scheduler/granpack.c)", "scheduler/granpack.c", "main",
                BIT(L_COMMON) | BIT(L_API) | BIT(L_MODEL) | BIT(L_QUEUE) | BIT(L_REPORT) | BIT(L_RUN) |
                    BIT(L_CLI)},
};

/* The layer of a source's path (from the repository root), or -1 (tests,
 * tools, benchmarks: over everything).  The longest folder that holds it:
 * solver/include/ before solver/. */
static int layer_of(const char *path)
{
    int best = -1;
    size_t best_len = 0;
    for (int l = 0; l < N_LAYERS; l++) {
        size_t n = strlen(layers[l].dir);
        if (strncmp(path, layers[l].dir, n) == 0 && n > best_len)
            best = l, best_len = n;
    }
    return best;
}

/* The include paths of the build (Makefile INC_*: every layer's folder, and
 * scheduler/ itself, the tests' "queue/store.h"), after the includer's own
 * folder, as the compiler searches them. */
static const char *const include_roots[] = {"common", "solver/include", "solver", "scheduler/model",
                                            "scheduler/queue", "scheduler/report", "scheduler/run",
                                            "scheduler/cli", "scheduler"};
#define N_ROOTS (sizeof include_roots / sizeof include_roots[0])

/* The file a quoted #include of `from` names, as the compiler finds it
 * (its own folder, then the include paths), into out; 0 when it is none of
 * the repository's (a generated or a system header). */
static int resolve_include(const char *from, const char *name, char *out, size_t len)
{
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", from);
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = '\0';
    struct stat sb;
    for (size_t i = 0; i <= N_ROOTS; i++) {
        int n = snprintf(out, len, "%s/%s", i == 0 ? dir : include_roots[i - 1], name);
        if (n > 0 && (size_t)n < len && stat(out, &sb) == 0)
            return 1;
    }
    return 0;
}

/* The next #include line of f from *no on: its name into name[len] and 1
 * when it is quoted ("x.h"), 2 when angled (<x.h>); 0 at the end. */
static int next_include(FILE *f, int *no, char *name, size_t len)
{
    char line[4096];
    while (fgets(line, sizeof line, f)) {
        ++*no;
        const char *p = line + strspn(line, " \t");
        if (*p++ != '#')
            continue;
        p += strspn(p, " \t");
        if (strncmp(p, "include", 7) != 0)
            continue;
        p += 7 + strspn(p + 7, " \t");
        const char *end = *p == '"' ? strchr(p + 1, '"') : *p == '<' ? strchr(p + 1, '>') : NULL;
        if (!end)
            continue;
        snprintf(name, len, "%.*s", (int)(end - p - 1), p + 1);
        return *p == '"' ? 1 : 2;
    }
    return 0;
}

/* The names of the layers `set` holds, "a, b and c", into out[len]. */
static const char *layer_list(unsigned set, char *out, size_t len)
{
    size_t at = 0;
    int n = 0, total = __builtin_popcount(set);
    out[0] = '\0';
    for (int l = 0; l < N_LAYERS && at < len; l++)
        if (set & BIT(l)) {
            const char *sep = n == 0 ? "" : n == total - 1 ? " and " : ", ";
            at += (size_t)snprintf(out + at, len - at, "%s%s", sep, layers[l].name);
            n++;
        }
    return out;
}

/* The includes of the C file at `file_at`, read as if it were at `path`,
 * that its layer may not make (a layer not below it, or a path out of its
 * folder: "../x.h", which no include path needs), each printed on stderr
 * with the file, the line and both layers; returns their count. */
static int upward_includes_as(const char *file_at, const char *path)
{
    int layer = layer_of(path), found = 0, no = 0, kind;
    if (layer < 0 && (strncmp(path, "scheduler/", 10) == 0 || strncmp(path, "common/", 7) == 0)) {
        fprintf(stderr, "%s is in no layer: give its folder a row in tests/test_layout.c and an INC_ line "
                "in the Makefile\n", path);
        return 1;
    }
    FILE *f = fopen(file_at, "r");
    assert_non_null(f);
    char name[PATH_MAX], file[PATH_MAX], may[512];
    while ((kind = next_include(f, &no, name, sizeof name)) != 0) {
        if (kind != 1 || layer < 0)
            continue;
        if (strstr(name, "..")) {
            fprintf(stderr, "%s:%d includes \"%s\": a path out of its folder; name the header alone, the "
                    "include paths of %s find what it may include\n", path, no, name, layers[layer].name);
            found++;
            continue;
        }
        if (!resolve_include(path, name, file, sizeof file))
            continue;
        int to = layer_of(file);
        if (to >= 0 && !(layers[layer].may & BIT(to))) {
            fprintf(stderr, "%s:%d includes \"%s\", a header of %s: %s may include only %s\n", path, no, name,
                    layers[to].name, layers[layer].name, layer_list(layers[layer].may, may, sizeof may));
            found++;
        }
    }
    fclose(f);
    return found;
}

static int upward_includes(const char *path)
{
    return upward_includes_as(path, path);
}

/* Calls fn on every C file below dir; sums what it returns. */
static int each_source(const char *dir, int (*fn)(const char *), int *files)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    int sum = 0;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat sb;
        assert_int_equal(stat(path, &sb), 0);
        if (S_ISDIR(sb.st_mode))
            sum += each_source(path, fn, files);
        else if (is_c_source(e->d_name))
            sum += fn(path), ++*files;
    }
    closedir(d);
    return sum;
}

static void test_no_layer_includes_one_above_it(void **state)
{
    (void)state;
    int files = 0;
    int up = each_source("common", upward_includes, &files) + each_source("solver", upward_includes, &files) +
             each_source("scheduler", upward_includes, &files);
    assert_true(files > 50);
    assert_int_equal(up, 0);
}

/* The check sees an include of a layer above, beside and by "..", and
 * passes the downward ones, in a planted copy judged as a file of the layer. */
static void test_the_layer_check_sees_an_upward_include(void **state)
{
    (void)state;
    static const struct {
        const char *as, *includes;
        int bad;
    } cases[] = {
        {"scheduler/report/probe.c", "#include \"store.h\"\n#include \"job.h\"\n#include \"gp_limits.h\"\n"
                                     "#include \"queue/store.h\"\n#include <stdio.h>\n", 0},
        {"scheduler/report/probe.c", "  #  include \"cli.h\"\n", 1},       /* upward */
        {"scheduler/report/probe.c", "#include \"../cli/cli.h\"\n", 1},    /* by its folder */
        {"scheduler/model/probe.c", "#include \"store.h\"\n", 1},          /* the model under the queue */
        {"scheduler/model/probe.c", "#include \"box.h\"\n", 1},            /* the engine, beside */
        {"scheduler/granpack.c", "#include \"cli.h\"\n#include \"cli/cli.h\"\n", 0},
        {"scheduler/granpack.c", "#include \"integrate.h\"\n", 1},
        {"solver/probe.c", "#include \"job.h\"\n#include \"exit_codes.h\"\n#include \"box.h\"\n", 0},
        {"solver/probe.c", "#include \"util.h\"\n", 1},                    /* the scheduler's */
        {"solver/include/probe.h", "#include \"box.h\"\n", 1},             /* the API on the engine */
        {"common/probe.h", "#include \"job.h\"\n", 1},                     /* the contract on the API */
        {"scheduler/newfolder/probe.c", "#include <stdio.h>\n", 1},       /* a folder of no layer */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char path[] = "/tmp/granpack-layers-XXXXXX";
        assert_int_equal(close(mkstemp(path)), 0);
        probe(path, "w", cases[i].includes);
        int found = upward_includes_as(path, cases[i].as);
        remove(path);
        if (found != cases[i].bad)
            fail_msg("as %s, %s: %d found, not %d", cases[i].as, cases[i].includes, found, cases[i].bad);
    }
}

/* The include paths find a header by its name alone, in the first folder
 * that has one: two headers of one name would hide one of them. */
static void test_every_header_name_is_one_file(void **state)
{
    (void)state;
    const char *const dirs[] = {"common", "solver/include", "solver", "solver/kernels", "scheduler/model",
                                "scheduler/queue", "scheduler/report", "scheduler/run", "scheduler/cli",
                                "tests/helpers"};
    static char seen[512][NAME_MAX + 1], where[512][PATH_MAX];
    int n = 0, twice = 0;
    for (size_t i = 0; i < sizeof dirs / sizeof dirs[0]; i++) {
        DIR *d = opendir(dirs[i]);
        assert_non_null(d);
        struct dirent *e;
        while ((e = readdir(d))) {
            size_t len = strlen(e->d_name);
            if (len < 3 || strcmp(e->d_name + len - 2, ".h") != 0)
                continue;
            for (int j = 0; j < n; j++)
                if (strcmp(seen[j], e->d_name) == 0) {
                    fprintf(stderr, "%s/%s and %s: one name, two headers\n", dirs[i], e->d_name, where[j]);
                    twice++;
                }
            assert_true(n < 512);
            snprintf(seen[n], sizeof seen[n], "%s", e->d_name);
            snprintf(where[n], sizeof where[n], "%s/%s", dirs[i], e->d_name);
            n++;
        }
        closedir(d);
    }
    assert_true(n > 50);
    assert_int_equal(twice, 0);
}

/* ---- cJSON is the job reader's and writer's, not the engine's --------- */

/* Whether the C file at `file_at`, read as if at `path`, includes cJSON's
 * header itself or through the repository's headers it includes (depth
 * levels at most; the headers are a few deep). */
static int sees_cjson_as(const char *file_at, const char *path, int depth)
{
    FILE *f = fopen(file_at, "r");
    if (!f)
        return 0;
    char name[PATH_MAX], file[PATH_MAX];
    int no = 0, kind, sees = 0;
    while (!sees && (kind = next_include(f, &no, name, sizeof name)) != 0) {
        const char *base = strrchr(name, '/') ? strrchr(name, '/') + 1 : name;
        if (strcmp(base, "cJSON.h") == 0)
            sees = 1;
        else if (kind == 1 && depth > 0 && resolve_include(path, name, file, sizeof file))
            sees = sees_cjson_as(file, file, depth - 1);
    }
    fclose(f);
    return sees;
}

/* The solver's sources that speak JSON: the job's reader and echo (job.c,
 * and job_json.h, which declares the echo and the reader of inputs), the
 * reader that tells running out of memory from bad JSON (input_file.c:
 * cJSON's allocation hooks), the result's writer and the checkpoint's match
 * (job_run.c), the result's provenance (provenance.c: cJSON's version). */
static const char *const json_sources[] = {"solver/job.c", "solver/include/job_json.h", "solver/input_file.c",
                                           "solver/job_run.c", "solver/provenance.c"};

/* 1 (and a line on stderr) when the file of the contract or the solver at
 * `file_at` (judged as at `path`) sees cJSON and is not one of json_sources;
 * `saw` counts those that do and are. */
static int json_saw;
static int cjson_outside_json_as(const char *file_at, const char *path)
{
    if (!sees_cjson_as(file_at, path, 8))
        return 0;
    for (size_t i = 0; i < sizeof json_sources / sizeof json_sources[0]; i++)
        if (strcmp(path, json_sources[i]) == 0) {
            json_saw++;
            return 0;
        }
    fprintf(stderr, "%s sees cjson/cJSON.h: only the job's reader and writer (%s, ...) speak JSON; "
            "the engine takes a gp_job (job.h)\n", path, json_sources[0]);
    return 1;
}

static int cjson_outside_json(const char *path)
{
    return cjson_outside_json_as(path, path);
}

static void test_the_engine_does_not_see_cjson(void **state)
{
    (void)state;
    int files = 0;
    json_saw = 0;
    int outside = each_source("common", cjson_outside_json, &files) +
                  each_source("solver", cjson_outside_json, &files);
    assert_true(files > 40);
    assert_int_equal(json_saw, sizeof json_sources / sizeof json_sources[0]); /* the check sees them */
    assert_int_equal(outside, 0);
}

/* The check sees cJSON included directly and through a header. */
static void test_the_cjson_check_sees_an_include(void **state)
{
    (void)state;
    static const struct {
        const char *includes;
        int bad;
    } cases[] = {
        {"#include \"job.h\"\n#include \"box.h\"\n#include <stdio.h>\n", 0},
        {"#include <cjson/cJSON.h>\n", 1},
        {"#include \"job_json.h\"\n", 1}, /* through the echo's header */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char path[] = "/tmp/granpack-cjson-XXXXXX";
        assert_int_equal(close(mkstemp(path)), 0);
        probe(path, "w", cases[i].includes);
        int found = cjson_outside_json_as(path, "solver/barostat.h");
        remove(path);
        if (found != cases[i].bad)
            fail_msg("%s: %d found, not %d", cases[i].includes, found, cases[i].bad);
    }
}

/* ---- the Makefile compiles each layer with its own include paths ------ */

/* The value of the Makefile's `INC_<name> = ...` with its $(INC_x) expanded,
 * appended to out[len]; 0 when there is no such line. */
static int make_inc(const char *makefile, const char *name, char *out, size_t len, int depth)
{
    char want[80], line[1024];
    snprintf(want, sizeof want, "INC_%s", name);
    FILE *f = fopen(makefile, "r");
    assert_non_null(f);
    int found = 0;
    while (!found && fgets(line, sizeof line, f)) {
        size_t n = strlen(want);
        if (strncmp(line, want, n) != 0 || (line[n] != ' ' && line[n] != '='))
            continue;
        found = 1;
        char *value = strchr(line, '=');
        assert_non_null(value);
        char *save = NULL;
        for (char *w = strtok_r(value + 1, " \t\n", &save); w; w = strtok_r(NULL, " \t\n", &save)) {
            if (strncmp(w, "$(INC_", 6) == 0 && depth > 0) {
                char ref[64];
                snprintf(ref, sizeof ref, "%.*s", (int)(strcspn(w + 6, ")")), w + 6);
                char sub[1024] = "";
                assert_true(make_inc(makefile, ref, sub, sizeof sub, depth - 1));
                strncat(out, sub, len - strlen(out) - 1);
            } else {
                strncat(out, w, len - strlen(out) - 1);
                strncat(out, " ", len - strlen(out) - 1);
            }
        }
    }
    fclose(f);
    return found;
}

/* The layers whose folders the -I words of `inc` name; a word that names
 * none sets BIT(N_LAYERS). */
static unsigned layers_of_inc(const char *inc)
{
    unsigned set = 0;
    char copy[1024];
    snprintf(copy, sizeof copy, "%s", inc);
    char *save = NULL;
    for (char *w = strtok_r(copy, " ", &save); w; w = strtok_r(NULL, " ", &save)) {
        int l = -1;
        if (strncmp(w, "-I", 2) == 0)
            for (int k = 0; k < N_LAYERS; k++) {
                size_t n = strlen(layers[k].dir);
                if (k != L_MAIN && strncmp(w + 2, layers[k].dir, n - 1) == 0 && w[2 + n - 1] == '\0')
                    l = k;
            }
        set |= l >= 0 ? BIT(l) : BIT(N_LAYERS);
    }
    return set;
}

static void test_the_makefile_compiles_each_layer_with_its_own_paths(void **state)
{
    (void)state;
    for (int l = 0; l < N_LAYERS; l++) {
        if (!layers[l].make_inc)
            continue;
        char inc[1024] = "", got[512], want[512];
        if (!make_inc("Makefile", layers[l].make_inc, inc, sizeof inc, 16))
            fail_msg("the Makefile has no INC_%s (the include paths of %s)", layers[l].make_inc, layers[l].name);
        unsigned set = layers_of_inc(inc);
        if (set != layers[l].may)
            fail_msg("the Makefile's INC_%s is \"%s\" (%s%s); %s may include only %s", layers[l].make_inc, inc,
                     layer_list(set & ~BIT(N_LAYERS), got, sizeof got),
                     set & BIT(N_LAYERS) ? " and a path of no layer" : "", layers[l].name,
                     layer_list(layers[l].may, want, sizeof want));
    }
}

GP_TEST_MAIN("layout", NULL, NULL,
             cmocka_unit_test(test_only_the_queue_includes_sqlite),
             cmocka_unit_test(test_the_check_sees_an_include),
             cmocka_unit_test(test_no_layer_includes_one_above_it),
             cmocka_unit_test(test_the_layer_check_sees_an_upward_include),
             cmocka_unit_test(test_every_header_name_is_one_file),
             cmocka_unit_test(test_the_engine_does_not_see_cjson),
             cmocka_unit_test(test_the_cjson_check_sees_an_include),
             cmocka_unit_test(test_the_makefile_compiles_each_layer_with_its_own_paths))
