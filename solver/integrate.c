/* integrate.c: the time step (see integrate.h).  gp_sim_step is meant to
 * be read against PHYSICS.md section 2; each phase is a named call. */
#include "integrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "stress.h"

const char *gp_sim_status_text(gp_sim_status st)
{
    switch (st) {
    case GP_SIM_OK: return "ok";
    case GP_SIM_NOMEM: return "out of memory";
    case GP_SIM_BOX_TOO_SMALL: return "periodic cell thinner than twice the neighbour cutoff";
    case GP_SIM_NOT_FINITE: return "state became NaN or infinite";
    }
    return "unknown status";
}

/* The per-particle factors of the kicks, as LAMMPS computes them each step
 * (dtf / m, dtfrotate / (r^2 m)): constant, so computed once. */
static int ensure_work(gp_sim *s)
{
    const gp_particles *p = &s->p;
    if (s->work_n != p->n || !s->dtfm) {
        free(s->dtfm);
        free(s->dtir);
        free(s->kin_part);
        size_t n_blocks = ((size_t)p->n + GP_KINETIC_BLOCK - 1) / GP_KINETIC_BLOCK + 1;
        s->dtfm = malloc((size_t)p->n * sizeof(double));
        s->dtir = malloc((size_t)p->n * sizeof(double));
        s->kin_part = malloc(6 * n_blocks * sizeof(double));
        s->work_n = 0;
        if (!s->dtfm || !s->dtir || !s->kin_part)
            return -1;
        s->work_n = p->n;
    }
    const double dtf = 0.5 * s->law.dt;
    const double dtfrotate = dtf / GP_INERTIA_FACTOR;
    for (int i = 0; i < p->n; i++) {
        s->dtfm[i] = dtf / p->mass[i];
        s->dtir[i] = dtfrotate / (p->radius[i] * p->radius[i] * p->mass[i]);
    }
    return 0;
}

void gp_sim_wrap(gp_sim *s)
{
    gp_particles *p = &s->p;
    for (int i = 0; i < p->n; i++) {
        double x[3] = {p->x[i], p->y[i], p->z[i]}, f[3];
        gp_box_to_frac(&s->box, x, f);
        for (int a = 0; a < 3; a++) {
            /* LAMMPS Domain::pbc in lamda coordinates, repeated if needed. */
            while (f[a] < 0.0)
                f[a] += 1.0;
            while (f[a] >= 1.0) {
                f[a] -= 1.0;
                if (f[a] < 0.0)
                    f[a] = 0.0;
            }
        }
        gp_box_from_frac(&s->box, f, x);
        p->x[i] = x[0];
        p->y[i] = x[1];
        p->z[i] = x[2];
    }
}

static int box_is_finite(const gp_box *b)
{
    for (int a = 0; a < 6; a++)
        if (!isfinite(b->h[a]))
            return 0;
    return isfinite(b->lo[0]) && isfinite(b->lo[1]) && isfinite(b->lo[2]);
}

/* Sorts the particles by the cell of the binned neighbour build (stable:
 * by index within a cell), so that the particles a pass visits together sit
 * together in memory.  The order is a function of the state alone, so a
 * run resumed from a checkpoint sorts exactly as the uninterrupted run. */
static int sort_particles(gp_sim *s)
{
    gp_particles *p = &s->p;
    const int n = p->n;
    int n_cells = 0, rc = -1;
    int *cell = malloc(((size_t)n + 1) * sizeof(int)), *order = malloc(((size_t)n + 1) * sizeof(int));
    int *inv = malloc(((size_t)n + 1) * sizeof(int)), *start = NULL;
    if (!cell || !order || !inv)
        goto out;
    gp_contacts_cells(&s->contacts, p, &s->box, cell, &n_cells);
    if (!(start = calloc((size_t)n_cells + 1, sizeof(int))))
        goto out;
    for (int k = 0; k < n; k++)
        start[cell[k] + 1]++;
    for (int c = 0; c < n_cells; c++)
        start[c + 1] += start[c];
    int moved = 0;
    for (int k = 0; k < n; k++) {
        int m = start[cell[k]]++;
        order[m] = k;
        inv[k] = m;
        moved |= m != k;
    }
    rc = 0;
    if (moved) {
        rc = -1;
        if (gp_contacts_renumber(&s->contacts, inv) || gp_particles_permute(p, order))
            goto out;
        s->kin_valid = 0;
        s->work_n = -1; /* per-particle factors: recomputed in the new order */
        rc = 0;
    }
out:
    free(cell);
    free(order);
    free(inv);
    free(start);
    return rc;
}

