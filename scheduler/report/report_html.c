/* report/report_html.c: DIR/index.html of a campaign's report, and the top-level
 * index of a report of every campaign (report.h).
 *
 * The page stands alone: inline CSS, no script, every image and link a
 * relative path into its own directory, so it works from file:// and when
 * the directory is copied elsewhere.  Every string from the database or the
 * campaign is HTML-escaped.  What it shows beyond the report's own numbers
 * (the campaign text, failed jobs, solver revisions, hosts, run times) is
 * read here with read-only SQL on its own connection, as report/detail.c does. */
#include "report.h"
#include "plot.h"
#include "store.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Failed jobs listed at most; the page says how many more there are. */
#define HTML_MAX_FAILED 200
/* Characters of a failed job's stderr tail shown. */
#define HTML_TAIL_CHARS 600

static const char css[] =
    "body{font-family:'DejaVu Sans',Arial,sans-serif;margin:1.5em auto;max-width:1250px;color:#222}"
    "h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;margin-top:1.6em}"
    "table{border-collapse:collapse;font-size:.85em;margin:.5em 0}"
    "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f2f2f2}"
    "td.t,th.t{text-align:left}pre{background:#f7f7f7;padding:.6em;overflow-x:auto;font-size:.8em}"
    "figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}"
    ".figs{display:flex;flex-wrap:wrap;gap:0 2%}.figs figure{width:49%;margin:.5em 0}"
    "figcaption{font-size:.9em}.none{color:#777}";

static void esc(FILE *f, const char *s)
{
    for (; s && *s; s++)
        switch (*s) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        default: fputc(*s, f);
        }
}

/* A file name as a relative URL: percent-encoded but for safe characters. */
static void url(FILE *f, const char *s)
{
    for (const unsigned char *c = (const unsigned char *)s; *c; c++)
        if ((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
            strchr("-_./+", *c))
            fputc(*c, f);
        else
            fprintf(f, "%%%02X", *c);
}

static void num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "<td>%.6g</td>", v);
    else
        fputs("<td></td>", f);
}

static void head(FILE *f, const char *title)
{
    fputs("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>", f);
    esc(f, title);
    fprintf(f, "</title><style>%s</style></head><body>\n", css);
}

