/* report/detail.h: what a report needs of each state beyond the states table: the
 * pressure tensor, the applied pressure and the force-ratio histogram
 * P(F_s / mu F_n), read from the stored result JSON of every done job and
 * aggregated over seeds per (point, state label) -- the same groups, in the
 * same order, as gp_stats (report/stats.h).
 *
 * Promises: details[i] belongs to stats->groups[i]; sums run in seed order,
 * so the numbers do not depend on the order jobs finished in; a seed whose
 * histogram is empty (no contacts, or mu = 0: all zeros by the result
 * schema) is left out of that group's histogram, never counted as zeros. */
#ifndef GP_DETAIL_H
#define GP_DETAIL_H

#include <stddef.h>
#include "stats.h"

/* Pressure-tensor components in the result's order. */
enum { GP_DETAIL_XX, GP_DETAIL_YY, GP_DETAIL_ZZ, GP_DETAIL_XY, GP_DETAIL_XZ, GP_DETAIL_YZ,
       GP_DETAIL_NCOMP };

/* "xx", "yy", ... in GP_DETAIL_* order. */
extern const char *const gp_detail_component[GP_DETAIL_NCOMP];

typedef struct {
    int n;                          /* seeds whose result had this state */
    double p_applied;               /* mean applied pressure; NaN when null (method V) */
    double tensor_mean[GP_DETAIL_NCOMP], tensor_sd[GP_DETAIL_NCOMP]; /* sd NaN when n < 2 */
    size_t nbins;                   /* 0: no histogram (none had contacts, or bins disagree) */
    int hist_seeds;                 /* seeds in the histogram aggregate */
    double *lo, *hi, *centre;       /* bin edges and centres, nbins each */
    double *mean, *sd;              /* per-bin mean and sample std over hist_seeds (sd NaN if 1) */
} gp_detail;

/* Loads the details of every group of st (gp_stats_load of the same
 * database and campaign; campaign 0 is all) into *out, a new array of
 * st->n_groups entries (free with gp_detail_free).  The database is opened
 * read-only.  Returns 0, or -1 with one line in err. */
int gp_detail_load(const char *db_path, long long campaign, const gp_stats *st, gp_detail **out,
                   char *err, size_t errlen);
void gp_detail_free(gp_detail *d, size_t n);

#endif
