/* checkpoint.c: write and read the state of a job run (see checkpoint.h). */
#include "checkpoint.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "gp_limits.h"
#include "provenance.h"

/* The header (checkpoint.h): magic, then what a reader checks before it
 * trusts anything else, each in one line of its own when it differs. */
#define MAGIC GP_CHECKPOINT_MAGIC
#define MAGIC_STEM GP_CHECKPOINT_MAGIC_STEM
/* 6: the detector's first jamming (t_jammed, phi_jammed), jamming.hold_time and
 * hold_pressure_time in its job settings, and time_jammed, phi_jammed in every state. */
/* 7: the coarse series (coarse.h): of the stage in progress after the
 * detector, and of every state after its histogram. */
#define FORMAT_VERSION 7u
#define BYTE_ORDER_MARK 0x01020304u
#define MAX_REVISION_BYTES 256u
#define TRAILER_BYTES sizeof(uint64_t)
/* Neighbour-list pairs (i < j) per particle: a sphere of a packing of unit
 * spheres has about a dozen others within the list cutoff (1.3 d), so a
 * list this long is no list the solver built. */
#define MAX_PAIRS_PER_PARTICLE 512

/* FNV-1a, 64 bit: detects a truncated or damaged file. */
static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *b = data;
    for (size_t k = 0; k < n; k++)
        h = (h ^ b[k]) * 0x100000001b3ULL;
    return h;
}
#define FNV_OFFSET 0xcbf29ce484222325ULL

/* The sizes of what the body stores as raw records: a build or machine on
 * which any differs would misread it. */
enum { N_RECORD_SIZES = 11 };
static void record_sizes(uint32_t sizes[N_RECORD_SIZES])
{
    const gp_outcome *out = NULL;
    const gp_jam_detector *d = NULL;
    const uint32_t all[N_RECORD_SIZES] = {
        sizeof(int), sizeof(long), sizeof(double), sizeof(gp_box), sizeof(gp_contact_law),
        sizeof(gp_barostat), sizeof d->cfg, sizeof *d->iv, sizeof(gp_state), sizeof out->error,
        sizeof out->end};
    memcpy(sizes, all, sizeof all);
}

/* Bytes of the header for a revision and key of these lengths. */
static size_t header_bytes(size_t rev_len, size_t key_len)
{
    return 8 + 3 * sizeof(uint32_t) + N_RECORD_SIZES * sizeof(uint32_t) + sizeof(uint32_t) + rev_len +
           sizeof(uint64_t) + sizeof(uint32_t) + key_len;
}

/* One description of the file layout serves both directions: each field
 * is passed to xfer(), which writes it or reads it.  A reader reads from
 * the whole file in memory, already verified, and checks every count
 * against the job and the bytes left before it allocates. */
typedef enum { WRITING, READING } stream_mode;

typedef struct {
    stream_mode mode;
    FILE *f;                  /* writing */
    uint64_t hash;            /* writing: of everything so far */
    const unsigned char *buf; /* reading: the file */
    size_t len;               /* reading: its length less the checksum */
    size_t pos;               /* reading: bytes read */
    const gp_job *job;        /* reading: what the contents must fit */
    int bad;
    char why[160];            /* reading: what did not fit */
} stream;

static void xfer(stream *st, void *data, size_t size)
{
    if (st->bad || size == 0)
        return;
    if (st->mode == WRITING) {
        st->bad = fwrite(data, 1, size, st->f) != size;
        if (!st->bad)
            st->hash = fnv1a(st->hash, data, size);
    } else if (size > st->len - st->pos) {
        st->bad = 1;
        snprintf(st->why, sizeof st->why, "contents longer than the file");
    } else {
        memcpy(data, st->buf + st->pos, size);
        st->pos += size;
    }
}

#define XFER(st, v) xfer((st), &(v), sizeof(v))

/* Marks a read as failed, with the first reason.  Returns -1. */
static int reject(stream *st, const char *fmt, ...)
{
    if (!st->why[0]) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(st->why, sizeof st->why, fmt, ap);
        va_end(ap);
    }
    st->bad = 1;
    return -1;
}

/* Whether `count` items of `each` bytes fit in what is left to read. */
static int fits(const stream *st, double count, size_t each)
{
    return count >= 0 && count * (double)each <= (double)(st->len - st->pos);
}

/* --- what a checkpoint of a job can hold --------------------------------- */

