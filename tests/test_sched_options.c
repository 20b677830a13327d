/* test_sched_options.c: the subcommands' option parser (gp_cli_parse,
 * scheduler/cli/options.c): typed values and their bounds, the exit status
 * of --help and of each usage error, arguments in any order, and which
 * option came first; --help printed from the option table (gp_cli_help);
 * and, running build/granpack, that every command's --help lists exactly
 * options its parser takes, so that help and options cannot drift. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "test_sched_util.h"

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
        GP_CLI_OPT_FLAG("flag", &v->flag, "a flag"),
        GP_CLI_OPT_GROUP("a heading between options"),
        {.name = "count", .short_name = 'n', .type = GP_CLI_INT, .value = &v->count, .lo = 1, .hi = 10,
         .given = &v->count_at, .arg = "N", .help = "a count"},
        {.name = "ratio", .type = GP_CLI_DOUBLE, .value = &v->ratio, .lo = 0, .hi = 1, .arg = "R",
         .help = "a ratio"},
        {.name = "name", .type = GP_CLI_STRING, .value = &v->name, .given = &v->name_at, .arg = "NAME",
         .help = "a name"},
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "test", .usage = "usage: test\n", .options = opts, .no_args = no_args};
    return gp_cli_parse(&c, argc, argv, first);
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

/* ---- --help printed from the table ------------------------------------------ */

static char *help_text(const gp_cli_command *c)
{
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    assert_non_null(f);
    gp_cli_help(c, f);
    fclose(f);
    return sched_keep(text);
}

/* The line of text that starts with `start`, or NULL. */
static const char *line_of(const char *text, const char *start)
{
    for (const char *l = text; *l; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : l + strlen(l))
        if (strncmp(l, start, strlen(start)) == 0)
            return l;
    return NULL;
}

static void test_help_lists_every_option_of_the_table_aligned_and_wrapped(void **state)
{
    (void)state;
    int flag = 0, n = 0;
    const char *s = NULL;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&s),
        GP_CLI_OPT_FLAG("all", &flag, "every campaign's"),
        {.name = "jobs", .short_name = 'j', .type = GP_CLI_INT, .value = &n, .lo = 1, .hi = 9, .arg = "N",
         .help = "workers at most.  A long help text that goes on past the eightieth column of the line, "
                 "so it is wrapped, its next lines under its first"},
        GP_CLI_OPT_GROUP("Slurm (a heading):"),
        GP_CLI_OPT_STRING("an-option-with-a-long-name", &s, "VALUE", "its help on the next line"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "t", .usage = "usage: t [--all]\n\nDoes t.\n", .options = opts,
                              .epilogue = "Exit status: 0.\n"};
    const char *h = help_text(&c);
    /* usage and description first, as written, then a blank line and the list */
    assert_int_equal(strncmp(h, "usage: t [--all]\n\nDoes t.\n\n  --db FILE", 37), 0);
    /* each entry's help starts in one column: two spaces past the longest entry that fits */
    assert_non_null(line_of(h, "  --db FILE     database (default $GRANPACK_DB, else granpack.db)\n"));
    assert_non_null(line_of(h, "  --all         every campaign's\n"));
    const char *j = line_of(h, "  -j, --jobs N  workers at most.  A long help");
    assert_non_null(j);
    const char *next = strchr(j, '\n') + 1; /* wrapped: the sentence gap kept, the rest under it */
    assert_true(strncmp(next, "                ", 16) == 0 && next[16] != ' ');
    assert_non_null(strstr(h, "\nSlurm (a heading):\n  --an-option-with-a-long-name VALUE\n"
                              "                its help on the next line\n"));
    size_t hl = strlen(h), el = strlen("\nExit status: 0.\n");
    assert_true(hl > el && strcmp(h + hl - el, "\nExit status: 0.\n") == 0);
    for (const char *l = h; *l; l = strchr(l, '\n') + 1)
        assert_true(strchr(l, '\n') - l <= GP_CLI_HELP_WIDTH);
    /* and gp_cli_parse's --help is that text */
    const gp_cli_option no_options[] = {GP_CLI_OPT_END};
    const gp_cli_command none = {.cmd = "t", .usage = "usage: t\n", .options = no_options};
    assert_string_equal(help_text(&none), "usage: t\n"); /* no options: no empty list */
}

/* ---- every command's --help against its parser (build/granpack) --------------- */

static const char *const quiet_env[] = {"GRANPACK_DB=/nonexistent-granpack-test-dir/none.db", NULL};

/* Runs build/granpack with up to three words; the output (stdout and stderr) into *out. */
static int granpack(char **out, const char *a, const char *b, const char *c)
{
    char *argv[] = {SCHED_GRANPACK, (char *)a, (char *)b, (char *)c, NULL};
    int rc = sched_run(argv, quiet_env, out);
    sched_keep(*out);
    return rc;
}

/* The commands of granpack --help: its lines "  NAME   what it does". */
static size_t commands(char names[][32], size_t max)
{
    char *top;
    assert_int_equal(granpack(&top, "--help", NULL, NULL), 0);
    size_t n = 0;
    for (const char *l = top; *l && n < max; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : l + strlen(l)) {
        size_t k = strspn(l + 2, "abcdefghijklmnopqrstuvwxyz-");
        if (strncmp(l, "  ", 2) == 0 && k > 0 && k < 32 && l[2 + k] == ' ')
            snprintf(names[n++], 32, "%.*s", (int)k, l + 2);
    }
    return n;
}

