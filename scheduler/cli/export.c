/* cli/export.c: granpack export: results as RFC 4180 CSV (CRLF line ends,
 * fields with commas, quotes or line breaks quoted, quotes doubled).  The
 * summary has one row per point and state; --per-job one row per job and
 * state.  Nothing in it depends on timing (no wall times), so an interrupted
 * and resumed campaign exports the same bytes as an uninterrupted one. */
#include "cli.h"
#include "outputs.h"
#include "csv.h"
#include "stats.h"
#include "store.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char usage[] =
    "usage: granpack export [--db FILE] [--campaign ID] [-o FILE] [--per-job] [--allow-mixed]\n"
    "       granpack export --files [--db FILE] [--campaign ID] [-o FILE]\n\n"
    "Writes results as CSV (RFC 4180) to FILE (atomically) or standard output.\n"
    "Summary (default): one row per parameter point and state label with n, and\n"
    "mean and sample standard deviation over seeds (_mean, _std of phi, z, z_all,\n"
    "rattler_fraction, f_slide, pressure_measured), then their standard errors\n"
    "SD/sqrt(n) (_sem); rows sorted by the axes' values, numbers as numbers.  Every\n"
    "axis has a column where some point sets it (n_particles always).  --per-job:\n"
    "one row per job and state.  Empty fields are parameters a protocol does not\n"
    "have, or a standard deviation or error of fewer than two seeds.  A job whose\n"
    "stored result fails its checksum is named and left out, and export exits 1.\n";

static void header(gp_csv *o, const gp_stats *st, const char *const *extra)
{
    gp_csv_point_header(o, 1, st->axis_set);
    for (size_t i = 0; extra[i]; i++)
        gp_csv_field(o, 0, extra[i]);
}

/* With `revisions` (--allow-mixed), a last column: how many solver
 * revisions made the point's seeds. */
static void summary(gp_csv *o, const gp_stats *st, int revisions)
{
    static const char *const cols[] = {"state", "state_index", "n", "seeds", NULL};
    header(o, st, cols);
    for (int q = 0; q < GP_Q_COUNT; q++) {
        char c[64];
        snprintf(c, sizeof c, "%s_mean", gp_stats_quantity[q]);
        gp_csv_field(o, 0, c);
        snprintf(c, sizeof c, "%s_std", gp_stats_quantity[q]);
        gp_csv_field(o, 0, c);
    }
    /* after the pairs, which readers of older exports find where they were */
    for (int q = 0; q < GP_Q_COUNT; q++) {
        char c[64];
        snprintf(c, sizeof c, "%s_sem", gp_stats_quantity[q]);
        gp_csv_field(o, 0, c);
    }
    if (revisions)
        gp_csv_field(o, 0, "solver_revisions");
    gp_csv_eol(o);
    for (size_t k = 0; k < st->n_points; k++) {
        size_t i = st->order[k];
        const gp_point_row *r = &st->points[i].row;
        int any = 0;
        for (size_t g = st->group_start[i]; g < st->group_start[i + 1]; g++) {
            const gp_stats_group *gr = &st->groups[g];
            any = 1;
            gp_csv_point_fields(o, 1, r, st->axis_set);
            gp_csv_field(o, 0, gr->label);
            gp_csv_int(o, gr->idx, 1);
            gp_csv_int(o, gr->n, 1);
            gp_csv_int(o, r->n_jobs, 1);
            for (int q = 0; q < GP_Q_COUNT; q++) {
                gp_csv_num(o, gr->mean[q]);
                gp_csv_num(o, gr->sd[q]);
            }
            for (int q = 0; q < GP_Q_COUNT; q++)
                gp_csv_num(o, gp_stats_se(gr, q));
            if (revisions)
                gp_csv_int(o, r->n_revisions, 1);
            gp_csv_eol(o);
        }
        if (!any) {
            gp_csv_point_fields(o, 1, r, st->axis_set);
            gp_csv_field(o, 0, "");
            gp_csv_field(o, 0, "");
            gp_csv_int(o, 0, 1);
            gp_csv_int(o, r->n_jobs, 1);
            for (int q = 0; q < 3 * GP_Q_COUNT; q++)
                gp_csv_field(o, 0, "");
            if (revisions)
                gp_csv_int(o, r->n_revisions, 1);
            gp_csv_eol(o);
        }
    }
}

