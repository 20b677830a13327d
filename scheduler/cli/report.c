/* cli/report.c: granpack report: the figures and tables of a campaign in one
 * directory (report.h): per campaign, the seed aggregates (report/stats.h), the
 * stored results' tensors and histograms (report/detail.h), the method III fits,
 * then every figure the results allow. */
#include "cli.h"
#include "util.h"
#include "detail.h"
#include "plot.h"
#include "report.h"
#include "stats.h"
#include "store.h"
#include "axes.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char usage[] =
    "usage: granpack report [--db FILE] [--campaign ID] [--style paper] [--paper-only] [--allow-mixed]\n"
    "                       [--x AXIS [--series AXIS] [--y phi|z|f_slide] [--error se|sd]] -o DIR\n\n"
    "Writes the figures (PNG, SVG and PDF, drawn by gnuplot) and CSV tables of a\n"
    "campaign's results into DIR: phi(P_a) and Z(P_a) on a log pressure axis;\n"
    "phi(f_slide); phi(mu) when friction varies; method III phi(N_cycle) with\n"
    "KWW and logarithmic (Knight 1995) fits, their parameters (fit_kww.csv,\n"
    "fit_log.csv) and KWW alpha, beta against P_a; the pressure path of methods\n"
    "IV and V; P(F_s/(mu F_n)) per method and pressure; the pressure tensor of\n"
    "the end states per stress mode.  Points are means over seeds, error bars one\n"
    "sample standard deviation; each NAME.png has NAME.csv with its numbers, as\n"
    "granpack export writes them.  A fit that did not converge is \"not fitted\".\n"
    "A campaign of campaigns/ also gets its paper figure, laid out as the paper\n"
    "draws it (CAMPAIGN_paper.png).  DIR/index.html shows it all in a browser.\n"
    "Without --campaign every campaign gets its own DIR/NAME/ and DIR/index.html\n"
    "links them.  A job whose stored result fails its checksum is named and left\n"
    "out, and the report exits 1.\n";

static int make_dir(const char *dir)
{
    if (mkdir(dir, 0755) == 0 || errno == EEXIST) {
        struct stat st;
        if (stat(dir, &st) == 0 && S_ISDIR(st.st_mode))
            return 0;
        errno = ENOTDIR;
    }
    gp_cli_error("report", "%s: cannot create the output directory: %s", dir, strerror(errno));
    return -1;
}

typedef struct {
    const char *db;
    int plots, paper, paper_only, allow_mixed;
    int x_axis, series_axis, y_quantity, bars_sd; /* --x, --series, --y, --error (gp_report) */
} options;

/* The axis named by its CSV column or table heading ("n_particles", "N"), or -1. */
static int axis_named(const char *name)
{
    int a = gp_axis_by_name(name);
    for (int b = 0; a < 0 && b < GP_N_AXES; b++)
        if (strcmp(gp_axes[b].table_head, name) == 0)
            a = b;
    return a;
}

/* The report of one campaign into dir.  Returns the exit status. */
static int report_campaign(gp_store *s, const options *o, long long id, const char *name, const char *dir)
{
    /* The name becomes paths (DIR/NAME, NAME_paper.*): one from a database
     * edited by hand ("../x") must not lead them out of DIR. */
    if (!gp_util_name_ok(name)) {
        gp_cli_error("report", "campaign %lld's name \"%s\" is no campaign name (letters, digits, '_', "
                     "'.', '-'): not reported", id, name);
        return GP_EXIT_USAGE;
    }
    const char *db = o->db;
    gp_stats st;
    if (gp_stats_load(s, id, &st) != 0) {
        gp_cli_error("report", "%s", gp_store_errmsg(s));
        return GP_EXIT_FAIL;
    }
    char why[1024];
    if (gp_stats_check_revisions(&st, o->allow_mixed, why, sizeof why) != 0) {
        gp_cli_error("report", "campaign %s: %s", name, why);
        gp_stats_free(&st);
        return GP_EXIT_USAGE;
    }
    gp_detail *det = NULL;
    char err[512];
    int rc = GP_EXIT_OK;
    printf("campaign %s: %s\n", name, dir);
    gp_report r = {.st = &st, .dir = dir, .campaign = name, .plots = o->plots, .paper = o->paper, .paper_only = o->paper_only,
                   .pdf = o->plots && gp_plot_pdf_available(), .db = db, .campaign_id = id,
                   .x_axis = o->x_axis, .series_axis = o->series_axis, .y_quantity = o->y_quantity,
                   .bars_sd = o->bars_sd};
    if (st.n_groups > 0 && gp_detail_load(db, id, &st, &det, err, sizeof err) != 0) {
        gp_cli_error("report", "%s", err);
        rc = GP_EXIT_FAIL;
    } else if (make_dir(dir) != 0) {
        rc = GP_EXIT_FAIL;
    } else {
        r.det = det;
        if (st.n_groups == 0)
            printf("  (no results yet: granpack run)\n");
        else if (gp_report_write(&r) != 0)
            rc = GP_EXIT_FAIL;
        /* the page also of a campaign without results: its failed jobs, its file */
        if (gp_report_html(&r, id) != 0)
            rc = GP_EXIT_FAIL;
        if (st.n_groups > 0)
            printf("  %d figures, %d tables%s\n", r.n_figures, r.n_tables,
                   r.n_failed ? ", some failed (see above)" : "");
    }
    free(r.fits);
    free(r.size_fits);
    gp_report_captions_free(&r);
    gp_detail_free(det, st.n_groups);
    gp_stats_free(&st);
    return rc;
}

