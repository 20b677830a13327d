/* cli/run.c: granpack run: its options, and the wiring of a runner
 * (run/runner.c: claims queued jobs and runs each in a worker process
 * through a backend, until nothing is left to claim or a signal asks it to
 * stop): the solver, the store and work directory, the backend (backend.h:
 * the local fork/exec one, or Slurm job arrays) and the summary at the end.
 *
 * Threads: each solver runs with --threads N, N its campaign's threads as
 * the job was claimed.  Locally a job takes N of the runner's --cores while
 * it runs, and the runner claims only jobs that fit in the cores still free,
 * so the threads running at once never exceed --cores (-j only caps the
 * number of solvers); a queued job asking for more than --cores is refused
 * before anything runs.  In Slurm each task asks for --cpus-per-task=N.
 *
 * With --backend slurm the solvers run in Slurm and outlive this process:
 * each submitted task is journalled in the database (gp_store_slurm_*), a
 * runner started after this one dies adopts them instead of submitting them
 * again, and SIGINT/SIGTERM leave them running.  This process alone opens
 * the database; the tasks only read and write files in the work directory. */
#include "campaign.h"
#include "cli.h"
#include "gp_threads.h"
#include "job.h"
#include "gp_limits.h"
#include "outputs.h"
#include "backend.h"
#include "preflight.h"
#include "progress.h"
#include "runner.h"
#include "slurm.h"
#include "solver_info.h"
#include "sbatch.h"
#include "store.h"
#include "util.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define GP_RUN_LEASE_SECONDS 60.0   /* a dead runner's jobs return to the queue after this */
#define GP_RUN_KILL_GRACE 10.0      /* seconds a solver gets to checkpoint before SIGKILL */
#define GP_RUN_SLURM_POLL 10.0      /* seconds between two looks at the Slurm cluster */
#define GP_RUN_PROGRESS_SECONDS 60.0 /* between two progress lines when stderr is no terminal */
#define GP_RUN_SLURM_LOST 120.0     /* seconds a task may be missing from Slurm's list, no end record */
/* Seconds a task Slurm lists as over may lack its end record (NFS caches a
 * directory's attributes for at most 60 s by default, acdirmax); a value
 * given in the environment is cut to GP_RUN_SLURM_END_GRACE_MAX. */
#define GP_RUN_SLURM_END_GRACE 60.0
#define GP_RUN_SLURM_END_GRACE_MAX 3600.0

static const char usage[] =
    "usage: granpack run [--db FILE] [-j N] [--cores C] [--threads T] [--campaign ID]\n"
    "                    [--solver PATH] [--notify URL] [--outputs DIR] [--progress S]\n"
    "       granpack run --backend slurm [--partition P] [--max-array K] [--throttle M]\n"
    "                    [--workdir DIR] [--slurm-rest URL] [--sbatch-option OPT]...\n"
    "                    [--dry-run] [--db FILE] [--campaign ID] ...\n\n"
    "Runs queued jobs, each a separate granpack-solve process with --threads T (T: its\n"
    "campaign's threads, default 1; \"auto\": by the job's size, at most the cores free\n"
    "when it starts), as many at a time as the cores allow, until none\n"
    "is left: the threads of the solvers running at once never exceed C, and -j caps\n"
    "the number of solvers (-j 4 with threads 2 on --cores 4 runs two at a time, and\n"
    "says so).  A queued job whose threads exceed C is an error (exit 2) before\n"
    "anything runs.  Each attempt's exit status, wall time, stderr tail and result are\n"
    "stored; a failed job is retried up to the campaign's max_attempts.  An attempt\n"
    "may take the campaign's task_time_limit (the solver gets it as --deadline): one\n"
    "that ends at that limit with a checkpoint of more steps than before is continued\n"
    "(requeued, not a failure), one without is a failed attempt; a job whose attempts\n"
    "have used the campaign's time_limit fails (out_of_time).  granpack show JOB\n"
    "lists a job's attempts.\n"
    "SIGINT or SIGTERM stops dispatching, lets running solvers checkpoint, requeues\n"
    "them and exits; granpack run again resumes.  Jobs of a runner that died are\n"
    "reclaimed (at once on this host, else when their lease expires).\n";

