/* queue/store.h: the campaign queue in SQLite.  Every job is a row of
 * `jobs` in one of the states of gp_job_state, and every run of it a row of
 * `attempts` with one of the outcomes of gp_outcome; the enum names are the
 * stored strings (GP_JOB_QUEUED is 'queued', GP_OUTCOME_FAILED_FOR_GOOD is
 * 'failed_for_good'), gp_store_state_name and gp_store_outcome_name print them.
 * A running job is leased to one owner (host + pid) until an expiry its
 * runner renews.
 *
 * The job's states and the function that makes each move:
 *
 *   (none)  -> queued     gp_store_submit: a new job of a campaign
 *   queued  -> running    gp_store_claim (a local runner), also the Slurm
 *                         backend's claim before it submits the task
 *   running -> running    gp_store_renew, gp_store_renew_all (the lease);
 *                         gp_store_slurm_adopt (a new owner of a task in
 *                         flight)
 *   running -> done       gp_store_finish, outcome done (its result and
 *                         states stored in the same transaction)
 *   running -> queued     gp_store_finish, outcome interrupted or continued,
 *                         or failed while attempts remain (failures + 1)
 *   running -> failed     gp_store_finish, outcome failed at max_attempts,
 *                         rejected, failed_for_good or out_of_time
 *   running -> queued     gp_store_reclaim (in gp_store_claim too): its
 *                         owner is gone, attempt 'abandoned', not a failure
 *   queued, running -> cancelled   gp_store_cancel
 *   failed, cancelled -> queued    gp_store_retry (failures back to 0)
 *   done -> queued        gp_store_retry_stale (the done attempt becomes
 *                         'stale'), gp_store_retry_done ('rerun'): the
 *                         result moves to that attempt, the states go
 *
 * Outcomes only gp_store_finish writes are done, interrupted, continued,
 * failed, rejected, failed_for_good, out_of_time; 'abandoned' is written by
 * the reclaim, 'stale' and 'rerun' by the requeues of done jobs (they
 * rewrite the done attempt).  No other move exists: a done job never fails,
 * a cancelled one never runs until retried.
 *
 * Promises: a job is claimed by one owner at a time (claims are one
 * IMMEDIATE transaction); an attempt's outcome, its result and the job's new
 * state are written in one transaction, and only by the job's current owner,
 * so a job is done at most once and a crash at any moment leaves either the
 * old state or the new one.  All SQL goes through prepared statements; the
 * database is in WAL mode with a busy timeout. */
#ifndef GP_STORE_H
#define GP_STORE_H

#include <stddef.h>
#include "campaign.h"
#include "gp_limits.h"
#include "result.h" /* gp_state_row */

typedef struct gp_store gp_store;

#define GP_STORE_CREATE 1   /* create the database file when it does not exist */
#define GP_STORE_READONLY 2 /* only read (status, table, export, report): opened read-only, no
                               schema set-up, so it works on a read-only filesystem; a database
                               of an older schema is still migrated, which needs write access */
#define GP_STORE_BUSY_TIMEOUT_MS 30000
#define GP_STORE_VIA_LEN (GP_LIMIT_STRING_CHARS + 1) /* a Slurm task's `via` and NUL (run/slurm.h) */

typedef enum { GP_JOB_QUEUED, GP_JOB_RUNNING, GP_JOB_DONE, GP_JOB_FAILED, GP_JOB_CANCELLED,
               GP_JOB_NSTATES } gp_job_state;

const char *gp_store_state_name(gp_job_state s);

/* Opens (and with GP_STORE_CREATE creates) the database at path.  Returns 0,
 * or -1 with one line in err. */
int gp_store_open(const char *path, int flags, gp_store **out, char *err, size_t errlen);

void gp_store_close(gp_store *s);

/* The last error of s, as one line. */
const char *gp_store_errmsg(const gp_store *s);

