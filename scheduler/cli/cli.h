/* cli.h: what every subcommand shares: the database and work-directory
 * paths, opening the store with a one-line error, campaign selection, and
 * the entry points of the subcommands (one file each, cmd_NAME.c). */
#ifndef GP_CLI_H
#define GP_CLI_H

#include <stddef.h>
#include "queue/store.h"

#define GP_EXIT_OK 0
#define GP_EXIT_FAIL 1
#define GP_EXIT_USAGE 2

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

/* Resolves --campaign (NULL: all, id 0).  Returns 0, or prints and returns
 * GP_EXIT_USAGE for an unknown campaign. */
int gp_cli_campaign(const char *cmd, gp_store *s, const char *arg, long long *id);

/* gp_cli_open (with flags: GP_STORE_READONLY for a command that only
 * reads), then gp_cli_campaign: 0 with the store open, or the exit status
 * with the error printed and nothing open. */
int gp_cli_open_campaign(const char *cmd, const char *db, int flags, const char *campaign, gp_store **s,
                         long long *id);

/* Formats a double with %.*g, or "" for NaN (CSV) / "-" (tables). */
const char *gp_cli_num(char *buf, size_t len, double v, int digits, const char *missing);

/* cancel and retry: parses --db, --campaign, --all and job ids, then applies
 * `act` and prints "VERB N jobs".  Returns the exit status. */
int gp_cli_job_command(const char *cmd, const char *usage_text, int need_selection, int argc,
                       char **argv,
                       int (*act)(gp_store *, long long, const long long *, size_t, long long *),
                       const char *verb);

int gp_cmd_submit(int argc, char **argv);
int gp_cmd_run(int argc, char **argv);
int gp_cmd_status(int argc, char **argv);
int gp_cmd_table(int argc, char **argv);
int gp_cmd_export(int argc, char **argv);
int gp_cmd_report(int argc, char **argv);
int gp_cmd_cancel(int argc, char **argv);
int gp_cmd_retry(int argc, char **argv);
int gp_cmd_slurm_task(int argc, char **argv);
int gp_cmd_show(int argc, char **argv);

#endif