static const char epilogue[] =
    "With Slurm, a failed task is submitted again (up to max_attempts); a requeued or\n"
    "preempted one goes on from its checkpoint, and one continued at its time limit\n"
    "goes on in a new array (a task's limit is also at most the partition's MaxTime).\n"
    "SIGINT or SIGTERM leave the submitted tasks running; granpack run --backend\n"
    "slurm again re-attaches to them (nothing is submitted twice) and takes in the\n"
    "results that came meanwhile.\n\n"
    "Exit status: 0 when no job failed for good in this run (failed jobs of earlier\n"
    "runs are reported, not counted), 1 when some did (or on an error),\n"
    "128+signal when stopped by a signal.\n";

static double env_double(const char *name, double dflt)
{
    const char *v = getenv(name);
    char *end;
    double d = v ? strtod(v, &end) : 0;
    return v && *v && !*end && d > 0 ? d : dflt;
}

/* Every message goes through the progress display, which clears its line first. */
#define say(r, ...) gp_progress_say(&(r)->progress, __VA_ARGS__)

static int online_cpus(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)n : 1;
}

typedef struct {
    const char *db, *campaign, *solver, *notify;
    const char *outputs;       /* --outputs DIR, or NULL */
    double progress;           /* --progress SECONDS: progress lines without a terminal */
    int dry_run;               /* --dry-run (Slurm): print the arrays, submit nothing */
    int jobs, jobs_given;
    int cores, cores_given;    /* --cores, default the online CPUs */
    int slurm;                 /* --backend slurm */
    const char *slurm_only;    /* the first Slurm option given, for a usage error */
    const char *partition, *workdir, *rest;
    int max_array, throttle;   /* 0 when not given */
    const char *threads_text;  /* --threads N or auto */
    int threads;               /* of --threads: N, GP_CAMPAIGN_THREADS_AUTO; -1 when not given */
} run_options;

/* --threads N (1..GP_JOB_MAX_THREADS) or auto. */
static int threads_option(const char *cmd, const char *name, const char *arg)
{
    char *end;
    errno = 0;
    long n = strtol(arg, &end, 10);
    if (strcmp(arg, "auto") != 0 && (end == arg || *end || errno || n < 1 || n > GP_JOB_MAX_THREADS))
        return gp_cli_usage(cmd, "%s wants a whole number from 1 to %d or auto, not \"%s\"", name,
                            GP_JOB_MAX_THREADS, arg);
    return 0;
}

static int url_option(const char *cmd, const char *name, const char *arg)
{
    char shown[GP_LIMIT_STRING_CHARS + 1];
    gp_util_redact_url(arg, shown, sizeof shown);
    if (strncmp(arg, "http://", 7) != 0 && strncmp(arg, "https://", 8) != 0)
        return gp_cli_usage(cmd, "%s wants an http:// or https:// URL, not \"%s\"", name, shown);
    if (strlen(arg) > GP_LIMIT_STRING_CHARS)
        return gp_cli_usage(cmd, "%s: a URL of more than %d characters", name, GP_LIMIT_STRING_CHARS);
    return 0;
}

/* --sbatch-option OPT, repeatable: each is kept here in the order given. */
#define GP_RUN_MAX_SBATCH_OPTIONS 64
static const char *sbatch_opts[GP_RUN_MAX_SBATCH_OPTIONS];
static int n_sbatch;

/* One sbatch option: "--name=value" or "--name", one #SBATCH line of the
 * batch script; not one granpack sets itself. */
static int sbatch_option(const char *cmd, const char *name, const char *arg)
{
    static const char *const own[][2] = {
        {"--array", "--max-array, --throttle"}, {"--job-name", "granpack"}, {"--chdir", "--workdir"},
        {"--output", "--workdir"}, {"--error", "--workdir"}, {"--time", "the campaign's task_time_limit"},
        {"--partition", "--partition"}, {"--cpus-per-task", "the campaign's threads"},
        {"--parsable", "granpack"}, {"--requeue", "granpack"}, {"--wrap", "granpack"},
    };
    if (strncmp(arg, "--", 2) != 0 || !arg[2] || arg[2] == '=' || strpbrk(arg, " \t\n\r"))
        return gp_cli_usage(cmd, "%s wants one sbatch option as --name=value (no blanks), not \"%s\"", name,
                            arg);
    if (strlen(arg) > GP_LIMIT_STRING_CHARS)
        return gp_cli_usage(cmd, "%s: an option of more than %d characters", name, GP_LIMIT_STRING_CHARS);
    size_t k = strcspn(arg, "=");
    for (size_t i = 0; i < sizeof own / sizeof own[0]; i++)
        if (strlen(own[i][0]) == k && strncmp(arg, own[i][0], k) == 0)
            return gp_cli_usage(cmd, "%s %.*s: granpack sets it (%s)", name, (int)k, arg, own[i][1]);
    if (n_sbatch == GP_RUN_MAX_SBATCH_OPTIONS)
        return gp_cli_usage(cmd, "%s: at most %d", name, GP_RUN_MAX_SBATCH_OPTIONS);
    sbatch_opts[n_sbatch++] = arg;
    return 0;
}

