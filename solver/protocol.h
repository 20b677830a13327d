/* protocol.h: the packing protocols of the paper (PHYSICS.md section 5) as
 * sequences of jamming stages, and the jammed states they produce.
 *   I   jam at `pressure` from the dilute state            -> state "final"
 *   II  jam at p_initial, then at `pressure`                -> "initial", "final"
 *   III cycles of (p_initial, pressure)                     -> "cycle k" at pressure
 *   IV  jam at p_initial, then lower the target in `steps`
 *       equal steps to `pressure`                           -> "step k"
 * Each stage continues the same dynamics (box, barostat, histories) with a
 * new target pressure. */
#ifndef GP_PROTOCOL_H
#define GP_PROTOCOL_H

#include <stdio.h>

#include "analysis.h"
#include "integrate.h"
#include "job.h"

typedef struct {
    char label[32];
    int index;                /* cycle / step number, 0 for single states */
    double pressure_applied;  /* NAN when the volume is prescribed */
    double pressure_measured; /* trace / 3 */
    double pressure_tensor[6];
    double phi;
    gp_contact_stats contacts;
    double *histogram;        /* job->histogram_bins probabilities */
    double cell_lengths[3], cell_angles[3];
    double kinetic_energy;    /* translational, per particle */
    double t_jam, time;       /* stage time */
    long steps;               /* steps of the stage */
} gp_state;

typedef struct {
    gp_state *states;
    int n_states, cap;
    int failed;               /* a stage did not jam, or the simulation failed */
    char error[256];
    long steps;               /* all steps */
    double max_momentum;      /* self-check: largest |total momentum| seen */
    long flips, rebuilds;     /* self-check: box flips and neighbour rebuilds */
} gp_outcome;

/* Runs the job's protocol on a set-up simulation.  `stop` is polled every
 * step (a signal handler sets it); `series` gets a time-series row every
 * job->time_series_interval tau when not NULL.  Returns 0 when every stage
 * jammed, 1 when one failed (outcome->error says why), 2 when stopped. */
int gp_protocol_run(gp_sim *s, const gp_job *job, gp_outcome *out, volatile int *stop, FILE *series);

void gp_outcome_free(gp_outcome *out);

#endif
