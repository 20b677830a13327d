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

#define MAGIC "GPCKPT02"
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

typedef struct {
    FILE *f;
    uint64_t hash;
    int bad;
} stream;

static void put(stream *w, const void *data, size_t size)
{
    if (w->bad || size == 0)
        return;
    w->hash = fnv1a(w->hash, data, size);
    w->bad = fwrite(data, 1, size, w->f) != size;
}

static void get(stream *r, void *data, size_t size)
{
    if (r->bad || size == 0)
        return;
    r->bad = fread(data, 1, size, r->f) != size;
    if (!r->bad)
        r->hash = fnv1a(r->hash, data, size);
}

#define PUT(w, v) put((w), &(v), sizeof(v))
#define GET(r, v) get((r), &(v), sizeof(v))

/* The particle arrays, in one fixed order. */
enum { PARTICLE_ARRAYS = 20 };
static void particle_arrays(const gp_particles *p, double *a[PARTICLE_ARRAYS])
{
    double *all[PARTICLE_ARRAYS] = {p->x,  p->y,  p->z,  p->vx, p->vy, p->vz,     p->wx,   p->wy, p->wz, p->fx,
                                    p->fy, p->fz, p->tx, p->ty, p->tz, p->radius, p->mass, p->x0, p->y0, p->z0};
    memcpy(a, all, sizeof all);
}

static void put_sim(stream *w, const gp_sim *s)
{
    PUT(w, s->p.n);
    PUT(w, s->box);
    PUT(w, s->law);
    PUT(w, s->baro);
    PUT(w, s->barostat_on);
    PUT(w, s->skin);
    put(w, s->virial, sizeof s->virial);
    PUT(w, s->step);
    PUT(w, s->time);
    PUT(w, s->flips);
    PUT(w, s->rebuilds);
    size_t n = (size_t)s->p.n;
    put(w, s->p.id, n * sizeof(long));
    double *arrays[PARTICLE_ARRAYS];
    particle_arrays(&s->p, arrays);
    for (int k = 0; k < PARTICLE_ARRAYS; k++)
        put(w, arrays[k], n * sizeof(double));
    const gp_contacts *c = &s->contacts;
    size_t np = (size_t)c->n_pairs;
    PUT(w, c->n_pairs);
    PUT(w, c->skin);
    PUT(w, c->contact_cut);
    PUT(w, c->list_cut);
    PUT(w, c->builds);
    PUT(w, c->box_at_build);
    put(w, c->row, (n + 1) * sizeof(int));
    put(w, c->i, np * sizeof(int));
    put(w, c->j, np * sizeof(int));
    put(w, c->image, np);
    put(w, c->sx, np * sizeof(double));
    put(w, c->sy, np * sizeof(double));
    put(w, c->sz, np * sizeof(double));
    put(w, c->touch, np);
    put(w, c->fn, np * sizeof(double));
    put(w, c->ft, np * sizeof(double));
}

static int get_sim(stream *r, gp_sim *s)
{
    int n = 0;
    GET(r, n);
    if (r->bad || n < 1 || gp_particles_alloc(&s->p, n))
        return -1;
    GET(r, s->box);
    GET(r, s->law);
    GET(r, s->baro);
    GET(r, s->barostat_on);
    GET(r, s->skin);
    get(r, s->virial, sizeof s->virial);
    GET(r, s->step);
    GET(r, s->time);
    GET(r, s->flips);
    GET(r, s->rebuilds);
    get(r, s->p.id, (size_t)n * sizeof(long));
    double *arrays[PARTICLE_ARRAYS];
    particle_arrays(&s->p, arrays);
    for (int k = 0; k < PARTICLE_ARRAYS; k++)
        get(r, arrays[k], (size_t)n * sizeof(double));
    double r_max = 0.0;
    for (int i = 0; i < n; i++)
        r_max = fmax(r_max, s->p.radius[i]);
    gp_contacts *c = &s->contacts;
    int n_pairs = -1;
    GET(r, n_pairs);
    if (r->bad || n_pairs < 0 || gp_contacts_init(c, n, r_max, s->skin) || gp_contacts_reserve(c, n_pairs + 1))
        return -1;
    c->n_pairs = n_pairs;
    size_t np = (size_t)n_pairs;
    GET(r, c->skin);
    GET(r, c->contact_cut);
    GET(r, c->list_cut);
    GET(r, c->builds);
    GET(r, c->box_at_build);
    get(r, c->row, ((size_t)n + 1) * sizeof(int));
    get(r, c->i, np * sizeof(int));
    get(r, c->j, np * sizeof(int));
    get(r, c->image, np);
    get(r, c->sx, np * sizeof(double));
    get(r, c->sy, np * sizeof(double));
    get(r, c->sz, np * sizeof(double));
    get(r, c->touch, np);
    get(r, c->fn, np * sizeof(double));
    get(r, c->ft, np * sizeof(double));
    return r->bad ? -1 : 0;
}