static void when(FILE *f, double t)
{
    char b[64];
    time_t s = (time_t)t;
    struct tm tm;
    if (isfinite(t) && gmtime_r(&s, &tm) && strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S UTC", &tm))
        esc(f, b);
}

/* ---- what only the database has ---------------------------------------- */

/* The newest of a campaign's versions (campaign_versions): the page names its
 * number, the file (or command) it came from and its time, and shows its
 * text, so that a campaign extended from another file is never shown with
 * the first version's time. */
typedef struct {
    int version, n_versions;
    char *source, *spec;
    double submitted;
} newest_version;

static int keep_newest(const gp_campaign_version_row *v, void *arg)
{
    newest_version *n = arg;
    char *source = strdup(v->source ? v->source : ""), *spec = strdup(v->spec ? v->spec : "");
    if (!source || !spec) {
        free(source);
        free(spec);
        return -1;
    }
    free(n->source);
    free(n->spec);
    *n = (newest_version){v->version, n->n_versions + 1, source, spec, v->submitted};
    return 0;
}

static void campaign_text(FILE *f, gp_store *s, long long id)
{
    fputs("<h2 id=\"campaign\">Campaign file</h2>\n", f);
    newest_version n = {0};
    if (gp_store_each_version(s, id, keep_newest, &n) != 0 || !n.spec) {
        fputs("<p class=\"none\">(not found)</p>\n", f);
    } else {
        fprintf(f, "<p>Version %d (of %d), submitted from <code>", n.version, n.n_versions);
        esc(f, n.source);
        fputs("</code>, ", f);
        when(f, n.submitted);
        fputs(" (as stored: the campaign's canonical text; <code>granpack show --campaign NAME</code>"
              " lists every version):</p>\n<pre>", f);
        cJSON *spec = cJSON_Parse(n.spec);
        char *pretty = spec ? cJSON_Print(spec) : NULL;
        esc(f, pretty ? pretty : n.spec);
        free(pretty);
        cJSON_Delete(spec);
        fputs("</pre>\n", f);
    }
    free(n.source);
    free(n.spec);
}

typedef struct {
    FILE *f;
    int n;
} html_rows;

static int failed_row(const gp_failed_row *j, void *arg)
{
    html_rows *h = arg;
    FILE *f = h->f;
    if (h->n++ == 0)
        fputs("<table><tr><th>job</th><th>method</th><th>seed</th><th>attempts failed</th>"
              "<th class=\"t\">reason</th><th class=\"t\">stderr (end)</th></tr>\n", f);
    if (h->n > HTML_MAX_FAILED)
        return 0;
    fprintf(f, "<tr><td>%lld</td><td class=\"t\">", j->id);
    esc(f, j->method);
    fprintf(f, "</td><td>%d</td><td>%d</td><td class=\"t\">", j->seed, j->failures);
    esc(f, j->error);
    fputs("</td><td class=\"t\"><pre>", f);
    size_t len = strlen(j->stderr_tail);
    esc(f, len > HTML_TAIL_CHARS ? j->stderr_tail + len - HTML_TAIL_CHARS : j->stderr_tail);
    fputs("</pre></td></tr>\n", f);
    return 0;
}

static void failed_jobs(FILE *f, gp_store *s, long long id)
{
    fputs("<h2 id=\"failed\">Failed jobs</h2>\n", f);
    html_rows h = {f, 0};
    gp_store_each_failed(s, id, INT_MAX, failed_row, &h);
    int n = h.n;
    if (n)
        fputs("</table>\n", f);
    if (n > HTML_MAX_FAILED)
        fprintf(f, "<p>%d more failed jobs: <code>granpack status</code> lists them.</p>\n", n - HTML_MAX_FAILED);
    if (!n)
        fputs("<p class=\"none\">None.</p>\n", f);
}

static int revision_row(const gp_revision_row *r, void *arg)
{
    html_rows *h = arg;
    FILE *f = h->f;
    if (h->n++ == 0)
        fputs("<table><tr><th class=\"t\">solver revision</th><th class=\"t\">solver version</th>"
              "<th>results</th><th>solver wall time (s)</th></tr>\n", f);
    fputs("<tr><td class=\"t\">", f);
    esc(f, r->revision);
    fputs("</td><td class=\"t\">", f);
    esc(f, r->solver_version);
    fprintf(f, "</td><td>%d</td>", r->results);
    num(f, r->solver_wall_seconds);
    fputs("</tr>\n", f);
    return 0;
}

static int host_row(const gp_host_row *r, void *arg)
{
    html_rows *h = arg;
    FILE *f = h->f;
    if (h->n++ == 0)
        fputs("<table><tr><th class=\"t\">host</th><th>attempts</th><th>done</th><th>wall time (s)</th>"
              "<th class=\"t\">first start</th><th class=\"t\">last end</th></tr>\n", f);
    fputs("<tr><td class=\"t\">", f);
    esc(f, r->host);
    fprintf(f, "</td><td>%d</td><td>%d</td>", r->attempts, r->done);
    num(f, r->wall_seconds);
    fputs("<td class=\"t\">", f);
    when(f, r->first_started);
    fputs("</td><td class=\"t\">", f);
    when(f, r->last_finished);
    fputs("</td></tr>\n", f);
    return 0;
}

static void provenance(FILE *f, gp_store *s, long long id)
{
    fputs("<h2 id=\"provenance\">Provenance</h2>\n<p>Solver revisions of the stored results (the done"
          " attempts'; the results of one point are never averaged over two unless the report was made"
          " with <code>--allow-mixed</code>):</p>\n", f);
    html_rows h = {f, 0};
    gp_store_each_revision(s, id, revision_row, &h);
    fputs(h.n ? "</table>\n" : "<p class=\"none\">No results.</p>\n", f);
    fputs("<p>Attempts by host (from the attempts table):</p>\n", f);
    h.n = 0;
    gp_store_each_host(s, id, host_row, &h);
    fputs(h.n ? "</table>\n" : "<p class=\"none\">No attempts recorded.</p>\n", f);
}

/* ---- what the report has -------------------------------------------------- */

/* The columns of a point: every axis gp_stats_shown_axes shows (each that
 * differs between points, n_particles included), in column order, headed by
 * the table's short name with the CSV's column name below where they
 * differ ("N" over "n_particles"). */
static void point_header(FILE *f, const gp_report *r)
{
    int shown[GP_N_AXES], order[GP_N_AXES];
    gp_stats_shown_axes(r->st, shown);
    gp_axes_by_column(order);
    for (int k = 0; k < GP_N_AXES; k++) {
        const gp_axis *a = &gp_axes[order[k]];
        if (!shown[order[k]])
            continue;
        fprintf(f, "<th%s>", a->kind == GP_AXIS_TEXT ? " class=\"t\"" : "");
        esc(f, a->table_head);
        if (strcmp(a->table_head, a->name) != 0) {
            fputs("<br><code>", f);
            esc(f, a->name);
            fputs("</code>", f);
        }
        fputs("</th>", f);
    }
}

static void point_cells(FILE *f, const gp_report *r, const gp_point_row *p)
{
    int shown[GP_N_AXES], order[GP_N_AXES];
    gp_stats_shown_axes(r->st, shown);
    gp_axes_by_column(order);
    for (int k = 0; k < GP_N_AXES; k++) {
        int a = order[k];
        if (!shown[a])
            continue;
        if (gp_axes[a].kind == GP_AXIS_TEXT) {
            fputs("<td class=\"t\">", f);
            esc(f, p->v.text[a]);
            fputs("</td>", f);
        } else {
            num(f, p->v.num[a]);
        }
    }
}

static void seeds_done(FILE *f, const gp_report *r)
{
    fputs("<h2 id=\"seeds\">Seeds done per point</h2>\n<table><tr>", f);
    point_header(f, r);
    fputs("<th>seeds done</th><th>jobs</th></tr>\n", f);
    for (size_t k = 0; k < r->st->n_points; k++) {
        const gp_point_row *p = &r->st->points[r->st->order[k]].row;
        fputs("<tr>", f);
        point_cells(f, r, p);
        fprintf(f, "<td>%d</td><td>%d</td></tr>\n", p->n_done, p->n_jobs);
    }
    fputs("</table>\n", f);
}

static void means(FILE *f, const gp_report *r)
{
    static const int q[] = {GP_Q_PHI, GP_Q_Z, GP_Q_FSLIDE, GP_Q_PRESSURE};
    static const char *const name[] = {"φ", "Z", "f_slide", "P measured"};
    fputs("<h2 id=\"means\">Means, standard deviations and standard errors over seeds</h2>\n"
          "<p>SD: the sample standard deviation over the seeds (CSV <code>_std</code>); SE: the standard"
          " error of the mean, SD/√n (CSV <code>_sem</code>).</p>\n<table><tr>", f);
    point_header(f, r);
    fputs("<th class=\"t\">state</th><th>seeds</th>", f);
    for (size_t k = 0; k < sizeof q / sizeof q[0]; k++)
        fprintf(f, "<th>%s mean</th><th>%s SD</th><th>%s SE</th>", name[k], name[k], name[k]);
    fputs("</tr>\n", f);
    for (size_t i = 0; i < r->st->n_points; i++) {
        size_t p = r->st->order[i];
        for (size_t g = r->st->group_start[p]; g < r->st->group_start[p + 1]; g++) {
            const gp_stats_group *gr = &r->st->groups[g];
            fputs("<tr>", f);
            point_cells(f, r, &r->st->points[p].row);
            fputs("<td class=\"t\">", f);
            esc(f, gr->label);
            fprintf(f, "</td><td>%d</td>", gr->n);
            for (size_t k = 0; k < sizeof q / sizeof q[0]; k++) {
                num(f, gr->mean[q[k]]);
                num(f, gr->sd[q[k]]);
                num(f, gp_stats_se(gr, q[k]));
            }
            fputs("</tr>\n", f);
        }
    }
    fputs("</table>\n<p>Every figure's numbers are in its CSV (same digits as <code>granpack export</code>).</p>\n",
          f);
}

static void fits(FILE *f, const gp_report *r)
{
    fputs("<h2 id=\"fits\">Fits of φ(N_cycle), method III</h2>\n", f);
    int any = 0;
    for (size_t i = 0; r->fits && i < r->st->n_points; i++)
        for (int m = GP_FIT_KWW; m <= GP_FIT_LOG; m++) {
            size_t p = r->st->order[i];
            const gp_fit_result *fr = &r->fits[p][m];
            if (strcmp(r->st->points[p].text[GP_AXIS_METHOD], "III") != 0 || fr->n_points == 0)
                continue;
            if (!any++) {
                fputs("<table><tr>", f);
                point_header(f, r);
                fputs("<th class=\"t\">law</th><th>cycles</th><th class=\"t\">status</th>"
                      "<th class=\"t\">parameters ± standard error</th><th>residual SD</th></tr>\n", f);
            }
            fputs("<tr>", f);
            point_cells(f, r, &r->st->points[p].row);
            fprintf(f, "<td class=\"t\">%s</td><td>%zu</td><td class=\"t\">%s</td><td class=\"t\">",
                    gp_fit_model_name((gp_fit_model)m), fr->n_points, fr->converged ? "fitted" : "not fitted");
            if (fr->converged)
                for (size_t k = 0; k < fr->n_params; k++)
                    fprintf(f, "%s%s = %.6g ± %.2g", k ? ", " : "", gp_fit_param_name((gp_fit_model)m, k),
                            fr->params[k], fr->errors[k]);
            else
                esc(f, fr->status);
            fputs("</td>", f);
            num(f, fr->converged ? fr->residual_std : NAN);
            fputs("</tr>\n", f);
        }
    fputs(any ? "</table>\n" : "<p class=\"none\">No method III points.</p>\n", f);
}

/* File names with the numbers in them compared as numbers
 * (stress_n-particles-250 before stress_n-particles-1000, p-1e-05 before
 * p-0.001), the rest as text. */
/* The extrapolations of report --x n_particles (finite_size.csv), when made. */
static void finite_size(FILE *f, const gp_report *r)
{
    if (!r->n_size_fits)
        return;
    const char *q = gp_stats_quantity[r->y_quantity];
    fprintf(f, "<h2 id=\"finite-size\">Finite-size extrapolation</h2>\n<p>Per series, the seed means of %s"
               " at each N fitted by the straight line %s(N) = %s<sub>∞</sub> + a N<sup>-1/2</sup>, weighted by"
               " 1/SE² (<code>gsl_fit_wlinear</code>); %s<sub>∞</sub> is its value at N → ∞, the uncertainty"
               " from the SEs as they are (χ² against dof = sizes − 2 says whether the line and the SEs agree)."
               " In <code>finite_size.csv</code>.</p>\n<table><tr><th class=\"t\">series</th>", q, q, q, q);
    point_header(f, r);
    fprintf(f, "<th>sizes</th><th>N min</th><th>N max</th><th>%s<sub>∞</sub></th><th>± uncertainty</th>"
               "<th>slope a</th><th>± uncertainty</th><th>χ²</th><th>dof</th><th class=\"t\">status</th></tr>\n", q);
    for (size_t i = 0; i < r->n_size_fits; i++) {
        const gp_report_size_fit *s = &r->size_fits[i];
        char plain[256];
        gp_report_plain(s->series, plain, sizeof plain);
        fputs("<tr><td class=\"t\">", f);
        esc(f, plain);
        fputs("</td>", f);
        gp_point_row row = r->st->points[s->point].row;
        row.v.num[GP_AXIS_N_PARTICLES] = NAN; /* the series has every N */
        point_cells(f, r, &row);
        fprintf(f, "<td>%zu</td>", s->fit.n_points);
        num(f, s->n_min);
        num(f, s->n_max);
        num(f, s->fit.y_inf);
        num(f, s->fit.y_inf_err);
        num(f, s->fit.slope);
        num(f, s->fit.slope_err);
        num(f, s->fit.chi2);
        if (s->fit.fitted)
            fprintf(f, "<td>%d</td><td class=\"t\">fitted", s->fit.dof);
        else
            fputs("<td></td><td class=\"t\">not fitted: ", f);
        if (!s->fit.fitted)
            esc(f, s->fit.status);
        fputs("</td></tr>\n", f);
    }
    fputs("</table>\n", f);
}

static int by_name(const void *a, const void *b)
{
    const char *x = *(char *const *)a, *y = *(char *const *)b;
    while (*x && *y) {
        if (*x >= '0' && *x <= '9' && *y >= '0' && *y <= '9') {
            char *xe, *ye;
            double u = strtod(x, &xe), v = strtod(y, &ye);
            if (u != v)
                return u < v ? -1 : 1;
            x = xe;
            y = ye;
        } else if (*x != *y) {
            return (unsigned char)*x < (unsigned char)*y ? -1 : 1;
        } else {
            x++, y++;
        }
    }
    return (unsigned char)*x - (unsigned char)*y;
}

static int has(const char *dir, const char *stem, const char *ext)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/%s.%s", dir, stem, ext);
    FILE *t = fopen(path, "r");
    if (t)
        fclose(t);
    return t != NULL;
}