static double max_pairs(int n)
{
    return fmin(fmin(0.5 * n * (n - 1.0), (double)n * MAX_PAIRS_PER_PARTICLE), INT_MAX / 2 - 1);
}

/* Steps of one stage, and detector samples (one per check) within them, as
 * protocol.c's run_stage counts them. */
static double max_stage_steps(const gp_job *job)
{
    return gp_job_stage_steps(job);
}

static double max_samples(const gp_job *job)
{
    return floor(max_stage_steps(job) / gp_job_steps_per_check(job)) + 1.0;
}

/* Coarse samples of one stage (coarse.h); 0 when the job keeps none. */
static double max_coarse(const gp_job *job)
{
    return job->coarse_series ? gp_coarse_max_samples(max_stage_steps(job)) : 0;
}
#define COARSE_SAMPLE_BYTES (GP_COARSE_VALUES * sizeof(double))

/* States of the whole protocol (job.h). */
static double max_states(const gp_job *job)
{
    return gp_job_max_states(job);
}

/* States kept by the stages before `stage`: one per stage, except for
 * method III's compressions (stage_at in protocol.c). */
static double states_before(const gp_job *job, int stage)
{
    return job->protocol.method == GP_METHOD_III ? stage / 2 : stage;
}

/* The particle arrays, in one fixed order. */
enum { PARTICLE_ARRAYS = 20 };
#define PARTICLE_BYTES (sizeof(long) + PARTICLE_ARRAYS * sizeof(double))
#define PAIR_BYTES (2 * sizeof(int) + 2 + 5 * sizeof(double))
#define SAMPLE_BYTES (2 * sizeof(double) + sizeof(gp_jam_interval))

/* The longest file a checkpoint of the job can be: every fixed-size field
 * is part of one of the structures counted first. */
static double max_file_bytes(const gp_job *job, size_t key_len)
{
    double n = job->n_particles;
    double fixed = header_bytes(MAX_REVISION_BYTES, 0) + TRAILER_BYTES + sizeof(gp_sim) + sizeof(gp_protocol_pos) + sizeof(gp_outcome) +
                   sizeof(gp_checkpoint_extra) + 64;
    double state = sizeof(gp_state) + (double)job->histogram_bins * sizeof(double) + sizeof(int) +
                   max_coarse(job) * COARSE_SAMPLE_BYTES;
    return fixed + (double)key_len + sizeof(int) + max_coarse(job) * COARSE_SAMPLE_BYTES + n * PARTICLE_BYTES + (n + 1) * sizeof(int) +
           max_pairs(job->n_particles) * PAIR_BYTES + max_samples(job) * SAMPLE_BYTES + max_states(job) * state;
}

static void particle_arrays(const gp_particles *p, double *a[PARTICLE_ARRAYS])
{
    double *all[PARTICLE_ARRAYS] = {p->x,  p->y,  p->z,  p->vx, p->vy, p->vz,     p->wx,   p->wy, p->wz, p->fx,
                                    p->fy, p->fz, p->tx, p->ty, p->tz, p->radius, p->mass, p->x0, p->y0, p->z0};
    memcpy(a, all, sizeof all);
}

/* --- checks of what was read --------------------------------------------- */

/* A cell the solver can have made: finite, h and h_inv those of its bounds. */
static int box_ok(const gp_box *b)
{
    gp_box u = *b;
    for (int a = 0; a < 3; a++)
        if (!isfinite(b->lo[a]) || !isfinite(b->hi[a]) || !(b->hi[a] > b->lo[a]))
            return 0;
    if (!isfinite(b->xy) || !isfinite(b->xz) || !isfinite(b->yz))
        return 0;
    gp_box_update(&u);
    return memcmp(u.h, b->h, sizeof u.h) == 0 && memcmp(u.h_inv, b->h_inv, sizeof u.h_inv) == 0;
}

/* Finite values, spheres of positive size and mass, positions near the cell
 * (wrapped at the last list build, moved less than the skin since). */