static int report_all(gp_store *s, const options *o, long long id, const char *out)
{
    gp_campaign_counts *v = NULL;
    size_t n = 0;
    if (gp_store_counts(s, id, &v, &n) != 0) {
        gp_cli_error("report", "%s", gp_store_errmsg(s));
        return GP_EXIT_FAIL;
    }
    int rc = n == 0 ? GP_EXIT_OK : make_dir(out) != 0 ? GP_EXIT_FAIL : GP_EXIT_OK;
    if (n == 0)
        printf("(no campaigns: granpack submit CAMPAIGN.json)\n");
    for (size_t i = 0; rc != GP_EXIT_FAIL && i < n; i++) {
        char dir[PATH_MAX];
        if (id == 0)
            snprintf(dir, sizeof dir, "%s/%s", out, v[i].name);
        else
            snprintf(dir, sizeof dir, "%s", out);
        int c = report_campaign(s, o, v[i].id, v[i].name, dir);
        if (c != GP_EXIT_OK)
            rc = c;
    }
    /* The index only of a whole report (a refused campaign has no page). */
    if (id == 0 && n > 0 && rc == GP_EXIT_OK && gp_report_html_index(out, v, n) != 0)
        rc = GP_EXIT_FAIL;
    free(v);
    return rc;
}

int gp_cmd_report(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *out = NULL, *style = NULL;
    const char *x = NULL, *series = NULL, *y = NULL, *error = NULL;
    int paper_only = 0, allow_mixed = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "only this campaign (id or name), written into DIR itself"),
        GP_CLI_OPT_STRING("style", &style, "paper", "no titles (for a manuscript)"),
        GP_CLI_OPT_FLAG("paper-only", &paper_only, "only the paper's figures and tables (a quick redraw)"),
        GP_CLI_OPT_FLAG("allow-mixed", &allow_mixed,
                        "average seeds of a point made by different solver revisions (refused by "
                        "default: exit 2, that campaign not drawn)"),
        GP_CLI_OPT_STRING("x", &x, "AXIS",
                          "also QUANTITY_vs_AXIS.png: the end states' seed means against any axis "
                          "(its CSV column name, or its table heading: N), one series per value of "
                          "the other varying axes, joined by lines and spread sideways where they "
                          "share an x.  --x n_particles also draws QUANTITY_vs_n_inv_sqrt (against "
                          "N^-1/2) with each series' weighted line to N -> infinity, its value, "
                          "uncertainty and chi2 in finite_size.csv and on the page"),
        GP_CLI_OPT_STRING("series", &series, "AXIS",
                          "one series per value of this axis only (the others: files)"),
        GP_CLI_OPT_STRING("y", &y, "Q", "the quantity drawn: phi (default), z or f_slide"),
        GP_CLI_OPT_STRING("error", &error, "E",
                          "its bars: se, the standard error SD/sqrt(n) (default), or sd"),
        {.name = "output", .short_name = 'o', .type = GP_CLI_STRING, .value = &out, .arg = "DIR",
         .help = "output directory (created when missing)"},
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "report", .usage = usage, .options = opts, .no_args = 1};
    int rc = gp_cli_parse(&c, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    if (!out || !*out)
        return gp_cli_usage("report", "no output directory (give -o DIR)");
    if (style && strcmp(style, "paper") != 0 && strcmp(style, "report") != 0)
        return gp_cli_usage("report", "--style %s: expected paper or report", style);
    int x_axis = x ? axis_named(x) : -1, series_axis = series ? axis_named(series) : -1;
    if (x && (x_axis < 0 || gp_axes[x_axis].kind == GP_AXIS_TEXT))
        return gp_cli_usage("report", "--x %s: expected a numeric axis (a column of granpack export: "
                            "n_particles, pressure, friction, ...)", x);
    if (series && (series_axis < 0 || series_axis == x_axis))
        return gp_cli_usage("report", "--series %s: expected an axis other than --x", series);
    if ((series || y || error) && !x)
        return gp_cli_usage("report", "--series, --y and --error need --x AXIS");
    int y_quantity = !y || strcmp(y, "phi") == 0 ? GP_Q_PHI : strcmp(y, "z") == 0 ? GP_Q_Z
                   : strcmp(y, "f_slide") == 0 ? GP_Q_FSLIDE : -1;
    if (y_quantity < 0)
        return gp_cli_usage("report", "--y %s: expected phi, z or f_slide", y);
    if (error && strcmp(error, "se") != 0 && strcmp(error, "sd") != 0)
        return gp_cli_usage("report", "--error %s: expected se or sd", error);
    const char *path = gp_cli_db_path(db);
    gp_store *s;
    long long id;
    rc = gp_cli_open_campaign("report", path, GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    options o = {.db = path, .plots = gp_plot_available(), .paper = style && strcmp(style, "paper") == 0,
                 .paper_only = paper_only, .allow_mixed = allow_mixed, .x_axis = x_axis,
                 .series_axis = series_axis, .y_quantity = y_quantity, .bars_sd = error && strcmp(error, "sd") == 0};
    if (!o.plots)
        gp_cli_error("report", "gnuplot not found on PATH: writing tables only (install gnuplot-nox)");
    /* A damaged result is left out, and the report (still written) exits 1. */
    int damaged = gp_cli_damaged("report", path, s, id, 0);
    rc = damaged < 0 ? GP_EXIT_FAIL : report_all(s, &o, id, out);
    if (rc == GP_EXIT_OK && damaged)
        rc = GP_EXIT_FAIL;
    if (rc == GP_EXIT_OK && !o.plots)
        rc = GP_EXIT_FAIL;
    gp_store_close(s);
    return rc;
}
