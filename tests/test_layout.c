/* test_layout.c: the architecture the folders promise (README "Layout"):
 * SQLite is the queue's business, so no source outside scheduler/queue/
 * includes sqlite3.h, and every statement the scheduler runs is in one
 * folder; and every layer (solver, the scheduler's model, queue/, report/,
 * run/, cli/) includes only the layers below it.  Reads the sources from the
 * repository root (the tests' working directory). */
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

/* The layers, lowest first (README "Layout"): the solver knows nothing of
 * the scheduler; at the scheduler's top the model (campaigns, axes, results,
 * helpers: scheduler/ itself), then queue/, report/, run/ and cli/, and over
 * them all granpack's main, which dispatches to the commands. */
static const char *const layer_names[] = {"solver", "scheduler (the model)", "scheduler/queue",
                                          "scheduler/report", "scheduler/run", "scheduler/cli",
                                          "granpack's main (scheduler/granpack.c)"};

/* The layer of a source's path (from the repository root), or -1. */
static int layer_of(const char *path)
{
    static const char *const dirs[] = {"scheduler/queue/", "scheduler/report/", "scheduler/run/",
                                       "scheduler/cli/"};
    if (strcmp(path, "scheduler/granpack.c") == 0) /* the command table, above every command */
        return 6;
    for (int i = 0; i < 4; i++)
        if (strncmp(path, dirs[i], strlen(dirs[i])) == 0)
            return 2 + i;
    if (strncmp(path, "scheduler/", 10) == 0)
        return 1;
    if (strncmp(path, "solver/", 7) == 0)
        return 0;
    return -1;
}

/* The file a quoted #include of `from` names, as the compiler finds it
 * (its own folder, then -Isolver, then -Ischeduler), into out; 0 when it is
 * none of the repository's (a generated or a system header). */
static int resolve_include(const char *from, const char *name, char *out, size_t len)
{
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", from);
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = '\0';
    const char *const roots[] = {dir, "solver", "scheduler"};
    struct stat sb;
    for (int i = 0; i < 3; i++) {
        int n = snprintf(out, len, "%s/%s", roots[i], name);
        if (n > 0 && (size_t)n < len && stat(out, &sb) == 0)
            return 1;
    }
    return 0;
}

/* The upward includes of the C file at `file`, read as if it were at `path`,
 * each printed on stderr with its two layers; returns their count. */
static int upward_includes_as(const char *file_at, const char *path)
{
    int layer = layer_of(path), found = 0;
    FILE *f = fopen(file_at, "r");
    assert_non_null(f);
    char line[4096];
    for (int no = 1; fgets(line, sizeof line, f); no++) {
        const char *p = line + strspn(line, " \t");
        if (*p++ != '#')
            continue;
        p += strspn(p, " \t");
        if (strncmp(p, "include", 7) != 0)
            continue;
        p += 7 + strspn(p + 7, " \t");
        const char *end = *p == '"' ? strchr(p + 1, '"') : NULL;
        if (!end)
            continue;
        char name[PATH_MAX], file[PATH_MAX];
        snprintf(name, sizeof name, "%.*s", (int)(end - p - 1), p + 1);
        if (!resolve_include(path, name, file, sizeof file))
            continue;
        int to = layer_of(file);
        if (layer >= 0 && to > layer) {
            fprintf(stderr, "%s:%d includes \"%s\" (%s): the layer %s may include only the layers below it\n",
                    path, no, name, layer_names[to], layer_names[layer]);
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
    int up = each_source("solver", upward_includes, &files) + each_source("scheduler", upward_includes, &files);
    assert_true(files > 50);
    assert_int_equal(up, 0);
}

/* The check sees an upward include, and passes a downward one. */
static void test_the_layer_check_sees_an_upward_include(void **state)
{
    (void)state;
    char path[] = "/tmp/granpack-layers-XXXXXX";
    const char *as = "scheduler/report/probe.c"; /* judged as a file of report/ */
    assert_int_equal(close(mkstemp(path)), 0);
    probe(path, "w", "#include \"queue/store.h\"\n#include \"job.h\"\n#include <stdio.h>\n");
    int down = upward_includes_as(path, as);
    probe(path, "a", "  #  include \"cli/cli.h\"\n");
    int up = upward_includes_as(path, as);
    remove(path);
    assert_int_equal(down, 0);
    assert_int_equal(up, 1);
}

GP_TEST_MAIN("layout", NULL, NULL,
             cmocka_unit_test(test_only_the_queue_includes_sqlite),
             cmocka_unit_test(test_the_check_sees_an_include),
             cmocka_unit_test(test_no_layer_includes_one_above_it),
             cmocka_unit_test(test_the_layer_check_sees_an_upward_include))