/* Inserts the campaign (by name; a known name is updated) and those of its
 * points and jobs the database does not hold yet, in one transaction.  The
 * scheduler fields (max_attempts, time_limit, task_time_limit, threads) are the campaign's
 * row, not its jobs': changing only them adds and changes no job or point.
 * Returns 0, -1 on a database error, or GP_STORE_TOO_LARGE (nothing
 * written) when the campaign would then hold more than
 * GP_LIMIT_CAMPAIGN_JOBS jobs. */
#define GP_STORE_TOO_LARGE (-2)
int gp_store_submit(gp_store *s, const gp_campaign *c, const char *source, long long *campaign_id,
                    size_t *n_new, size_t *n_total);

/* As gp_store_submit, but unless `extend` is set a campaign whose name is
 * known with other content (its canonical spec differs in more than the
 * scheduler fields, spec_diff.h) is refused: nothing is written (the
 * transaction is rolled back before any write) and GP_STORE_CHANGED is
 * returned with the stored spec in *stored_spec (a new string, free(); when
 * stored_spec is not NULL).  Every accepted submission whose canonical text
 * differs from the campaign's last version is recorded as a new version
 * (campaign_versions, schema version 7); gp_store_submit is this with
 * extend set. */
#define GP_STORE_CHANGED (-3)
/* With `extend`, a file that does not expand to every job the campaign holds
 * (a point or seed left out, a fixed field changed) is refused the same way:
 * nothing written, GP_STORE_DROPS, the stored spec in *stored_spec.  So the
 * stored text, the newest accepted file, describes every job. */
#define GP_STORE_DROPS (-4)
int gp_store_submit_checked(gp_store *s, const gp_campaign *c, const char *source, int extend,
                            char **stored_spec, long long *campaign_id, size_t *n_new, size_t *n_total);

/* The submitted versions of campaign `id`, oldest first (schema version 7):
 * strings live until the callback returns.  Returns 0, the callback's
 * non-zero value, or -1. */
typedef struct {
    int version;
    const char *source, *spec;
    double submitted;
    long long n_jobs, n_new; /* jobs the file expanded to; how many of them were new */
} gp_campaign_version_row;
int gp_store_each_version(gp_store *s, long long id, int (*fn)(const gp_campaign_version_row *, void *),
                          void *arg);

/* The key and state of every job of campaign `id`, in key order. */
int gp_store_each_job_key(gp_store *s, long long id,
                          int (*fn)(const char *key, const char *state, void *), void *arg);

/* What the dry run's cost estimate (cost.h) reads from the done jobs of the
 * whole database (all campaigns): each done job whose result reports
 * positive steps and wall_seconds, with its job JSON, threads (1 when the
 * result names none) and the revision and host of its provenance ("" when
 * absent), in job id order.  Strings live until the callback returns.
 * Returns 0, the callback's non-zero value, or -1. */
typedef struct {
    const char *job_json, *revision, *host;
    double steps, wall_seconds;
    int threads;
} gp_cost_row;
int gp_store_each_cost_job(gp_store *s, int (*fn)(const gp_cost_row *, void *), void *arg);

/* The queued and running jobs of campaign `campaign` (0: all), in id order,
 * for the ETA of granpack run and its Slurm dry run: the job JSON, the
 * campaign's threads and task time limit (task_time_limit, else
 * time_limit), and for a running job when it started (epoch seconds; 0 for
 * a queued one). */
typedef struct {
    long long id, campaign;
    const char *key, *job_json;
    int threads, running;
    double started, task_limit;
} gp_pending_row;
int gp_store_each_pending_job(gp_store *s, long long campaign, int (*fn)(const gp_pending_row *, void *),
                              void *arg);

/* The job's canonical JSON (what its solver was given) into *json (free()).
 * Returns 0, or -1 when there is no such job. */
int gp_store_job_json(gp_store *s, long long job, char **json);

/* Finds a campaign by its name exactly, else by an id written as digits
 * only ("3": gp_util_parse_id).  Returns 0, or -1 when unknown. */