/* The option an entry line of the list declares ("  -j, --jobs N  ...",
 * "  --db FILE  ...", "  -o FILE  ..."): its long name (else its short one)
 * into name, and whether a value name follows it. */
static int entry_option(const char *line, char name[64], int *takes_value)
{
    if (strncmp(line, "  -", 3) != 0)
        return 0;
    const char *p = line + 2;
    size_t k = 1; /* "-o" */
    if (p[1] != '-' && p[2] == ',' && p[3] == ' ')
        p += 4; /* "-j, --jobs": the long name */
    if (p[1] == '-')
        k = 1 + strspn(p + 2, "abcdefghijklmnopqrstuvwxyz0123456789-");
    assert_true(k > 0 && k < 60 && p[k + 1] != '\0');
    snprintf(name, 64, "%.*s", (int)(k + 1), p);
    *takes_value = p[k + 1] == ' ' && p[k + 2] != ' ' && p[k + 2] != '\n';
    return 1;
}

static void test_every_command_lists_in_help_just_the_options_its_parser_takes(void **state)
{
    (void)state;
    char names[32][32];
    size_t n = commands(names, 32);
    assert_true(n >= 12);
    for (size_t i = 0; i < n; i++) {
        char *h, *out;
        assert_int_equal(granpack(&h, names[i], "--help", NULL), 0);
        assert_int_equal(strncmp(h, "usage: granpack ", 16), 0);
        /* the probe itself: an option no command has is refused as one */
        assert_int_equal(granpack(&out, names[i], "--gp-no-such-option", NULL), GP_EXIT_USAGE);
        assert_non_null(strstr(out, "bad option --gp-no-such-option"));
        char listed[64][64];
        size_t n_listed = 0;
        for (const char *l = h; *l; l = strchr(l, '\n') ? strchr(l, '\n') + 1 : l + strlen(l)) {
            char name[64], probe[80];
            int value;
            if (!entry_option(l, name, &value))
                continue;
            assert_true(n_listed < 64);
            snprintf(listed[n_listed++], 64, "%s", name);
            /* The parser takes it: a value option with its value given
             * inline (--name=v, -ov) is no "bad option" (an unknown one is,
             * and a flag too), and after a flag the next word is parsed as
             * the next option.  The unknown option after it stops the
             * command before it runs. */
            snprintf(probe, sizeof probe, !value ? "%s" : name[1] == '-' ? "%s=v" : "%sv", name);
            int rc = granpack(&out, names[i], probe, "--gp-no-such-option");
            char bad[96];
            snprintf(bad, sizeof bad, "bad option %s", probe);
            if (rc != GP_EXIT_USAGE || strstr(out, bad) ||
                (!value && !strstr(out, "bad option --gp-no-such-option")))
                fail_msg("granpack %s --help lists %s, which its parser refuses (exit %d): %s", names[i],
                         probe, rc, out);
        }
        /* the usage lines (written by hand) name only options the list has */
        const char *end = strstr(h, "\n\n");
        assert_non_null(end);
        for (const char *p = h; (p = strstr(p, "--")) && p < end; p += 2) {
            size_t k = strspn(p + 2, "abcdefghijklmnopqrstuvwxyz0123456789-");
            if (k == 0 || (p > h && p[-1] != ' ' && p[-1] != '[' && p[-1] != '('))
                continue;
            int found = strncmp(p, "--help", 6) == 0;
            for (size_t j = 0; j < n_listed && !found; j++)
                found = strlen(listed[j]) == k + 2 && strncmp(listed[j], p, k + 2) == 0;
            if (!found)
                fail_msg("granpack %s --help: its usage names %.*s, which its options list lacks", names[i],
                         (int)(k + 2), p);
        }
    }
}

/* retry has one table for its three forms: an option of another form is
 * refused by name before anything opens. */
static void test_retry_refuses_the_options_of_its_other_form(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(granpack(&out, "retry", "--solver=/bin/true", NULL), GP_EXIT_USAGE);
    assert_non_null(strstr(out, "granpack retry: --solver is for --stale"));
    assert_int_equal(granpack(&out, "retry", "--stale", "--where=seed=1"), GP_EXIT_USAGE);
    assert_non_null(strstr(out, "granpack retry: --stale takes no --where"));
    assert_int_equal(granpack(&out, "retry", "--stale", "--done"), GP_EXIT_USAGE);
    assert_non_null(strstr(out, "granpack retry: --stale takes no --done"));
    assert_int_equal(granpack(&out, "retry", "--stale", "7"), GP_EXIT_USAGE);
    assert_non_null(strstr(out, "--stale takes no job ids"));
}

GP_TEST_MAIN("sched_options", NULL, NULL,
             cmocka_unit_test(test_values_of_every_type_are_stored),
             cmocka_unit_test(test_help_exits_0_and_usage_errors_exit_2),
             cmocka_unit_test(test_help_lists_every_option_of_the_table_aligned_and_wrapped),
             cmocka_unit_test(test_every_command_lists_in_help_just_the_options_its_parser_takes),
             cmocka_unit_test(test_retry_refuses_the_options_of_its_other_form))
