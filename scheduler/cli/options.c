/* cli/options.c: the subcommands' option parser (cli.h): a table of
 * gp_cli_option turned into getopt_long's, and the same table printed as the
 * options list of --help, so that the usage errors and --help read the same
 * in every command and --help lists exactly the options the parser takes. */
#include "cli.h"

#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GP_CLI_MAX_OPTIONS 32
#define GP_CLI_LONG_ONLY 256 /* getopt values of options without a short name: 256 + index */
#define GP_CLI_LEFT_MAX 22   /* an entry "-j, --jobs N" longer than this has its help on the next line */

/* The end of a table: no name, and not a group heading (which has none). */
static int is_end(const gp_cli_option *o)
{
    return !o->name && o->type != GP_CLI_GROUP;
}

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
    case GP_CLI_GROUP: break; /* never stored: no option */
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
    for (size_t i = 0; !is_end(&c->options[i]); i++) {
        const gp_cli_option *o = &c->options[i];
        if (o->type == GP_CLI_GROUP)
            continue;
        if (n == GP_CLI_MAX_OPTIONS || !o->help || !o->help[0] || (o->type == GP_CLI_FLAG) != !o->arg)
            abort(); /* a table this long, an option without help, or a value name on a flag (none on
                      * a value) is a programming error, which every run of the command shows */
        int has_arg = o->type == GP_CLI_FLAG ? no_argument : required_argument;
        longs[n] = (struct option){o->name, has_arg, NULL, o->short_name ? o->short_name
                                                                         : GP_CLI_LONG_ONLY + (int)i};
        if (o->short_name) {
            shorts[k++] = o->short_name;
            if (has_arg)
                shorts[k++] = ':';
        }
        n++;
    }
    longs[n++] = (struct option){"help", no_argument, NULL, 'h'};
    longs[n] = (struct option){NULL, 0, NULL, 0};
    shorts[k] = '\0';

    int seen = 0, v;
    optind = 0; /* 0, not 1: getopt starts afresh (each command parses its own argv) */
    opterr = 0;
    while ((v = getopt_long(argc, argv, shorts, longs, NULL)) != -1) {
        if (v == 'h') {
            gp_cli_help(c, stdout);
            return GP_EXIT_OK;
        }
        if (v == '?')
            return gp_cli_usage(c->cmd, "bad option %s", argv[optind - 1]);
        if (v == ':')
            return gp_cli_usage(c->cmd, "bad option %s (its value is missing)", argv[optind - 1]);
        const gp_cli_option *o = NULL;
        for (size_t i = 0; !is_end(&c->options[i]) && !o; i++)
            if (c->options[i].type != GP_CLI_GROUP &&
                v == (c->options[i].short_name ? c->options[i].short_name : GP_CLI_LONG_ONLY + (int)i))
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

/* An option's entry in --help: "-j, --jobs N", "--db FILE", "--all". */
static int entry(const gp_cli_option *o, char *buf, size_t len)
{
    char s[8] = "";
    if (o->short_name)
        snprintf(s, sizeof s, "-%c, ", o->short_name);
    return snprintf(buf, len, "%s--%s%s%s", s, o->name, o->arg ? " " : "", o->arg ? o->arg : "");
}

/* Writes text from column `at` (what is printed of the line so far, itself
 * `indent` or more), its words wrapped at GP_CLI_HELP_WIDTH columns with
 * each next line indented by `indent`; a newline in text breaks the line
 * there, and two spaces between words (after a sentence) stay two. */
static void wrap(FILE *out, const char *text, int indent, int at)
{
    int gap = 0; /* spaces before the next word: 0 at the start of a line */
    for (const char *p = text; *p;) {
        if (*p == ' ') {
            gap = gap ? 2 : 1;
            p++;
            continue;
        }
        if (*p == '\n') {
            fprintf(out, "\n%*s", indent, "");
            at = indent;
            gap = 0;
            p++;
            continue;
        }
        int w = (int)strcspn(p, " \n");
        if (at > indent && at + gap + w > GP_CLI_HELP_WIDTH) {
            fprintf(out, "\n%*s", indent, "");
            at = indent;
        } else if (at > indent) {
            fprintf(out, "%*s", gap, "");
            at += gap;
        }
        fprintf(out, "%.*s", w, p);
        at += w;
        p += w;
        gap = 0;
    }
    fputc('\n', out);
}

void gp_cli_help(const gp_cli_command *c, FILE *out)
{
    char buf[128];
    int width = 0;
    for (const gp_cli_option *o = c->options; !is_end(o); o++) {
        int w = o->type == GP_CLI_GROUP ? 0 : entry(o, buf, sizeof buf);
        if (w <= GP_CLI_LEFT_MAX && w > width)
            width = w;
    }
    int column = 2 + width + 2;
    fputs(c->usage, out);
    for (const gp_cli_option *o = c->options; !is_end(o); o++) {
        if (o == c->options)
            fputc('\n', out);
        if (o->type == GP_CLI_GROUP) {
            fputc('\n', out);
            wrap(out, o->help, 0, 0);
            continue;
        }
        int w = entry(o, buf, sizeof buf);
        fprintf(out, "  %s", buf);
        if (w > GP_CLI_LEFT_MAX)
            fprintf(out, "\n%*s", column, "");
        else
            fprintf(out, "%*s", column - 2 - w, "");
        wrap(out, o->help, column, column);
    }
    if (c->epilogue)
        fprintf(out, "\n%s", c->epilogue);
}
