/* granpack.c: the granpack program: global options, then dispatch to one
 * subcommand (scheduler/cli/NAME.c). */
#include "cli.h"
#include "util.h"
#include "provenance.h"
#include "version.h"

#include <stdio.h>
#include <string.h>

static const struct {
    const char *name;
    int (*fn)(int, char **);
    const char *summary;
} commands[] = {
    {"submit", gp_cmd_submit, "validate a campaign and queue its jobs"},
    {"run", gp_cmd_run, "run queued jobs in worker processes"},
    {"status", gp_cmd_status, "job counts per campaign"},
    {"table", gp_cmd_table, "per-point results: phi, Z, f_slide over seeds"},
    {"export", gp_cmd_export, "results as CSV (RFC 4180)"},
    {"report", gp_cmd_report, "figures (PNG, SVG) and tables of a campaign"},
    {"cancel", gp_cmd_cancel, "cancel queued and running jobs"},
    {"retry", gp_cmd_retry, "requeue failed and cancelled jobs"},
    {"drop", gp_cmd_drop, "take points out of a campaign's results (kept in its history)"},
    {"jobs", gp_cmd_jobs, "list jobs: axes, state, attempts, wall time, steps (--sort wall)"},
    {"show", gp_cmd_show, "one job's parameters and chain of attempts"},
    {"clean", gp_cmd_clean, "remove a campaign's output files (--outputs)"},
    {"slurm-task", gp_cmd_slurm_task, "(internal) one task of a Slurm job array"},
};

static void usage(FILE *out)
{
    fprintf(out, "usage: granpack [--db FILE] COMMAND [ARGS]\n"
                 "       granpack --help | --version\n\n"
                 "Runs parameter-sweep campaigns of granular packings (granpack-solve) from a\n"
                 "SQLite queue, and turns their results into tables and figures.\n\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\nThe database is --db FILE, else $GRANPACK_DB, else granpack.db.\n"
                 "granpack COMMAND --help describes each command.\n");
}

int main(int argc, char **argv)
{
    int i = 1;
    while (i < argc && argv[i][0] == '-') {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return GP_EXIT_OK;
        } else if (strcmp(argv[i], "--version") == 0) {
            /* The scheduler and the solver beside it are built from one tree. */
            printf("granpack %s\nrevision: %s\n", GP_SOLVER_VERSION + strlen("granpack-solve "),
                   gp_provenance_revision());
            return GP_EXIT_OK;
        } else if (strcmp(argv[i], "--db") == 0 && i + 1 < argc) {
            gp_cli_global_db = argv[i + 1];
            i += 2;
        } else if (strncmp(argv[i], "--db=", 5) == 0) {
            gp_cli_global_db = argv[i] + 5;
            i++;
        } else {
            gp_util_line(stderr, "granpack: unknown option %s (see granpack --help)", argv[i]);
            return GP_EXIT_USAGE;
        }
    }
    if (i >= argc) {
        usage(stderr);
        return GP_EXIT_USAGE;
    }
    for (size_t k = 0; k < sizeof commands / sizeof commands[0]; k++)
        if (strcmp(argv[i], commands[k].name) == 0)
            return commands[k].fn(argc - i, argv + i);
    gp_util_line(stderr, "granpack: unknown command \"%s\" (see granpack --help)", argv[i]);
    return GP_EXIT_USAGE;
}
