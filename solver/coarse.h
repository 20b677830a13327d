/* coarse.h: the coarse time series a result keeps of each stage (job field
 * output.coarse_series): phi, the measured pressure and the kinetic energy
 * per particle at stage steps spaced logarithmically, about 20 a decade, so
 * that a stage of 10^9 steps keeps fewer than 200 samples.
 *
 * The schedule is a function of the stage's step count alone: step k is
 * sampled when k = round(10^(j / 20)) for some j = 0, 1, ... (steps 1, 2,
 * ..., 10, 11, 12, 14, 16, 18, 20, 22, 25, 28, 32, ...).  A run resumed from
 * a checkpoint (which holds the samples so far and the step) therefore
 * samples the steps the uninterrupted run does.  The stage's last step is
 * always a sample, and the state's t_jam gets one more (protocol.c): t_jam
 * lies between two checks, not on a step, so its values are interpolated
 * linearly in ln t between the samples either side of it.
 *
 * Sampling only reads the simulation: the physics is the same with the
 * series on or off. */
#ifndef GP_COARSE_H
#define GP_COARSE_H

/* Samples per decade of stage time. */
#define GP_COARSE_PER_DECADE 20

/* Values of one sample, in this order. */
enum { GP_COARSE_T, GP_COARSE_PHI, GP_COARSE_P, GP_COARSE_KE, GP_COARSE_VALUES };

typedef struct {
    double *v;                /* n samples of GP_COARSE_VALUES values, t increasing */
    int n, cap;
} gp_coarse;

/* The first sampled step after step k (k >= 0). */
long gp_coarse_next_step(long k);

/* Samples a stage of at most `steps` steps can keep: its scheduled steps,
 * its last step and t_jam. */
int gp_coarse_max_samples(double steps);

/* Appends a sample (GP_COARSE_VALUES values): 0, or -1 out of memory. */
int gp_coarse_add(gp_coarse *c, const double sample[GP_COARSE_VALUES]);

/* Inserts a sample at time t, t_first < t < t_last, its other values
 * interpolated linearly in ln t between the samples either side; nothing
 * when a sample is at t already or t is outside the samples.  0, or -1 out
 * of memory. */
int gp_coarse_insert_at(gp_coarse *c, double t);

void gp_coarse_free(gp_coarse *c);

#endif
