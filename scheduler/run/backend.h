/* backend.h: how the runner starts solver tasks and learns that they ended.
 * The runner (run/runner.c) owns the queue and the database; a backend only
 * runs "granpack-solve JOB -o RESULT --checkpoint CKPT --threads N
 * --deadline S" somewhere and reports how each run ended.  The local backend forks and execs on this
 * machine; the Slurm backend submits job arrays and polls them.
 *
 * Contract: every task that start() accepted is reported by wait() exactly
 * once, whatever happens to it; a backend enforces each task's time limit
 * itself (a batch system may do it better than we can); and a task runs only
 * while it holds an exclusive lock on its lock_path, so two solvers never
 * share a checkpoint even for the moment a killed one takes to die. */
#ifndef GP_BACKEND_H
#define GP_BACKEND_H

#include <stddef.h>
#include <stdio.h>

#define GP_BACKEND_TAIL 4096 /* bytes of a task's stderr kept: the end of it */

typedef struct {
    long long job_id;
    const char *job_path, *result_path, *checkpoint_path;
    const char *lock_path; /* a file the task holds flock on for its whole life */
    double time_limit; /* seconds of wall time of this task; 0 for none.  The solver gets it as
                          --deadline (it checkpoints and exits 75 shortly before) */
    int threads;       /* the solver's --threads, and the cores the task takes; 0: no
                          --threads (an adopted Slurm task, which has its CPUs already) */
    const char *sbatch; /* Slurm: its campaign's sbatch options, one a line (sbatch.h); NULL: none */
} gp_task;

typedef struct {
    long long job_id;
    int exit_code;     /* -1 when killed by a signal */
    int signal;        /* the signal that killed it, else 0 */
    int timed_out;     /* stopped because it ran past its time limit */
    int stopped;       /* stopped because the runner asked (gp_backend_stop) */
    int lost;          /* ended without a word on how (stderr_tail says what is known) */
    int not_submitted; /* never reached the batch system (stderr_tail says why) */
    double wall_seconds;
    long long slurm_job_id; /* Slurm backend: the array's job id, else 0 */
    int slurm_array_index;
    char slurm_state[32];   /* the task's last Slurm state, "" when never seen */
    char log_path[4096];    /* Slurm's output file of the task, "" for none */
    char host[256];         /* where the solver ran (a Slurm node), "" when not known */
    char stderr_tail[GP_BACKEND_TAIL + 1];
} gp_task_end;

typedef enum {
    GP_STOP_CHECKPOINT, /* ask the solver to checkpoint and exit (SIGTERM; exit 75) */
    GP_STOP_KILL        /* stop it now, nothing saved */
} gp_stop_how;

typedef struct gp_backend gp_backend;

typedef struct {
    const char *name;
    int (*start)(gp_backend *b, const gp_task *t, char *err, size_t errlen);
    /* Waits up to timeout_ms for a task to end; returns 1 with *end filled,
     * 0 on timeout or when woken (signal arrived), -1 on error. */
    int (*wait)(gp_backend *b, int timeout_ms, gp_task_end *end);
    void (*stop)(gp_backend *b, long long job_id, gp_stop_how how);
    void (*destroy)(gp_backend *b);
    /* Tasks outlive the runner (a batch system runs them): on SIGINT/SIGTERM
     * the runner leaves them running and exits, and a later runner re-attaches. */
    int detaches;
} gp_backend_ops;

struct gp_backend {
    const gp_backend_ops *ops;
    int slots; /* tasks it may run at once */
    int cores; /* threads of the tasks running at once, summed, at most; 0: no such limit
                  (Slurm gives each task its own CPUs) */
};

/* Forks and execs `solver` on this machine, up to `slots` at a time and
 * up to `cores` threads at a time (a task of 0 threads counts as 1).
 * `wake_fd` (or -1) is the read end of a pipe that signal handlers write
 * to; wait() returns early when it becomes readable.  A task that does not
 * exit within `grace` seconds of a stop request or its time limit is
 * killed.  Returns NULL when out of memory. */
gp_backend *gp_backend_local_new(const char *solver, int slots, int cores, int wake_fd, double grace);

/* The Slurm backend (run/backend_slurm.c).  A task's files are PREFIX.job.json,
 * PREFIX.result.json, PREFIX.ckpt and PREFIX.lock in the shared work
 * directory, plus the task's own PREFIX.end.json (see cli/slurm_task.c).
 * Tasks started are gathered into job arrays, submitted at the next wait(),
 * and their submission is journalled through these callbacks, so that a
 * scheduler started after this one dies finds them (gp_backend_slurm_adopt). */
