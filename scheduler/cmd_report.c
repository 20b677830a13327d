/* cmd_report.c: granpack report: the figures and tables of a campaign in one
 * directory (report.h): per campaign, the seed aggregates (stats.h), the
 * stored results' tensors and histograms (detail.h), the method III fits,
 * then every figure the results allow. */
#include "cli.h"
#include "detail.h"
#include "plot.h"
#include "report.h"
#include "stats.h"
#include "store.h"

#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char help[] =
    "usage: granpack report [--db FILE] [--campaign ID] -o DIR\n\n"
    "Writes the figures (PNG and SVG, drawn by gnuplot) and CSV tables of a\n"
    "campaign's results into DIR: phi(P_a) and Z(P_a) on a log pressure axis;\n"
    "phi(f_slide); phi(mu) when friction varies; method III phi(N_cycle) with\n"
    "KWW and logarithmic (Knight 1995) fits, their parameters (fit_kww.csv,\n"
    "fit_log.csv) and KWW alpha, beta against P_a; the pressure path of methods\n"
    "IV and V; P(F_s/(mu F_n)) per method and pressure; the pressure tensor of\n"
    "the end states per stress mode.  Points are means over seeds, error bars one\n"
    "sample standard deviation; each NAME.png has NAME.csv with its numbers, as\n"
    "granpack export writes them.  A fit that did not converge is \"not fitted\".\n"
    "Without --campaign every campaign gets its own DIR/NAME/.\n\n"
    "  --db FILE       database (default $GRANPACK_DB, else granpack.db)\n"
    "  --campaign ID   only this campaign (id or name), written into DIR itself\n"
    "  -o DIR          output directory (created when missing)\n";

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

/* The report of one campaign into dir.  Returns the exit status. */
static int report_campaign(gp_store *s, const char *db, long long id, const char *name, const char *dir,
                           int plots)
{
    gp_stats st;
    if (gp_stats_load(s, id, &st) != 0) {
        gp_cli_error("report", "%s", gp_store_errmsg(s));
        return GP_EXIT_FAIL;
    }
    gp_detail *det = NULL;
    char err[512];
    int rc = GP_EXIT_OK;
    printf("campaign %s: %s\n", name, dir);
    if (st.n_groups == 0) {
        printf("  (no results yet: granpack run)\n");
    } else if (gp_detail_load(db, id, &st, &det, err, sizeof err) != 0) {
        gp_cli_error("report", "%s", err);
        rc = GP_EXIT_FAIL;
    } else if (make_dir(dir) != 0) {
        rc = GP_EXIT_FAIL;
    } else {
        gp_report r = {.st = &st, .det = det, .dir = dir, .campaign = name, .plots = plots};
        if (gp_report_write(&r) != 0)
            rc = GP_EXIT_FAIL;
        printf("  %d figures, %d tables%s\n", r.n_figures, r.n_tables,
               r.n_failed ? ", some failed (see above)" : "");
        free(r.fits);
    }
    gp_detail_free(det, st.n_groups);
    gp_stats_free(&st);
    return rc;
}

static int report_all(gp_store *s, const char *db, long long id, const char *out, int plots)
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
        int c = report_campaign(s, db, v[i].id, v[i].name, dir, plots);
        if (c != GP_EXIT_OK)
            rc = c;
    }
    free(v);
    return rc;
}

int gp_cmd_report(int argc, char **argv)
{
    static const struct option opts[] = {
        {"db", required_argument, NULL, 'd'},
        {"campaign", required_argument, NULL, 'c'},
        {"output", required_argument, NULL, 'o'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *db = NULL, *campaign = NULL, *out = NULL;
    int c;
    optind = 0;
    opterr = 0;
    while ((c = getopt_long(argc, argv, "ho:", opts, NULL)) != -1) {
        switch (c) {
        case 'd': db = optarg; break;
        case 'c': campaign = optarg; break;
        case 'o': out = optarg; break;
        case 'h': fputs(help, stdout); return GP_EXIT_OK;
        default: return gp_cli_usage("report", "bad option %s (or its value is missing)", argv[optind - 1]);
        }
    }
    if (optind != argc)
        return gp_cli_usage("report", "unexpected argument \"%s\"", argv[optind]);
    if (!out || !*out)
        return gp_cli_usage("report", "no output directory (give -o DIR)");
    const char *path = gp_cli_db_path(db);
    gp_store *s;
    long long id;
    int rc = gp_cli_open_campaign("report", path, GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    int plots = gp_plot_available();
    if (!plots)
        gp_cli_error("report", "gnuplot not found on PATH: writing tables only (install gnuplot-nox)");
    rc = report_all(s, path, id, out, plots);
    if (rc == GP_EXIT_OK && !plots)
        rc = GP_EXIT_FAIL;
    gp_store_close(s);
    return rc;
}