static int particles_ok(stream *st, const gp_sim *s)
{
    const gp_particles *p = &s->p;
    double *arrays[PARTICLE_ARRAYS];
    particle_arrays(p, arrays);
    for (int k = 0; k < PARTICLE_ARRAYS; k++)
        for (int i = 0; i < p->n; i++)
            if (!isfinite(arrays[k][i]))
                return reject(st, "particle %d: a value that is not finite", i);
    for (int i = 0; i < p->n; i++) {
        double x[3] = {p->x[i], p->y[i], p->z[i]}, f[3];
        gp_box_to_frac(&s->box, x, f);
        if (!(p->radius[i] > 0) || !(p->mass[i] > 0))
            return reject(st, "particle %d: radius or mass not positive", i);
        for (int a = 0; a < 3; a++)
            if (!(f[a] > -1.0 && f[a] < 2.0))
                return reject(st, "particle %d: far outside the cell", i);
    }
    return 0;
}

/* The list of gp_contacts_build: rows from 0 to n_pairs, pairs i < j < n
 * with an image code and a touch flag. */
static int contacts_ok(stream *st, const gp_contacts *c)
{
    if (c->row[0] != 0 || c->row[c->n] != c->n_pairs)
        return reject(st, "neighbour list rows do not span its pairs");
    /* All rows first: then every row lies within the pairs. */
    for (int i = 0; i < c->n; i++)
        if (c->row[i + 1] < c->row[i])
            return reject(st, "neighbour list rows out of order");
    for (int i = 0; i < c->n; i++)
        for (int q = c->row[i]; q < c->row[i + 1]; q++)
            if (c->i[q] != i || c->j[q] <= i || c->j[q] >= c->n || c->image[q] >= GP_IMAGE_CODES || c->touch[q] > 1)
                return reject(st, "neighbour list pair %d out of range", q);
    return 0;
}

/* --- the layout ---------------------------------------------------------- */

/* Allocates what a reader is about to fill: particles, once n is known. */
static int reading_particles(stream *st, gp_sim *s, int n)
{
    if (st->mode != READING)
        return 0;
    if (n != st->job->n_particles || !fits(st, n, PARTICLE_BYTES))
        return reject(st, "%d particles, the job has %d", n, st->job->n_particles);
    if (!box_ok(&s->box))
        return reject(st, "a cell the solver cannot have made");
    if (gp_particles_alloc(&s->p, n))
        return reject(st, "out of memory for %d particles", n);
    return 0;
}

/* ... and the list, once its number of pairs is known. */
static int reading_contacts(stream *st, gp_sim *s, int n_pairs)
{
    if (st->mode != READING)
        return 0;
    if (particles_ok(st, s))
        return -1;
    const gp_job *job = st->job;
    gp_contact_law law = {job->kn, job->kt, job->gamma_n, job->gamma_t, job->friction, job->dt};
    if (memcmp(&s->law, &law, sizeof law) != 0 || s->baro.mode != job->stress || s->baro.n_atoms != s->p.n ||
        (s->barostat_on != 0 && s->barostat_on != 1))
        return reject(st, "a contact law or barostat that is not the job's");
    if (n_pairs < 0 || n_pairs > max_pairs(s->p.n) || !fits(st, n_pairs, PAIR_BYTES))
        return reject(st, "%d neighbour pairs for %d particles", n_pairs, s->p.n);
    if (!(s->skin > 0) || !isfinite(s->skin))
        return reject(st, "skin %g", s->skin);
    double r_max = 0.0;
    for (int i = 0; i < s->p.n; i++)
        r_max = fmax(r_max, s->p.radius[i]);
    gp_contacts *c = &s->contacts;
    if (gp_contacts_init(c, s->p.n, r_max, s->skin) || gp_contacts_reserve(c, n_pairs + 1))
        return reject(st, "out of memory for %d neighbour pairs", n_pairs);
    c->n_pairs = n_pairs;
    return 0;
}

/* The cutoffs and box of the list read over those gp_contacts_init set. */
static int reading_cutoffs_ok(stream *st, const gp_contacts *c, double skin, double contact_cut)
{
    if (st->mode != READING)
        return 0;
    if (c->skin != skin || c->contact_cut != contact_cut || !(c->list_cut > c->contact_cut) ||
        !(c->list_cut <= c->contact_cut + c->skin) || c->builds < 1 || !box_ok(&c->box_at_build))
        return reject(st, "neighbour list cutoffs or cell not those of its particles");
    return 0;
}

