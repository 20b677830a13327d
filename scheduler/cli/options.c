/* cli/options.c: the subcommands' option parser (cli.h): a table of
 * gp_cli_option turned into getopt_long's, so that the usage errors and
 * --help read the same in every command. */
#include "cli.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GP_CLI_MAX_OPTIONS 32
#define GP_CLI_LONG_ONLY 256 /* getopt values of options without a short name: 256 + index */

/* How the option is named in a message: its short name when it has one
 * (run's "-j"), else --NAME. */
static const char *shown_name(const gp_cli_option *o, char *buf, size_t len)
{
    if (o->short_name)
        snprintf(buf, len, "-%c", o->short_name);
    else
        snprintf(buf, len, "--%s", o->name);
    return buf;
}

/* Stores one option's value.  Returns 0 or a usage error's exit status. */
static int store(const char *cmd, const gp_cli_option *o, const char *arg)
{
    char name[64], *end;
    shown_name(o, name, sizeof name);
    switch (o->type) {
    case GP_CLI_FLAG: *(int *)o->value = 1; break;
    case GP_CLI_STRING: *(const char **)o->value = arg; break;
    case GP_CLI_INT: {
        long v = strtol(arg, &end, 10);
        if (!*arg || *end || v < o->lo || v > o->hi)
            return gp_cli_usage(cmd, "%s wants a whole number from %.0f to %.0f, not \"%s\"", name,
                                o->lo, o->hi, arg);
        *(int *)o->value = (int)v;
        break;
    }
    case GP_CLI_DOUBLE: {
        double v = strtod(arg, &end);
        if (!*arg || *end || !(v >= o->lo && v <= o->hi)) /* NaN fails too */
            return gp_cli_usage(cmd, "%s wants a number from %g to %g, not \"%s\"", name, o->lo, o->hi,
                                arg);
        *(double *)o->value = v;
        break;
    }
    }
    return o->check ? o->check(cmd, name, arg) : 0;
}

int gp_cli_parse(const gp_cli_command *c, int argc, char **argv, int *first_arg)
{
    struct option longs[GP_CLI_MAX_OPTIONS + 2];
    char shorts[2 * GP_CLI_MAX_OPTIONS + 3] = ":h"; /* ':': a missing value is told apart */
    size_t n = 0, k = strlen(shorts);
    for (; c->options[n].name; n++) {
        const gp_cli_option *o = &c->options[n];
        if (n == GP_CLI_MAX_OPTIONS)
            abort(); /* a table this long is a programming error */
        int has_arg = o->type == GP_CLI_FLAG ? no_argument : required_argument;
        longs[n] = (struct option){o->name, has_arg, NULL, o->short_name ? o->short_name
                                                                         : GP_CLI_LONG_ONLY + (int)n};
        if (o->short_name) {
            shorts[k++] = o->short_name;
            if (has_arg)
                shorts[k++] = ':';
        }
    }
    longs[n++] = (struct option){"help", no_argument, NULL, 'h'};
    longs[n] = (struct option){NULL, 0, NULL, 0};
    shorts[k] = '\0';

    int seen = 0, v;
    optind = 0; /* 0, not 1: getopt starts afresh (each command parses its own argv) */
    opterr = 0;
    while ((v = getopt_long(argc, argv, shorts, longs, NULL)) != -1) {
        if (v == 'h') {
            fputs(c->help, stdout);
            return GP_EXIT_OK;
        }
        if (v == '?')
            return gp_cli_usage(c->cmd, "bad option %s", argv[optind - 1]);
        if (v == ':')
            return gp_cli_usage(c->cmd, "bad option %s (its value is missing)", argv[optind - 1]);
        const gp_cli_option *o = NULL;
        for (size_t i = 0; c->options[i].name && !o; i++)
            if (v == (c->options[i].short_name ? c->options[i].short_name
                                               : GP_CLI_LONG_ONLY + (int)i))
                o = &c->options[i];
        seen++;
        if (o->given && !*o->given)
            *o->given = seen;
        int rc = store(c->cmd, o, optarg);
        if (rc != 0)
            return rc;
    }
    if (c->no_args && optind != argc)
        return gp_cli_usage(c->cmd, "unexpected argument \"%s\"", argv[optind]);
    if (first_arg)
        *first_arg = optind;
    return -1;
}
