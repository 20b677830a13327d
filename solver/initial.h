/* initial.h: the dilute initial state of a packing job (docs/physics.md
 * section 5): N unit spheres at volume fraction phi0 in a cube, placed
 * without overlaps (random sequential addition) or uniformly at random
 * with overlaps (as LAMMPS create_atoms random), and zero velocities or
 * Gaussian translational velocities scaled exactly to a kinetic energy per
 * particle or a kinetic pressure, with zero net momentum.  Everything is
 * drawn from the job's seed. */
#ifndef GP_INITIAL_H
#define GP_INITIAL_H

#include <gsl/gsl_rng.h>

#include "integrate.h"
#include "job.h"

/* A generator seeded from the job seed (every seed its own stream). */
gsl_rng *gp_initial_rng(unsigned long seed);

/* Allocates and places the particles and sets the box.  Returns 0, or -1
 * with a one-line reason in err (out of memory, no room to place). */
int gp_initial_state(gp_sim *s, const gp_job *job, gsl_rng *rng, char *err, size_t errlen);

/* Draws Gaussian velocities with zero mean, scaled so that the
 * translational kinetic energy is exactly `total_ke` (to roundoff). */
void gp_initial_velocities(gp_particles *p, double total_ke, gsl_rng *rng);

#endif