typedef struct {
    gp_csv *o;
    const gp_stats *st;
} per_job_ctx;

static int per_job_row(const gp_result_row *r, void *arg)
{
    per_job_ctx *x = arg;
    const gp_stats_point *p = gp_stats_find_point(x->st, r->point);
    if (!p)
        return 0;
    gp_csv *o = x->o;
    gp_csv_point_fields(o, 1, &p->row, x->st->axis_set);
    gp_csv_int(o, r->job, 1);
    gp_csv_int(o, r->seed, 1);
    gp_csv_field(o, 0, r->st.label);
    gp_csv_int(o, r->st.idx, 1);
    gp_csv_num(o, r->st.pressure_applied);
    gp_csv_num(o, r->st.pressure_measured);
    gp_csv_num(o, r->st.phi);
    gp_csv_num(o, r->st.z);
    gp_csv_num(o, r->st.z_all);
    gp_csv_num(o, r->st.rattler_fraction);
    gp_csv_num(o, r->st.f_slide);
    gp_csv_int(o, r->st.contacts, 1);
    gp_csv_num(o, r->st.t_jam);
    gp_csv_eol(o);
    return o->failed;
}

static int per_job(gp_csv *o, gp_store *s, long long campaign, const gp_stats *st)
{
    static const char *const cols[] = {"job", "seed", "state", "state_index", "pressure_applied",
                                       "pressure_measured", "phi", "z", "z_all",
                                       "rattler_fraction", "f_slide", "contacts", "t_jam", NULL};
    header(o, st, cols);
    gp_csv_eol(o);
    per_job_ctx x = {o, st};
    return gp_store_each_state(s, campaign, per_job_row, &x) < 0 ? -1 : 0;
}

/* Writes the CSV (to `output` or standard output) unless rc says it failed,
 * and frees everything; returns the exit status. */
static int finish(gp_csv *o, gp_stats *st, gp_store *s, const char *output, int rc, int has_stats)
{
    if (rc == 0 && o->failed) {
        gp_cli_error("export", "out of memory");
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0) {
        if (output) {
            if (gp_csv_write(o, output) != 0) {
                gp_cli_error("export", "%s: %s", output, strerror(errno));
                rc = GP_EXIT_FAIL;
            }
        } else if (fwrite(o->p ? o->p : "", 1, o->n, stdout) != o->n || fflush(stdout) != 0) {
            gp_cli_error("export", "writing standard output: %s", strerror(errno));
            rc = GP_EXIT_FAIL;
        }
    }
    gp_csv_free(o);
    if (has_stats)
        gp_stats_free(st);
    gp_store_close(s);
    return rc;
}

/* The rows of one done job: the output files its result names (job.output,
 * the paths the solver wrote, as granpack show prints them) that exist. */
static int files_row(long long point, long long job, const char *result, void *arg)
{
    (void)point;
    gp_csv *o = arg;
    cJSON *r = result ? cJSON_Parse(result) : NULL;
    const cJSON *j = cJSON_GetObjectItemCaseSensitive(r, "job");
    const cJSON *out = cJSON_GetObjectItemCaseSensitive(j, "output");
    const cJSON *seed = cJSON_GetObjectItemCaseSensitive(j, "seed");
    for (int k = 0; cJSON_IsNumber(seed) && k < GP_N_OUTPUTS; k++) {
        const cJSON *path = cJSON_GetObjectItemCaseSensitive(out, gp_output_names[k]);
        if (!cJSON_IsString(path) || access(path->valuestring, F_OK) != 0)
            continue;
        char id[32];
        snprintf(id, sizeof id, "%lld", job);
        gp_csv_field(o, 1, id);
        gp_csv_int(o, seed->valueint, 1);
        gp_csv_field(o, 0, gp_output_names[k]);
        gp_csv_field(o, 0, path->valuestring);
        gp_csv_eol(o);
    }
    cJSON_Delete(r);
    return o->failed;
}

