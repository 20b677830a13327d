/* vm_probe: how this machine runs two threads of one process right now,
 * for reading the two-thread rows of make bench (docs/benchmarks.md, "Two
 * threads").  On the 2-core VM of the benchmarks the same solver run is
 * 1.6 times or 1.9 times as fast on two threads as on one depending on the
 * minute, and the difference lies in the VM: a cache line passing between
 * its two CPUs costs several times more in the slow minutes, and for other
 * minutes one of its CPUs runs at part speed.  This program measures both
 * with no solver in it.
 *
 * Each thread streams its own half of FIELDS arrays of N doubles, as the
 * time step's passes stream theirs (x[i] += c y[i] along the arrays), each
 * pass one fork-join.  Timed: one thread alone on each of the first two
 * CPUs this process may use, then two threads, one on each; the time is
 * per particle of a thread's own work (its busy time, not the fork-join).
 * The ratio, two threads' time over one thread's on the same CPU (the mean
 * of the two CPUs), is near 1.0 when the two CPUs work as two machines and
 * 1.1-1.3 in the slow minutes.
 *
 * usage: vm_probe [PASSES]   (default 2000: about a second) */
#include <omp.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

enum { N = 32000, FIELDS = 24 };

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The calling thread onto `cpu` (-1: left where it is); 0, or -1. */
static int pin(int cpu)
{
    if (cpu < 0)
        return 0;
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return sched_setaffinity(0, sizeof set, &set);
}

/* Nanoseconds per particle of each thread's own streaming on `threads`
 * threads, thread t on cpus[t], into ns[t]. */
static void per_particle(double *a, int threads, const int *cpus, int passes, double *ns)
{
    double busy[2] = {0.0, 0.0};
#pragma omp parallel num_threads(threads)
    pin(cpus[omp_get_thread_num()]);
    for (int s = 0; s < passes; s++) {
#pragma omp parallel num_threads(threads)
        {
            const int t = omp_get_thread_num(), i0 = N * t / threads, i1 = N * (t + 1) / threads;
            const double start = now();
            for (int f = 0; f + 1 < FIELDS; f++) {
                double *x = a + (size_t)f * N;
                const double *y = a + (size_t)(f + 1) * N;
                for (int i = i0; i < i1; i++)
                    x[i] += 1e-9 * y[i];
            }
            busy[t] += now() - start;
        }
    }
    for (int t = 0; t < threads; t++)
        ns[t] = 1e9 * busy[t] / passes / (N / threads);
}

int main(int argc, char **argv)
{
    static const char usage[] = "usage: vm_probe [PASSES]   (1..1000000, default 2000)\n";
    if (argc == 2 && strcmp(argv[1], "--help") == 0) {
        fputs(usage, stdout);
        return 0;
    }
    const int passes = argc > 1 ? atoi(argv[1]) : 2000;
    if (argc > 2 || passes < 1 || passes > 1000000) {
        fputs(usage, stderr);
        return 2;
    }
    /* The first two CPUs this process may run on (taskset), or none pinned. */
    int cpus[2] = {-1, -1}, found = 0;
    cpu_set_t allowed;
    if (sched_getaffinity(0, sizeof allowed, &allowed) == 0)
        for (int c = 0; c < CPU_SETSIZE && found < 2; c++)
            if (CPU_ISSET(c, &allowed))
                cpus[found++] = c;
    if (found < 2) {
        printf("vm probe: one CPU: nothing to measure\n");
        return 0;
    }
    double *a = malloc(sizeof(double) * N * FIELDS);
    if (!a) {
        fprintf(stderr, "vm_probe: out of memory\n");
        return 1;
    }
    for (int i = 0; i < N * FIELDS; i++)
        a[i] = 1e-9 * i;
    double one[2], two[2], warm[2];
    per_particle(a, 2, cpus, passes / 10 + 1, warm); /* the threads started, the pages touched */
    per_particle(a, 1, &cpus[0], passes, &one[0]);
    per_particle(a, 1, &cpus[1], passes, &one[1]);
    per_particle(a, 2, cpus, passes, two);
    printf("vm probe: one thread streams at %.2f ns a particle on CPU %d, %.2f on CPU %d; two threads of one "
           "process at %.2f and %.2f: ratio %.2f (near 1.0: the CPUs work as two; 1.1 or more: two threads "
           "gain less)\n",
           one[0], cpus[0], one[1], cpus[1], two[0], two[1], 0.5 * (two[0] / one[0] + two[1] / one[1]));
    free(a);
    return 0;
}
