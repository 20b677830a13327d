/* jamming.h: deciding that a packing stage has jammed (schemas/job.schema.json,
 * `jamming`).  Every check_interval tau of stage time, after t > pdamp, a
 * stage is jammed when
 *   1. the kinetic energy per particle is below ke_tol * P_target,
 *   2. the measured stress equals the applied one within stress_tol * P_target
 *      in every barostatted diagonal component, and the barostatted
 *      off-diagonals (tri modes) are below shear_tol * P_target,
 *   3. phi changed by less than phi_tol over the last `window` tau, and
 *   4. t >= 2 t_jam, where t_jam is the inflection point of the kinetic energy
 *      (steepest decrease of ln KE against ln t after the KE peak and t > pdamp).
 * Kinetic energy alone is not enough: some packings creep with KE ~ 1e-6 P
 * per particle for 10^7 steps while stress and phi are settled. */
#ifndef GP_JAMMING_H
#define GP_JAMMING_H

#include "job.h"

typedef struct {
    gp_jamming cfg;
    double pdamp;
    double *t, *ke, *phi, *pm; /* samples, one per check (pm: measured pressure) */
    int n, cap;
    int peak;               /* index of the largest KE sample so far */
    double best_slope;      /* most negative d ln KE / d ln t since the peak */
    double t_jam;           /* NAN until a decrease is seen */
} gp_jam_detector;

void gp_jam_init(gp_jam_detector *d, const gp_jamming *cfg, double pdamp);
void gp_jam_free(gp_jam_detector *d);

/* Adds a sample at stage time t (ke per particle, phi, measured pressure pm)
 * and returns 1 if the stage is jammed at target pressure p_target, given
 * whether the stress criterion holds now.  0 also when out of memory. */
int gp_jam_sample(gp_jam_detector *d, double t, double ke, double phi, double pm, double p_target,
                  int stress_ok);

/* Stress criterion at fixed volume (method V), where no pressure is applied,
 * for a sample about to be added: pm differs from the measured pressure a
 * window earlier by less than stress_tol pm. */
int gp_jam_pressure_settled(const gp_jam_detector *d, double pm);

#endif