static int xfer_sim(stream *st, gp_sim *s)
{
    int n = s->p.n;
    XFER(st, n);
    XFER(st, s->box);
    if (st->bad || reading_particles(st, s, n))
        return -1;
    XFER(st, s->law);
    XFER(st, s->baro);
    XFER(st, s->barostat_on);
    XFER(st, s->skin);
    xfer(st, s->virial, sizeof s->virial);
    XFER(st, s->step);
    XFER(st, s->time);
    XFER(st, s->flips);
    XFER(st, s->rebuilds);
    xfer(st, s->p.id, (size_t)n * sizeof(long));
    double *arrays[PARTICLE_ARRAYS];
    particle_arrays(&s->p, arrays);
    for (int k = 0; k < PARTICLE_ARRAYS; k++)
        xfer(st, arrays[k], (size_t)n * sizeof(double));
    gp_contacts *c = &s->contacts;
    int n_pairs = c->n_pairs;
    XFER(st, n_pairs);
    if (st->bad || reading_contacts(st, s, n_pairs))
        return -1;
    size_t np = (size_t)n_pairs;
    double skin = c->skin, contact_cut = c->contact_cut;
    XFER(st, c->skin);
    XFER(st, c->contact_cut);
    XFER(st, c->list_cut);
    XFER(st, c->builds);
    XFER(st, c->box_at_build);
    if (st->bad || reading_cutoffs_ok(st, c, skin, contact_cut))
        return -1;
    xfer(st, c->row, ((size_t)n + 1) * sizeof(int));
    xfer(st, c->i, np * sizeof(int));
    xfer(st, c->j, np * sizeof(int));
    xfer(st, c->image, np);
    xfer(st, c->sx, np * sizeof(double));
    xfer(st, c->sy, np * sizeof(double));
    xfer(st, c->sz, np * sizeof(double));
    xfer(st, c->touch, np);
    xfer(st, c->fn, np * sizeof(double));
    xfer(st, c->ft, np * sizeof(double));
    if (st->bad || (st->mode == READING && contacts_ok(st, c)))
        return -1;
    return 0;
}

/* The detector of a started stage is the job's, with samples it can hold. */
static int reading_detector(stream *st, const gp_protocol_pos *pos)
{
    if (st->mode != READING)
        return 0;
    const gp_job *job = st->job;
    const gp_jam_detector *d = &pos->det;
    if (pos->started != 0 && pos->started != 1)
        return reject(st, "stage state %d", pos->started);
    if (pos->k < 0 || pos->k > max_stage_steps(job))
        return reject(st, "%ld steps into a stage", pos->k);
    if (d->n < 0 || d->n > max_samples(job) || !fits(st, d->n, SAMPLE_BYTES) || (!pos->started && d->n))
        return reject(st, "%d jamming-detector samples", d->n);
    if (d->peak < -1 || d->peak >= d->n)
        return reject(st, "jamming-detector peak %d of %d samples", d->peak, d->n);
    if (pos->started && (memcmp(&d->cfg, &job->jamming, sizeof d->cfg) != 0 || d->pdamp != job->pdamp ||
                         (d->fixed_volume != 0 && d->fixed_volume != 1)))
        return reject(st, "a jamming detector that is not the job's");
    /* Jammed during its hold, at a check of this stage so far, or not yet. */
    if (pos->started && !(isnan(d->t_jammed) && isnan(d->phi_jammed)) &&
        !(d->t_jammed > 0 && d->t_jammed <= pos->k * job->dt && d->phi_jammed > 0 && isfinite(d->phi_jammed)))
        return reject(st, "a first jamming at %g tau (phi %g) of a stage %ld steps in", d->t_jammed, d->phi_jammed,
                      pos->k);
    return 0;
}

/* A coarse series (coarse.h): its count, then its samples.  Read, it holds
 * at most the samples of one stage of the job (none when `empty`), of
 * increasing positive times, all finite. */