/* Checks what the options say together; returns 0 or a usage error. */
static int check_options(run_options *o, const char *backend)
{
    if (backend && strcmp(backend, "slurm") != 0 && strcmp(backend, "local") != 0)
        return gp_cli_usage("run", "--backend wants local or slurm, not \"%s\"", backend);
    o->slurm = backend ? strcmp(backend, "slurm") == 0 : o->rest != NULL;
    if (!o->slurm && o->slurm_only)
        return gp_cli_usage("run", "--%s is for --backend slurm", o->slurm_only);
    if (o->slurm && o->jobs_given)
        return gp_cli_usage("run", "-j is for the local backend (with Slurm, see --throttle)");
    if (o->slurm && o->cores_given)
        return gp_cli_usage("run", "--cores is for the local backend (a Slurm task asks for "
                            "--cpus-per-task = its campaign's threads)");
    if (o->partition && (!*o->partition || strpbrk(o->partition, " \t\n")))
        return gp_cli_usage("run", "--partition wants a partition name, not \"%s\"", o->partition);
    if (o->workdir && (!*o->workdir || strpbrk(o->workdir, "\t\n")))
        return gp_cli_usage("run", "--workdir wants a directory path without tabs or newlines");
    if (o->rest && n_sbatch > 0)
        return gp_cli_usage("run", "--sbatch-option is for sbatch: slurmrestd takes no sbatch options");
    if (o->rest && !o->dry_run && (!getenv("SLURM_JWT") || !*getenv("SLURM_JWT")))
        return gp_cli_usage("run", "--slurm-rest needs a token in SLURM_JWT (from scontrol token)");
    return 0;
}

