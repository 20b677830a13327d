/* queue/results_view.c: the view `results`, for people's own analysis: one
 * row per job and result state (a job without states yet: one row, its state
 * columns NULL), with the campaign, the job's state, n_particles, every axis
 * of the axis table (axes.h) as a column of its own name, and the measured
 * quantities.  A parameter's value is the stored job's, which holds every
 * default (schema version 8), else the one its result echoes (a job of an
 * older granpack that the solver no longer reads, kept as it was: NULL
 * while such a job has not run).  `sqlite3 granpack.db 'SELECT * FROM results'` and pandas'
 * read_sql("SELECT * FROM results", con) read it as it is; docs/database.md
 * documents its columns.
 *
 * The view is made from the axis table, so a build with another table makes
 * another view: every read-write open compares the stored definition with
 * this build's and replaces it when they differ (a write only then).  A
 * migration that drops or renames a column the view reads must drop the
 * view first (SQLite refuses it otherwise); the next open makes it anew. */
#include "store_db.h"
#include "axes.h"

#include <stdlib.h>

#define VIEW_SQL_MAX 16384

/* CREATE VIEW results ... of this build, into sql[VIEW_SQL_MAX]. */
static void view_sql(char *sql)
{
    int n = snprintf(sql, VIEW_SQL_MAX,
                     "CREATE VIEW results AS SELECT c.name AS campaign, j.campaign AS campaign_id,"
                     " j.point AS point, j.id AS job, j.seed AS seed, j.state AS job_state,"
                     " json_extract(j.job, '$.n_particles') AS n_particles");
    /* Axis names and job paths are the table's own identifiers (no quotes). */
    int order[GP_N_AXES];
    gp_axes_by_column(order);
    for (int k = 0; k < GP_N_AXES; k++) {
        const char *name = gp_axes[order[k]].name, *path = gp_axes[order[k]].job_path;
        if (strcmp(name, "n_particles") != 0)
            n += snprintf(sql + n, VIEW_SQL_MAX - (size_t)n,
                          ", coalesce(json_extract(j.job, '$.%s'), json_extract(j.result, '$.job.%s')) AS \"%s\"",
                          path, path, name);
    }
    snprintf(sql + n, VIEW_SQL_MAX - (size_t)n,
             ", s.idx AS state_index, s.label AS state_label, s.pressure_applied, s.pressure_measured,"
             " s.phi, s.z, s.z_all, s.rattler_fraction, s.f_slide, s.contacts, s.t_jam,"
             " j.wall_seconds AS job_wall_seconds,"
             " (SELECT a.solver_revision FROM attempts a WHERE a.job = j.id AND a.outcome = 'done')"
             " AS solver_revision"
             " FROM jobs j JOIN campaigns c ON c.id = j.campaign JOIN points p ON p.id = j.point"
             " LEFT JOIN states s ON s.job = j.id WHERE " GP_STORE_POINT_IN);
}

/* The stored definition of the view, or NULL (none, or an error: s->err). */
static char *stored_sql(gp_store *s, int *failed)
{
    sqlite3_stmt *st = prep(s, "SELECT sql FROM sqlite_master WHERE type = 'view' AND name = 'results'");
    *failed = !st;
    if (!st)
        return NULL;
    int rc = sqlite3_step(st);
    char *sql = rc == SQLITE_ROW ? strdup(col_text(st, 0)) : NULL;
    *failed = rc != SQLITE_ROW && rc != SQLITE_DONE;
    if (*failed)
        dberr(s, "read the results view");
    sqlite3_finalize(st);
    return sql;
}

int gp_store_results_view(gp_store *s)
{
    char *want = malloc(VIEW_SQL_MAX);
    if (!want)
        return seterr(s, "%s: out of memory", s->path);
    view_sql(want);
    int failed;
    char *have = stored_sql(s, &failed);
    int rc = failed ? -1 : 0;
    if (!failed && (!have || strcmp(have, want) != 0)) {
        rc = begin(s) != 0 || run1(s, "DROP VIEW IF EXISTS results") != 0 || run1(s, want) != 0 ||
                     commit(s) != 0
                 ? -1
                 : 0;
        if (rc != 0)
            rollback(s);
    }
    free(have);
    free(want);
    return rc;
}
