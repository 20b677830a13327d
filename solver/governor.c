/* governor.c: the thread-count rule of governor.h. */
#include "governor.h"

#include <sched.h>
#include <unistd.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "particles.h"

double gp_governor_clock(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void start_window(gp_governor *g, int threads, double seconds)
{
    if (threads != g->now)
        g->changes++;
    g->now = threads;
    g->window = seconds;
    g->busy = 0.0;
    g->steps = 0;
}

void gp_governor_init(gp_governor *g, int threads, double now)
{
    *g = (gp_governor){.mode = GP_GOVERN_ADAPT, .max = threads, .now = threads, .best = threads,
                       .window = GP_GOVERNOR_WINDOW, .interval = GP_GOVERNOR_FIRST_INTERVAL};
    /* The first try after GP_GOVERNOR_FIRST_INTERVAL: a run shorter than
     * that (a benchmark's) never tries, and costs nothing on a quiet machine;
     * one started on a loaded machine leaves its threads within a second and
     * a window (its waits are bounded: granpack_solve.c). */
    g->next_probe = now + GP_GOVERNOR_FIRST_INTERVAL;
}

void gp_governor_init_alternate(gp_governor *g, int threads, long period)
{
    *g = (gp_governor){.mode = GP_GOVERN_ALTERNATE, .max = threads, .now = threads, .best = threads,
                       .period = period > 0 ? period : 1};
}

int gp_governor_step_begin(gp_governor *g, double now)
{
    g->step_start = now;
    return g->now;
}

/* A window ended: after a try, keep the faster count (threads only when
 * GP_GOVERNOR_GAIN faster than one); otherwise, when a try is due, start it. */
static void decide(gp_governor *g, double now)
{
    const double speed = g->steps / g->busy;
    const int other = g->now == 1 ? g->max : 1;
    if (!g->probing) {
        if (now >= g->next_probe) {
            g->speed_before = speed;
            g->probing = 1;
            start_window(g, other, GP_GOVERNOR_PROBE);
        } else {
            start_window(g, g->now, GP_GOVERNOR_WINDOW);
        }
        return;
    }
    const double many = g->now == 1 ? g->speed_before : speed, one = g->now == 1 ? speed : g->speed_before;
    const int winner = many > GP_GOVERNOR_GAIN * one ? g->max : 1;
    if (winner != g->best)
        g->interval = GP_GOVERNOR_FIRST_INTERVAL;
    else
        g->interval = fmin(2.0 * g->interval, GP_GOVERNOR_MAX_INTERVAL);
    g->best = winner;
    g->probing = 0;
    g->next_probe = now + g->interval;
    start_window(g, winner, GP_GOVERNOR_WINDOW);
}

void gp_governor_step_end(gp_governor *g, double now)
{
    g->total_steps++;
    g->steps_on_one += g->now == 1;
    if (g->mode == GP_GOVERN_ALTERNATE) {
        if (g->total_steps % g->period == 0) {
            g->now = g->now == 1 ? g->max : 1;
            g->changes++;
        }
        return;
    }
    /* A clock that went backwards (it should not) counts as no time. */
    g->busy += fmax(0.0, now - g->step_start);
    g->steps++;
    if (g->busy >= g->window)
        decide(g, now);
}

int gp_governor_from_env(gp_governor *g, int threads, char *err, size_t len)
{
    const char *v = getenv("GRANPACK_GOVERNOR");
    if (v && strncmp(v, "alternate:", 10) == 0) {
        char *end;
        errno = 0;
        long period = strtol(v + 10, &end, 10);
        if (errno || end == v + 10 || *end || period < 1) {
            snprintf(err, len, "GRANPACK_GOVERNOR=%.40s: the period of alternate:K must be an integer >= 1", v);
            return -1;
        }
        gp_governor_init_alternate(g, threads, period);
        return threads > 1;
    }
    if (v && *v && strcmp(v, "adapt") != 0 && strcmp(v, "off") != 0) {
        snprintf(err, len, "GRANPACK_GOVERNOR=%.40s: must be adapt, off or alternate:K", v);
        return -1;
    }
    if (threads <= 1 || (v && strcmp(v, "off") == 0))
        return 0;
    gp_governor_init(g, threads, gp_governor_clock());
    return 1;
}

int gp_threads_auto(long n_particles, int cores)
{
    if (n_particles < GP_PARALLEL_MIN || cores < 2)
        return 1;
    long t = n_particles / GP_AUTO_PARTICLES_PER_THREAD;
    if (t > cores)
        t = cores;
    return t > GP_AUTO_MAX_THREADS ? GP_AUTO_MAX_THREADS : (int)t;
}

int gp_cores_available(void)
{
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0)
        return CPU_COUNT(&set);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}