/* Parses argv into *o.  Returns -1 to go on, else the exit status. */
static int parse_options(int argc, char **argv, run_options *o)
{
    memset(o, 0, sizeof *o);
    o->cores = online_cpus();
    o->progress = GP_RUN_PROGRESS_SECONDS;
    const char *backend = NULL, *sbatch_last = NULL;
    n_sbatch = 0;
    /* Where each Slurm-only option came first (0: not given), to name the first
     * one in the error of giving it without --backend slurm. */
    int at[7] = {0};
    const gp_cli_option opts[] = {
        GP_CLI_OPT_DB(&o->db),
        {.name = "jobs", .short_name = 'j', .type = GP_CLI_INT, .value = &o->jobs, .lo = 1, .hi = 256,
         .given = &o->jobs_given, .arg = "N",
         .help = "solver processes at most (default: as many as --cores allows, cores / threads)"},
        {.name = "cores", .type = GP_CLI_INT, .value = &o->cores, .lo = 1, .hi = 1 << 20,
         .given = &o->cores_given, .arg = "C",
         .help = "cores the solvers' threads may use at once (default: all online CPUs)"},
        {.name = "threads", .type = GP_CLI_STRING, .value = &o->threads_text, .check = threads_option,
         .arg = "T",
         .help = "every job's threads, whatever its campaign says: a count (at most C) or auto (one "
                 "below 2048 spheres, else one per 1024, at most 8; locally at most the cores free; "
                 "Slurm: --cpus-per-task)"},
        GP_CLI_OPT_CAMPAIGN(&o->campaign, "only this campaign (id or name)"),
        GP_CLI_OPT_STRING("solver", &o->solver, "PATH",
                          "solver program (default $GRANPACK_SOLVE, else granpack-solve next to the "
                          "granpack executable)"),
        {.name = "notify", .type = GP_CLI_STRING, .value = &o->notify, .check = url_option, .arg = "URL",
         .help = "post {\"text\": ...} to this webhook (Slack, Mattermost) when a campaign finishes "
                 "and when a job fails for good"},
        GP_CLI_OPT_STRING("outputs", &o->outputs, "DIR",
                          "the files a campaign's output asks for go under DIR/CAMPAIGN/ (default "
                          "$GRANPACK_OUTPUTS, else DB.outputs; on a cluster, a filesystem the nodes "
                          "share)"),
        {.name = "progress", .type = GP_CLI_DOUBLE, .value = &o->progress, .lo = 0, .hi = 1e6, .arg = "S",
         .help = "when stderr is no terminal (a log, nohup, a Slurm job), a line \"progress: "
                 "[done/total] ..., ETA\" every S seconds (default 60; 0: none); on a terminal the "
                 "status line shows the same"},
        GP_CLI_OPT_GROUP("Slurm (the solvers run as Slurm job arrays, a task with --cpus-per-task T "
                         "and its solver with --threads T; only this process opens the database):"),
        GP_CLI_OPT_STRING("backend", &backend, "B", "local (default) or slurm"),
        {.name = "partition", .type = GP_CLI_STRING, .value = &o->partition, .given = &at[0], .arg = "P",
         .help = "submit to partition P (default: the cluster's default)"},
        {.name = "max-array", .type = GP_CLI_INT, .value = &o->max_array, .lo = 1, .hi = 4000000,
         .given = &at[1], .arg = "K",
         .help = "tasks per array at most (default: the cluster's MaxArraySize)"},
        {.name = "throttle", .type = GP_CLI_INT, .value = &o->throttle, .lo = 1, .hi = 4000000,
         .given = &at[2], .arg = "M",
         .help = "tasks of one array running at once at most (sbatch --array=...%M)"},
        {.name = "workdir", .type = GP_CLI_STRING, .value = &o->workdir, .given = &at[3], .arg = "DIR",
         .help = "job, result and checkpoint files, on a filesystem the compute nodes share (default "
                 "DB.d); Slurm's output goes to DIR/slurm/"},
        {.name = "slurm-rest", .type = GP_CLI_STRING, .value = &o->rest, .given = &at[4],
         .check = url_option, .arg = "URL",
         .help = "talk to slurmrestd at URL (REST API v0.0.38, token from $SLURM_JWT) instead of "
                 "running sbatch, squeue and scancel"},
        {.name = "sbatch-option", .type = GP_CLI_STRING, .value = &sbatch_last, .given = &at[5],
         .check = sbatch_option, .arg = "OPT",
         .help = "one more sbatch option for every array, as an #SBATCH line of its script: "
                 "--sbatch-option=--account=proj --sbatch-option --qos=normal --sbatch-option "
                 "--mem=4G --sbatch-option --constraint=skylake (repeatable; sbatch only, not with "
                 "--slurm-rest)"},
        {.name = "dry-run", .type = GP_CLI_FLAG, .value = &o->dry_run, .given = &at[6],
         .help = "print the arrays the queued jobs would make (sbatch's command line and each batch "
                 "script) and exit: nothing is claimed or submitted"},
        GP_CLI_OPT_END,
    };
    const gp_cli_command c = {.cmd = "run", .usage = usage, .options = opts, .no_args = 1,
                              .epilogue = epilogue};
    int rc = gp_cli_parse(&c, argc, argv, NULL);
    if (rc >= 0)
        return rc;
    int first = 0;
    for (const gp_cli_option *p = opts; p->name || p->type == GP_CLI_GROUP; p++)
        for (size_t k = 0; k < sizeof at / sizeof at[0]; k++)
            if (p->given == &at[k] && at[k] && (!first || at[k] < first)) {
                first = at[k];
                o->slurm_only = p->name;
            }
    o->threads = !o->threads_text                    ? -1
                 : strcmp(o->threads_text, "auto") == 0 ? GP_CAMPAIGN_THREADS_AUTO
                                                      : atoi(o->threads_text);
    if (!o->jobs_given) /* as many as the cores allow: the cores are the limit */
        o->jobs = o->cores < 256 ? o->cores : 256;
    return (rc = check_options(o, backend)) != 0 ? rc : -1;
}

/* The work directory of the Slurm tasks, absolute: --workdir (created when
 * missing) or DB.d.  Returns 0, or an exit status after saying why. */
static int slurm_work_dir(const run_options *o, const char *db, char *out, size_t len)
{
    char given[PATH_MAX], real[PATH_MAX], logs[PATH_MAX + 8];
    if (o->workdir)
        snprintf(given, sizeof given, "%s", o->workdir);
    if (!o->workdir && gp_cli_work_dir(db, given, sizeof given, 1) != 0) {
        gp_cli_error("run", "work directory %s.d: %s", db, strerror(errno));
        return GP_EXIT_FAIL;
    }
    if ((mkdir(given, 0755) != 0 && errno != EEXIST) || !realpath(given, real)) {
        gp_cli_error("run", "--workdir %s: %s", given, strerror(errno));
        return GP_EXIT_USAGE;
    }
    snprintf(logs, sizeof logs, "%s/slurm", real);
    if (strpbrk(real, "\t\n") || strlen(real) >= len ||
        (mkdir(logs, 0755) != 0 && errno != EEXIST)) {
        gp_cli_error("run", "work directory %s: %s", real,
                     strpbrk(real, "\t\n") ? "has a tab or newline in its path" : strerror(errno));
        return GP_EXIT_USAGE;
    }
    /* It fits (checked above); a snprintf here made GCC warn of truncation
     * (-Werror=format-truncation at -O1 with the sanitizers), as it cannot
     * see the check. */
    memcpy(out, real, strlen(real) + 1);
    return 0;
}

