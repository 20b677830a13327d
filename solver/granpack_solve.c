/* granpack_solve.c: main of granpack-solve.  Dispatches between the job
 * mode (one job JSON in, one result JSON out) and the validation mode
 * (a LAMMPS data file in, dump and thermo out). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "exit_codes.h"
#include "isa.h"
#include "job_run.h"
#include "provenance.h"
#include "validate_run.h"
#include "version.h"

static void usage(FILE *out)
{
    fprintf(out,
            "usage: granpack-solve JOB.json [-o RESULT.json] [--checkpoint FILE [--checkpoint-interval S]]\n"
            "                      [--threads N] [--deadline S]\n"
            "       granpack-solve --data FILE --steps N [options]   (validation mode)\n"
            "       granpack-solve --help | --version\n\n"
            "Job mode: runs one packing job (schemas/job.schema.json) and writes its result\n"
            "(schemas/result.schema.json) to RESULT.json atomically, or to stdout.  Exit 0: every\n"
            "state jammed; 1: runtime failure that another run may not repeat (result has status\n"
            "\"error\": out of memory, an output the job asks for that cannot be written); 3: a\n"
            "failure every run of the job repeats (result has status \"error\": a stage that did\n"
            "not jam within max_time, a non-finite state, a cell too thin); 2: bad job or usage (also a job\n"
            "or file past a limit of common/gp_limits.h); 75: stopped by SIGTERM/SIGINT or at\n"
            "the deadline (checkpointed; run again to continue).\n"
            "With --checkpoint, the full state is written to FILE atomically every S seconds of\n"
            "wall time (default 300) and when stopped; started again with the same arguments (or\n"
            "another --threads), the run continues from FILE and gives the same result bit for\n"
            "bit.  FILE is removed once the result is written.  An existing FILE that is\n"
            "no granpack checkpoint (a typo naming another file) is refused, exit 2, and left\n"
            "alone; one that is granpack's but damaged is replaced (the job starts afresh).\n"
            "The job, RESULT.json and FILE must be three files, RESULT.json and FILE not\n"
            "directories and in writable directories (checked before the run, exit 2).\n"
            "After each checkpoint,\n"
            "FILE.progress says \"steps N\" (the steps FILE holds) and \"wall_seconds W\" (of the\n"
            "job so far): how a scheduler sees that a run got further.\n"
            "--deadline S (seconds > 0 from the start) or $GRANPACK_DEADLINE (a Unix time; with\n"
            "both, the earlier) is when this run's time is up, as a batch system's time limit:\n"
            "with --checkpoint, the run checkpoints and exits 75 a margin before it: 2 %% of\n"
            "the time given, at least 5 s but at most a tenth of it.  --deadline needs --checkpoint;\n"
            "$GRANPACK_DEADLINE is ignored without one.\n"
            "--threads N (1..256, or auto) sets the threads of the time step; without it the\n"
            "job's \"threads\" field, else $GRANPACK_THREADS, else 1.  auto: one below 2048\n"
            "particles, else one per 1024 particles, at most 8 and at most the cores this\n"
            "process may run on.  An execution setting: the numbers of a result do not depend\n"
            "on it, the job echo and the checkpoint's job key leave it out (a checkpoint\n"
            "resumes under any count), and the result records the count used as \"threads\".\n"
            "On T > 1 threads the run times its steps and runs on one thread while that is\n"
            "faster (other work holds the cores), trying T again now and then; the numbers\n"
            "are the same either way.  GRANPACK_GOVERNOR=off keeps T throughout.  Unless\n"
            "OMP_WAIT_POLICY or GOMP_SPINCOUNT is set, waiting threads spin briefly\n"
            "(GOMP_SPINCOUNT=10000) before they sleep.\n"
            "The force kernel takes the fastest instruction-set path this CPU has (scalar,\n"
            "avx2, avx512; --version names it); GRANPACK_ISA=scalar|avx2|avx512 forces one.\n"
            "Every path gives the same numbers bit for bit.\n\n");
    gp_validate_usage(out);
}

static void version(void)
{
    printf("%s\nrevision: %s\ncompiler: %s (%s)\nkernel path: %s (this CPU can run:", GP_SOLVER_VERSION,
           gp_provenance_revision(), gp_provenance_compiler(), gp_provenance_flags(),
           gp_isa_name(gp_isa_active()));
    for (int k = 0; k < GP_ISA_COUNT; k++)
        if (gp_isa_supported((gp_isa)k))
            printf(" %s", gp_isa_name((gp_isa)k));
    printf(")\n");
}

/* OpenMP's wait at the step's fork-joins.  libgomp reads it from the
 * environment as it is loaded, before main, and by default spins about
 * 300000 times (milliseconds) before it sleeps: on a machine whose cores are
 * busy, a thread spinning for a descheduled one made two threads up to 90x
 * slower than one.  Unless the user chose a policy, the program runs itself
 * again with a spin of GP_SPIN_COUNT, about 0.1-0.4 ms: as fast as the
 * default on a quiet machine (docs/benchmarks.md), since the step's serial
 * gaps between regions are shorter, and the governor (governor.h) handles
 * the rest.  If the exec fails the run goes on with libgomp's default. */
#define GP_SPIN_COUNT "10000"

static void bound_the_spin(char **argv)
{
    if (getenv("OMP_WAIT_POLICY") || getenv("GOMP_SPINCOUNT"))
        return;
    if (setenv("GOMP_SPINCOUNT", GP_SPIN_COUNT, 1) == 0)
        execv("/proc/self/exe", argv);
}

int main(int argc, char **argv)
{
    char err[128];
    bound_the_spin(argv);
    if (gp_isa_check_env(err, sizeof err)) {
        fprintf(stderr, "granpack-solve: %s\n", err);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--help") == 0 || strcmp(argv[k], "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(argv[k], "--version") == 0) {
            version();
            return 0;
        }
        if (strcmp(argv[k], "--data") == 0)
            return gp_validate_main(argc, argv);
    }
    if (argc < 2) {
        usage(stderr);
        return GP_SOLVE_EXIT_BAD_JOB;
    }
    return gp_job_main(argc, argv);
}
