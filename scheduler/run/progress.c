/* run/progress.c: granpack run's status line and event lines (progress.h). */
#include "run/progress.h"
#include "util.h"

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

void gp_progress_eta(const gp_progress *p, const gp_progress_totals *t, char *buf, size_t len)
{
    long long left = t->n[GP_JOB_QUEUED] + t->n[GP_JOB_RUNNING];
    if (p->done == 0 || left == 0) {
        snprintf(buf, len, left ? "--" : "0:00");
        return;
    }
    double per_job = p->wall / (double)p->done;
    long long par = p->slots; /* a batch system's slots are not all running */
    if (t->n[GP_JOB_RUNNING] > 0 && t->n[GP_JOB_RUNNING] < par)
        par = t->n[GP_JOB_RUNNING];
    long eta = (long)(per_job * (double)left / (double)par + 0.5);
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

void gp_progress_show(gp_progress *p, int force)
{
    double now = gp_util_monotonic();
    if (!p->tty || (!force && now < p->due))
        return;
    p->due = now + 1.0;
    gp_progress_totals t;
    gp_progress_count(p, &t);
    char eta[32];
    gp_progress_eta(p, &t, eta, sizeof eta);
    fprintf(stderr, "\r\033[K[%lld/%lld done] %lld running, %lld queued, %lld failed, ETA %s%s",
            t.n[GP_JOB_DONE], t.total, t.n[GP_JOB_RUNNING], t.n[GP_JOB_QUEUED],
            t.n[GP_JOB_FAILED], eta, p->stopping ? " (stopping)" : "");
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