/* --files: the output files of the done jobs of `campaign` (0: all), by
 * campaign id, then point, seed and job.  Returns 0 or -1 (store error). */
static int files(gp_csv *o, gp_store *s, long long campaign)
{
    gp_csv_field(o, 1, "job");
    gp_csv_field(o, 0, "seed");
    gp_csv_field(o, 0, "kind");
    gp_csv_field(o, 0, "path");
    gp_csv_eol(o);
    gp_campaign_counts *v;
    size_t n;
    if (gp_store_counts(s, campaign, &v, &n) != 0)
        return -1;
    int rc = 0;
    for (size_t i = 0; rc == 0 && i < n; i++)
        if (gp_store_each_done_result(s, v[i].id, files_row, o) < 0)
            rc = -1;
    free(v);
    return rc;
}

int gp_cmd_export(int argc, char **argv)
{
    const char *db = NULL, *campaign = NULL, *output = NULL;
    int jobs = 0, allow_mixed = 0, list_files = 0;
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&db),
        GP_CLI_OPT_CAMPAIGN(&campaign, "only this campaign (id or name)"),
        {.name = "output", .short_name = 'o', .type = GP_CLI_STRING, .value = &output, .arg = "FILE",
         .help = "output file (default: standard output)"},
        GP_CLI_OPT_FLAG("per-job", &jobs, "one row per job and state instead of the summary"),
        GP_CLI_OPT_FLAG("allow-mixed", &allow_mixed,
                        "average seeds of a point made by different solver revisions (refused by "
                        "default, exit 2); adds the column solver_revisions"),
        GP_CLI_OPT_FLAG("files", &list_files,
                        "instead: one row job,seed,kind,path per output file of a done job that "
                        "exists (kind: final_data, time_series, trajectory), the absolute path its "
                        "result names (as granpack show prints it): OUTPUTS/CAMPAIGN/POINT/seed-N.EXT, "
                        "beside POINT/point.json"),
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "export", .usage = usage, .options = opts, .no_args = 1};
    int rc = gp_cli_parse(&c, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    if (list_files && (jobs || allow_mixed))
        return gp_cli_usage("export", "--files lists files: it takes no --per-job or --allow-mixed");
    gp_store *s;
    long long id;
    gp_stats st;
    rc = gp_cli_open_campaign("export", gp_cli_db_path(db), GP_STORE_READONLY, campaign, &s, &id);
    if (rc != 0)
        return rc;
    /* A damaged result is left out, and the export (still written) exits 1. */
    int damaged = gp_cli_damaged("export", gp_cli_db_path(db), s, id, 0);
    if (damaged < 0) {
        gp_store_close(s);
        return GP_EXIT_FAIL;
    }
    if (list_files) {
        gp_csv o = {0};
        if (files(&o, s, id) != 0) {
            gp_cli_error("export", "%s", gp_store_errmsg(s));
            rc = GP_EXIT_FAIL;
        }
        memset(&st, 0, sizeof st);
        rc = finish(&o, &st, s, output, rc, 0);
        return rc == 0 && damaged ? GP_EXIT_FAIL : rc;
    }
    if (gp_stats_load(s, id, &st) != 0) {
        gp_cli_error("export", "%s", gp_store_errmsg(s));
        gp_store_close(s);
        return GP_EXIT_FAIL;
    }
    char why[1024];
    if (!jobs && gp_stats_check_revisions(&st, allow_mixed, why, sizeof why) != 0) {
        gp_cli_error("export", "%s", why);
        gp_stats_free(&st);
        gp_store_close(s);
        return GP_EXIT_USAGE;
    }
    gp_csv o = {0};
    if (jobs) {
        if (per_job(&o, s, id, &st) != 0) {
            gp_cli_error("export", "%s", gp_store_errmsg(s));
            rc = GP_EXIT_FAIL;
        }
    } else {
        summary(&o, &st, allow_mixed);
    }
    rc = finish(&o, &st, s, output, rc, 1);
    return rc == 0 && damaged ? GP_EXIT_FAIL : rc;
}