static int xfer_coarse(stream *st, gp_coarse *c, int empty)
{
    if (st->mode == READING)
        memset(c, 0, sizeof *c);
    int n = c->n;
    XFER(st, n);
    if (st->bad)
        return -1;
    if (st->mode == READING) {
        double max = empty ? 0 : max_coarse(st->job);
        if (n < 0 || n > max || !fits(st, n, COARSE_SAMPLE_BYTES))
            return reject(st, "%d coarse-series samples", n);
        if (n && !(c->v = malloc((size_t)n * COARSE_SAMPLE_BYTES)))
            return reject(st, "out of memory for %d coarse-series samples", n);
        c->n = c->cap = n;
    }
    xfer(st, c->v, (size_t)n * COARSE_SAMPLE_BYTES);
    if (st->bad || st->mode != READING)
        return st->bad ? -1 : 0;
    for (int i = 0; i < n; i++) {
        const double *v = c->v + (size_t)i * GP_COARSE_VALUES;
        for (int q = 0; q < GP_COARSE_VALUES; q++)
            if (!isfinite(v[q]))
                return reject(st, "a coarse-series sample that is not finite");
        if (!(v[GP_COARSE_T] > (i ? v[GP_COARSE_T - GP_COARSE_VALUES] : 0.0)))
            return reject(st, "coarse-series times that do not increase");
    }
    return 0;
}

static int xfer_pos(stream *st, gp_protocol_pos *pos)
{
    XFER(st, pos->stage);
    XFER(st, pos->started);
    XFER(st, pos->k);
    XFER(st, pos->next_series);
    gp_jam_detector *d = &pos->det;
    XFER(st, d->cfg);
    XFER(st, d->pdamp);
    XFER(st, d->fixed_volume);
    XFER(st, d->now);
    XFER(st, d->last);
    XFER(st, d->n);
    XFER(st, d->peak);
    XFER(st, d->best_slope);
    XFER(st, d->t_jam);
    XFER(st, d->t_jammed);
    XFER(st, d->phi_jammed);
    if (st->bad || reading_detector(st, pos))
        return -1;
    size_t n = (size_t)d->n;
    if (st->mode == READING && n &&
        (!(d->t = malloc(n * sizeof *d->t)) || !(d->ke = malloc(n * sizeof *d->ke)) ||
         !(d->iv = malloc(n * sizeof *d->iv))))
        return reject(st, "out of memory for %d jamming-detector samples", d->n);
    xfer(st, d->t, n * sizeof *d->t);
    xfer(st, d->ke, n * sizeof *d->ke);
    xfer(st, d->iv, n * sizeof *d->iv);
    if (st->mode == READING)
        d->cap = d->n;
    if (st->bad || xfer_coarse(st, &pos->coarse, !pos->started))
        return -1;
    return 0;
}

/* The states: as many as the stages before this one kept, with the job's
 * histogram bins. */
static int reading_states(stream *st, const gp_protocol_pos *pos, gp_outcome *out, int n_states, int nbins)
{
    if (st->mode != READING)
        return 0;
    const gp_job *job = st->job;
    if (nbins != job->histogram_bins)
        return reject(st, "%d histogram bins, the job has %d", nbins, job->histogram_bins);
    double each = sizeof(gp_state) + (double)nbins * sizeof(double);
    if (n_states < 0 || n_states > max_states(job) || n_states * each > (double)(st->len - st->pos))
        return reject(st, "%d states", n_states);
    if (pos->stage < 0 || states_before(job, pos->stage) != n_states)
        return reject(st, "%d states after %d stages", n_states, pos->stage);
    /* n_states only with the states it counts: gp_outcome_free walks them. */
    if (n_states && !(out->states = calloc((size_t)n_states, sizeof *out->states)))
        return reject(st, "out of memory for %d states", n_states);
    out->n_states = out->cap = n_states;
    return 0;
}

static int xfer_outcome(stream *st, const gp_protocol_pos *pos, gp_outcome *out, int *nbins)
{
    int n_states = out->n_states;
    XFER(st, *nbins);
    XFER(st, n_states);
    if (st->bad || reading_states(st, pos, out, n_states, *nbins))
        return -1;
    size_t bins = (size_t)*nbins;
    for (int k = 0; k < out->n_states; k++) {
        gp_state *state = &out->states[k];
        double *histogram = state->histogram;
        XFER(st, *state); /* its histogram and coarse pointers are meaningless in the file */
        if (st->mode == READING) {
            /* Until they are replaced, the pointers read must not be freed. */
            state->histogram = NULL;
            memset(&state->coarse, 0, sizeof state->coarse);
            state->label[sizeof state->label - 1] = '\0';
            if (!(histogram = malloc(bins * sizeof(double))))
                return reject(st, "out of memory for %d states", out->n_states);
        }
        state->histogram = histogram;
        xfer(st, histogram, bins * sizeof(double));
        if (st->bad || xfer_coarse(st, &state->coarse, 0))
            return -1;
    }
    XFER(st, out->failed);
    xfer(st, out->error, sizeof out->error);
    XFER(st, out->ended);
    xfer(st, out->end, sizeof out->end);
    XFER(st, out->steps);
    XFER(st, out->max_momentum);
    XFER(st, out->flips);
    XFER(st, out->rebuilds);
    out->error[sizeof out->error - 1] = out->end[sizeof out->end - 1] = '\0';
    /* Checkpoints are written only between the steps of a running stage: a
     * protocol that has failed or ended writes its result instead.  (A
     * restored "ended" at a pressure stage skipped the stage's state and
     * read method V's first state from an empty list.) */
    if (!st->bad && st->mode == READING && (out->failed || out->ended))
        return reject(st, "a run that had %s", out->failed ? "failed" : "ended");
    return st->bad ? -1 : 0;
}