gp_sim_status gp_sim_rebuild(gp_sim *s)
{
    if (!box_is_finite(&s->box))
        return GP_SIM_NOT_FINITE;
    if (gp_box_flip(&s->box))
        s->flips++;
    gp_sim_wrap(s);
    if (!s->keep_order && s->contacts.row && sort_particles(s))
        return GP_SIM_NOMEM;
    if (s->work_n != s->p.n && ensure_work(s))
        return GP_SIM_NOMEM;
    int rc = gp_contacts_build(&s->contacts, &s->p, &s->box);
    if (rc == -1)
        return GP_SIM_NOMEM;
    if (rc == -2)
        return GP_SIM_BOX_TOO_SMALL;
    s->rebuilds++;
    return GP_SIM_OK;
}

/* A flip is due when a tilt passed its limit: only the representation
 * changes, but the list's image codes must be rebuilt with it. */
static int flip_due(const gp_box *b)
{
    double xmax = GP_BOX_FLIP_LIMIT * b->h[0], ymax = GP_BOX_FLIP_LIMIT * b->h[1];
    return b->yz < -ymax || b->yz >= ymax || b->xz < -xmax || b->xz >= xmax || b->xy < -xmax ||
           b->xy >= xmax;
}

static gp_sim_status rebuild_if_needed(gp_sim *s)
{
    if (!flip_due(&s->box) && !gp_contacts_need_rebuild(&s->contacts, &s->p, &s->box, s->threads))
        return GP_SIM_OK;
    return gp_sim_rebuild(s);
}

static gp_sim_status compute_forces(gp_sim *s, gp_force_mode mode)
{
    if (gp_force_compute(&s->law, &s->p, &s->contacts, &s->box, mode, s->record_forces, s->threads, s->virial))
        return GP_SIM_NOMEM;
    return GP_SIM_OK;
}

gp_sim_status gp_sim_setup(gp_sim *s)
{
    double r_max = 0.0;
    for (int i = 0; i < s->p.n; i++)
        r_max = fmax(r_max, s->p.radius[i]);
    if (gp_contacts_init(&s->contacts, s->p.n, r_max, s->skin))
        return GP_SIM_NOMEM;
    gp_sim_status st = gp_sim_rebuild(s);
    if (st != GP_SIM_OK)
        return st;
    s->kin_valid = 0;
    if (ensure_work(s))
        return GP_SIM_NOMEM;
    return compute_forces(s, GP_FORCE_SETUP);
}

void gp_sim_kinetic_tensor(gp_sim *s, double k[6])
{
    if (!s->kin_valid) {
        gp_stress_kinetic_tensor(&s->p, s->kin);
        s->kin_valid = 1;
    }
    memcpy(k, s->kin, sizeof s->kin);
}

gp_sim_status gp_sim_dilate(gp_sim *s, double factor)
{
    gp_box *b = &s->box;
    gp_box old = *b;
    double lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        double centre = 0.5 * (b->lo[a] + b->hi[a]);
        lo[a] = centre + factor * (b->lo[a] - centre);
        hi[a] = centre + factor * (b->hi[a] - centre);
    }
    gp_box_set(b, lo, hi, factor * b->xy, factor * b->xz, factor * b->yz);
    gp_particles *p = &s->p;
    for (int i = 0; i < p->n; i++) {
        double x[3] = {p->x[i], p->y[i], p->z[i]}, f[3];
        gp_box_to_frac(&old, x, f);
        gp_box_from_frac(b, f, x);
        p->x[i] = x[0], p->y[i] = x[1], p->z[i] = x[2];
    }
    return gp_sim_resetup(s);
}