/* Makes the Slurm backend.  Returns 0, or an exit status after saying why. */
static int slurm_backend(gp_runner *r, const run_options *o, const char *solver)
{
    char err[1024], self[PATH_MAX], solver_abs[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0 || !realpath(solver, solver_abs)) {
        gp_cli_error("run", "cannot find %s: %s", n <= 0 ? "this program" : solver, strerror(errno));
        return GP_EXIT_FAIL;
    }
    self[n] = '\0';
    gp_slurm *cluster = o->rest ? gp_slurm_rest_new(o->rest, getenv("SLURM_JWT"), err, sizeof err)
                                : gp_slurm_cli_new();
    if (!cluster) {
        gp_cli_error("run", "%s", o->rest ? err : "out of memory");
        return GP_EXIT_FAIL;
    }
    snprintf(r->via, sizeof r->via, "%s", gp_slurm_via(cluster));
    /* A task longer than the partition allows would be refused or killed
     * early: each gets at most MaxTime (and the job goes on in more tasks). */
    if (gp_slurm_max_time(cluster, o->partition, &r->max_time, err, sizeof err) != 0)
        say(r, "cannot read the partition's MaxTime (%s); tasks get their campaign's task_time_limit", err);
    gp_slurm_options so = {
        .granpack = self,
        .solver = solver_abs,
        .work_dir = r->work,
        .partition = o->partition,
        .max_array = o->max_array ? o->max_array
                     : o->rest ? GP_SLURM_DEFAULT_MAX_ARRAY : gp_slurm_max_array_size(),
        .throttle = o->throttle,
        .wake_fd = gp_runner_wake_fd(),
        .poll_seconds = env_double("GRANPACK_SLURM_POLL_SECONDS", GP_RUN_SLURM_POLL),
        .lost_seconds = env_double("GRANPACK_SLURM_LOST_SECONDS", GP_RUN_SLURM_LOST),
        .end_grace_seconds = fmin(env_double("GRANPACK_SLURM_END_GRACE_SECONDS", GP_RUN_SLURM_END_GRACE),
                                  GP_RUN_SLURM_END_GRACE_MAX),
        .sbatch = sbatch_opts,
        .n_sbatch = n_sbatch,
        .journal = gp_runner_journal(r),
    };
    if (!(r->be = gp_backend_slurm_new(cluster, &so, err, sizeof err))) {
        gp_cli_error("run", "%s", err);
        return GP_EXIT_FAIL;
    }
    return 0;
}

/* The local runner's cores against the threads of the queued jobs: a job
 * that can never fit is an error (exit 2, said in one line); -j solvers of
 * that many threads that cannot all run at once get a note.  Returns 0 or an
 * exit status. */
static int check_cores(gp_runner *r, const run_options *o)
{
    int most;
    char name[128];
    if (o->threads > o->cores) {
        gp_cli_error("run", "--threads %d is more than --cores %d", o->threads, o->cores);
        return GP_EXIT_USAGE;
    }
    if (o->threads >= 0)
        return 0; /* every job runs --threads, whatever its campaign says */
    if (gp_store_max_threads(r->store, r->campaign, &most, name, sizeof name) != 0) {
        gp_cli_error("run", "%s", gp_store_errmsg(r->store));
        return GP_EXIT_FAIL;
    }
    if (most > o->cores) {
        gp_cli_error("run", "campaign %s runs %d threads per job, more than --cores %d (give --cores %d, "
                     "or submit it with fewer threads)", name, most, o->cores, most);
        return GP_EXIT_USAGE;
    }
    if (o->jobs_given && most > 0 && (long)o->jobs * most > o->cores)
        say(r, "-j %d x %d threads (campaign %s) is more than --cores %d: at most %d such solvers at once",
            o->jobs, most, name, o->cores, o->cores / most);
    return 0;
}

/* The outputs directory (outputs.h: --outputs, $GRANPACK_OUTPUTS or
 * DB.outputs), absolute, so that a
 * solver started anywhere (a Slurm node) writes there; made when a job
 * first needs it.  Returns 0, or -1 (errno set). */