/* Everything after the header, in both directions. */
static int xfer_body(stream *st, gp_sim *s, gp_protocol_pos *pos, gp_outcome *out, gp_checkpoint_extra *extra)
{
    if (xfer_sim(st, s) || xfer_pos(st, pos) || xfer_outcome(st, pos, out, &extra->histogram_bins))
        return -1;
    XFER(st, extra->wall_seconds);
    XFER(st, extra->series_bytes);
    if (st->mode == READING && !st->bad &&
        (!(extra->wall_seconds >= 0) || !isfinite(extra->wall_seconds) || extra->series_bytes < 0))
        return reject(st, "wall time or time-series length out of range");
    /* The trajectory record (checkpoint.h), present exactly when the job
     * writes a trajectory: the writer is told so by its length, the reader
     * by the job, which the header's job echo has already matched. */
    int has_trajectory = st->mode == WRITING ? extra->trajectory_bytes >= 0 : st->job->trajectory_path != NULL;
    if (!has_trajectory) {
        extra->trajectory_bytes = -1;
        return st->bad ? -1 : 0;
    }
    XFER(st, extra->trajectory_bytes);
    XFER(st, pos->next_frame);
    XFER(st, pos->last_frame_step);
    if (st->mode == READING && !st->bad &&
        (extra->trajectory_bytes < 0 || !isfinite(pos->next_frame) || pos->last_frame_step < 0 ||
         pos->last_frame_step > s->step))
        return reject(st, "trajectory length or frame position out of range");
    return st->bad ? -1 : 0;
}

int gp_checkpoint_write(const char *path, const char *job_key, const gp_sim *s, const gp_protocol_pos *pos,
                        const gp_outcome *out, const gp_checkpoint_extra *extra)
{
    size_t len = strlen(path) + 32;
    char *tmp = malloc(len);
    if (!tmp)
        return -1;
    snprintf(tmp, len, "%s.tmp.%ld", path, (long)getpid());
    stream w = {.mode = WRITING, .f = fopen(tmp, "wb"), .hash = FNV_OFFSET};
    if (!w.f) {
        free(tmp);
        return -1;
    }
    uint32_t key_len = (uint32_t)strlen(job_key), format = FORMAT_VERSION, order = BYTE_ORDER_MARK;
    uint32_t n_sizes = N_RECORD_SIZES, sizes[N_RECORD_SIZES];
    record_sizes(sizes);
    const char *revision = gp_provenance_revision();
    uint32_t rev_len = (uint32_t)strnlen(revision, MAX_REVISION_BYTES);
    uint64_t job_hash = fnv1a(FNV_OFFSET, job_key, key_len);
    gp_checkpoint_extra e = *extra;
    xfer(&w, MAGIC, 8);
    XFER(&w, format);
    XFER(&w, order);
    XFER(&w, n_sizes);
    xfer(&w, sizes, sizeof sizes);
    XFER(&w, rev_len);
    xfer(&w, (char *)revision, rev_len);
    XFER(&w, job_hash);
    XFER(&w, key_len);
    xfer(&w, (char *)job_key, key_len);
    /* Writing only reads these: the casts drop const for the shared layout. */
    xfer_body(&w, (gp_sim *)s, (gp_protocol_pos *)pos, (gp_outcome *)out, &e);
    uint64_t sum = w.hash;
    int bad = w.bad || fwrite(&sum, sizeof sum, 1, w.f) != 1;
    bad |= fflush(w.f) != 0 || fsync(fileno(w.f)) != 0;
    bad |= fclose(w.f) != 0;
    int saved = errno;
    if (bad || rename(tmp, path) != 0) {
        saved = bad ? saved : errno;
        unlink(tmp);
        free(tmp);
        errno = saved ? saved : EIO;
        return -1;
    }
    free(tmp);
    return 0;
}