/* Where a figure comes on the page: the paper's figure, then the main
 * figures (the one asked for with --x, phi and Z against P_a), then the
 * rest, the force-ratio densities last; figures of one rank by name, numbers
 * as numbers. */
static int figure_rank(const char *name)
{
    static const char *const first[] = {"phi_pressure", "z_pressure", "phi_friction", "phi_fslide",
                                        "phi_cycles", "kww_", "path_pressure", "coarse_series", "stress",
                                        "force_ratio"};
    if (strstr(name, "_paper"))
        return 0;
    if (strstr(name, "_vs_"))
        return 1;
    for (size_t k = 0; k < sizeof first / sizeof first[0]; k++)
        if (strncmp(name, first[k], strlen(first[k])) == 0)
            return 2 + (int)k;
    return 99;
}

static int by_rank(const void *a, const void *b)
{
    const char *x = *(char *const *)a, *y = *(char *const *)b;
    int rx = figure_rank(x), ry = figure_rank(y);
    return rx != ry ? (rx < ry ? -1 : 1) : by_name(a, b);
}

/* Every NAME.png of the directory in figure_rank's order, each with its
 * caption when this report drew it. */
static void figures(FILE *f, const gp_report *r)
{
    const char *dir = r->dir;
    fputs("<h2 id=\"figures\">Figures</h2>\n", f);
    DIR *d = opendir(dir);
    char **names = NULL;
    size_t n = 0, cap = 0;
    for (struct dirent *de; d && (de = readdir(d));) {
        size_t len = strlen(de->d_name);
        if (len < 5 || strcmp(de->d_name + len - 4, ".png") != 0 || de->d_name[0] == '.')
            continue;
        if (n == cap) {
            char **bigger = realloc(names, (cap = cap ? 2 * cap : 32) * sizeof *names);
            if (!bigger)
                break;
            names = bigger;
        }
        if (!(names[n] = strndup(de->d_name, len - 4)))
            break;
        n++;
    }
    if (d)
        closedir(d);
    if (n)
        qsort(names, n, sizeof *names, by_rank);
    /* the paper's figure across the page, the single plots two to a row */
    for (int paper = 1; paper >= 0; paper--) {
        if (!paper)
            fputs("<div class=\"figs\">\n", f);
        for (size_t i = 0; i < n; i++) {
            if ((strstr(names[i], "_paper") != NULL) != paper)
                continue;
            fputs("<figure><img src=\"", f);
            url(f, names[i]);
            fputs(".png\" alt=\"", f);
            esc(f, names[i]);
            fputs("\"><figcaption><b>", f);
            esc(f, names[i]);
            fputs("</b>", f);
            static const char *const ext[] = {"svg", "pdf", "csv"};
            for (size_t k = 0; k < 3; k++)
                if (has(dir, names[i], ext[k])) {
                    fputs(" · <a href=\"", f);
                    url(f, names[i]);
                    fprintf(f, ".%s\">%s</a>", ext[k], ext[k]);
                }
            const char *caption = gp_report_caption_of(r, names[i]);
            if (caption) {
                fputs("<br>", f);
                esc(f, caption);
            }
            fputs("</figcaption></figure>\n", f);
        }
        if (!paper)
            fputs("</div>\n", f);
    }
    if (!n)
        fputs("<p class=\"none\">No figures (gnuplot missing, or nothing to draw).</p>\n", f);
    for (size_t i = 0; i < n; i++)
        free(names[i]);
    free(names);
}

