/* cost.h: what a job will cost before it runs: its simulated time, steps
 * and wall seconds, from a model of its stages (docs/guide.md, "Planning:
 * submit --dry-run", states the model and its measurements), corrected by
 * the done jobs of a database when there are any.
 *
 * Two factors correct the built-in model, each from its own sample:
 *   1. steps, per method: the done jobs' steps over the model's steps for
 *      the same jobs (any build: the physics does not change between
 *      builds);
 *   2. speed: the done jobs' wall seconds over the model's seconds for the
 *      steps they took, from the done jobs of this build on this host only
 *      (another build or machine runs at another speed).
 * Without a sample a factor is 1, and its source says "built-in". */
#ifndef GP_COST_H
#define GP_COST_H

#include <cjson/cJSON.h>

#define GP_COST_N_METHODS 5 /* I ... V */

/* "I" ... "V", by index. */
extern const char *const gp_cost_method_names[GP_COST_N_METHODS];

/* A job's estimated cost. */
typedef struct {
    double tau;     /* simulated time, tau */
    double steps;   /* tau / dt */
    double seconds; /* wall seconds on its threads */
    int method;     /* index into gp_cost_method_names, or -1 (priced as method I) */
} gp_cost_job;

/* The done jobs that correct the model (gp_cost_fit_add). */
typedef struct {
    double done_steps[GP_COST_N_METHODS], model_steps[GP_COST_N_METHODS];
    long long n_steps[GP_COST_N_METHODS];
    double done_seconds, model_seconds; /* of this build's done jobs */
    long long n_speed;
} gp_cost_fit;

/* The built-in model's cost of `job` (a job JSON: n_particles, dt,
 * barostat, protocol, initial, phi0, jamming; absent fields take the
 * solver's defaults) on `threads` solver threads (< 1: one).  Never fails:
 * a job it cannot read costs 0 with method -1. */
void gp_cost_model(const cJSON *job, int threads, gp_cost_job *out);

/* Adds a done job to the fit: its job JSON, the steps and wall seconds its
 * result reports, its threads, and whether it ran on this build and host.
 * Jobs without positive steps and seconds are left out. */
void gp_cost_fit_add(gp_cost_fit *f, const cJSON *job, double steps, double wall_seconds, int threads,
                     int this_build);

/* The fit's factors (1 without a sample) and how many done jobs each rests on. */
double gp_cost_steps_factor(const gp_cost_fit *f, int method, long long *n);
double gp_cost_speed_factor(const gp_cost_fit *f, long long *n);

/* The model's cost of `job`, corrected by the fit (NULL: none). */
void gp_cost_estimate(const gp_cost_fit *f, const cJSON *job, int threads, gp_cost_job *out);

#endif
