/* fuzz_lammps_data.c: the LAMMPS data file reader, gp_lammps_read_data
 * (solver/lammps_io.c), reading the input from a memory file.  What it
 * accepts is then wrapped into the cell (gp_sim_wrap), the first thing
 * granpack-solve --data does with it (setup), so that a file whose numbers
 * the solver cannot use is found here too. */
#include "fuzz_util.h"

#include <math.h>

#include "integrate.h"
#include "lammps_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64], err[1024];
    fuzz_file(data, size, path, sizeof path);
    gp_sim s;
    memset(&s, 0, sizeof s);
    if (gp_lammps_read_data(path, &s.box, &s.p, 1, err, sizeof err) != 0) {
        fuzz_check_error("gp_lammps_read_data", err);
        return 0;
    }
    fuzz_say("gp_lammps_read_data", "accepted");
    FUZZ_REQUIRE(s.p.n >= 1, "%d atoms", s.p.n);
    for (int i = 1; i < s.p.n; i++)
        FUZZ_REQUIRE(s.p.id[i - 1] < s.p.id[i], "atoms not in id order at %d", i);
    gp_sim_wrap(&s);
    gp_particles_free(&s.p);
    return 0;
}
