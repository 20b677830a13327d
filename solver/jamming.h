/* jamming.h: deciding that a packing stage has jammed (schemas/job.schema.json,
 * `jamming`).  Every step feeds the detector (gp_jam_observe); every
 * check_interval tau of stage time, after t > pdamp, a stage is jammed when
 *   1. the kinetic energy per particle is below ke_tol * P_target,
 *   2. at EVERY step of the last `window` tau the measured stress equalled the
 *      applied one within stress_tol * P_target in every barostatted diagonal
 *      component, and the barostatted off-diagonals (tri modes) averaged over
 *      that window are below shear_tol * P_target; at fixed volume (method V)
 *      the measured pressure ranged over less than stress_tol of itself,
 *   3. phi ranged over less than phi_tol in the last `window` tau (max - min
 *      over every step), and
 *   4. t >= 2 t_jam, where t_jam is the inflection point of the kinetic energy
 *      (steepest decrease of ln KE against ln t after the KE peak and t > pdamp),
 *      located while the KE is above ke_tol * P_target.
 * Every step, not every check: at drag 0 the cell rings (period ~20 tau,
 * decaying over ~10^4 tau, since contacts do not damp affine motion), and
 * samples 10 tau apart alias it: a ringing packing looked settled.  The
 * cell's shear rocking (a few % of P at drag 0, N <= 500) is not damped at
 * all, so shear is judged by its mean, which the barostat holds at zero; the
 * measured packing's own shear stress can be that large (drag damps it).
 * A check's step records the contact forces: a jammed packing is measured
 * at the step the detector judged.
 * Kinetic energy alone is not enough: some packings creep with KE ~ 1e-6 P
 * per particle for 10^7 steps while stress and phi are settled. */
#ifndef GP_JAMMING_H
#define GP_JAMMING_H

#include "job.h"

/* What the steps of one check interval did. */
typedef struct {
    double phi_lo, phi_hi;  /* range of phi */
    double pm_lo, pm_hi;    /* range of the measured pressure */
    int stress_held;        /* the diagonal stress criterion held at every step */
    double shear_sum[3];    /* sums of P_xy, P_xz, P_yz over the steps */
    int steps;
} gp_jam_interval;

typedef struct {
    gp_jamming cfg;
    double pdamp;
    int fixed_volume;       /* method V: no applied pressure; pm's range instead */
    gp_jam_interval now;    /* the interval in progress */
    gp_jam_interval last;   /* the last step alone: each interval starts with it */
    double *t, *ke;         /* one sample per check */
    gp_jam_interval *iv;    /* the interval that ended at each check */
    int n, cap;
    int peak;               /* index of the largest KE sample so far */
    double best_slope;      /* most negative d ln KE / d ln t since the peak */
    double t_jam;           /* NAN until a decrease is seen */
    /* The first check that found the stage jammed: its stage time and the
     * phi of its step (NAN before).  From then on t_jam stays: a stage held
     * on at its target (jamming.hold_time) keeps the inflection of its
     * compression, which a late avalanche's KE burst would otherwise move. */
    double t_jammed, phi_jammed;
} gp_jam_detector;

void gp_jam_init(gp_jam_detector *d, const gp_jamming *cfg, double pdamp, int fixed_volume);
void gp_jam_free(gp_jam_detector *d);

/* One step: phi, the measured pressure pm, whether the diagonal stress
 * criterion (pressure stages) holds after it, and the barostatted
 * off-diagonal stresses P_xy, P_xz, P_yz (zeros where none is barostatted).  Also once for the state a stage starts
 * from, so that a window covers its first and last step (as LAMMPS' fix
 * vector, which the validation uses, stores the setup step). */
void gp_jam_observe(gp_jam_detector *d, double phi, double pm, int stress_ok, const double shear[3]);

/* A check at stage time t (ke per particle): closes the interval and returns
 * 1 if the stage is jammed at target pressure p_target (at fixed volume, pass
 * the measured pressure), recording the first such check in t_jammed and
 * phi_jammed.  0 also when out of memory. */
int gp_jam_sample(gp_jam_detector *d, double t, double ke, double p_target);

#endif
