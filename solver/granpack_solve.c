/* granpack_solve.c: main of granpack-solve.  Dispatches between the job
 * mode (one job JSON in, one result JSON out) and the validation mode
 * (a LAMMPS data file in, dump and thermo out). */
#include <stdio.h>
#include <string.h>

#include "job_run.h"
#include "validate_run.h"
#include "version.h"

static void usage(FILE *out)
{
    fprintf(out,
            "usage: granpack-solve JOB.json [-o RESULT.json] [--checkpoint FILE [--checkpoint-interval S]]\n"
            "       granpack-solve --data FILE --steps N [options]   (validation mode)\n"
            "       granpack-solve --help | --version\n\n"
            "Job mode: runs one packing job (schemas/job.schema.json) and writes its result\n"
            "(schemas/result.schema.json) to RESULT.json atomically, or to stdout.  Exit 0: every\n"
            "state jammed; 1: runtime failure (result has status \"error\"); 2: bad job or usage;\n"
            "75: stopped by SIGTERM/SIGINT.\n"
            "With --checkpoint, the full state is written to FILE atomically every S seconds of\n"
            "wall time (default 300) and when stopped; started again with the same arguments, the\n"
            "run continues from FILE and gives the same result bit for bit.  FILE is removed once\n"
            "the result is written.\n\n");
    gp_validate_usage(out);
}

int main(int argc, char **argv)
{
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--help") == 0 || strcmp(argv[k], "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(argv[k], "--version") == 0) {
            puts(GP_SOLVER_VERSION);
            return 0;
        }
        if (strcmp(argv[k], "--data") == 0)
            return gp_validate_main(argc, argv);
    }
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    return gp_job_main(argc, argv);
}