gp_sim_status gp_sim_resetup(gp_sim *s)
{
    s->kin_valid = 0;
    gp_sim_status st = ensure_work(s) ? GP_SIM_NOMEM : gp_sim_rebuild(s);
    if (st == GP_SIM_OK)
        st = compute_forces(s, GP_FORCE_SETUP);
    return st;
}

/* The arrays of the time step's passes, restrict so that they vectorise
 * (each pass is elementwise: any order of the particles gives the same
 * bits). */
#define STEP_ARRAYS(s)                                                                                     \
    gp_particles *p_ = &(s)->p;                                                                         \
    double *restrict x = p_->x, *restrict y = p_->y, *restrict z = p_->z;                                 \
    double *restrict vx = p_->vx, *restrict vy = p_->vy, *restrict vz = p_->vz;                           \
    double *restrict wx = p_->wx, *restrict wy = p_->wy, *restrict wz = p_->wz;                           \
    const double *restrict fx = p_->fx, *restrict fy = p_->fy, *restrict fz = p_->fz;                     \
    const double *restrict tx = p_->tx, *restrict ty = p_->ty, *restrict tz = p_->tz;                     \
    const double *restrict dtfm = (s)->dtfm, *restrict dtir = (s)->dtir;                                 \
    (void)x, (void)y, (void)z, (void)wx, (void)wy, (void)wz, (void)tx, (void)ty, (void)tz, (void)fx,      \
        (void)fy, (void)fz, (void)dtfm, (void)dtir

/* v += (dt/2) F/m, w += (dt/2) tau/I, with the factors of ensure_work. */
#define KICK(i)                                                                                            \
    do {                                                                                                   \
        vx[i] += dtfm[i] * fx[i];                                                                          \
        vy[i] += dtfm[i] * fy[i];                                                                          \
        vz[i] += dtfm[i] * fz[i];                                                                          \
        wx[i] += dtir[i] * tx[i];                                                                          \
        wy[i] += dtir[i] * ty[i];                                                                          \
        wz[i] += dtir[i] * tz[i];                                                                          \
    } while (0)

/* The time step's passes over the particles, one function for each
 * combination of barostat and triclinic scaling, with the flags as literals
 * (not parameters, which OpenMP would capture as variables), so that the
 * loops have no branch and vectorise. */
#define SCALE(BARO, TRI, i)                                                                                \
    do {                                                                                                   \
        if (BARO) {                                                                                        \
            vx[i] *= g0;                                                                                   \
            vy[i] *= g1;                                                                                   \
            vz[i] *= g2;                                                                                   \
            if (TRI) {                                                                                     \
                vx[i] += -dthalf * (vy[i] * e5 + vz[i] * e4);                                              \
                vy[i] += -dthalf * vz[i] * e3;                                                             \
            }                                                                                              \
            vx[i] *= g0;                                                                                   \
            vy[i] *= g1;                                                                                   \
            vz[i] *= g2;                                                                                   \
        }                                                                                                  \
    } while (0)

/* The scaling's factors as locals: read through a pointer, the compiler
 * would have to reload them after every store to a velocity. */
#define SCALING_LOCALS(vs)                                                                                 \
    const double g0 = (vs)->g[0], g1 = (vs)->g[1], g2 = (vs)->g[2], dthalf = (vs)->dthalf;                 \
    const double e3 = (vs)->e3, e4 = (vs)->e4, e5 = (vs)->e5;                                              \
    (void)g0, (void)g1, (void)g2, (void)dthalf, (void)e3, (void)e4, (void)e5

/* x keeps its fractional coordinates from box `old` to the current one, in
 * the operations of gp_box_to_frac and gp_box_from_frac. */
#define REMAP(BARO, i)                                                                                     \
    do {                                                                                                   \
        if (BARO) {                                                                                        \
            const double d0 = x[i] - olo0, d1 = y[i] - olo1, d2 = z[i] - olo2;                             \
            const double s0 = oi0 * d0 + oi5 * d1 + oi4 * d2, s1 = oi1 * d1 + oi3 * d2, s2 = oi2 * d2;    \
            x[i] = nh0 * s0 + nh5 * s1 + nh4 * s2 + nlo0;                                                  \
            y[i] = nh1 * s1 + nh3 * s2 + nlo1;                                                             \
            z[i] = nh2 * s2 + nlo2;                                                                        \
        }                                                                                                  \
    } while (0)