int gp_report_html(const gp_report *r, long long campaign)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/index.html", r->dir);
    gp_store *db;
    char why[512];
    if (gp_store_open(r->db, GP_STORE_READONLY, &db, why, sizeof why) != 0) {
        fprintf(stderr, "granpack report: %s\n", why);
        return -1;
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        gp_store_close(db);
        return -1;
    }
    char title[200];
    snprintf(title, sizeof title, "granpack report: %s", r->campaign);
    head(f, title);
    fputs("<h1>", f);
    esc(f, title);
    fprintf(f, "</h1>\n<p><a href=\"#figures\">figures</a> · <a href=\"#means\">means</a> · <a href=\"#fits\">fits</a>%s",
            r->n_size_fits ? " · <a href=\"#finite-size\">finite size</a>" : "");
    fputs(" · <a href=\"#seeds\">seeds</a> · <a href=\"#failed\">failed jobs</a> · <a href=\"#provenance\">"
          "provenance</a> · <a href=\"#campaign\">campaign file</a></p>\n", f);
    figures(f, r);
    means(f, r);
    fits(f, r);
    finite_size(f, r);
    seeds_done(f, r);
    failed_jobs(f, db, campaign);
    provenance(f, db, campaign);
    campaign_text(f, db, campaign);
    fputs("</body></html>\n", f);
    gp_store_close(db);
    if (fclose(f) != 0) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        return -1;
    }
    printf("  index.html\n");
    return 0;
}