/* The whole file, if it is a regular file of at most `limit` bytes.
 * Returns it (free it), or NULL: *missing set when there is no file, else
 * err says why. */
static unsigned char *slurp(const char *path, double limit, size_t *len, int *missing, char *err, size_t errlen)
{
    *missing = 0;
    /* Not blocking: a FIFO in its place is reported, not waited on. */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    FILE *f = fd >= 0 ? fdopen(fd, "rb") : NULL;
    if (!f) {
        *missing = errno == ENOENT;
        snprintf(err, errlen, "%s: cannot open the checkpoint: %s", path, strerror(errno));
        if (fd >= 0)
            close(fd);
        return NULL;
    }
    struct stat sb;
    unsigned char *buf = NULL;
    if (fstat(fileno(f), &sb) != 0) {
        snprintf(err, errlen, "%s: cannot read the checkpoint: %s", path, strerror(errno));
    } else if (!S_ISREG(sb.st_mode)) {
        snprintf(err, errlen, "%s: not a checkpoint (not a regular file)", path);
    } else if ((double)sb.st_size > fmin(limit, (double)GP_LIMIT_CHECKPOINT_BYTES)) {
        snprintf(err, errlen, "%s: damaged checkpoint (%lld bytes, more than one of this job can have)", path,
                 (long long)sb.st_size);
    } else if (!(buf = malloc((size_t)sb.st_size + 1))) {
        snprintf(err, errlen, "%s: out of memory reading the checkpoint (%lld bytes)", path, (long long)sb.st_size);
    } else if ((*len = fread(buf, 1, (size_t)sb.st_size + 1, f)) != (size_t)sb.st_size || ferror(f)) {
        /* Also when it grew or shrank while being read. */
        snprintf(err, errlen, "%s: cannot read the checkpoint%s%s", path, ferror(f) ? ": " : " (it changed)",
                 ferror(f) ? strerror(errno) : "");
        free(buf);
        buf = NULL;
    }
    fclose(f);
    return buf;
}

/* A revision read from a file, as one line of printable ASCII ('?' for any
 * other byte), cut to fit out[len]. */
static void printable(const char *in, char *out, size_t len)
{
    size_t k = 0;
    for (; in[k] && k + 1 < len; k++)
        out[k] = in[k] >= 0x20 && in[k] < 0x7f ? in[k] : '?';
    out[k] = '\0';
}

/* Reads n bytes at *at of a file in memory, if there are that many. */
static int take(const unsigned char *buf, size_t len, size_t *at, void *out, size_t n)
{
    if (n > len || *at > len - n)
        return -1;
    memcpy(out, buf + *at, n);
    *at += n;
    return 0;
}

/* The header, then the checksum, of a file in memory: 0 with *body set to
 * where the body starts, or -1 with one line in err.  The header is
 * checked first, so that a checkpoint of another build, machine or job is
 * named as such rather than as damaged.  A file cut short fails the
 * checksum: its last 8 bytes are not the sum of the rest. */