typedef struct {
    void *arg;
    /* Before submitting the array `name` of tasks jobs[0..n); non-zero: do not. */
    int (*submitting)(void *arg, const char *name, const long long *jobs, int n);
    /* After: its Slurm job id, or 0 when the submission failed. */
    void (*submitted)(void *arg, const char *name, long long array_job_id);
} gp_slurm_journal;

struct gp_slurm;

typedef struct {
    const char *granpack;  /* absolute path of this program: it runs each task */
    const char *solver;    /* absolute path of granpack-solve */
    const char *work_dir;  /* absolute, shared with the compute nodes */
    const char *partition; /* NULL for the cluster's default */
    int max_array;         /* tasks per array at most (MaxArraySize) */
    int throttle;          /* running tasks per array at most; 0 for no limit */
    int wake_fd;           /* as for the local backend */
    double poll_seconds;   /* between two looks at the cluster */
    double lost_seconds;   /* a task missing from the cluster this long, with no end record, is lost */
    double end_grace_seconds; /* a task in a final state this long, with no end record, is lost */
    const char *const *sbatch; /* more sbatch options ("--account=x"), each an #SBATCH line of
                                  every array's script (run --sbatch-option) */
    int n_sbatch;
    gp_slurm_journal journal;
} gp_slurm_options;

/* One queued job as the Slurm dry run sees it. */
typedef struct {
    long long job_id, campaign;
    const char *key;
    int threads;
    double time_limit; /* of its task, seconds; 0 for none */
    const char *sbatch; /* its campaign's sbatch options, one a line; NULL: none */
} gp_slurm_dry_task;

/* Writes to `out` the job arrays that submitting tasks t[0..n) would make
 * (grouped as the backend groups them: one thread count, time limit and
 * campaign's sbatch options an array, o->max_array tasks at most): per array a comment with the sbatch
 * command line, then the batch script as it would be submitted, its #SBATCH
 * lines included.  Their files would be PREFIX = WORK/c<campaign>-<key>.
 * Returns 0, or -1 when out of memory. */
int gp_backend_slurm_dry_run(const gp_slurm_options *o, const gp_slurm_dry_task *t, size_t n, FILE *out);

/* A Slurm backend on `cluster` (which it owns from now on).  NULL with err
 * set when the options cannot work (a path a kernel cannot run as a script
 * interpreter, out of memory). */
gp_backend *gp_backend_slurm_new(struct gp_slurm *cluster, const gp_slurm_options *o, char *err,
                                 size_t errlen);

/* Re-attaches a task that an earlier scheduler submitted: index `index` of
 * array `name`, whose job id is array_job_id (0 when unknown: it is then
 * found by name).  wait() reports it as any other. */
int gp_backend_slurm_adopt(gp_backend *b, const gp_task *t, const char *name, int index,
                           long long array_job_id);

/* The solver's command line, "SOLVER JOB -o RESULT --checkpoint CKPT
 * [--threads T] [--deadline S]" (threads, deadline: NULL to leave out), into
 * argv[GP_BACKEND_ARGV], NULL-terminated.  Allocates nothing: a child
 * between fork and exec may call it. */
#define GP_BACKEND_ARGV 12
void gp_backend_solver_argv(char **argv, const char *solver, const char *job, const char *result,
                            const char *checkpoint, const char *threads, const char *deadline);

/* The PREFIX of a task's files (its job_path less ".job.json") into out. */
int gp_backend_task_prefix(const gp_task *t, char *out, size_t len);

/* A time limit in seconds as Slurm's --time in whole minutes, 0 for none;
 * any double gives a valid int (at most GP_LIMIT_TIME_LIMIT's minutes). */
int gp_backend_slurm_minutes(double limit);

static inline int gp_backend_start(gp_backend *b, const gp_task *t, char *err, size_t errlen)
{
    return b->ops->start(b, t, err, errlen);
}
static inline int gp_backend_wait(gp_backend *b, int timeout_ms, gp_task_end *end)
{
    return b->ops->wait(b, timeout_ms, end);
}
static inline void gp_backend_stop(gp_backend *b, long long job_id, gp_stop_how how)
{
    b->ops->stop(b, job_id, how);
}
static inline void gp_backend_destroy(gp_backend *b)
{
    if (b)
        b->ops->destroy(b);
}

#endif
