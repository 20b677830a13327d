/* cmd_export.c: granpack export: results as RFC 4180 CSV (CRLF line ends,
 * fields with commas, quotes or line breaks quoted, quotes doubled).  The
 * summary has one row per point and state; --per-job one row per job and
 * state.  Nothing in it depends on timing (no wall times), so an interrupted
 * and resumed campaign exports the same bytes as an uninterrupted one. */
#include "cli.h"
#include "stats.h"
#include "store.h"
#include "util.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GP_CSV_DIGITS 10

static const char help[] =
    "usage: granpack export [--db FILE] [--campaign ID] [-o FILE] [--per-job]\n\n"
    "Writes results as CSV (RFC 4180) to FILE (atomically) or standard output.\n"
    "Summary (default): one row per parameter point and state label with n, and\n"
    "mean and sample standard deviation over seeds (phi, z, z_all,\n"
    "rattler_fraction, f_slide, pressure_measured).  --per-job: one row per job and\n"
    "state.  Empty fields are parameters a protocol does not have, or a standard\n"
    "deviation of fewer than two seeds.\n\n"
    "  --db FILE       database (default $GRANPACK_DB, else granpack.db)\n"
    "  --campaign ID   only this campaign (id or name)\n"
    "  -o FILE         output file (default: standard output)\n"
    "  --per-job       one row per job and state instead of the summary\n";

typedef struct {
    char *buf;
    size_t len, cap;
    int failed;
} out_buf;

static void put(out_buf *o, const char *s, size_t n)
{
    if (o->len + n + 1 > o->cap) {
        size_t cap = o->cap ? o->cap : 65536;
        while (o->len + n + 1 > cap)
            cap *= 2;
        char *bigger = realloc(o->buf, cap);
        if (!bigger) {
            o->failed = 1;
            return;
        }
        o->buf = bigger;
        o->cap = cap;
    }
    memcpy(o->buf + o->len, s, n);
    o->len += n;
}

/* One field; `first` fields get no leading comma. */
static void field(out_buf *o, int first, const char *s)
{
    if (!first)
        put(o, ",", 1);
    if (strpbrk(s, ",\"\r\n") == NULL) {
        put(o, s, strlen(s));
        return;
    }
    put(o, "\"", 1);
    for (const char *p = s; *p; p++)
        put(o, p, 1), (*p == '"' ? put(o, "\"", 1) : (void)0);
    put(o, "\"", 1);
}

static void num(out_buf *o, double v)
{
    char b[40];
    field(o, 0, gp_cli_num(b, sizeof b, v, GP_CSV_DIGITS, ""));
}

static void integer(out_buf *o, long long v, int present)
{
    char b[32];
    snprintf(b, sizeof b, "%lld", v);
    field(o, 0, present ? b : "");
}

static void eol(out_buf *o)
{
    put(o, "\r\n", 2);
}

static const char *const point_cols[] = {"campaign", "method", "friction", "pressure",
                                         "p_initial", "cycles", "steps", "dphi", "pdamp", "drag",
                                         "stress", "initial_kinetic_energy", NULL};

static void point_fields(out_buf *o, const gp_point_row *r)
{
    field(o, 1, r->campaign_name);
    field(o, 0, r->method);
    num(o, r->friction);
    num(o, r->pressure);
    num(o, r->p_initial);
    integer(o, r->cycles, r->cycles != 0);
    integer(o, r->steps, r->steps != 0);
    num(o, r->dphi);
    num(o, r->pdamp);
    num(o, r->drag);
    field(o, 0, r->stress);
    num(o, r->initial_kinetic_energy);
}

static void header(out_buf *o, const char *const *extra)
{
    for (size_t i = 0; point_cols[i]; i++)
        field(o, i == 0, point_cols[i]);
    for (size_t i = 0; extra[i]; i++)
        field(o, 0, extra[i]);
}

static void summary(out_buf *o, const gp_stats *st)
{
    static const char *const cols[] = {"state", "state_index", "n", "seeds", NULL};
    header(o, cols);
    for (int q = 0; q < GP_Q_COUNT; q++) {
        char c[64];
        snprintf(c, sizeof c, "%s_mean", gp_stats_quantity[q]);
        field(o, 0, c);
        snprintf(c, sizeof c, "%s_std", gp_stats_quantity[q]);
        field(o, 0, c);
    }
    eol(o);
    size_t g = 0;
    for (size_t i = 0; i < st->n_points; i++) {
        const gp_point_row *r = &st->points[i].row;
        int any = 0;
        for (; g < st->n_groups && st->groups[g].point == i; g++) {
            const gp_stats_group *gr = &st->groups[g];
            any = 1;
            point_fields(o, r);
            field(o, 0, gr->label);
            integer(o, gr->idx, 1);
            integer(o, gr->n, 1);
            integer(o, r->n_jobs, 1);
            for (int q = 0; q < GP_Q_COUNT; q++) {
                num(o, gr->mean[q]);
                num(o, gr->sd[q]);
            }
            eol(o);
        }
        if (!any) {
            point_fields(o, r);
            field(o, 0, "");
            field(o, 0, "");
            integer(o, 0, 1);
            integer(o, r->n_jobs, 1);
            for (int q = 0; q < 2 * GP_Q_COUNT; q++)
                field(o, 0, "");
            eol(o);
        }
    }
}