static int verify(const char *path, const unsigned char *buf, size_t len, const char *job_key, size_t *body,
                  char *err, size_t errlen)
{
    uint32_t format, order, n_sizes, sizes[N_RECORD_SIZES], want[N_RECORD_SIZES], rev_len, key_len;
    uint64_t job_hash, sum;
    char revision[MAX_REVISION_BYTES + 1];
    const char *ours = gp_provenance_revision();
    size_t at = 8, key_n = strlen(job_key);
    record_sizes(want);
    if (len < 8) {
        snprintf(err, errlen, "%s: damaged checkpoint (truncated to %zu bytes)", path, len);
        return -1;
    }
    if (memcmp(buf, MAGIC, MAGIC_STEM) != 0) {
        snprintf(err, errlen, "%s: not a granpack checkpoint", path);
        return -1;
    }
    if (memcmp(buf, MAGIC, 8) != 0) {
        char tag[3] = {(char)buf[MAGIC_STEM], (char)buf[MAGIC_STEM + 1], '\0'}, shown[3];
        printable(tag, shown, sizeof shown);
        snprintf(err, errlen, "%s: checkpoint of an older granpack format (%s)", path, shown);
        return -1;
    }
    /* Each field is checked as soon as it is read; a file that ends first
     * is truncated. */
    const char *mismatch = NULL;
    char why[200] = "";
    if (take(buf, len, &at, &format, sizeof format))
        goto truncated;
    if (format != FORMAT_VERSION) {
        snprintf(err, errlen, "%s: checkpoint of format version %u (this solver reads %u)", path, format,
                 FORMAT_VERSION);
        return -1;
    }
    if (take(buf, len, &at, &order, sizeof order))
        goto truncated;
    if (order != BYTE_ORDER_MARK) {
        snprintf(err, errlen, "%s: checkpoint of a machine of another byte order", path);
        return -1;
    }
    if (take(buf, len, &at, &n_sizes, sizeof n_sizes))
        goto truncated;
    if (n_sizes != N_RECORD_SIZES)
        mismatch = "another number of record sizes";
    else if (take(buf, len, &at, sizes, sizeof sizes))
        goto truncated;
    else if (memcmp(sizes, want, sizeof want) != 0)
        mismatch = "the sizes of its records differ";
    if (mismatch) {
        snprintf(err, errlen, "%s: checkpoint of another build or machine type (%s)", path, mismatch);
        return -1;
    }
    if (take(buf, len, &at, &rev_len, sizeof rev_len))
        goto truncated;
    if (rev_len > MAX_REVISION_BYTES) {
        snprintf(err, errlen, "%s: damaged checkpoint (a solver revision of %u bytes)", path, rev_len);
        return -1;
    }
    if (take(buf, len, &at, revision, rev_len))
        goto truncated;
    revision[rev_len] = '\0';
    if (rev_len != strnlen(ours, MAX_REVISION_BYTES) || memcmp(revision, ours, rev_len) != 0) {
        printable(revision, why, 80);
        snprintf(err, errlen, "%s: checkpoint of solver revision %s (this is %s)", path, why, ours);
        return -1;
    }
    if (take(buf, len, &at, &job_hash, sizeof job_hash) || take(buf, len, &at, &key_len, sizeof key_len))
        goto truncated;
    if (job_hash != fnv1a(FNV_OFFSET, job_key, key_n)) {
        snprintf(err, errlen, "%s: the checkpoint belongs to another job", path);
        return -1;
    }
    if (len < at + TRAILER_BYTES) {
        snprintf(err, errlen, "%s: damaged checkpoint (truncated to %zu bytes)", path, len);
        return -1;
    }
    memcpy(&sum, buf + len - TRAILER_BYTES, sizeof sum);
    if (fnv1a(FNV_OFFSET, buf, len - TRAILER_BYTES) != sum) {
        snprintf(err, errlen, "%s: damaged or truncated checkpoint (checksum)", path);
        return -1;
    }
    if (key_len != key_n || key_len > len - TRAILER_BYTES - at || memcmp(buf + at, job_key, key_len) != 0) {
        snprintf(err, errlen, "%s: the checkpoint belongs to another job", path);
        return -1;
    }
    *body = at + key_len;
    return 0;
truncated:
    snprintf(err, errlen, "%s: damaged checkpoint (truncated to %zu bytes)", path, len);
    return -1;
}

int gp_checkpoint_read(const char *path, const gp_job *job, const char *job_key, gp_sim *s, gp_protocol_pos *pos,
                       gp_outcome *out, gp_checkpoint_extra *extra, char *err, size_t errlen)
{
    size_t key_len = strlen(job_key), len = 0;
    int missing;
    unsigned char *buf = slurp(path, max_file_bytes(job, key_len), &len, &missing, err, errlen);
    if (!buf)
        return missing ? 1 : -1;
    int rc = -1;
    size_t body = 0;
    if (verify(path, buf, len, job_key, &body, err, errlen) == 0) {
        stream r = {.mode = READING, .buf = buf, .len = len - TRAILER_BYTES, .pos = body, .job = job};
        if (xfer_body(&r, s, pos, out, extra) == 0 && r.pos != r.len)
            reject(&r, "%zu bytes after the contents", r.len - r.pos);
        if (r.bad)
            snprintf(err, errlen, "%s: damaged checkpoint (%s)", path, r.why[0] ? r.why : "unreadable contents");
        else
            rc = 0;
    }
    free(buf);
    return rc;
}
