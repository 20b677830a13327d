/* governor.h: how many of its threads a job's time step uses, step by step.
 *
 * The time step gives the same numbers bit for bit on any thread count
 * (integrate.h), so a run may change its count between any two steps.  That
 * matters on a machine whose cores are taken by other work: the step's
 * threads meet at several fork-joins per step, and a thread the kernel has
 * descheduled keeps the others waiting, so two threads can run several times
 * slower than one.  The governor times the steps (their own time only, not
 * the output between them) in windows of GP_GOVERNOR_WINDOW seconds, runs the
 * faster of its two candidates, one thread and all of the run's, and now and
 * then tries the other for a short window (GP_GOVERNOR_PROBE): first after
 * GP_GOVERNOR_FIRST_INTERVAL seconds, then at intervals doubling from there
 * up to GP_GOVERNOR_MAX_INTERVAL while it keeps losing,
 * and from the first interval again when it wins.  Each try is compared with
 * the window just before it, so the physics (the step's cost grows as a
 * packing densifies) is the same in both.  A change costs no rebuild: the
 * near list keeps the layout of the most threads, which a team of one walks
 * part by part (force.h).  On a quiet machine this costs well under 1 % (a
 * window of 0.02 s on one thread every 16 s); on a loaded one a run falls
 * back to one thread within a window and returns to its threads within an
 * interval of the cores freeing up.  docs/design.md ("Threads") says why,
 * and docs/benchmarks.md what it costs.
 *
 * Times are passed in (seconds of a monotonic clock), so that the rule is
 * tested with times chosen by the test. */
#ifndef GP_GOVERNOR_H
#define GP_GOVERNOR_H

#include <stddef.h>
#include "gp_threads.h" /* threads "auto", the rule the scheduler applies too */

#define GP_GOVERNOR_WINDOW 0.2          /* s of steps between decisions */
#define GP_GOVERNOR_PROBE 0.02          /* s of steps of a try of the other count */
#define GP_GOVERNOR_FIRST_INTERVAL 1.0  /* s before the first try, and after a change */
#define GP_GOVERNOR_MAX_INTERVAL 16.0   /* s between tries, at most */
#define GP_GOVERNOR_GAIN 1.05           /* threads are kept only when this much faster */

typedef enum {
    GP_GOVERN_ADAPT,     /* the rule above */
    GP_GOVERN_ALTERNATE, /* tests: one thread and all, alternately, every `period` steps */
} gp_governor_mode;

typedef struct {
    gp_governor_mode mode;
    int max;             /* the run's threads (> 1) */
    int now;             /* threads of the next step */
    int best;            /* the count that won the last comparison */
    int probing;         /* the window being timed tries the other count */
    long period;         /* GP_GOVERN_ALTERNATE: steps between changes */
    double window;       /* s of steps the current window lasts */
    double busy;         /* s of steps timed in the current window */
    long steps;          /* steps timed in the current window */
    double speed_before; /* steps/s of the window before the try */
    double next_probe;   /* clock time of the next try */
    double interval;     /* between tries now */
    double step_start;   /* clock time the step being timed began */
    long changes;        /* how many times the count changed */
    long total_steps, steps_on_one;
} gp_governor;

/* A governor of `threads` threads, starting on all of them at clock time
 * `now`. */
void gp_governor_init(gp_governor *g, int threads, double now);

/* The test schedule: `threads` and 1 alternately, `period` steps each. */
void gp_governor_init_alternate(gp_governor *g, int threads, long period);

/* The threads the step about to start at clock time `now` runs on. */
int gp_governor_step_begin(gp_governor *g, double now);

/* The step that began at gp_governor_step_begin ended at clock time `now`. */
void gp_governor_step_end(gp_governor *g, double now);

/* The governor a run of `threads` threads gets from $GRANPACK_GOVERNOR:
 * unset or "adapt", the rule above; "off", none (the threads as given);
 * "alternate:K", the test schedule of period K steps.  Returns 1 with *g set
 * when the run is governed, 0 when not (also for one thread), -1 with a
 * message in err when the variable is not one of these. */
int gp_governor_from_env(gp_governor *g, int threads, char *err, size_t len);

/* A monotonic clock in seconds, for the callers. */
double gp_governor_clock(void);

#endif
