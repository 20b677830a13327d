/* cli.h: what every subcommand shares: the option parser (cli/options.c),
 * the database and work-directory paths, opening the store with a one-line
 * error, campaign selection, and the entry points of the subcommands (one
 * file each, cli/NAME.c). */
#ifndef GP_CLI_H
#define GP_CLI_H

#include <stddef.h>
#include <stdio.h>
#include "store.h"

#define GP_EXIT_OK 0
#define GP_EXIT_FAIL 1
#define GP_EXIT_USAGE 2

/* One option of a subcommand, for gp_cli_parse, and its line of --help, as
 * git's struct option carries its help text: the options list of --help is
 * printed from the table, so that help and options cannot drift.  `value`
 * points to an int (GP_CLI_FLAG: set to 1; GP_CLI_INT), a const char *
 * (GP_CLI_STRING: the argv string itself) or a double (GP_CLI_DOUBLE); it
 * keeps its value when the option is not given, so a default is set before
 * parsing.  A GP_CLI_GROUP entry is no option: its help is a heading that
 * --help prints before the options after it (run's "Slurm ...:"). */
typedef enum { GP_CLI_FLAG, GP_CLI_STRING, GP_CLI_INT, GP_CLI_DOUBLE, GP_CLI_GROUP } gp_cli_type;

typedef struct {
    const char *name;  /* long name without the dashes; NULL ends a table (but for a group) */
    char short_name;   /* 0 for none; messages then name the option by it (-j) */
    gp_cli_type type;
    void *value;
    double lo, hi;     /* GP_CLI_INT and GP_CLI_DOUBLE: the bounds, both allowed */
    int *given;        /* optional: set to 1 + the options before it when first given */
    /* Optional: a check of the value (a URL, say), called after it is stored
     * with the option's shown name; returns 0 or a usage error (gp_cli_usage). */
    int (*check)(const char *cmd, const char *name, const char *arg);
    const char *arg;   /* the value's name in --help ("FILE", "N"); NULL for a flag */
    const char *help;  /* what --help says of it, one paragraph (wrapped there) */
} gp_cli_option;

/* The usual kinds of option; an INT, a DOUBLE, or one with a short name, a
 * check or `given` is written out with designated initializers. */
#define GP_CLI_OPT_FLAG(l, p, h) {.name = (l), .type = GP_CLI_FLAG, .value = (p), .help = (h)}
#define GP_CLI_OPT_STRING(l, p, a, h) \
    {.name = (l), .type = GP_CLI_STRING, .value = (p), .arg = (a), .help = (h)}
#define GP_CLI_OPT_GROUP(h) {.type = GP_CLI_GROUP, .help = (h)}
/* The options every command that works on a database or campaign has. */
#define GP_CLI_OPT_DB(p) \
    GP_CLI_OPT_STRING("db", (p), "FILE", "database (default $GRANPACK_DB, else granpack.db)")
#define GP_CLI_OPT_CAMPAIGN(p, h) GP_CLI_OPT_STRING("campaign", (p), "ID", (h))
/* --where of the commands that act on jobs (cancel, retry, jobs). */
#define GP_CLI_HELP_WHERE \
    "with --campaign: only the jobs whose point has these values: AXIS=VALUE pairs separated by ',' " \
    "(as granpack show --where)"
#define GP_CLI_OPT_END {.name = NULL, .type = GP_CLI_FLAG}

typedef struct {
    const char *cmd;               /* "run": the name in messages */
    const char *usage;             /* what --help prints first: usage lines, blank line, description */
    const gp_cli_option *options;  /* ended by GP_CLI_OPT_END; -h/--help is implied */
    int no_args;                   /* arguments besides the options are a usage error */
    const char *epilogue;          /* optional: what --help prints after the options (exit status) */
} gp_cli_command;

/* Parses argv (argv[0] the command's name) with getopt_long, arguments and
 * options in any order.  --help or -h prints the help (gp_cli_help) on
 * stdout and returns GP_EXIT_OK; an unknown option, a missing or bad value,
 * or (no_args) an argument is one line on stderr (gp_cli_usage) and
 * GP_EXIT_USAGE.  Returns -1 to go on, with the arguments at
 * argv[*first_arg..argc-1] (first_arg may be NULL). */
int gp_cli_parse(const gp_cli_command *c, int argc, char **argv, int *first_arg);

/* Writes c's --help to out: c->usage; then, when the table has options, a
 * blank line and one entry per option ("  -j, --jobs N  HELP", every help
 * starting in one column and wrapped at GP_CLI_HELP_WIDTH columns; a group's
 * heading at the margin after a blank line); then a blank line and
 * c->epilogue when there is one. */
