/* cli.c: helpers shared by the subcommands (see cli.h). */
#include "cli/cli.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

const char *gp_cli_global_db = NULL;

const char *gp_cli_db_path(const char *opt)
{
    if (opt)
        return opt;
    if (gp_cli_global_db)
        return gp_cli_global_db;
    const char *env = getenv("GRANPACK_DB");
    return env && *env ? env : "granpack.db";
}

int gp_cli_work_dir(const char *db, char *out, size_t len, int create)
{
    if ((size_t)snprintf(out, len, "%s.d", db) >= len) {
        errno = ENAMETOOLONG;
        return -1;
    }
    if (create && mkdir(out, 0755) != 0 && errno != EEXIST)
        return -1;
    return 0;
}

void gp_cli_error(const char *cmd, const char *fmt, ...)
{
    char msg[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    gp_util_line(stderr, "granpack %s: %s", cmd, msg);
}

int gp_cli_usage(const char *cmd, const char *fmt, ...)
{
    char msg[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    gp_util_line(stderr, "granpack %s: %s (see granpack %s --help)", cmd, msg, cmd);
    return GP_EXIT_USAGE;
}

int gp_cli_open(const char *cmd, const char *db, int flags, gp_store **s)
{
    char err[1024];
    if (gp_store_open(db, flags, s, err, sizeof err) != 0) {
        gp_cli_error(cmd, "%s", err);
        return GP_EXIT_FAIL;
    }
    return 0;
}

int gp_cli_campaign(const char *cmd, gp_store *s, const char *arg, long long *id)
{
    *id = 0;
    if (!arg)
        return 0;
    if (gp_store_find_campaign(s, arg, id) != 0) {
        gp_cli_error(cmd, "%s", gp_store_errmsg(s));
        return GP_EXIT_USAGE;
    }
    return 0;
}

int gp_cli_open_campaign(const char *cmd, const char *db, int flags, const char *campaign, gp_store **s,
                         long long *id)
{
    int rc = gp_cli_open(cmd, db, flags, s);
    if (rc == 0 && (rc = gp_cli_campaign(cmd, *s, campaign, id)) != 0) {
        gp_store_close(*s);
        *s = NULL;
    }
    return rc;
}

const char *gp_cli_num(char *buf, size_t len, double v, int digits, const char *missing)
{
    if (isnan(v))
        snprintf(buf, len, "%s", missing);
    else
        snprintf(buf, len, "%.*g", digits, v);
    return buf;
}

int gp_cli_job_command(const char *cmd, const char *usage_text, int need_selection, int argc,
                       char **argv,
                       int (*act)(gp_store *, long long, const long long *, size_t, long long *),
                       const char *verb)
{
    const char *db = NULL, *campaign = NULL;
    int all = 0, first;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign),
        {"all", 0, GP_CLI_FLAG, &all, 0, 0, NULL, NULL},
        GP_CLI_OPT_END,
    };
    int rc = gp_cli_parse(&(gp_cli_command){cmd, usage_text, opts, 0}, argc, argv, &first);
    if (rc >= 0)
        return rc;
    size_t n_ids = (size_t)(argc - first);
    if (need_selection && !all && !campaign && n_ids == 0)
        return gp_cli_usage(cmd, "say which jobs: --campaign ID, --all, or job ids");
    long long *ids = calloc(n_ids ? n_ids : 1, sizeof *ids);
    if (!ids)
        return GP_EXIT_FAIL;
    for (size_t i = 0; i < n_ids; i++) {
        char *end;
        ids[i] = strtoll(argv[first + (int)i], &end, 10);
        if (*end || ids[i] <= 0) {
            free(ids);
            return gp_cli_usage(cmd, "\"%s\" is not a job id", argv[first + (int)i]);
        }
    }
    gp_store *s;
    long long id = 0, changed = 0;
    rc = gp_cli_open_campaign(cmd, gp_cli_db_path(db), 0, campaign, &s, &id);
    if (rc == 0) {
        if (act(s, id, ids, n_ids, &changed) != 0) {
            gp_cli_error(cmd, "%s", gp_store_errmsg(s));
            rc = GP_EXIT_FAIL;
        } else {
            printf("%s %lld job%s\n", verb, changed, changed == 1 ? "" : "s");
        }
        gp_store_close(s);
    }
    free(ids);
    return rc;
}
