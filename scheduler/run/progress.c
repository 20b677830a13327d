/* run/progress.c: granpack run's status line and event lines (progress.h). */
#include "progress.h"
#include "cost.h"
#include "provenance.h"
#include "util.h"

#include <cjson/cJSON.h>

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void gp_progress_count(const gp_progress *p, gp_progress_totals *t)
{
    memset(t, 0, sizeof *t);
    gp_campaign_counts *v;
    size_t n;
    if (!p->store || gp_store_counts(p->store, p->campaign, &v, &n) != 0)
        return;
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < GP_JOB_NSTATES; k++)
            t->n[k] += v[i].n[k];
        t->total += v[i].total;
    }
    free(v);
}

double gp_progress_eta_seconds(const gp_progress *p, const gp_progress_totals *t, double now)
{
    long long left = t->n[GP_JOB_QUEUED] + t->n[GP_JOB_RUNNING];
    if (left == 0)
        return 0;
    if (!p->estimated)
        return -1;
    long long par = p->slots > 0 ? p->slots : 1;
    if (par > p->est_pending && p->est_pending > 0)
        par = p->est_pending;
    double eta = p->est_left / (double)par;
    if (eta < p->est_longest)
        eta = p->est_longest;
    eta -= now - p->est_at;
    return eta > 0 ? eta : 0;
}

typedef struct {
    gp_cost_fit fit;
    const char *revision;
    char host[256];
    double now, left, longest;
    long long n;
} estimate_ctx;

static int fit_done(const gp_cost_row *r, void *arg)
{
    estimate_ctx *x = arg;
    cJSON *job = cJSON_Parse(r->job_json);
    if (job)
        gp_cost_fit_add(&x->fit, job, r->steps, r->wall_seconds, r->threads,
                        x->revision && strcmp(r->revision, x->revision) == 0 && strcmp(r->host, x->host) == 0);
    cJSON_Delete(job);
    return 0;
}

static int add_pending(const gp_pending_row *r, void *arg)
{
    estimate_ctx *x = arg;
    cJSON *job = cJSON_Parse(r->job_json);
    gp_cost_job c;
    gp_cost_estimate(&x->fit, job, r->threads, &c);
    cJSON_Delete(job);
    double left = c.seconds;
    if (r->running && r->started > 0)
        left -= x->now - r->started; /* what is left of it; none once past its estimate */
    left = left > 0 ? left : 0;
    x->left += left;
    x->longest = left > x->longest ? left : x->longest;
    x->n++;
    return 0;
}

void gp_progress_estimate(gp_progress *p, const gp_progress_totals *t)
{
    double t0 = gp_util_monotonic();
    long long pending = t->n[GP_JOB_QUEUED] + t->n[GP_JOB_RUNNING];
    if (!p->store || (p->estimated && (pending == p->est_pending || t0 < p->est_at + GP_PROGRESS_ESTIMATE_SECONDS ||
                                       t0 < p->est_at + 20 * p->est_cost)))
        return;
    estimate_ctx x;
    memset(&x, 0, sizeof x);
    x.revision = p->revision;
    gp_provenance_host(x.host, sizeof x.host);
    x.now = gp_util_now();
    if (gp_store_each_cost_job(p->store, fit_done, &x) != 0 ||
        gp_store_each_pending_job(p->store, p->campaign, add_pending, &x) != 0)
        return; /* keep the last estimate */
    p->estimated = 1;
    p->est_left = x.left;
    p->est_longest = x.longest;
    p->est_pending = x.n;
    p->est_at = gp_util_monotonic();
    p->est_cost = p->est_at - t0;
}

void gp_progress_eta(const gp_progress *p, const gp_progress_totals *t, char *buf, size_t len)
{
    double s = gp_progress_eta_seconds(p, t, gp_util_monotonic());
    if (s < 0) {
        snprintf(buf, len, "--");
        return;
    }
    long eta = (long)(s + 0.5);
    if (eta >= 3600)
        snprintf(buf, len, "%ld:%02ld:%02ld", eta / 3600, eta / 60 % 60, eta % 60);
    else
        snprintf(buf, len, "%ld:%02ld", eta / 60, eta % 60);
}

void gp_progress_clear(gp_progress *p)
{
    if (p->tty && p->shown) {
        fputs("\r\033[K", stderr);
        p->shown = 0;
    }
}

/* The counts and ETA as "[D/T done] R running, Q queued, F failed, ETA e",
 * " (stopping)" added while the run stops. */
static void progress_line(gp_progress *p, char *line, size_t len)
{
    gp_progress_totals t;
    gp_progress_count(p, &t);
    gp_progress_estimate(p, &t);
    char eta[32];
    gp_progress_eta(p, &t, eta, sizeof eta);
    snprintf(line, len, "[%lld/%lld done] %lld running, %lld queued, %lld failed, ETA %s%s", t.n[GP_JOB_DONE],
             t.total, t.n[GP_JOB_RUNNING], t.n[GP_JOB_QUEUED], t.n[GP_JOB_FAILED], eta,
             p->stopping ? " (stopping)" : "");
}

void gp_progress_show(gp_progress *p, int force)
{
    double now = gp_util_monotonic();
    if (!p->tty) {
        if (p->every <= 0 || now < p->log_due)
            return;
        if (p->log_due == 0) { /* the first line after one interval */
            p->log_due = now + p->every;
            return;
        }
        p->log_due = now + p->every;
        char line[256];
        progress_line(p, line, sizeof line);
        gp_progress_say(p, "progress: %s", line);
        return;
    }
    if (!force && now < p->due)
        return;
    p->due = now + 1.0;
    char line[256];
    progress_line(p, line, sizeof line);
    fprintf(stderr, "\r\033[K%s", line);
    fflush(stderr);
    p->shown = 1;
}

void gp_progress_say(gp_progress *p, const char *fmt, ...)
{
    char msg[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    gp_progress_clear(p);
    gp_util_line(stderr, "granpack run: %s", msg);
}

void gp_progress_event(gp_progress *p, long long job, const char *campaign_name, int seed,
                       const char *what)
{
    /* The point by its varying axes: "job 23 (mine mu 0.2 p 0.001 seed 5) done". */
    char point[512] = "";
    if (p->store && gp_store_point_label(p->store, job, &p->label_campaign, &p->label_vary, point,
                                         sizeof point) != 0)
        point[0] = '\0';
    if (p->tty) {
        gp_progress_say(p, "job %lld (%s%s seed %d) %s", job, campaign_name, point, seed, what);
        gp_progress_show(p, 1);
        return;
    }
    gp_progress_totals t;
    gp_progress_count(p, &t);
    gp_progress_say(p, "job %lld (%s%s seed %d) %s [%lld/%lld done, %lld running, %lld failed]", job,
                    campaign_name, point, seed, what, t.n[GP_JOB_DONE], t.total, t.n[GP_JOB_RUNNING],
                    t.n[GP_JOB_FAILED]);
}
