/* cli.c: helpers shared by the subcommands (see cli.h). */
#include "axes.h"
#include "cli.h"
#include "util.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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

/* "granpack CMD: MESSAGE" on stderr, with " (see granpack CMD --help)"
 * after it for a usage error. */
static void vsay(const char *cmd, int usage, const char *fmt, va_list ap)
{
    char msg[4096];
    vsnprintf(msg, sizeof msg, fmt, ap);
    if (usage)
        gp_util_line(stderr, "granpack %s: %s (see granpack %s --help)", cmd, msg, cmd);
    else
        gp_util_line(stderr, "granpack %s: %s", cmd, msg);
}

void gp_cli_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsay(cmd, 0, fmt, ap);
    va_end(ap);
}

int gp_cli_usage(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsay(cmd, 1, fmt, ap);
    va_end(ap);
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

typedef struct {
    const char *cmd, *db;
} damage_line;

static int print_damaged(long long job, const char *why, void *arg)
{
    const damage_line *d = arg;
    gp_cli_error(d->cmd, "%s: job %lld: %s (the database was changed after the result was stored: a "
                 "damaged disk, or an edit by hand); it is left out of every result (granpack retry "
                 "--done %lld runs it again)", d->db, job, why, job);
    return 0;
}

int gp_cli_damaged(const char *cmd, const char *db, gp_store *s, long long campaign, long long job)
{
    int n = gp_store_each_damaged(s, campaign, job, print_damaged, &(damage_line){cmd, db});
    if (n < 0)
        gp_cli_error(cmd, "%s", gp_store_errmsg(s));
    return n;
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

int gp_cli_job_id(const char *cmd, const char *arg, long long *id)
{
    if (gp_util_parse_id(arg, id) != 0)
        return gp_cli_usage(cmd, "\"%s\" is not a job id (a whole number from 1 to %lld, in digits)",
                            arg, LLONG_MAX);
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

#define WHERE_MAX 64

int gp_cli_where(const char *cmd, gp_store *s, long long campaign, const char *where, long long **ids,
                 size_t *found)
{
    *ids = NULL;
    *found = 0;
    char *copy = strdup(where);
    int axis[WHERE_MAX];
    const char *value[WHERE_MAX];
    size_t n = 0;
    if (!copy)
        return GP_EXIT_FAIL;
    int rc = 0;
    for (char *save = NULL, *cond = strtok_r(copy, ",", &save); cond && rc == 0;
         cond = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(cond, '='), *end;
        if (!eq || eq == cond || !eq[1]) {
            rc = gp_cli_usage(cmd, "--where takes AXIS=VALUE pairs separated by ',', not \"%s\"", cond);
            break;
        }
        *eq = '\0';
        int a = strcmp(cond, "seed") == 0 ? -1 : gp_axis_by_name(cond);
        if (a < 0 && strcmp(cond, "seed") != 0)
            rc = gp_cli_usage(cmd, "--where: no axis \"%s\" (the column names of granpack export, or seed)",
                              cond);
        else if ((a < 0 || gp_axes[a].kind != GP_AXIS_TEXT) && (strtod(eq + 1, &end), *end))
            rc = gp_cli_usage(cmd, "--where: %s takes a number, not \"%s\"", cond, eq + 1);
        else if (n == WHERE_MAX)
            rc = gp_cli_usage(cmd, "--where: at most %d conditions", WHERE_MAX);
        else {
            axis[n] = a;
            value[n++] = eq + 1;
        }
    }
    if (rc == 0 && n == 0)
        rc = gp_cli_usage(cmd, "--where: give at least one AXIS=VALUE");
    /* Counted first, then listed: a campaign may have any number of jobs. */
    size_t count = 0;
    if (rc == 0 && gp_store_find_jobs(s, campaign, n, axis, value, NULL, 0, &count) != 0)
        rc = -1;
    if (rc == 0 && !(*ids = malloc((count ? count : 1) * sizeof **ids))) {
        gp_cli_error(cmd, "out of memory");
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0 && gp_store_find_jobs(s, campaign, n, axis, value, *ids, count, found) != 0)
        rc = -1;
    if (rc == -1) {
        gp_cli_error(cmd, "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    }
    if (rc != 0) {
        free(*ids);
        *ids = NULL;
        *found = 0;
    }
    free(copy);
    return rc;
}

#define SKIPS_LISTED 20 /* per-job skip lines before the rest are summed up */

/* Acts on the listed jobs in a.states; says why each other one is skipped. */
static int act_on_ids(const gp_cli_job_action *a, gp_store *s, long long *ids, size_t n, long long *changed,
                      int *skipped)
{
    size_t keep = 0;
    for (size_t i = 0; i < n; i++) {
        gp_job_state st;
        int rc = gp_store_job_state(s, ids[i], &st);
        if (rc < 0)
            return -1;
        if (rc == 0 && (a->states >> st & 1u)) {
            ids[keep++] = ids[i];
            continue;
        }
        if (++*skipped <= SKIPS_LISTED)
            gp_util_line(stdout, "job %lld: %s", ids[i], a->why(st));
    }
    if (*skipped > SKIPS_LISTED)
        printf("(%d more jobs skipped)\n", *skipped - SKIPS_LISTED);
    if (keep == 0)
        return 0;
    return a->act(s, 0, ids, keep, changed);
}

int gp_cli_job_command(const gp_cli_job_action *a, const char *db, const char *campaign, const char *where,
                       int all, char **args, size_t n_args)
{
    if (where && !campaign)
        return gp_cli_usage(a->cmd, "--where and --campaign go together");
    if (a->need_selection && !all && !campaign && n_args == 0)
        return gp_cli_usage(a->cmd, "say which jobs: --campaign ID, --all, or job ids");
    if (where && n_args)
        return gp_cli_usage(a->cmd, "job ids or --where, not both");
    long long *ids = calloc(n_args ? n_args : 1, sizeof *ids);
    if (!ids)
        return GP_EXIT_FAIL;
    for (size_t i = 0; i < n_args; i++) {
        if (gp_cli_job_id(a->cmd, args[i], &ids[i]) != 0) {
            free(ids);
            return GP_EXIT_USAGE;
        }
    }
    gp_store *s;
    long long id = 0, changed = 0;
    const char *path = gp_cli_db_path(db);
    int rc = gp_cli_open_campaign(a->cmd, path, 0, campaign, &s, &id);
    if (rc != 0) {
        free(ids);
        return rc;
    }
    size_t n = n_args;
    if (where) {
        free(ids);
        rc = gp_cli_where(a->cmd, s, id, where, &ids, &n);
        if (rc == 0 && n == 0) {
            gp_cli_error(a->cmd, "no job of campaign %s matches --where %s", campaign, where);
            rc = GP_EXIT_USAGE;
        }
    }
    /* An unknown job id is a usage error before anything changes. */
    for (size_t i = 0; rc == 0 && !where && i < n; i++) {
        gp_job_state st;
        int k = gp_store_job_state(s, ids[i], &st);
        if (k == 1) {
            gp_cli_error(a->cmd, "%s: no job %lld", path, ids[i]);
            rc = GP_EXIT_USAGE;
        } else if (k < 0) {
            gp_cli_error(a->cmd, "%s", gp_store_errmsg(s));
            rc = GP_EXIT_FAIL;
        }
    }
    int skipped = 0;
    gp_campaign_counts *before = NULL;
    size_t n_before = 0;
    if (rc == 0 && n > 0) {
        rc = act_on_ids(a, s, ids, n, &changed, &skipped) != 0 ? -1 : 0;
    } else if (rc == 0) {
        /* A whole campaign (or all): the jobs skipped, per state. */
        rc = gp_store_counts(s, id, &before, &n_before) != 0 || a->act(s, id, NULL, 0, &changed) != 0 ? -1 : 0;
        for (int st = 0; rc == 0 && st < GP_JOB_NSTATES; st++) {
            long long k = 0;
            for (size_t c = 0; c < n_before; c++)
                k += before[c].n[st];
            if (k > 0 && !(a->states >> st & 1u))
                gp_util_line(stdout, "skipped %lld job%s: %s", k, k == 1 ? "" : "s", a->why((gp_job_state)st));
            skipped += (int)(a->states >> st & 1u ? 0 : k);
        }
    }
    if (rc == -1) {
        gp_cli_error(a->cmd, "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0) {
        printf("%s %lld job%s\n", a->verb, changed, changed == 1 ? "" : "s");
        /* Nothing that was asked for could be done: a script must notice. */
        if (changed == 0) {
            gp_cli_error(a->cmd, "no job to %s%s", a->cmd, skipped ? " (see above)" : "");
            rc = GP_EXIT_FAIL;
        }
    }
    free(before);
    gp_store_close(s);
    free(ids);
    return rc;
}
