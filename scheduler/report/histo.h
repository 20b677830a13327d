/* report/histo.h: histograms aggregated over seeds (docs/physics.md section 6: the
 * uncertainty of a measured quantity is the standard deviation over seeds).
 * Each seed's histogram, e.g. P(F_s / (mu F_n)) from
 * gp_analysis_force_histogram, is normalised to sum 1; the aggregate is the
 * per-bin mean and sample standard deviation across seeds. */
#ifndef GP_HISTO_H
#define GP_HISTO_H

#include <stddef.h>

typedef enum {
    GP_HISTO_OK = 0,
    GP_HISTO_EINVAL = 1,    /* NULL, zero size, lo >= hi, non-finite or negative entry */
    GP_HISTO_ENOTNORM = 2,  /* a histogram does not sum to 1 (or is empty) */
} gp_histo_code;

/* centre[b] = lo + (b + 1/2) (hi - lo) / nbins for b < nbins. */
gp_histo_code gp_histo_centres(double lo, double hi, size_t nbins, double *centre);

/* Scale h[0..nbins) to sum 1.  GP_HISTO_ENOTNORM (h unchanged) when it sums
 * to 0, as an empty packing's histogram does. */
gp_histo_code gp_histo_normalise(double *h, size_t nbins);

/* hists holds n_seeds histograms row-major (hists[s * nbins + b]), each
 * normalised to sum 1 (within 1e-9).  Writes the per-bin mean over seeds and
 * the sample standard deviation (n - 1 denominator, gsl_stats_sd); with one
 * seed the spread is unknown and std is NAN.  On error mean and std are
 * untouched and the return says which rule was broken; *bad_seed (if not
 * NULL) gets the offending row. */
gp_histo_code gp_histo_aggregate(const double *hists, size_t n_seeds, size_t nbins, double *mean,
                                 double *std, size_t *bad_seed);

#endif