static void put_pos(stream *w, const gp_protocol_pos *pos)
{
    PUT(w, pos->stage);
    PUT(w, pos->started);
    PUT(w, pos->k);
    PUT(w, pos->next_series);
    const gp_jam_detector *d = &pos->det;
    PUT(w, d->cfg);
    PUT(w, d->pdamp);
    PUT(w, d->n);
    PUT(w, d->peak);
    PUT(w, d->best_slope);
    PUT(w, d->t_jam);
    size_t n = (size_t)d->n;
    put(w, d->t, n * sizeof(double));
    put(w, d->ke, n * sizeof(double));
    put(w, d->phi, n * sizeof(double));
    put(w, d->pm, n * sizeof(double));
}

static int get_pos(stream *r, gp_protocol_pos *pos)
{
    GET(r, pos->stage);
    GET(r, pos->started);
    GET(r, pos->k);
    GET(r, pos->next_series);
    gp_jam_detector *d = &pos->det;
    GET(r, d->cfg);
    GET(r, d->pdamp);
    GET(r, d->n);
    GET(r, d->peak);
    GET(r, d->best_slope);
    GET(r, d->t_jam);
    if (r->bad || d->n < 0)
        return -1;
    size_t n = (size_t)d->n;
    d->cap = d->n;
    if (n) {
        double **a[] = {&d->t, &d->ke, &d->phi, &d->pm};
        for (int k = 0; k < 4; k++) {
            if (!(*a[k] = malloc(n * sizeof(double))))
                return -1;
            get(r, *a[k], n * sizeof(double));
        }
    }
    return r->bad ? -1 : 0;
}

static void put_outcome(stream *w, const gp_outcome *out, int nbins)
{
    PUT(w, nbins);
    PUT(w, out->n_states);
    for (int k = 0; k < out->n_states; k++) {
        gp_state st = out->states[k];
        st.histogram = NULL;
        PUT(w, st);
        put(w, out->states[k].histogram, (size_t)nbins * sizeof(double));
    }
    PUT(w, out->failed);
    put(w, out->error, sizeof out->error);
    PUT(w, out->ended);
    put(w, out->end, sizeof out->end);
    PUT(w, out->steps);
    PUT(w, out->max_momentum);
    PUT(w, out->flips);
    PUT(w, out->rebuilds);
}

static int get_outcome(stream *r, gp_outcome *out)
{
    int nbins = -1, n_states = -1;
    GET(r, nbins);
    GET(r, n_states);
    if (r->bad || nbins < 1 || n_states < 0)
        return -1;
    if (n_states && !(out->states = calloc((size_t)n_states, sizeof *out->states)))
        return -1;
    out->cap = n_states;
    for (int k = 0; k < n_states; k++) {
        gp_state *st = &out->states[k];
        GET(r, *st);
        st->histogram = malloc((size_t)nbins * sizeof(double));
        out->n_states = k + 1;
        if (r->bad || !st->histogram)
            return -1;
        get(r, st->histogram, (size_t)nbins * sizeof(double));
    }
    GET(r, out->failed);
    get(r, out->error, sizeof out->error);
    GET(r, out->ended);
    get(r, out->end, sizeof out->end);
    GET(r, out->steps);
    GET(r, out->max_momentum);
    GET(r, out->flips);
    GET(r, out->rebuilds);
    out->error[sizeof out->error - 1] = out->end[sizeof out->end - 1] = '\0';
    return r->bad ? -1 : 0;
}

int gp_checkpoint_write(const char *path, const char *job_key, const gp_sim *s, const gp_protocol_pos *pos,
                        const gp_outcome *out, const gp_checkpoint_extra *extra)
{
    size_t len = strlen(path) + 32;
    char *tmp = malloc(len);
    if (!tmp)
        return -1;
    snprintf(tmp, len, "%s.tmp.%ld", path, (long)getpid());
    stream w = {fopen(tmp, "wb"), FNV_OFFSET, 0};
    if (!w.f) {
        free(tmp);
        return -1;
    }
    uint32_t key_len = (uint32_t)strlen(job_key);
    put(&w, MAGIC, 8);
    PUT(&w, key_len);
    put(&w, job_key, key_len);
    put_sim(&w, s);
    put_pos(&w, pos);
    put_outcome(&w, out, extra->histogram_bins);
    PUT(&w, extra->wall_seconds);
    PUT(&w, extra->series_bytes);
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
    stream r = {f, FNV_OFFSET, 0};
    char magic[8];
    uint32_t key_len = 0;
    get(&r, magic, 8);
    GET(&r, key_len);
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
    get(&r, key, key_len);
    key[key_len] = '\0';
    if (r.bad || strcmp(key, job_key) != 0) {
        snprintf(err, errlen, "%s: the checkpoint belongs to another job (remove it to start over)", path);
        rc = -2;
        goto done;
    }
    int bad = get_sim(&r, s) || get_pos(&r, pos) || get_outcome(&r, out);
    if (!bad) {
        GET(&r, extra->wall_seconds);
        GET(&r, extra->series_bytes);
    }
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