#define REMAP_LOCALS(old, now)                                                                             \
    const double olo0 = (old)->lo[0], olo1 = (old)->lo[1], olo2 = (old)->lo[2];                            \
    const double oi0 = (old)->h_inv[0], oi1 = (old)->h_inv[1], oi2 = (old)->h_inv[2];                      \
    const double oi3 = (old)->h_inv[3], oi4 = (old)->h_inv[4], oi5 = (old)->h_inv[5];                      \
    const double nlo0 = (now)->lo[0], nlo1 = (now)->lo[1], nlo2 = (now)->lo[2];                            \
    const double nh0 = (now)->h[0], nh1 = (now)->h[1], nh2 = (now)->h[2];                                  \
    const double nh3 = (now)->h[3], nh4 = (now)->h[4], nh5 = (now)->h[5];                                  \
    (void)olo0, (void)olo1, (void)olo2, (void)oi0, (void)oi1, (void)oi2, (void)oi3, (void)oi4, (void)oi5,  \
        (void)nlo0, (void)nlo1, (void)nlo2, (void)nh0, (void)nh1, (void)nh2, (void)nh3, (void)nh4, (void)nh5

#define STEP_PASSES(SUFFIX, BARO, TRI)                                                                     \
    /* Steps 3-5: barostat scaling, kick, remap of the positions from box                                \
     * `old` to the current one. */                                                                        \
    static void scale_kick_remap_##SUFFIX(gp_sim *s, const gp_velocity_scaling *vs, const gp_box *old)    \
    {                                                                                                      \
        STEP_ARRAYS(s);                                                                                    \
        const int n = p_->n;                                                                               \
        SCALING_LOCALS(vs);                                                                                \
        REMAP_LOCALS(old, &s->box);                                                                        \
        _Pragma("omp parallel for simd num_threads(s->threads) if (s->threads > 1 && n >= GP_PARALLEL_MIN) schedule(static)")     \
        for (int i = 0; i < n; i++) {                                                                      \
            SCALE(BARO, TRI, i);                                                                           \
            KICK(i);                                                                                       \
            REMAP(BARO, i);                                                                                \
        }                                                                                                  \
    }                                                                                                      \
    /* Steps 6-7: drift, remap. */                                                                         \
    static void drift_remap_##SUFFIX(gp_sim *s, const gp_box *old)                                        \
    {                                                                                                      \
        STEP_ARRAYS(s);                                                                                    \
        const int n = p_->n;                                                                               \
        const double dtv = s->law.dt;                                                                      \
        REMAP_LOCALS(old, &s->box);                                                                        \
        _Pragma("omp parallel for simd num_threads(s->threads) if (s->threads > 1 && n >= GP_PARALLEL_MIN) schedule(static)")     \
        for (int i = 0; i < n; i++) {                                                                      \
            x[i] += dtv * vx[i];                                                                           \
            y[i] += dtv * vy[i];                                                                           \
            z[i] += dtv * vz[i];                                                                           \
            REMAP(BARO, i);                                                                                \
        }                                                                                                  \
    }                                                                                                      \
    /* Steps 10-11 and the kinetic tensor of the result (for step 12 and for                             \
     * whoever measures the state next), by blocks of GP_KINETIC_BLOCK summed                             \
     * as gp_stress_kinetic_tensor sums them: the updates vectorise, the sum                               \
     * of each block stays in particle order. */                                                          \
    static void kick_scale_measure_##SUFFIX(gp_sim *s, const gp_velocity_scaling *vs)                     \
    {                                                                                                      \
        STEP_ARRAYS(s);                                                                                    \
        const int n = p_->n;                                                                               \
        const int n_blocks = (n + GP_KINETIC_BLOCK - 1) / GP_KINETIC_BLOCK;                                \
        double(*part)[6] = (double(*)[6])s->kin_part;                                                      \
        SCALING_LOCALS(vs);                                                                                \
        _Pragma("omp parallel for num_threads(s->threads) if (s->threads > 1 && n >= GP_PARALLEL_MIN) schedule(static)")          \
        for (int b = 0; b < n_blocks; b++) {                                                               \
            const int i0 = b * GP_KINETIC_BLOCK;                                                           \
            const int i1 = i0 + GP_KINETIC_BLOCK < n ? i0 + GP_KINETIC_BLOCK : n;                          \
            _Pragma("omp simd")                                                                            \
            for (int i = i0; i < i1; i++) {                                                                \
                KICK(i);                                                                                   \
                SCALE(BARO, TRI, i);                                                                       \
            }                                                                                              \
            double t[6] = {0, 0, 0, 0, 0, 0};                                                              \
            for (int i = i0; i < i1; i++)                                                                  \
                gp_stress_kinetic_add(p_, i, t);                                                           \
            memcpy(part[b], t, sizeof t);                                                                  \
        }                                                                                                  \
        sum_kinetic_blocks(s, n_blocks);                                                                   \
    }

