/* report/stats.h: per-point aggregation of result states over seeds: for each
 * (parameter point, state label), the number of seeds and the mean and
 * sample standard deviation (GSL) of each measured quantity. */
#ifndef GP_STATS_H
#define GP_STATS_H

#include <stddef.h>
#include "store.h"

enum { GP_Q_PHI, GP_Q_Z, GP_Q_Z_ALL, GP_Q_RATTLER, GP_Q_FSLIDE, GP_Q_PRESSURE, GP_Q_COUNT };

/* Column stems of the quantities, in GP_Q_* order ("phi", "z", ...). */
extern const char *const gp_stats_quantity[GP_Q_COUNT];

typedef struct {
    gp_point_row row;     /* strings point into the fields below */
    char campaign_name[128];
    char text[GP_N_AXES][GP_AXIS_TEXT_MAX]; /* the text axes' values */
} gp_stats_point;

typedef struct {
    size_t point;         /* index into gp_stats.points */
    char *label;
    int idx;              /* the state's index (ordering) */
    int n;                /* seeds that reached this state */
    double mean[GP_Q_COUNT], sd[GP_Q_COUNT]; /* sd NaN when n < 2 */
} gp_stats_group;

typedef struct {
    gp_stats_point *points;
    size_t n_points;
    gp_stats_group *groups; /* ordered by point, then state index */
    size_t n_groups;
    int axis_set[GP_N_AXES]; /* whether some point sets axis a (columns shown only then) */
    size_t *order;          /* the points in the order tables list them: by campaign, then the
                               axes' values in column order (numbers as numbers, absent first),
                               then id; n_points entries */
    size_t *group_start;    /* groups of point i: [group_start[i], group_start[i + 1]) */
} gp_stats;

/* Mean and sample standard deviation of v[0..n-1] (NaN where undefined). */
void gp_stats_mean_sd(const double *v, size_t n, double *mean, double *sd);

/* The standard error of the mean of quantity q, SD/sqrt(n) (NaN when n < 2). */
double gp_stats_se(const gp_stats_group *g, int q);

/* Which axes every results table gives a column (`table`, the report's
 * page): each axis whose value differs between points, and each of group 0
 * and of a group one of whose axes some point sets (axes.h table_group);
 * n_particles, which every point has, only where it differs. */
void gp_stats_shown_axes(const gp_stats *st, int shown[GP_N_AXES]);

/* Aggregates the done results of a campaign (all when 0).  Returns 0, or -1
 * with the store's error. */
int gp_stats_load(gp_store *s, long long campaign, gp_stats *out);
void gp_stats_free(gp_stats *st);

/* The aggregation's rule on solver builds: seeds of one point made by
 * different solver revisions (row.n_revisions > 1) are not averaged unless
 * the caller allows it (--allow-mixed).  Returns 0 when no point mixes them
 * or allow_mixed; else -1 with one line in err naming the points (at most a
 * few, and how many in all). */
int gp_stats_check_revisions(const gp_stats *st, int allow_mixed, char *err, size_t errlen);

/* The point with this id, or NULL. */
const gp_stats_point *gp_stats_find_point(const gp_stats *st, long long id);

#endif
