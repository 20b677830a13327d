/* protocol.h: the packing protocols of the paper (docs/physics.md section 5) as
 * sequences of jamming stages, and the jammed states they produce.
 *   I   jam at `pressure` from the dilute state            -> state "final"
 *   II  jam at p_initial, then at `pressure`                -> "initial", "final"
 *   III cycles of (p_initial, pressure)                     -> "cycle k" at pressure
 *   IV  jam at p_initial, then lower the target in `steps`
 *       equal steps to `pressure`                           -> "step 0", "step k"
 *   V   jam at p_initial, then dilate affinely by dphi and
 *       relax at fixed volume (barostat off), until the
 *       packing no longer carries stress                    -> "step 0", "step k"
 * Each stage continues the same dynamics (box, barostat, histories) with a
 * new target pressure or a new volume.  A stage ends at the first check
 * that finds it jammed once its stage time has reached its hold
 * (gp_job_stage_hold: jamming.hold_time, hold_pressure_time / P); until then
 * it runs on at its target, the barostat on.  A method V volume step ends the
 * protocol (unjammed) when its measured pressure falls below p_unjam, or when
 * it does not relax within jamming.max_time; the protocol makes at most
 * gp_job_max_volume_steps of them (job.h), which bounds the result's size. */
#ifndef GP_PROTOCOL_H
#define GP_PROTOCOL_H

#include <stdio.h>

#include "analysis.h"
#include "coarse.h"
#include "integrate.h"
#include "jamming.h"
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
    /* The stage's first jamming (jamming.h): time and phi then.  Without a
     * hold the stage ended there (time, phi); with one it went on to the
     * first jammed check at or after its hold. */
    double time_jammed, phi_jammed;
    gp_coarse coarse;         /* the stage's coarse series (coarse.h); empty when the job keeps none */
} gp_state;

typedef struct {
    gp_state *states;
    int n_states, cap;
    int failed;               /* a stage did not jam, or the simulation failed */
    int deterministic;        /* ... in a way every run repeats (did not jam within max_time, a
                                 non-finite state, a cell too thin): not worth a retry (exit
                                 GP_SOLVE_EXIT_DETERMINISTIC); not in checkpoints */
    char error[256];
    int ended;                /* method V: the packing unjammed; `end` says how */
    char end[256];
    long steps;               /* all steps */
    double max_momentum;      /* self-check: largest |total momentum| seen */
    long flips, rebuilds;     /* self-check: box flips and neighbour rebuilds */
} gp_outcome;

/* Where a run of the protocol is: with the simulation and the outcome so
 * far, all it takes to continue exactly (checkpoint.h saves the three). */
typedef struct {
    int stage;                /* stages completed */
    int started;              /* the current stage's set-up (target, dilation) is done */
    long k;                   /* steps into the current stage */
    gp_jam_detector det;      /* of the current stage, while started */
    double next_series;       /* simulation time of the next time-series row */
    double next_frame;        /* simulation time of the next trajectory frame */
    long last_frame_step;     /* step of the last trajectory frame; 0 before the first (frames
                                 follow a step, so none is at step 0) */
    gp_coarse coarse;         /* the current stage's coarse series so far (its scheduled steps) */
} gp_protocol_pos;

typedef struct {
    volatile int *stop;       /* polled every step (a signal handler sets it) */
    FILE *series;             /* a time-series row every job->time_series_interval tau, or NULL */
    /* Called between two steps every `interval` seconds of wall time and
     * once more when stopped; returns 0, or nonzero (the run then fails). */
    int (*checkpoint)(void *ctx, const gp_sim *s, const gp_protocol_pos *pos, const gp_outcome *out);
    void *ctx;
    double interval;          /* 0: checkpoint only when stopped */
    /* A LAMMPS dump custom frame (lammps_io.h) every job->trajectory_interval
     * tau, after the step that reaches it as for the time series, and one
     * of the final packing when the protocol ends (completed or failed, not
     * stopped) unless the last frame is of that step already; or NULL. */
    FILE *trajectory;
} gp_protocol_io;

/* Runs (or continues) the job's protocol on a set-up simulation.  pos and
 * out are either fresh (zeroed) or restored from a checkpoint.  Returns 0
 * when the protocol completed (method V: also when it ended by unjamming),
 * 1 when a stage failed (out->error says why), 2 when stopped. */
int gp_protocol_run(gp_sim *s, const gp_job *job, gp_protocol_pos *pos, gp_outcome *out,
                    const gp_protocol_io *io);

void gp_protocol_pos_free(gp_protocol_pos *pos);
void gp_outcome_free(gp_outcome *out);

#endif
