/* test_sched_options.c: the subcommands' option parser (gp_cli_parse,
 * scheduler/cli/options.c): typed values and their bounds, the exit status
 * of --help and of each usage error, arguments in any order, and which
 * option came first. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <stdio.h>
#include <string.h>

#include "cli/cli.h"

typedef struct {
    const char *db, *name;
    int flag, count, count_at, name_at;
    double ratio;
} values;

static char *argv[16]; /* the last parse's, as getopt_long permuted them */

/* Parses the NULL-ended words after the command name into *v. */
static int parse(values *v, int no_args, int *first, ...)
{
    int argc = 1;
    memset(argv, 0, sizeof argv);
    argv[0] = "test";
    va_list ap;
    va_start(ap, first);
    for (char *w; (w = va_arg(ap, char *)) != NULL && argc < 15;)
        argv[argc++] = w;
    va_end(ap);
    memset(v, 0, sizeof *v);
    v->count = 7; /* a default stays when the option is not given */
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&v->db),
        {"flag", 0, GP_CLI_FLAG, &v->flag, 0, 0, NULL, NULL},
        {"count", 'n', GP_CLI_INT, &v->count, 1, 10, &v->count_at, NULL},
        {"ratio", 0, GP_CLI_DOUBLE, &v->ratio, 0, 1, NULL, NULL},
        {"name", 0, GP_CLI_STRING, &v->name, 0, 0, &v->name_at, NULL},
        GP_CLI_OPT_END,
    };
    return gp_cli_parse(&(gp_cli_command){"test", "usage: test\n", opts, no_args}, argc, argv, first);
}

static void test_values_of_every_type_are_stored(void **state)
{
    (void)state;
    values v;
    int first = -1;
    assert_int_equal(parse(&v, 0, &first, "--db", "x.db", "A", "--flag", "-n", "3", "--ratio=0.25",
                           "--name", "N", "B", NULL), -1);
    assert_string_equal(v.db, "x.db");
    assert_int_equal(v.flag, 1);
    assert_int_equal(v.count, 3);
    assert_true(v.ratio == 0.25);
    assert_string_equal(v.name, "N");
    assert_int_equal(first, 9); /* the arguments, moved behind the options */
    assert_string_equal(argv[first], "A");
    assert_string_equal(argv[first + 1], "B");
    assert_int_equal(v.count_at, 3);
    assert_int_equal(v.name_at, 5);
    assert_int_equal(parse(&v, 1, NULL, NULL), -1);
    assert_int_equal(v.count, 7);
    assert_int_equal(v.count_at, 0);
    assert_null(v.db);
}

static void test_help_exits_0_and_usage_errors_exit_2(void **state)
{
    (void)state;
    values v;
    assert_int_equal(parse(&v, 0, NULL, "--help", NULL), GP_EXIT_OK);
    assert_int_equal(parse(&v, 0, NULL, "-h", NULL), GP_EXIT_OK);
    assert_int_equal(parse(&v, 0, NULL, "--bogus", NULL), GP_EXIT_USAGE);
    assert_int_equal(parse(&v, 0, NULL, "--db", NULL), GP_EXIT_USAGE);        /* no value */
    assert_int_equal(parse(&v, 0, NULL, "-n", "0", NULL), GP_EXIT_USAGE);     /* below */
    assert_int_equal(parse(&v, 0, NULL, "-n", "11", NULL), GP_EXIT_USAGE);    /* above */
    assert_int_equal(parse(&v, 0, NULL, "--count", "2x", NULL), GP_EXIT_USAGE);
    assert_int_equal(parse(&v, 0, NULL, "--count", "", NULL), GP_EXIT_USAGE);
    assert_int_equal(parse(&v, 0, NULL, "--ratio", "nan", NULL), GP_EXIT_USAGE);
    assert_int_equal(parse(&v, 0, NULL, "--ratio", "1.5", NULL), GP_EXIT_USAGE);
    assert_int_equal(parse(&v, 1, NULL, "stray", NULL), GP_EXIT_USAGE);
    assert_int_equal(parse(&v, 0, NULL, "-n", "10", "--ratio", "1", NULL), -1); /* bounds allowed */
}

GP_TEST_MAIN("sched_options", NULL, NULL,
             cmocka_unit_test(test_values_of_every_type_are_stored),
             cmocka_unit_test(test_help_exits_0_and_usage_errors_exit_2))