int gp_store_find_campaign(gp_store *s, const char *id_or_name, long long *id);

/* A runner as a lease owner: its host name and PID, and the instance that
 * tells apart processes of one host name: "BOOT PIDNS START", the kernel's
 * boot id, the PID namespace (readlink /proc/self/ns/pid) and the PID's start
 * time in clock ticks since boot (field 22 of /proc/PID/stat).  Containers
 * share a host name and reuse PIDs; only a runner whose boot and PID
 * namespace are this process's can see whether that PID is still it. */
typedef struct {
    char host[256];
    long pid;
    char instance[192];
} gp_owner;

/* The calling process as a lease owner. */
void gp_store_owner_self(gp_owner *o);

/* Process `pid` of this boot and PID namespace as a lease owner named
 * `host` (its start time read now; 0 when it does not exist). */
void gp_store_owner_of(gp_owner *o, const char *host, long pid);

typedef struct {
    long long id, campaign;
    char key[65];
    char campaign_name[128];
    char *job_json; /* free with free() */
    int seed, failures, max_attempts;
    double time_limit;
    int threads;    /* the campaign's solver threads at the claim */
} gp_claim;

/* Returns leases that expired, or that belong to a process gone from this
 * boot and PID namespace (the PID ended or now is another process: its start
 * time differs), to the queue; a runner of another boot or namespace, even
 * of this host name, keeps its lease until it expires.  Returns the number reclaimed, or -1. */
int gp_store_reclaim(gp_store *s, const gp_owner *self, double now);

/* Visits, in id order, the running jobs (of `campaign`, all when 0) that
 * gp_store_reclaim would requeue at `now`: their runner is gone (its lease
 * expired, or it was a process of this host that is no more), with why.
 * Reads only.  A callback returning non-zero stops the walk and is returned;
 * -1 is a database error. */
int gp_store_each_lost(gp_store *s, long long campaign, const gp_owner *self, double now,
                       int (*fn)(long long job, long long campaign, const char *why, void *), void *arg);

/* Atomically reclaims dead leases, then takes the next queued job (of
 * `campaign`, or any when 0) whose campaign's threads are at most
 * max_threads (any when 0: the free cores of a local runner) for `self`
 * until now + lease_seconds.  Returns 1 with *c filled, 0 when nothing
 * (that fits) is queued, -1 on error. */
int gp_store_claim(gp_store *s, long long campaign, const gp_owner *self, double now,
                   double lease_seconds, int max_threads, gp_claim *c);

/* The most threads a queued job of `campaign` (all when 0) asks for, and
 * its campaign's name (into name[len]); 0 and "" when none is queued.
 * Returns 0 or -1. */
int gp_store_max_threads(gp_store *s, long long campaign, int *threads, char *name, size_t len);

/* Extends the lease of a job to `expires`.  Returns 1 when the job is still
 * running under self, 0 when it is not (cancelled or reclaimed), -1 on error. */
int gp_store_renew(gp_store *s, long long job, const gp_owner *self, double expires);

/* Extends the lease of every job self holds to `expires`, in one
 * transaction, and lists those jobs in ascending id order (*ids: a new
 * array, free()): a job a runner believes it runs and that is not listed was
 * cancelled or reclaimed. */
int gp_store_renew_all(gp_store *s, const gp_owner *self, double expires, long long **ids,
                       size_t *n);

/* An attempt's outcome (attempts.outcome; the head of this file says who
 * writes each). */