static void sum_kinetic_blocks(gp_sim *s, int n_blocks)
{
    const double(*part)[6] = (const double(*)[6])s->kin_part;
    double sum[6] = {0, 0, 0, 0, 0, 0};
    for (int b = 0; b < n_blocks; b++)
        for (int a = 0; a < 6; a++)
            sum[a] += part[b][a];
    memcpy(s->kin, sum, sizeof sum);
    s->kin_valid = 1;
}

STEP_PASSES(fixed_box, 0, 0)
STEP_PASSES(ortho, 1, 0)
STEP_PASSES(tri, 1, 1)

typedef struct {
    void (*scale_kick_remap)(gp_sim *, const gp_velocity_scaling *, const gp_box *);
    void (*drift_remap)(gp_sim *, const gp_box *);
    void (*kick_scale_measure)(gp_sim *, const gp_velocity_scaling *);
} step_passes;

static const step_passes passes[3] = {
    {scale_kick_remap_fixed_box, drift_remap_fixed_box, kick_scale_measure_fixed_box},
    {scale_kick_remap_ortho, drift_remap_ortho, kick_scale_measure_ortho},
    {scale_kick_remap_tri, drift_remap_tri, kick_scale_measure_tri},
};

gp_sim_status gp_sim_step(gp_sim *s)
{
    gp_barostat *b = &s->baro;
    const int baro = s->barostat_on;
    gp_velocity_scaling vs = {{0, 0, 0}, 0, 0, 0, 0, 0};
    gp_box old = s->box;
    if (s->work_n != s->p.n && ensure_work(s))
        return GP_SIM_NOMEM;

    const step_passes *pass = &passes[!baro ? 0 : b->triclinic ? 2 : 1];
    if (baro) {
        double kin[6];
        gp_sim_kinetic_tensor(s, kin);
        gp_barostat_half_kick(b, &s->p, kin, s->virial, &s->box); /* 1-2: K, P(n); box half-kick */
        gp_barostat_velocity_scaling(b, &vs);
        gp_barostat_remap_box(b, &s->box, &old);
    }
    pass->scale_kick_remap(s, &vs, &old);                     /* 3, 4, 5 */
    if (baro)
        gp_barostat_remap_box(b, &s->box, &old);
    pass->drift_remap(s, &old);                               /* 6, 7 */
    gp_sim_status st = rebuild_if_needed(s);                  /* 8 */
    if (st != GP_SIM_OK)
        return st;
    if ((st = compute_forces(s, GP_FORCE_STEP)) != GP_SIM_OK) /* 9 */
        return st;
    if (baro)
        gp_barostat_velocity_scaling(b, &vs);
    pass->kick_scale_measure(s, &vs);                         /* 10, 11 */
    if (baro)
        gp_barostat_half_kick(b, &s->p, s->kin, s->virial, &s->box); /* 12-13: K, P(n+1); box half-kick */
    s->step++;
    s->time += s->law.dt;
    if (baro && !box_is_finite(&s->box))
        return GP_SIM_NOT_FINITE;
    return GP_SIM_OK;
}

void gp_sim_free(gp_sim *s)
{
    free(s->dtfm);
    free(s->dtir);
    free(s->kin_part);
    s->dtfm = s->dtir = s->kin_part = NULL;
    s->work_n = 0;
    gp_contacts_free(&s->contacts);
    gp_particles_free(&s->p);
}