void gp_cli_help(const gp_cli_command *c, FILE *out);

#define GP_CLI_HELP_WIDTH 80

/* Set by main from a --db given before the subcommand. */
extern const char *gp_cli_global_db;

/* The database path: the command's --db, else main's --db, else $GRANPACK_DB,
 * else "granpack.db". */
const char *gp_cli_db_path(const char *opt);

/* The work directory of a database ("DB.d"): job, result and checkpoint
 * files of running jobs.  Writes into out; creates it when `create`.
 * Returns 0, or -1 (errno set). */
int gp_cli_work_dir(const char *db, char *out, size_t len, int create);

/* Prints "granpack CMD: MESSAGE" on stderr, as one line (gp_util_line). */
void gp_cli_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Prints a usage error with a pointer to --help; returns GP_EXIT_USAGE. */
int gp_cli_usage(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Opens the store, printing the error; returns 0 or GP_EXIT_FAIL. */
int gp_cli_open(const char *cmd, const char *db, int flags, gp_store **s);

/* Resolves --campaign (NULL: all, id 0): a campaign's name exactly, else an
 * id in digits only (gp_store_find_campaign).  Returns 0, or prints and
 * returns GP_EXIT_USAGE for a campaign that matches nothing. */
int gp_cli_campaign(const char *cmd, gp_store *s, const char *arg, long long *id);

/* A job id argument (gp_util_parse_id: digits only, 1 to LLONG_MAX) into
 * *id.  Returns 0, or prints a usage error and returns GP_EXIT_USAGE. */
int gp_cli_job_id(const char *cmd, const char *arg, long long *id);

/* gp_cli_open (with flags: GP_STORE_READONLY for a command that only
 * reads), then gp_cli_campaign: 0 with the store open, or the exit status
 * with the error printed and nothing open. */
int gp_cli_open_campaign(const char *cmd, const char *db, int flags, const char *campaign, gp_store **s,
                         long long *id);

/* Names, one line each, the done jobs of `campaign` (0: all), or only
 * `job` (0: any), whose stored result fails its checksums
 * (gp_store_each_damaged; db is the database's path).  Returns how many
 * (the readers leave them out and exit GP_EXIT_FAIL), or -1 after printing
 * the error. */
int gp_cli_damaged(const char *cmd, const char *db, gp_store *s, long long campaign, long long job);

/* Formats a double with %.*g, or "" for NaN (CSV) / "-" (tables). */
const char *gp_cli_num(char *buf, size_t len, double v, int digits, const char *missing);

/* --where LIST (AXIS=VALUE,...: a column name of granpack export, or seed)
 * into the ids of the matching jobs of `campaign`, in id order (*ids: a new
 * array, free()).  Returns 0, or an exit status after its one-line message. */
int gp_cli_where(const char *cmd, gp_store *s, long long campaign, const char *where, long long **ids,
                 size_t *found);

/* What cancel and retry do to jobs: `act` (a gp_store_cancel-like call) on
 * those in `states` (bits 1u << gp_job_state); why() says in a few words why
 * a job in another state is skipped ("done (use retry --done)"). */
typedef struct {
    const char *cmd, *verb; /* "retry", "requeued" */
    int need_selection;     /* no ids, --campaign or --all is a usage error */
    unsigned states;
    const char *(*why)(gp_job_state st); /* GP_JOB_NSTATES: an unknown state */
    int (*act)(gp_store *, long long campaign, const long long *ids, size_t n_ids, long long *changed);
} gp_cli_job_action;

/* Applies a to the job ids args[0..n_args), or the --where matches, or the
 * campaign's jobs (all when NULL), saying per job it skips why, then "VERB N
 * jobs".  Returns the exit status: 1 when no job could be acted on, 2 for a
 * bad id, an unknown job or a --where that matches none (nothing changed). */
int gp_cli_job_command(const gp_cli_job_action *a, const char *db, const char *campaign, const char *where,
                       int all, char **args, size_t n_args);

int gp_cmd_submit(int argc, char **argv);
int gp_cmd_run(int argc, char **argv);
int gp_cmd_status(int argc, char **argv);
int gp_cmd_table(int argc, char **argv);
int gp_cmd_export(int argc, char **argv);
int gp_cmd_report(int argc, char **argv);
int gp_cmd_cancel(int argc, char **argv);
int gp_cmd_retry(int argc, char **argv);
int gp_cmd_drop(int argc, char **argv);
int gp_cmd_slurm_task(int argc, char **argv);
int gp_cmd_show(int argc, char **argv);
int gp_cmd_jobs(int argc, char **argv);
int gp_cmd_clean(int argc, char **argv);

#endif