typedef enum {
    GP_OUTCOME_DONE,      /* result stored, job done */
    GP_OUTCOME_INTERRUPTED, /* checkpointed and stopped: back to the queue, not a failure */
    GP_OUTCOME_FAILED,    /* counts against max_attempts, requeued while attempts remain */
    GP_OUTCOME_REJECTED,  /* the solver rejected the job: failed, no retry */
    GP_OUTCOME_FAILED_FOR_GOOD,   /* failed in a way every run repeats (the solver's exit 3: did not jam
                             within max_time, ...): failed, no retry */
    GP_OUTCOME_CONTINUED, /* stopped at its task's time limit after a newer checkpoint: back to
                             the queue to go on (the next task of a chain), not a failure */
    GP_OUTCOME_OUT_OF_TIME, /* the job's wall time, its attempts summed, reached the campaign's
                               time_limit: failed, no retry */
    GP_OUTCOME_ABANDONED, /* its runner was gone (gp_store_reclaim): back to the queue, not a
                             failure */
    GP_OUTCOME_STALE,     /* a done attempt of another solver revision, requeued
                             (gp_store_retry_stale); keeps its result */
    GP_OUTCOME_RERUN,     /* a done attempt requeued to run again (gp_store_retry_done); keeps
                             its result */
    GP_N_OUTCOMES
} gp_outcome;

/* The stored string of an outcome ("failed_for_good"), "?" for none. */
const char *gp_store_outcome_name(gp_outcome o);

typedef struct {
    gp_outcome outcome;
    double started, finished; /* epoch seconds */
    double wall_seconds;
    int exit_code;            /* -1 when killed by a signal */
    int signal;               /* 0 unless killed by a signal */
    const char *error;        /* NULL when none */
    const char *stderr_tail;
    const char *result;       /* result JSON text, or NULL: a done attempt's goes into the
                                 job's row (jobs.result), any other's into the attempt's */
    const gp_state_row *states;
    size_t n_states;
    long long slurm_job_id;   /* the Slurm array's job id, 0 when not run by Slurm */
    int slurm_array_index;    /* the task's index in that array */
    const char *slurm_state;  /* the task's last Slurm state (COMPLETED, FAILED...), or NULL */
    const char *solver_revision; /* the source revision of the solver that ran it, or NULL */
    const char *node;         /* the host the solver ran on (a Slurm node), or NULL */
    long long checkpoint_steps; /* steps of the job's checkpoint at the end (CKPT.progress), 0: none */
} gp_attempt;

/* Records an attempt of a job that self holds, and moves the job on; its Slurm
 * task in flight, if any, ends with it.
 * Returns 1 with *new_state set, 0 when the job is no longer self's
 * (nothing written), -1 on error. */
int gp_store_finish(gp_store *s, long long job, const gp_owner *self, const gp_attempt *a,
                    gp_job_state *new_state);

typedef struct {
    long long id;
    char name[128];
    long long n[GP_JOB_NSTATES];
    long long total;
} gp_campaign_counts;

/* Job counts per campaign (all when campaign is 0), in id order.  *out is a
 * new array (free with free()). */
int gp_store_counts(gp_store *s, long long campaign, gp_campaign_counts **out, size_t *n);

/* Drops from campaign `campaign` the points of the listed jobs (all its
 * points when n_ids is 0), or with `undo` takes them back, in one
 * transaction: the change is a new campaign version (source `source`, the
 * campaign's text unchanged, n_jobs the jobs of the points still in), the
 * points enter (or leave) the table dropped_points, and the queued jobs of
 * the points dropped are cancelled (retry requeues them).  A dropped
 * point's jobs and attempts stay; table, export, report, the results view
 * and run's counts leave it out.  *points gets the points changed (none:
 * no version is added), *cancelled the jobs cancelled. */
int gp_store_drop(gp_store *s, long long campaign, const long long *ids, size_t n_ids, int undo,
                  const char *source, long long *points, long long *cancelled);

/* SQL that is true for a point (alias p) still in its campaign's results. */
#define GP_STORE_POINT_IN "p.id NOT IN (SELECT point FROM dropped_points)"

/* Cancels queued and running jobs (their Slurm tasks in flight end: the
 * caller scancels them, see gp_store_slurm_active); retries (requeues, clearing the failure
 * count) failed and cancelled ones.  Either acts on the listed job ids, or on
 * a whole campaign (all when 0) when n_ids is 0.  *changed gets the count. */