static int outputs_dir(const char *db, const char *opt, char *out, size_t len)
{
    char rel[PATH_MAX], cwd[PATH_MAX] = "";
    if (gp_outputs_dir(db, opt, rel, sizeof rel) != 0)
        return -1;
    if (rel[0] != '/' && !getcwd(cwd, sizeof cwd))
        return -1;
    int n = snprintf(out, len, "%s%s%s", cwd, cwd[0] ? "/" : "", rel);
    if (n < 0 || (size_t)n >= len) {
        errno = ENAMETOOLONG;
        return -1;
    }
    return 0;
}

/* Opens the database and the work directory and makes the backend.  Returns
 * 0, or an exit status (the store is closed again). */
static int setup(gp_runner *r, const run_options *o)
{
    char solver[PATH_MAX];
    gp_solver_path(o->solver, solver, sizeof solver);
    if (access(solver, X_OK) != 0) {
        gp_cli_error("run", "solver %s: %s (build it with make, or set GRANPACK_SOLVE)", solver,
                     strerror(errno));
        return GP_EXIT_FAIL;
    }
    /* What every attempt records when its result names no revision. */
    char why[512];
    if (gp_solver_revision(solver, r->solver_revision, sizeof r->solver_revision, why, sizeof why) != 0) {
        r->solver_revision[0] = '\0';
        say(r, "%s: attempts record no solver revision", why);
    }
    const char *db = gp_cli_db_path(o->db);
    int rc = gp_cli_open("run", db, 0, &r->store);
    if (rc != 0)
        return rc;
    if ((rc = gp_cli_campaign("run", r->store, o->campaign, &r->campaign)) == 0) {
        if (o->slurm)
            rc = slurm_work_dir(o, db, r->work, sizeof r->work);
        else if (gp_cli_work_dir(db, r->work, sizeof r->work, 1) != 0) {
            gp_cli_error("run", "work directory %s.d: %s", db, strerror(errno));
            rc = GP_EXIT_FAIL;
        }
    }
    if (rc == 0 && outputs_dir(db, o->outputs, r->outputs, sizeof r->outputs) != 0) {
        gp_cli_error("run", "outputs directory: %s", strerror(errno));
        rc = GP_EXIT_FAIL;
    }
    char env[1024];
    if (rc == 0 && gp_preflight_check(r->work, r->outputs, env, sizeof env) != 0) {
        gp_cli_error("run", "%s: no job was started, none is charged (fix it, then granpack run again)", env);
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0 && !o->slurm)
        rc = check_cores(r, o);
    if (rc == 0 && gp_runner_signals() != 0) {
        gp_cli_error("run", "signal pipe: %s", strerror(errno));
        rc = GP_EXIT_FAIL;
    }
    gp_store_owner_self(&r->self);
    r->threads_override = o->threads;
    r->auto_cores = o->slurm ? GP_AUTO_MAX_THREADS : o->cores;
    r->lease = env_double("GRANPACK_LEASE_SECONDS", GP_RUN_LEASE_SECONDS);
    r->notify = o->notify;
    if (rc == 0 && o->slurm)
        rc = slurm_backend(r, o, solver);
    else if (rc == 0 && !(r->be = gp_backend_local_new(solver, o->jobs, o->cores, gp_runner_wake_fd(),
                                                       env_double("GRANPACK_KILL_GRACE",
                                                                  GP_RUN_KILL_GRACE)))) {
        gp_cli_error("run", "out of memory");
        rc = GP_EXIT_FAIL;
    }
    if (rc == 0 && o->slurm && gp_runner_adopt(r) != 0)
        rc = GP_EXIT_FAIL;
    if (rc != 0) {
        gp_backend_destroy(r->be);
        gp_store_close(r->store);
    }
    return rc;
}

/* An absolute form of `path` (relative to the working directory), made
 * without creating anything.  Returns 0, or -1 when it does not fit. */
static int absolute(const char *path, char *out, size_t len)
{
    char cwd[PATH_MAX] = "";
    if (path[0] != '/' && !getcwd(cwd, sizeof cwd))
        return -1;
    int n = snprintf(out, len, "%s%s%s", cwd, cwd[0] ? "/" : "", path);
    return n < 0 || (size_t)n >= len ? -1 : 0;
}

typedef struct {
    gp_slurm_dry_task *t;
    size_t n, cap;
    char **keys;
    int threads; /* run --threads: every job's; -1: the campaigns' */
} dry_jobs;