typedef struct {
    out_buf *o;
    const gp_stats *st;
} per_job_ctx;

static int per_job_row(const gp_result_row *r, void *arg)
{
    per_job_ctx *x = arg;
    const gp_stats_point *p = gp_stats_find_point(x->st, r->point);
    if (!p)
        return 0;
    out_buf *o = x->o;
    point_fields(o, &p->row);
    integer(o, r->job, 1);
    integer(o, r->seed, 1);
    field(o, 0, r->st.label);
    integer(o, r->st.idx, 1);
    num(o, r->st.pressure_applied);
    num(o, r->st.pressure_measured);
    num(o, r->st.phi);
    num(o, r->st.z);
    num(o, r->st.z_all);
    num(o, r->st.rattler_fraction);
    num(o, r->st.f_slide);
    integer(o, r->st.contacts, 1);
    num(o, r->st.t_jam);
    eol(o);
    return o->failed;
}

static int per_job(out_buf *o, gp_store *s, long long campaign, const gp_stats *st)
{
    static const char *const cols[] = {"job", "seed", "state", "state_index", "pressure_applied",
                                       "pressure_measured", "phi", "z", "z_all",
                                       "rattler_fraction", "f_slide", "contacts", "t_jam", NULL};
    header(o, cols);
    eol(o);
    per_job_ctx x = {o, st};
    return gp_store_each_state(s, campaign, per_job_row, &x) < 0 ? -1 : 0;
}

int gp_cmd_export(int argc, char **argv)
{
    static const struct option opts[] = {
        {"db", required_argument, NULL, 'd'},
        {"campaign", required_argument, NULL, 'c'},
        {"output", required_argument, NULL, 'o'},
        {"per-job", no_argument, NULL, 'p'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *db = NULL, *campaign = NULL, *output = NULL;
    int jobs = 0, c;
    optind = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "ho:", opts, NULL)) != -1) {
        switch (c) {
        case 'd': db = optarg; break;
        case 'c': campaign = optarg; break;
        case 'o': output = optarg; break;
        case 'p': jobs = 1; break;
        case 'h': fputs(help, stdout); return GP_EXIT_OK;
        default: return gp_cli_usage("export", "bad option %s", argv[optind - 1]);
        }
    }
    if (optind != argc)
        return gp_cli_usage("export", "unexpected argument \"%s\"", argv[optind]);
    gp_store *s;
    int rc = gp_cli_open("export", gp_cli_db_path(db), 0, &s);
    if (rc != 0)
        return rc;
    long long id;
    gp_stats st;
    if ((rc = gp_cli_campaign("export", s, campaign, &id)) != 0) {
        gp_store_close(s);
        return rc;
    }
    if (gp_stats_load(s, id, &st) != 0) {
        gp_cli_error("export", "%s", gp_store_errmsg(s));
        gp_store_close(s);
        return GP_EXIT_FAIL;
    }
    out_buf o = {0};
    if (jobs) {
        if (per_job(&o, s, id, &st) != 0) {
            gp_cli_error("export", "%s", gp_store_errmsg(s));
            rc = GP_EXIT_FAIL;
        }
    } else {
        summary(&o, &st);
    }
    if (rc == 0 && o.failed) {
        gp_cli_error("export", "out of memory");
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0) {
        if (output) {
            if (gp_util_write_atomic(output, o.buf ? o.buf : "", o.len) != 0) {
                gp_cli_error("export", "%s: %s", output, strerror(errno));
                rc = GP_EXIT_FAIL;
            }
        } else if (fwrite(o.buf ? o.buf : "", 1, o.len, stdout) != o.len || fflush(stdout) != 0) {
            gp_cli_error("export", "writing standard output: %s", strerror(errno));
            rc = GP_EXIT_FAIL;
        }
    }
    free(o.buf);
    gp_stats_free(&st);
    gp_store_close(s);
    return rc;
}