int gp_store_cancel(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                    long long *changed);
int gp_store_retry(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                   long long *changed);

/* Done jobs (of `campaign`, all when 0) made by a solver of another source
 * revision than `revision` (or of an unknown one): counted, or requeued in
 * one transaction (their states removed; the done attempt stays in the
 * history as outcome 'stale', with its result). */
int gp_store_count_stale(gp_store *s, long long campaign, const char *revision, long long *n);
int gp_store_retry_stale(gp_store *s, long long campaign, const char *revision, long long *changed);

/* Requeues done jobs (the listed ones, else the campaign's, all when 0) to
 * run again, in one transaction: their states leave the tables; the done
 * attempt stays in the history as outcome 'rerun', with its result. */
int gp_store_retry_done(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                        long long *changed);

/* The state of a job: 0, 1 when there is no such job, -1 on error. */
int gp_store_job_state(gp_store *s, long long job, gp_job_state *state);

/* A point's axis values come from its JSON (points.axes, schema version 6:
 * keys are the axis names of axes.h), so an axis added to the table needs no
 * new column; and from its job's text for an axis that its JSON lacks but
 * that tells its campaign's points apart (another point's JSON sets it, or
 * the points' jobs differ in it: a fixed field made an axis by --extend).
 * Texts live until the callback returns. */
typedef struct {
    long long id, campaign;
    const char *campaign_name;
    gp_axis_values v;         /* indexed by axis (axes.h); NaN / NULL absent */
    int n_jobs, n_done;
    int n_revisions;          /* solver revisions of its done jobs (an unknown one counts) */
} gp_point_row;

typedef struct {
    long long point, job;
    int seed;
    gp_state_row st;
} gp_result_row;

/* Visits points in id order; then the states of done jobs ordered by point,
 * state index, label and seed.  A callback returning non-zero stops the walk
 * and is returned. */
int gp_store_each_point(gp_store *s, long long campaign,
                        int (*fn)(const gp_point_row *, void *), void *arg);
int gp_store_each_state(gp_store *s, long long campaign,
                        int (*fn)(const gp_result_row *, void *), void *arg);

typedef struct {
    long long id;
    const char *campaign_name;
    int seed, failures;
    const char *error, *stderr_tail;
    const char *method;
} gp_failed_row;

/* Visits up to `limit` failed jobs, in id order. */
int gp_store_each_failed(gp_store *s, long long campaign, int limit,
                         int (*fn)(const gp_failed_row *, void *), void *arg);

/* Slurm array tasks (run/backend_slurm.c).  A claimed job sent to Slurm gets a
 * task row before sbatch runs (array name and index, no job id yet), its
 * array's job id once sbatch answers, and ends with the attempt recorded by
 * gp_store_finish or with a cancel.  A running job with a task in flight is
 * never reclaimed for the queue: a Slurm scheduler adopts it instead. */
typedef struct {
    long long job, campaign;
    char key[65];
    char campaign_name[128];
    int seed;
    double time_limit;
    char array_name[64];   /* sbatch --job-name, unique per submission */
    int array_index;
    long long array_job_id; /* 0 while sbatch's answer is not recorded */
    char via[GP_STORE_VIA_LEN]; /* "sbatch", or the slurmrestd URL */
    char work_dir[4096];
    double started;         /* when it was submitted (epoch) */
} gp_slurm_task_row;

/* Records that jobs[0..n) (running under the caller) are about to be
 * submitted as tasks 0..n-1 of the array `array_name`. */
int gp_store_slurm_submitting(gp_store *s, const char *array_name, const char *via,
                              const char *work_dir, const long long *jobs, int n, double now);
/* Records the array's Slurm job id; or forgets an array that sbatch refused. */
int gp_store_slurm_submitted(gp_store *s, const char *array_name, long long array_job_id);
int gp_store_slurm_unsubmitted(gp_store *s, const char *array_name);

