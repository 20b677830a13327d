/* checkpoint.c: write and read the state of a job run (see checkpoint.h). */
#include "checkpoint.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MAGIC "GPCKPT04"
#define MAX_KEY (1 << 20)

/* FNV-1a, 64 bit: detects a truncated or damaged file. */
static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *b = data;
    for (size_t k = 0; k < n; k++)
        h = (h ^ b[k]) * 0x100000001b3ULL;
    return h;
}
#define FNV_OFFSET 0xcbf29ce484222325ULL

/* One description of the file layout serves both directions: each field
 * is passed to xfer(), which writes it or reads it. */
typedef struct {
    FILE *f;
    int reading;
    uint64_t hash;
    int bad;
} stream;

static void xfer(stream *st, void *data, size_t size)
{
    if (st->bad || size == 0)
        return;
    if (st->reading) {
        st->bad = fread(data, 1, size, st->f) != size;
        if (st->bad)
            return;
    } else {
        st->bad = fwrite(data, 1, size, st->f) != size;
    }
    st->hash = fnv1a(st->hash, data, size);
}

#define XFER(st, v) xfer((st), &(v), sizeof(v))

/* The particle arrays, in one fixed order. */
enum { PARTICLE_ARRAYS = 20 };
static void particle_arrays(const gp_particles *p, double *a[PARTICLE_ARRAYS])
{
    double *all[PARTICLE_ARRAYS] = {p->x,  p->y,  p->z,  p->vx, p->vy, p->vz,     p->wx,   p->wy, p->wz, p->fx,
                                    p->fy, p->fz, p->tx, p->ty, p->tz, p->radius, p->mass, p->x0, p->y0, p->z0};
    memcpy(a, all, sizeof all);
}

/* Allocates what a reader is about to fill: particles, once n is known. */
static int reading_particles(stream *st, gp_sim *s, int n)
{
    return st->reading && (n < 1 || gp_particles_alloc(&s->p, n));
}

/* ... and the list, once its number of pairs is known. */
static int reading_contacts(stream *st, gp_sim *s, int n_pairs)
{
    if (!st->reading)
        return 0;
    double r_max = 0.0;
    for (int i = 0; i < s->p.n; i++)
        r_max = fmax(r_max, s->p.radius[i]);
    gp_contacts *c = &s->contacts;
    if (n_pairs < 0 || gp_contacts_init(c, s->p.n, r_max, s->skin) || gp_contacts_reserve(c, n_pairs + 1))
        return -1;
    c->n_pairs = n_pairs;
    return 0;
}

static int xfer_sim(stream *st, gp_sim *s)
{
    int n = s->p.n;
    XFER(st, n);
    if (st->bad || reading_particles(st, s, n))
        return -1;
    XFER(st, s->box);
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
    XFER(st, c->skin);
    XFER(st, c->contact_cut);
    XFER(st, c->list_cut);
    XFER(st, c->builds);
    XFER(st, c->box_at_build);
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
    return st->bad ? -1 : 0;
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
    if (st->bad || d->n < 0)
        return -1;
    size_t n = (size_t)d->n;
    if (st->reading && n &&
        (!(d->t = malloc(n * sizeof *d->t)) || !(d->ke = malloc(n * sizeof *d->ke)) ||
         !(d->iv = malloc(n * sizeof *d->iv))))
        return -1;
    xfer(st, d->t, n * sizeof *d->t);
    xfer(st, d->ke, n * sizeof *d->ke);
    xfer(st, d->iv, n * sizeof *d->iv);
    if (st->reading)
        d->cap = d->n;
    return st->bad ? -1 : 0;
}

static int xfer_outcome(stream *st, gp_outcome *out, int *nbins)
{
    XFER(st, *nbins);
    XFER(st, out->n_states);
    if (st->bad || *nbins < 1 || out->n_states < 0)
        return -1;
    size_t bins = (size_t)*nbins;
    if (st->reading) {
        out->cap = out->n_states;
        if (out->n_states && !(out->states = calloc((size_t)out->n_states, sizeof *out->states)))
            return -1;
    }
    for (int k = 0; k < out->n_states; k++) {
        gp_state *state = &out->states[k];
        double *histogram = state->histogram;
        XFER(st, *state); /* its histogram pointer is meaningless in the file */
        if (st->reading && !(histogram = malloc(bins * sizeof(double)))) {
            out->n_states = k;
            return -1;
        }
        state->histogram = histogram;
        xfer(st, histogram, bins * sizeof(double));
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
    return st->bad ? -1 : 0;
}

/* Everything after the header, in both directions. */
static int xfer_body(stream *st, gp_sim *s, gp_protocol_pos *pos, gp_outcome *out, gp_checkpoint_extra *extra)
{
    if (xfer_sim(st, s) || xfer_pos(st, pos) || xfer_outcome(st, out, &extra->histogram_bins))
        return -1;
    XFER(st, extra->wall_seconds);
    XFER(st, extra->series_bytes);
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
    stream w = {fopen(tmp, "wb"), 0, FNV_OFFSET, 0};
    if (!w.f) {
        free(tmp);
        return -1;
    }
    uint32_t key_len = (uint32_t)strlen(job_key);
    gp_checkpoint_extra e = *extra;
    xfer(&w, MAGIC, 8);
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

int gp_checkpoint_read(const char *path, const char *job_key, gp_sim *s, gp_protocol_pos *pos, gp_outcome *out,
                       gp_checkpoint_extra *extra, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        if (errno == ENOENT)
            return 1;
        snprintf(err, errlen, "%s: cannot open the checkpoint: %s", path, strerror(errno));
        return -1;
    }
    stream r = {f, 1, FNV_OFFSET, 0};
    char magic[8];
    uint32_t key_len = 0;
    xfer(&r, magic, 8);
    XFER(&r, key_len);
    int rc = -1;
    char *key = NULL;
    if (r.bad || memcmp(magic, MAGIC, 8) != 0) {
        snprintf(err, errlen, "%s: not a granpack checkpoint (or of another version)", path);
        goto done;
    }
    if (key_len > MAX_KEY || !(key = malloc(key_len + 1))) {
        snprintf(err, errlen, "%s: damaged checkpoint", path);
        goto done;
    }
    xfer(&r, key, key_len);
    key[key_len] = '\0';
    if (r.bad || strcmp(key, job_key) != 0) {
        snprintf(err, errlen, "%s: the checkpoint belongs to another job (remove it to start over)", path);
        rc = -2;
        goto done;
    }
    int bad = xfer_body(&r, s, pos, out, extra);
    uint64_t want = r.hash, sum = 0;
    if (bad || r.bad || fread(&sum, sizeof sum, 1, f) != 1 || sum != want || fgetc(f) != EOF) {
        snprintf(err, errlen, "%s: damaged or truncated checkpoint (remove it to start over)", path);
        goto done;
    }
    rc = 0;
done:
    free(key);
    fclose(f);
    return rc;
}
