/* test_layout.c: the architecture the folders promise (README "Layout"):
 * SQLite is the queue's business, so no source outside scheduler/queue/
 * includes sqlite3.h, and every statement the scheduler runs is in one
 * folder.  Reads the sources from the repository root (the tests' working
 * directory). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <dirent.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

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

/* Walks dir; counts the C files that include sqlite3.h in *inside (under
 * queue_dir) and lists those outside on stderr, counting them in *outside. */
static void walk(const char *dir, const char *queue_dir, int *inside, int *outside, int *files)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat sb;
        assert_int_equal(stat(path, &sb), 0);
        if (S_ISDIR(sb.st_mode)) {
            walk(path, queue_dir, inside, outside, files);
        } else if (is_c_source(e->d_name)) {
            ++*files;
            if (!includes_sqlite(path))
                continue;
            if (strncmp(path, queue_dir, strlen(queue_dir)) == 0) {
                ++*inside;
            } else {
                fprintf(stderr, "%s includes sqlite3.h outside %s\n", path, queue_dir);
                ++*outside;
            }
        }
    }
    closedir(d);
}

static void test_only_the_queue_includes_sqlite(void **state)
{
    (void)state;
    int inside = 0, outside = 0, files = 0;
    walk("scheduler", "scheduler/queue/", &inside, &outside, &files);
    walk("solver", "scheduler/queue/", &inside, &outside, &files);
    assert_true(files > 50);  /* the walk saw the sources */
    assert_true(inside >= 1); /* and would have seen an include */
    assert_int_equal(outside, 0);
}

/* The check itself tells an include from a mention. */
static void test_the_check_sees_an_include(void **state)
{
    (void)state;
    char path[] = "/tmp/granpack-layout-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fputs("/* sqlite3.h is the queue's */\n#include <stdio.h>\n", f);
    fclose(f);
    assert_false(includes_sqlite(path));
    f = fopen(path, "a");
    fputs("  #  include <sqlite3.h>\n", f);
    fclose(f);
    assert_true(includes_sqlite(path));
    remove(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_only_the_queue_includes_sqlite),
        cmocka_unit_test(test_the_check_sees_an_include),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