/* Takes over, for self until now + lease_seconds, the running jobs (of
 * `campaign`, or all when 0) whose Slurm task is in flight and whose owner
 * is gone (or is self), and lists them.  *out is a new array (free()). */
int gp_store_slurm_adopt(gp_store *s, long long campaign, const gp_owner *self, double now,
                         double lease_seconds, gp_slurm_task_row **out, size_t *n);

/* Lists the Slurm tasks in flight of queued and running jobs, selected as by
 * gp_store_cancel.  *out is a new array (free()). */
int gp_store_slurm_active(gp_store *s, long long campaign, const long long *ids, size_t n_ids,
                          gp_slurm_task_row **out, size_t *n);

/* A job's chain of attempts so far (jobs longer than one task, schema
 * version 5): its campaign's limits, the wall time of all its attempts
 * summed, how many there are, and the checkpoint steps the latest one left
 * (0: none recorded).  Returns 0, or -1 (no such job, database error). */
typedef struct {
    double time_limit;      /* the whole job's */
    double task_time_limit; /* one task's or local attempt's */
    double wall_seconds;
    int attempts;
    long long checkpoint_steps;
} gp_job_chain;
int gp_store_job_chain(gp_store *s, long long job, gp_job_chain *c);

/* One job for granpack show: its row and its campaign's execution settings,
 * then its attempts in order.  Strings are valid during the callback only;
 * absent texts are "" (error: NULL). */
typedef struct {
    long long id, campaign;
    const char *campaign_name, *state, *key, *job_json, *error;
    const char *result; /* the result JSON of a done job, else NULL */
    int seed, failures, max_attempts, threads;
    double time_limit, task_time_limit;
} gp_job_row;

typedef struct {
    long long id;
    const char *host, *node, *outcome, *error, *slurm_state, *stderr_tail;
    long pid;
    double started, finished, wall_seconds;
    int exit_code, signal;
    long long slurm_job_id;  /* 0: not run by Slurm */
    int slurm_array_index;
    long long checkpoint_steps; /* 0: none recorded */
} gp_attempt_row;

/* " mu 0.2 p 0.001": the axes of job's point that vary in its campaign, by
 * short name (axes.c dim_tag, else name), into buf ("" when none vary).
 * *campaign and *vary cache the campaign's varying axes between calls (start
 * with *campaign 0).  Returns 0, or -1 on a database error. */
int gp_store_point_label(gp_store *s, long long job, long long *campaign, unsigned long long *vary, char *buf,
                         size_t len);

/* The jobs of `campaign` whose point has axis[k] (an axis id, or -1 for the
 * seed) equal to value[k] for every k < n (numbers compared as numbers, text
 * axes as text; the point's value, else its job's): their ids in id order, the first `max` into ids[], the
 * count into *found.  Returns 0, or -1 on a database error. */
int gp_store_find_jobs(gp_store *s, long long campaign, size_t n, const int *axis, const char *const *value,
                       long long *ids, size_t max, size_t *found);

/* One job for granpack jobs.  Its current run (the attempts after its last
 * 'stale' or 'rerun' one): attempts, and wall seconds summed (a running
 * job's with the time since it started); from its result, if done: steps,
 * us_per_particle_step and the last state's t_jam (NaN / -1 when absent).
 * Strings live until the callback returns. */
typedef struct {
    long long id, campaign, point;
    const char *campaign_name, *state;
    const char *axes; /* the point's axis values as JSON: points.axes, and its job's
                         values of the axes points.axes lacks */
    int seed, attempts;
    double wall_seconds, t_jam, us_per_particle_step;
    long long steps;
} gp_job_list_row;

typedef enum { GP_JOB_SORT_ID, GP_JOB_SORT_WALL, GP_JOB_SORT_STEPS } gp_job_sort;

