/* sim_fixture.h: small simulations built in code for the physics tests. */
#ifndef GP_TEST_SIM_FIXTURE_H
#define GP_TEST_SIM_FIXTURE_H

#include "integrate.h"

/* n unit spheres (d = 1, m = 1) in a fixed cubic box of side `side` at the
 * origin, contact law kn = kt = 1 with the given damping and friction, no
 * barostat; positions and velocities zero (the caller sets them). */
void gp_test_sim_init(gp_sim *s, int n, double side, double gamma, double mu, double dt);

/* Reads the LAMMPS data file at path into *box and *p (zeroed first);
 * fails the calling test, printing the reader's message, when it refuses
 * the file. */
void gp_test_read_data(const char *path, gp_box *box, gp_particles *p);

/* Largest |total momentum component|. */
double gp_test_momentum(const gp_sim *s);

/* Kinetic (translational + rotational) plus elastic energy 0.5 kn delta^2. */
double gp_test_total_energy(const gp_sim *s);

#endif
