/* make_packing: writes N unit spheres at uniform random positions (overlaps
 * allowed) in a cube at volume fraction phi, as a LAMMPS data file.
 * usage: make_packing N PHI SEED OUT.data */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <gsl/gsl_rng.h>

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: make_packing N PHI SEED OUT.data\n");
        return 2;
    }
    int n = atoi(argv[1]);
    double phi = atof(argv[2]);
    if (n < 2 || !(phi > 0 && phi < 1)) {
        fprintf(stderr, "make_packing: need N >= 2 and 0 < PHI < 1\n");
        return 2;
    }
    double side = cbrt(n * M_PI / 6.0 / phi);
    FILE *f = fopen(argv[4], "w");
    if (!f) {
        perror(argv[4]);
        return 1;
    }
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, strtoul(argv[3], NULL, 10));
    fprintf(f, "random spheres\n\n%d atoms\n1 atom types\n\n0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n"
               "0 0 0 xy xz yz\n\nAtoms # sphere\n\n", n, side, side, side);
    for (int i = 0; i < n; i++)
        fprintf(f, "%d 1 1 %.17g %.17g %.17g %.17g\n", i + 1, 6.0 / M_PI, side * gsl_rng_uniform(rng),
                side * gsl_rng_uniform(rng), side * gsl_rng_uniform(rng));
    fprintf(f, "\nVelocities\n\n");
    for (int i = 0; i < n; i++)
        fprintf(f, "%d 0 0 0 0 0 0\n", i + 1);
    gsl_rng_free(rng);
    return fclose(f) ? 1 : 0;
}