static int got_dry_job(const gp_pending_row *r, void *arg)
{
    dry_jobs *d = arg;
    if (r->running) /* submitted already */
        return 0;
    if (d->n == d->cap) {
        size_t cap = d->cap ? 2 * d->cap : 256;
        gp_slurm_dry_task *t = realloc(d->t, cap * sizeof *t);
        if (t)
            d->t = t;
        char **k = realloc(d->keys, cap * sizeof *k);
        if (k)
            d->keys = k;
        if (!t || !k)
            return -1;
        d->cap = cap;
    }
    int threads = d->threads >= 0 ? d->threads : r->threads;
    if (threads == GP_CAMPAIGN_THREADS_AUTO) { /* as the runner gives Slurm tasks: by the job's size */
        cJSON *job = cJSON_Parse(r->job_json);
        long n = (long)cJSON_GetNumberValue(cJSON_GetObjectItemCaseSensitive(job, "n_particles"));
        cJSON_Delete(job);
        threads = gp_threads_auto(n > 0 ? n : 1, GP_AUTO_MAX_THREADS);
    }
    if (!(d->keys[d->n] = strdup(r->key)))
        return -1;
    d->t[d->n] = (gp_slurm_dry_task){r->id, r->campaign, d->keys[d->n], threads, r->task_limit, NULL};
    d->n++;
    return 0;
}

static int read_sbatch(const gp_campaign_text *t, void *arg)
{
    gp_sbatch_from_spec(t->spec, arg, GP_SBATCH_TEXT_MAX);
    return 0;
}

/* The campaigns' sbatch options of the tasks t[0..n) (sbatch.h), one string
 * per campaign in opts[0..*n_opts) (free them).  Returns 0 or -1. */
static int dry_campaign_options(gp_store *s, gp_slurm_dry_task *t, size_t n, char ***opts, size_t *n_opts)
{
    *opts = NULL;
    *n_opts = 0;
    long long last = 0;
    for (size_t i = 0; i < n; i++) {
        if (i > 0 && t[i].campaign == last) {
            t[i].sbatch = t[i - 1].sbatch;
            continue;
        }
        char **more = realloc(*opts, (*n_opts + 1) * sizeof *more);
        char *text = more ? calloc(1, GP_SBATCH_TEXT_MAX) : NULL;
        if (more)
            *opts = more;
        if (!text || gp_store_campaign_text(s, t[i].campaign, read_sbatch, text) < 0) {
            free(text);
            return -1;
        }
        (*opts)[(*n_opts)++] = text;
        t[i].sbatch = text;
        last = t[i].campaign;
    }
    return 0;
}

/* run --backend slurm --dry-run: the arrays the queued jobs of the
 * selection would make, printed; nothing is claimed, submitted or created.
 * The time limits are the campaigns' task_time_limit (a job's earlier
 * attempts and the partition's MaxTime may cut them). */
