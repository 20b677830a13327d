/* runner.h: the runner of granpack run: claims queued jobs of a campaign
 * (or all) while its backend has room, starts each as a solver task, renews
 * the leases on a heartbeat, records how each attempt ended (the outcome is
 * run/outcome.h's) and stops at the first SIGINT, SIGTERM or SIGHUP: local
 * solvers are asked to checkpoint and are requeued, Slurm tasks are left
 * running.  cli/run.c fills a gp_runner (the store open, the backend made)
 * and calls gp_runner_loop. */
#ifndef GP_RUN_RUNNER_H
#define GP_RUN_RUNNER_H

#include <limits.h>
#include <stddef.h>
#include "store.h"
#include "backend.h"
#include "progress.h"
#include "slurm.h"

struct gp_runner_slot;

/* The caller sets store, be, self, campaign, work, outputs, via and max_time (Slurm),
 * lease, heartbeat_due, notify, solver_revision and progress (its store,
 * slots and tty) before gp_runner_loop; the rest starts zeroed and is the
 * runner's. */
typedef struct {
    gp_store *store;
    gp_backend *be;
    gp_owner self;
    long long campaign;
    char work[PATH_MAX - 256]; /* room for the job file names below it */
    char outputs[PATH_MAX - 256]; /* DB.outputs, absolute: the files a campaign's `output`
                                     asks for (outputs.h) */
    char via[GP_SLURM_VIA_LEN]; /* Slurm: "sbatch" or the slurmrestd URL */
    double max_time;           /* Slurm: the partition's MaxTime in seconds, 0 for none */
    double lease, heartbeat_due;
    struct gp_runner_slot *slots; /* the jobs running, one each */
    int n_slots, cap_slots;
    int stopping;
    int fatal;                 /* an error that ends the run (exit 1) */
    gp_progress progress;      /* the status line; its done and wall: this run's done jobs */
    long long failed_here;     /* failed attempts of this run */
    long long failed_for_good; /* jobs this run's attempts left failed (no attempts left) */
    double start_mono;
    const char *notify;        /* webhook URL, or NULL */
    long long *touched;        /* campaigns with an attempt recorded by this run */
    size_t n_touched;
    char solver_revision[256]; /* the solver's --version revision, "" when unknown */
    int threads_override;      /* run --threads: every job's threads, GP_CAMPAIGN_THREADS_AUTO
                                  for auto; -1: the campaigns' own */
    int auto_cores;            /* the cores "auto" may give one job when the backend has no
                                  core budget (Slurm) */
} gp_runner;

/* Installs the signal handlers and the wake pipe a backend's wait() also
 * watches (gp_runner_wake_fd).  Returns 0, or -1 (errno set). */
int gp_runner_signals(void);
int gp_runner_wake_fd(void);

/* The first SIGINT, SIGTERM or SIGHUP caught, 0 for none. */
int gp_runner_signal(void);

/* The Slurm backend's journal: each array enters the database before
 * sbatch sees it (gp_store_slurm_submitting). */
gp_slurm_journal gp_runner_journal(gp_runner *r);

/* Re-attaches to the Slurm tasks of jobs whose runner is gone.  Returns 0,
 * or -1 on a database error (said). */
int gp_runner_adopt(gp_runner *r);

/* Runs until nothing is left to claim and nothing runs, or a signal came
 * (Slurm: or a submission failed, r->fatal).  Returns 0, or -1 on an error
 * that ends the run (said). */
int gp_runner_loop(gp_runner *r);

/* With r->notify: one message per campaign this run recorded an attempt
 * of that has nothing queued or running any more. */
void gp_runner_notify_finished(gp_runner *r);

/* Frees the slots and lists; the store and backend are the caller's. */
void gp_runner_free(gp_runner *r);

#endif
