/* analyze_packing.c: phi and Z of a packing stored as a LAMMPS data file,
 * with granpack's analysis (docs/physics.md section 6), so that packings made by
 * lmp and by granpack-solve are measured by the same code.
 *
 *   analyze_packing DATA MU [Z_MIN]
 *
 * Contacts are the pairs closer than R_i + R_j (nearest periodic image; the
 * cell is at least twice a diameter thick in a jammed packing of N >= 100).
 * Z_MIN defaults to the job default: 2 with friction above 0.01, else 4.
 * Prints one JSON object: n, phi, z, z_all, rattler_fraction, contacts. */
#include <stdio.h>
#include <stdlib.h>

#include "analysis.h"
#include "box.h"
#include "lammps_io.h"
#include "particles.h"

int main(int argc, char **argv)
{
    if (argc < 3 || argc > 4) {
        fprintf(stderr, "usage: analyze_packing DATA MU [Z_MIN]\n");
        return 2;
    }
    double mu = atof(argv[2]);
    int z_min = argc == 4 ? atoi(argv[3]) : (mu > 0.01 ? 2 : 4);
    gp_box box;
    gp_particles p;
    char err[256];
    if (gp_lammps_read_data(argv[1], &box, &p, 1, err, sizeof err)) {
        fprintf(stderr, "analyze_packing: %s: %s\n", argv[1], err);
        return 2;
    }
    size_t cap = 16 * (size_t)p.n, nc = 0;
    gp_contact_force *c = malloc(cap * sizeof *c);
    for (int i = 0; c && i < p.n; i++)
        for (int j = i + 1; j < p.n; j++) {
            double d[3] = {p.x[j] - p.x[i], p.y[j] - p.y[i], p.z[j] - p.z[i]};
            gp_box_min_image(&box, d);
            double rsum = p.radius[i] + p.radius[j];
            if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] >= rsum * rsum)
                continue;
            if (nc == cap && !(c = realloc(c, (cap *= 2) * sizeof *c)))
                break;
            c[nc++] = (gp_contact_force){i, j, 1.0, 0.0};
        }
    gp_contact_stats st;
    if (!c || gp_analysis_contacts(p.n, c, nc, mu, z_min, 1e-9, &st)) {
        fprintf(stderr, "analyze_packing: out of memory\n");
        return 1;
    }
    printf("{\"n\": %d, \"phi\": %.17g, \"z\": %.17g, \"z_all\": %.17g, \"rattler_fraction\": %.17g, "
           "\"contacts\": %d}\n",
           p.n, gp_analysis_phi(p.radius, p.n, gp_box_volume(&box)), st.z, st.z_all, st.rattler_fraction,
           st.n_contacts);
    free(c);
    gp_particles_free(&p);
    return 0;
}
