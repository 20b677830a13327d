/* progress.h: what granpack run shows while it runs: on a terminal one
 * status line on stderr, rewritten in place at most once a second (jobs
 * done, running, queued, failed and an ETA); elsewhere the event lines, each
 * with the counts, and every `every` seconds a progress line with the ETA
 * (for a log, as GNU parallel's --eta).  The ETA comes from the cost model
 * (cost.h, fitted to the database's done jobs as submit --dry-run is):
 * the model's seconds of the queued jobs and what is left of the running
 * ones, over the slots, and no less than the longest; it is estimated
 * again when the counts change (at most every GP_PROGRESS_ESTIMATE_SECONDS)
 * and counts down in between.  Every message of the run goes through
 * gp_progress_say, which first clears the status line, so the two never mix.
 * The counts are one grouped query of the store each time. */
#ifndef GP_RUN_PROGRESS_H
#define GP_RUN_PROGRESS_H

#include <stddef.h>
#include "store.h"

#define GP_PROGRESS_ESTIMATE_SECONDS 5.0 /* the least time between two estimates */

typedef struct {
    gp_store *store;    /* where the counts come from (NULL: none yet) */
    const char *revision; /* the solver's, whose done jobs on this host give the speed */
    double every;       /* seconds between two progress lines without a terminal; 0: none */
    double log_due;     /* monotonic time of the next progress line */
    int estimated;      /* est_* hold an estimate */
    double est_left, est_longest; /* model seconds of the work left, and of its longest job */
    long long est_pending;        /* the queued and running jobs it was made of */
    double est_at, est_cost;      /* monotonic time it was made, and how long it took */
    long long campaign; /* the run's campaign, 0 for all */
    int slots;          /* tasks the backend runs at once: the ETA's parallelism */
    int tty;            /* stderr is a terminal */
    int stopping;       /* the run stops dispatching: the line says so */
    int shown;          /* the status line is on the screen */
    double due;         /* monotonic time of the next redraw */
    long long done;     /* jobs this run finished, and their wall seconds: the ETA's pace */
    double wall;
    long long label_campaign; /* event lines: the campaign whose varying axes label_vary caches */
    unsigned long long label_vary;
} gp_progress;

typedef struct {
    long long n[GP_JOB_NSTATES], total;
} gp_progress_totals;

/* The job counts of p's campaign (all zero when the store cannot say). */
void gp_progress_count(const gp_progress *p, gp_progress_totals *t);

/* The seconds left at monotonic time `now` by the last estimate: the work
 * left over min(slots, jobs left) and no less than its longest job, minus
 * the time since; -1 without an estimate, 0 when nothing is left. */
double gp_progress_eta_seconds(const gp_progress *p, const gp_progress_totals *t, double now);

/* Makes the estimate again when due (the counts changed since the last one,
 * and GP_PROGRESS_ESTIMATE_SECONDS and twenty times its cost have passed). */
void gp_progress_estimate(gp_progress *p, const gp_progress_totals *t);

/* The time left, "H:MM:SS" or "M:SS" (gp_progress_eta_seconds, now);
 * "--" without an estimate, "0:00" when nothing is left. */
void gp_progress_eta(const gp_progress *p, const gp_progress_totals *t, char *buf, size_t len);

/* Removes the status line, if shown. */
void gp_progress_clear(gp_progress *p);

/* Redraws the status line on a terminal when it is due (or `force`);
 * elsewhere prints the progress line when it is due. */
void gp_progress_show(gp_progress *p, int force);

/* "granpack run: MESSAGE" on stderr, one line. */
void gp_progress_say(gp_progress *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* "job N (CAMPAIGN seed S) WHAT", with the counts where there is no status line. */
void gp_progress_event(gp_progress *p, long long job, const char *campaign_name, int seed,
                       const char *what);

#endif
