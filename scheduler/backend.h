/* backend.h: how the runner starts solver tasks and learns that they ended.
 * The runner (cmd_run.c) owns the queue and the database; a backend only
 * runs "granpack-solve JOB -o RESULT --checkpoint CKPT" somewhere and
 * reports how each run ended.  The local backend forks and execs on this
 * machine; a Slurm backend (later) would submit and poll the same way.
 *
 * Contract: every task that start() accepted is reported by wait() exactly
 * once, whatever happens to it; a backend enforces each task's time limit
 * itself (a batch system may do it better than we can); and a task runs only
 * while it holds an exclusive lock on its lock_path, so two solvers never
 * share a checkpoint even for the moment a killed one takes to die. */
#ifndef GP_BACKEND_H
#define GP_BACKEND_H

#include <stddef.h>

#define GP_BACKEND_TAIL 4096 /* bytes of a task's stderr kept: the end of it */

typedef struct {
    long long job_id;
    const char *job_path, *result_path, *checkpoint_path;
    const char *lock_path; /* a file the task holds flock on for its whole life */
    double time_limit; /* seconds of wall time; 0 for none */
} gp_task;

typedef struct {
    long long job_id;
    int exit_code;     /* -1 when killed by a signal */
    int signal;        /* the signal that killed it, else 0 */
    int timed_out;     /* stopped because it ran past its time limit */
    int stopped;       /* stopped because the runner asked (gp_backend_stop) */
    double wall_seconds;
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
    int (*running)(gp_backend *b);
    void (*destroy)(gp_backend *b);
} gp_backend_ops;

struct gp_backend {
    const gp_backend_ops *ops;
    int slots; /* tasks it may run at once */
};

/* Forks and execs `solver` on this machine, up to `slots` at a time.
 * `wake_fd` (or -1) is the read end of a pipe that signal handlers write
 * to; wait() returns early when it becomes readable.  A task that does not
 * exit within `grace` seconds of a stop request or its time limit is
 * killed.  Returns NULL when out of memory. */
gp_backend *gp_backend_local_new(const char *solver, int slots, int wake_fd, double grace);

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
static inline int gp_backend_running(gp_backend *b)
{
    return b->ops->running(b);
}
static inline void gp_backend_destroy(gp_backend *b)
{
    if (b)
        b->ops->destroy(b);
}

#endif
