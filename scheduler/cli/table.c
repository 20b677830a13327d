/* cli/table.c: granpack table: per parameter point and state label, the
 * number of seeds done and mean ± sample std of phi, Z (without rattlers)
 * and f_slide. */
#include "cli.h"
#include "stats.h"
#include "store.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char usage[] =
    "usage: granpack table [--db FILE] [--campaign ID] [--allow-mixed]\n\n"
    "Prints one row per parameter point and state (\"final\", \"cycle 3\", ...):\n"
    "seeds done of seeds, then mean and sample standard deviation over the seeds of\n"
    "phi, Z (rattlers removed) and f_slide, and phi's standard error SD/sqrt(n)\n"
    "(phi SE).  Points with no results show n = 0.\n"
    "Every axis that differs between the points has a column (N: n_particles);\n"
    "rows are sorted by the axes' values, numbers as numbers.  A job whose stored\n"
    "result fails its checksum is named and left out, and the table exits 1.\n";

static const char *pm(char *buf, size_t len, double mean, double sd, int prec)
{
    if (isnan(mean))
        snprintf(buf, len, "-");
    else if (isnan(sd))
        snprintf(buf, len, "%.*f", prec, mean);
    else
        snprintf(buf, len, "%.*f ± %.*f", prec, mean, prec, sd);
    return buf;
}

static void header(const gp_stats_point *p, const int shown[GP_N_AXES], int revs)
{
    int order[GP_N_AXES], first = 1;
    gp_axes_by_column(order);
    printf("\ncampaign %s (id %lld)\n", p->campaign_name, p->row.campaign);
    for (int k = 0; k < GP_N_AXES; k++)
        if (shown[order[k]]) {
            printf("%s%*s", first ? "" : " ", gp_axes[order[k]].table_width, gp_axes[order[k]].table_head);
            first = 0;
        }
    printf("  %-10s %5s  %-19s %-8s %-17s %-17s%s\n", "state", "n", "phi mean ± SD", "phi SE", "Z mean ± SD",
           "f_slide mean ± SD", revs ? " revs" : "");
}

/* Axis a of the point as its table cell ("-" when absent). */
static const char *cell(char *buf, size_t len, const gp_point_row *r, int a)
{
    double v = r->v.num[a];
    switch (gp_axes[a].kind) {
    case GP_AXIS_TEXT: return r->v.text[a] ? r->v.text[a] : "-";
    case GP_AXIS_INTEGER:
        if (isnan(v))
            return "-";
        snprintf(buf, len, "%d", (int)v);
        return buf;
    case GP_AXIS_NUMBER: break;
    }
    return gp_cli_num(buf, len, v, gp_axes[a].table_digits, "-");
}

static void row(const gp_stats_point *p, const gp_stats_group *g, const int shown[GP_N_AXES], int revs)
{
    char v[32], phi[64], se[32], z[64], fs[64], n[32];
    const gp_point_row *r = &p->row;
    int order[GP_N_AXES], first = 1;
    gp_axes_by_column(order);
    for (int k = 0; k < GP_N_AXES; k++)
        if (shown[order[k]]) {
            printf("%s%*s", first ? "" : " ", gp_axes[order[k]].table_width, cell(v, sizeof v, r, order[k]));
            first = 0;
        }
    snprintf(n, sizeof n, "%d/%d", g ? g->n : 0, r->n_jobs);
    double sem = g ? gp_stats_se(g, GP_Q_PHI) : NAN;
    if (isnan(sem))
        snprintf(se, sizeof se, "-");
    else
        snprintf(se, sizeof se, "%.5f", sem);
    printf("  %-10s %5s  %-19s %-8s %-17s %-17s",
           g ? g->label : "-", n,
           g ? pm(phi, sizeof phi, g->mean[GP_Q_PHI], g->sd[GP_Q_PHI], 5) : "-", se,
           g ? pm(z, sizeof z, g->mean[GP_Q_Z], g->sd[GP_Q_Z], 3) : "-",
           g ? pm(fs, sizeof fs, g->mean[GP_Q_FSLIDE], g->sd[GP_Q_FSLIDE], 4) : "-");
    if (revs)
        printf(" %4d", r->n_revisions);
    printf("\n");
}

int gp_cmd_table(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL;
    int allow_mixed = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "only this campaign (id or name)"),
        GP_CLI_OPT_FLAG("allow-mixed", &allow_mixed,
                        "average seeds of a point made by different solver revisions (refused by "
                        "default, exit 2); adds the column revs: how many solver revisions made the "
                        "point's seeds"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "table", .usage = usage, .options = opts, .no_args = 1};
    int rc = gp_cli_parse(&c, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    gp_store *s;
    long long id;
    gp_stats st;
    rc = gp_cli_open_campaign("table", gp_cli_db_path(db), GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    int damaged = gp_cli_damaged("table", gp_cli_db_path(db), s, id, 0);
    if (damaged < 0 || gp_stats_load(s, id, &st) != 0) {
        if (damaged >= 0)
            gp_cli_error("table", "%s", gp_store_errmsg(s));
        gp_store_close(s);
        return GP_EXIT_FAIL;
    }
    char why[1024];
    if (gp_stats_check_revisions(&st, allow_mixed, why, sizeof why) != 0) {
        gp_cli_error("table", "%s", why);
        gp_stats_free(&st);
        gp_store_close(s);
        return GP_EXIT_USAGE;
    }
    long long shown_campaign = -1;
    int shown[GP_N_AXES];
    gp_stats_shown_axes(&st, shown);
    for (size_t k = 0; k < st.n_points; k++) {
        size_t i = st.order[k];
        const gp_stats_point *p = &st.points[i];
        if (p->row.campaign != shown_campaign) {
            header(p, shown, allow_mixed);
            shown_campaign = p->row.campaign;
        }
        for (size_t g = st.group_start[i]; g < st.group_start[i + 1]; g++)
            row(p, &st.groups[g], shown, allow_mixed);
        if (st.group_start[i] == st.group_start[i + 1])
            row(p, NULL, shown, allow_mixed);
    }
    if (st.n_points == 0)
        printf("(no campaigns: granpack submit CAMPAIGN.json)\n");
    gp_stats_free(&st);
    gp_store_close(s);
    return damaged ? GP_EXIT_FAIL : GP_EXIT_OK; /* a damaged result: the table holds less than the database */
}