int gp_report_html_index(const char *dir, const gp_campaign_counts *c, size_t n)
{
    char path[PATH_MAX];
    snprintf(path, sizeof path, "%s/index.html", dir);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        return -1;
    }
    head(f, "granpack report");
    fputs("<h1>granpack report</h1>\n<table><tr><th class=\"t\">campaign</th><th>jobs</th><th>done</th>"
          "<th>failed</th><th>queued</th><th>running</th><th>cancelled</th></tr>\n", f);
    for (size_t i = 0; i < n; i++) {
        fputs("<tr><td class=\"t\"><a href=\"", f);
        url(f, c[i].name);
        fputs("/index.html\">", f);
        esc(f, c[i].name);
        fprintf(f, "</a></td><td>%lld</td><td>%lld</td><td>%lld</td><td>%lld</td><td>%lld</td><td>%lld</td></tr>\n",
                c[i].total, c[i].n[GP_JOB_DONE], c[i].n[GP_JOB_FAILED], c[i].n[GP_JOB_QUEUED],
                c[i].n[GP_JOB_RUNNING], c[i].n[GP_JOB_CANCELLED]);
    }
    fputs("</table>\n</body></html>\n", f);
    if (fclose(f) != 0) {
        fprintf(stderr, "granpack report: %s: cannot write: %m\n", path);
        return -1;
    }
    printf("index.html: %zu campaigns\n", n);
    return 0;
}