static int slurm_dry_run(const run_options *o)
{
    const char *db = gp_cli_db_path(o->db);
    char work[PATH_MAX], given[PATH_MAX], self[PATH_MAX], solver[PATH_MAX], solver_abs[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    self[len > 0 ? len : 0] = '\0';
    gp_solver_path(o->solver, solver, sizeof solver);
    if (!realpath(solver, solver_abs))
        snprintf(solver_abs, sizeof solver_abs, "%s", solver);
    if (o->workdir)
        snprintf(given, sizeof given, "%s", o->workdir);
    if ((!o->workdir && gp_cli_work_dir(db, given, sizeof given, 0) != 0) || absolute(given, work, sizeof work) != 0) {
        gp_cli_error("run", "work directory: %s", strerror(ENAMETOOLONG));
        return GP_EXIT_USAGE;
    }
    gp_store *s;
    long long campaign;
    int rc = gp_cli_open_campaign("run", db, GP_STORE_READONLY, o->campaign, &s, &campaign);
    if (rc != 0)
        return rc;
    dry_jobs d = {NULL, 0, 0, NULL, o->threads};
    char **opts = NULL;
    size_t n_opts = 0;
    if (gp_store_each_pending_job(s, campaign, got_dry_job, &d) != 0 ||
        dry_campaign_options(s, d.t, d.n, &opts, &n_opts) != 0) {
        gp_cli_error("run", "%s", gp_store_errmsg(s));
        rc = GP_EXIT_FAIL;
    }
    gp_store_close(s);
    gp_slurm_options so = {
        .granpack = self,
        .solver = solver_abs,
        .work_dir = work,
        .partition = o->partition,
        .max_array = o->max_array ? o->max_array : o->rest ? GP_SLURM_DEFAULT_MAX_ARRAY : gp_slurm_max_array_size(),
        .throttle = o->throttle,
        .sbatch = sbatch_opts,
        .n_sbatch = n_sbatch,
    };
    if (rc == 0 && gp_backend_slurm_dry_run(&so, d.t, d.n, stdout) != 0) {
        gp_cli_error("run", "out of memory");
        rc = GP_EXIT_FAIL;
    }
    for (size_t i = 0; i < d.n; i++)
        free(d.keys[i]);
    for (size_t i = 0; i < n_opts; i++)
        free(opts[i]);
    free(opts);
    free(d.keys);
    free(d.t);
    return rc;
}

int gp_cmd_run(int argc, char **argv)
{
    run_options o;
    int rc = parse_options(argc, argv, &o);
    if (rc >= 0)
        return rc;
    if (o.dry_run)
        return slurm_dry_run(&o);
    gp_runner r;
    memset(&r, 0, sizeof r);
    if ((rc = setup(&r, &o)) != 0)
        return rc;
    r.progress.store = r.store;
    r.progress.campaign = r.campaign;
    r.progress.slots = r.be->slots;
    r.progress.tty = isatty(2);
    r.progress.revision = r.solver_revision[0] ? r.solver_revision : NULL;
    r.progress.every = r.progress.tty ? 0 : o.progress;
    r.start_mono = gp_util_monotonic();
    r.heartbeat_due = gp_util_monotonic() + r.lease / 4;

    int lrc = gp_runner_loop(&r);
    gp_progress_clear(&r.progress);
    gp_progress_totals t;
    gp_progress_count(&r.progress, &t);
    fprintf(stderr, "granpack run: %lld of %lld jobs done, %lld failed, %lld queued, %lld running"
            " elsewhere, %lld cancelled (this run: %lld done, %lld failed attempts, %.0f s)\n",
            t.n[GP_JOB_DONE], t.total, t.n[GP_JOB_FAILED], t.n[GP_JOB_QUEUED],
            t.n[GP_JOB_RUNNING] - r.n_slots, t.n[GP_JOB_CANCELLED], r.progress.done, r.failed_here,
            gp_util_monotonic() - r.start_mono);
    if (r.n_slots > 0 && r.be->ops->detaches)
        fprintf(stderr, "granpack run: %d task%s go%s on in Slurm; granpack run --backend slurm"
                " again re-attaches\n", r.n_slots, r.n_slots == 1 ? "" : "s",
                r.n_slots == 1 ? "es" : "");
    /* Jobs that never fit: a campaign submitted again with more threads than
     * --cores while this ran (checked at the start otherwise). */
    int most = 0;
    char name[128];
    if (lrc == 0 && !gp_runner_signal() && !r.fatal && r.be->cores && r.threads_override < 0 &&
        gp_store_max_threads(r.store, r.campaign, &most, name, sizeof name) == 0 && most > r.be->cores)
        fprintf(stderr, "granpack run: jobs of campaign %s are left queued: they run %d threads, more"
                " than --cores %d\n", name, most, r.be->cores);
    else
        most = 0;
    if (lrc == 0 && !gp_runner_signal() && !r.fatal)
        gp_runner_notify_finished(&r);
    gp_backend_destroy(r.be);
    gp_store_close(r.store);
    gp_runner_free(&r);
    if (lrc != 0 || r.fatal)
        return GP_EXIT_FAIL;
    if (gp_runner_signal()) {
        fprintf(stderr, "granpack run: stopped by %s; run granpack run again to resume\n",
                strsignal(gp_runner_signal()));
        return 128 + gp_runner_signal();
    }
    /* Only this run's failures make its exit status: failed jobs of earlier
     * runs (or of dropped points) would fail `granpack run && granpack
     * report` for good. */
    if (r.failed_for_good > 0)
        fprintf(stderr, "granpack run: exit 1: %lld job%s failed for good in this run (granpack status)\n",
                r.failed_for_good, r.failed_for_good == 1 ? "" : "s");
    else if (t.n[GP_JOB_FAILED] > 0)
        fprintf(stderr, "granpack run: %lld job%s failed in earlier runs (granpack status); no job failed in"
                " this run, exit 0\n", t.n[GP_JOB_FAILED], t.n[GP_JOB_FAILED] == 1 ? " has" : "s have");
    return r.failed_for_good > 0 || most > 0 ? GP_EXIT_FAIL : GP_EXIT_OK;
}
