/* report/histo.c: per-bin statistics of seed histograms (see report/histo.h).  The rows are
 * checked completely before anything is written, so a caller never sees a
 * half-filled aggregate. */
#include "histo.h"

#include <math.h>

#include <gsl/gsl_statistics_double.h>

/* A normalised histogram sums to 1 up to the roundoff of summing ~100 bins;
 * 1e-9 is far above that and far below any real normalisation mistake. */
#define HISTO_SUM_TOL 1e-9

gp_histo_code gp_histo_centres(double lo, double hi, size_t nbins, double *centre)
{
    if (!centre || nbins == 0 || !isfinite(lo) || !isfinite(hi) || !(lo < hi)) return GP_HISTO_EINVAL;
    double w = (hi - lo) / (double)nbins;
    for (size_t b = 0; b < nbins; b++) centre[b] = lo + ((double)b + 0.5) * w;
    return GP_HISTO_OK;
}

static gp_histo_code row_sum(const double *h, size_t nbins, double *sum)
{
    *sum = 0.0;
    for (size_t b = 0; b < nbins; b++) {
        if (!isfinite(h[b]) || h[b] < 0.0) return GP_HISTO_EINVAL;
        *sum += h[b];
    }
    return GP_HISTO_OK;
}

gp_histo_code gp_histo_normalise(double *h, size_t nbins)
{
    double sum;
    if (!h || nbins == 0) return GP_HISTO_EINVAL;
    gp_histo_code c = row_sum(h, nbins, &sum);
    if (c != GP_HISTO_OK) return c;
    if (!(sum > 0.0)) return GP_HISTO_ENOTNORM;
    for (size_t b = 0; b < nbins; b++) h[b] /= sum;
    return GP_HISTO_OK;
}

gp_histo_code gp_histo_aggregate(const double *hists, size_t n_seeds, size_t nbins, double *mean,
                                 double *std, size_t *bad_seed)
{
    if (!hists || !mean || !std || n_seeds == 0 || nbins == 0) return GP_HISTO_EINVAL;
    for (size_t s = 0; s < n_seeds; s++) {
        double sum;
        gp_histo_code c = row_sum(hists + s * nbins, nbins, &sum);
        if (c == GP_HISTO_OK && !(fabs(sum - 1.0) <= HISTO_SUM_TOL)) c = GP_HISTO_ENOTNORM;
        if (c != GP_HISTO_OK) {
            if (bad_seed) *bad_seed = s;
            return c;
        }
    }
    for (size_t b = 0; b < nbins; b++) {
        /* column b: stride nbins through the row-major block */
        mean[b] = gsl_stats_mean(hists + b, nbins, n_seeds);
        std[b] = n_seeds > 1 ? gsl_stats_sd_m(hists + b, nbins, n_seeds, mean[b]) : NAN;
    }
    return GP_HISTO_OK;
}