/* Visits the jobs of `campaign` (all when 0) whose state is in `states`
 * (",done,failed,": the names between commas; NULL: any), by id, or by
 * wall time or steps, the most first (ties by id).  `now` is the time
 * running jobs are measured to.  A callback returning non-zero stops the
 * walk and is returned; -1 is a database error. */
int gp_store_each_job(gp_store *s, long long campaign, const char *states, gp_job_sort sort, double now,
                      int (*fn)(const gp_job_list_row *, void *), void *arg);

/* ---- Checksums of stored results (queue/sums.c) --------------------------
 * Each done job's result text and states rows carry SHA-256 sums, stored
 * with them; every reader of results (table, export, report, show, the cost
 * model) leaves out a job whose rows no longer match. */

/* Calls fn (when given) with each done job of campaign (0: all), or only
 * job (0: any), whose stored result does not match its checksums, and what
 * failed ("its states rows do not match their checksum"); returns how many
 * there are, or -1 on error. */
int gp_store_each_damaged(gp_store *s, long long campaign, long long job,
                          int (*fn)(long long job, const char *why, void *), void *arg);

/* Computes and stores the checksums of job's stored result as it is now
 * (0: of every done job), in its own transaction: what storing a result
 * does.  Only for results changed on purpose (a test's edit). */
int gp_store_seal(gp_store *s, long long job);

/* Calls job_fn with the job, then attempt_fn with each attempt (a callback
 * returning non-zero stops the walk).  Returns 0, 1 when there is no such
 * job, -1 on a database error. */
int gp_store_show_job(gp_store *s, long long job, int (*job_fn)(const gp_job_row *, void *),
                      int (*attempt_fn)(const gp_attempt_row *, void *), void *arg);

/* ---- What reports read (queue/report_data.c) ----------------------------
 * Each walk visits its rows in the order named; a callback returning non-zero
 * stops it and is returned; -1 is a database error (gp_store_errmsg).
 * Strings live until the callback returns. */

/* The stored result JSON of every done job, ordered by point, seed and id. */
int gp_store_each_done_result(gp_store *s, long long campaign,
                              int (*fn)(long long point, long long job, const char *result, void *),
                              void *arg);

/* The time-series path (the result's job.output.time_series) of every done
 * job that has one, ordered by point and seed. */
int gp_store_each_time_series(gp_store *s, long long campaign,
                              int (*fn)(long long point, const char *path, void *), void *arg);

/* The last state's coarse series (result.schema.json) of a done job. */
typedef struct {
    long long point;
    int seed;
    const char *label;   /* the state's */
    double t_jam;        /* NAN when it has none */
    const char *series;  /* the coarse_series object as JSON text */
} gp_coarse_row;

/* The coarse series of every done job whose last state has one, ordered by
 * point and seed. */
int gp_store_each_coarse_series(gp_store *s, long long campaign,
                                int (*fn)(const gp_coarse_row *, void *), void *arg);

typedef struct {
    const char *source, *spec; /* the file it was submitted from; its canonical text */
    double submitted;          /* Unix time of the last submission */
} gp_campaign_text;

/* The stored text of campaign `id`: 0, 1 when there is no such campaign, -1. */
int gp_store_campaign_text(gp_store *s, long long id, int (*fn)(const gp_campaign_text *, void *),
                           void *arg);

typedef struct {
    const char *revision;       /* "(unknown)" for attempts recorded before schema version 4 */
    const char *solver_version; /* the result's solver_version */
    int results;
    double solver_wall_seconds; /* summed over the results */
} gp_revision_row;

/* Done results per (solver revision, solver version), in that order. */
int gp_store_each_revision(gp_store *s, long long campaign, int (*fn)(const gp_revision_row *, void *),
                           void *arg);

typedef struct {
    const char *host;
    int attempts, done;
    double wall_seconds, first_started, last_finished;
} gp_host_row;

/* The attempts of the campaign's jobs per host, in host order. */
int gp_store_each_host(gp_store *s, long long campaign, int (*fn)(const gp_host_row *, void *), void *arg);

#endif
