/* integrate.c: the time step (see integrate.h).  gp_sim_step is meant to
 * be read against docs/physics.md section 2; each phase is a named call. */
#include "integrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "isa.h"
#include "step_passes.h"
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

int gp_sim_status_repeats(gp_sim_status st)
{
    return st == GP_SIM_BOX_TOO_SMALL || st == GP_SIM_NOT_FINITE;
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
        free(s->skin_part);
        size_t n_blocks = ((size_t)p->n + GP_KINETIC_BLOCK - 1) / GP_KINETIC_BLOCK + 1;
        size_t n_rows = ((size_t)p->n + GP_ROW_BLOCK - 1) / GP_ROW_BLOCK + 1;
        s->dtfm = malloc((size_t)p->n * sizeof(double));
        s->dtir = malloc((size_t)p->n * sizeof(double));
        s->kin_part = malloc(6 * n_blocks * sizeof(double));
        s->skin_part = malloc(2 * n_rows * sizeof(double));
        s->work_n = 0;
        if (!s->dtfm || !s->dtir || !s->kin_part || !s->skin_part)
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
            /* LAMMPS Domain::pbc in lamda coordinates, any number of periods
             * at once.  f - floor(f) is bit for bit what adding (subtracting)
             * 1 until f is in [0, 1) gives: every such step but a last one
             * into [0, 1) from below is exact, and that last one rounds the
             * same exact f + n; but it ends for any f (the repeated steps
             * never did from 1e17 or more, where f + 1 == f).  A negative f
             * within half an ulp of 0 rounds up to 1, which is 0. */
            if (f[a] < 0.0 || f[a] >= 1.0) {
                f[a] -= floor(f[a]);
                if (f[a] >= 1.0)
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
    s->contacts.near.state_fresh = 0; /* wrapped and maybe re-sorted below */
    s->contacts.near.stale_known = 0;
    gp_sim_wrap(s);
    if (!s->keep_order && s->contacts.row && sort_particles(s))
        return GP_SIM_NOMEM;
    if (s->work_n != s->p.n && ensure_work(s))
        return GP_SIM_NOMEM;
    int rc = gp_contacts_build(&s->contacts, &s->p, &s->box, s->threads);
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

static gp_sim_status rebuild_if_needed(gp_sim *s, int tested, int list_stale)
{
    if (!flip_due(&s->box) &&
        !(tested ? list_stale : gp_contacts_need_rebuild(&s->contacts, &s->p, &s->box, s->threads)))
        return GP_SIM_OK;
    return gp_sim_rebuild(s);
}

static gp_sim_status compute_forces(gp_sim *s, gp_force_mode mode, const gp_force_then *then)
{
    const int layout = s->governor ? s->governor->max : s->threads;
    if (gp_force_compute(&s->law, &s->p, &s->contacts, &s->box, mode, s->record_forces, s->threads, layout,
                         s->virial, then))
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
    return compute_forces(s, GP_FORCE_SETUP, NULL);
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
        st = compute_forces(s, GP_FORCE_SETUP, NULL);
    return st;
}

/* The time step's passes over the particles are step_passes.h's, of the
 * path in use; here they are run over the threads' ranges. */
static void pass_consts_set(gp_pass_consts *c, const gp_sim *s, const gp_velocity_scaling *vs, const gp_box *old)
{
    *c = (gp_pass_consts){vs->g[0], vs->g[1], vs->g[2], vs->dthalf, vs->e3, vs->e4, vs->e5, s->law.dt,
                          old->lo[0], old->lo[1], old->lo[2], old->h_inv[0], old->h_inv[1], old->h_inv[2],
                          old->h_inv[3], old->h_inv[4], old->h_inv[5], s->box.lo[0], s->box.lo[1], s->box.lo[2],
                          s->box.h[0], s->box.h[1], s->box.h[2], s->box.h[3], s->box.h[4], s->box.h[5],
                          NULL, s->p.radius, s->p.mass, NULL, {0}, {0}, NULL, NULL, NULL, NULL, NULL, NULL};
}

/* Thread t's particles in the passes: its part of the near list when the
 * list is laid out for these threads (the particles whose forces it
 * computes, so their data is in its cache, and the parts follow the
 * threads' speeds: near.h), else an equal share; whole blocks of
 * GP_ROW_BLOCK either way.  Any split gives the same numbers. */
static void thread_range(const gp_sim *s, int t, int *i0, int *i1)
{
    const gp_near *nl = &s->contacts.near;
    const int n = s->p.n, threads = s->threads;
    if (nl->parts == threads && nl->part_start[threads] == n) {
        *i0 = nl->part_start[t], *i1 = nl->part_start[t + 1];
        return;
    }
    const long long blocks = (n + GP_ROW_BLOCK - 1) / GP_ROW_BLOCK;
    const int b0 = (int)(blocks * t / threads), b1 = (int)(blocks * (t + 1) / threads);
    *i0 = b0 * GP_ROW_BLOCK < n ? b0 * GP_ROW_BLOCK : n;
    *i1 = b1 * GP_ROW_BLOCK < n ? b1 * GP_ROW_BLOCK : n;
}

/* Whether the passes run on s->threads threads. */
static int passes_parallel(const gp_sim *s)
{
    return s->threads > 1 && s->p.n >= GP_PARALLEL_MIN;
}

/* Particles of steps 3-5 and 6-7 at a time: whole runs of GP_PACK_RUN (the
 * drift's skin tests are per run), few enough that their data stays in a
 * core's cache between the two passes, many enough that each pass's call
 * (which copies its constants) costs nothing. */
enum { KICK_DRIFT_CHUNK = 16 * GP_PACK_RUN };

/* Steps 3-5 and 6-7 over particles [i0, i1), a chunk at a time: each
 * particle gets the same operations in the same order as in two whole
 * passes, but its data comes from memory once, not twice. */
static void kick_drift_range(const gp_step_passes *pass, const gp_pass_arrays *a, const gp_pass_consts *kick,
                             const gp_pass_consts *drift, int i0, int i1)
{
    for (int r0 = i0; r0 < i1; r0 += KICK_DRIFT_CHUNK) {
        const int r1 = r0 + KICK_DRIFT_CHUNK < i1 ? r0 + KICK_DRIFT_CHUNK : i1;
        pass->scale_kick_remap(a, kick, r0, r1);
        pass->drift_remap(a, drift, r0, r1);
    }
}

/* Steps 3-7 over every thread's range (thread t takes iteration t of a
 * static schedule of chunk 1): one fork-join for both passes, since each
 * thread's range is the same in both. */
static void kick_drift(gp_sim *s, const gp_step_passes *pass, const gp_pass_consts *kick,
                       const gp_pass_consts *drift)
{
    const gp_pass_arrays a = {&s->p, s->dtfm, s->dtir};
    if (passes_parallel(s)) {
#pragma omp parallel for num_threads(s->threads) schedule(static, 1)
        for (int t = 0; t < s->threads; t++) {
            int i0, i1;
            thread_range(s, t, &i0, &i1);
            kick_drift_range(pass, &a, kick, drift, i0, i1);
        }
    } else {
        kick_drift_range(pass, &a, kick, drift, 0, s->p.n); /* no OpenMP region: its cost, at small sizes */
    }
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

/* Steps 10-11 and the kinetic tensor of the result (for step 12 and for
 * whoever measures the state next), by blocks of GP_KINETIC_BLOCK summed
 * as gp_stress_kinetic_tensor sums them. */
static void kick_scale_block(const gp_step_passes *pass, const gp_pass_arrays *a, const gp_pass_consts *pc,
                             double (*kin)[6], int n, int b)
{
    const int i0 = b * GP_KINETIC_BLOCK, i1 = i0 + GP_KINETIC_BLOCK < n ? i0 + GP_KINETIC_BLOCK : n;
    pass->kick_scale_kinetic(a, pc, i0, i1, kin[b]);
}

/* Steps 10-11 of particles [i0, i1) and their blocks' kinetic tensors, run
 * by the force evaluation as soon as their forces are final
 * (gp_force_then), on the thread that computed them. */
typedef struct {
    gp_sim *s;
    const gp_step_passes *pass;
    const gp_pass_consts *pc;
} kick_ctx;

static void kick_after_forces(void *ctx, int i0, int i1)
{
    const kick_ctx *k = ctx;
    const gp_pass_arrays a = {&k->s->p, k->s->dtfm, k->s->dtir};
    double(*kin)[6] = (double(*)[6])k->s->kin_part;
    for (int b = i0 / GP_KINETIC_BLOCK; b * GP_KINETIC_BLOCK < i1; b++)
        kick_scale_block(k->pass, &a, k->pc, kin, k->s->p.n, b);
}

/* The skin tests of the list and of the near list, for the drift pass to
 * take (gp_pass_consts); 0 when it cannot (the lists are not built for these
 * particles), and the tests are taken apart. */
static int skin_tests_set(gp_sim *s, gp_pass_consts *pc, gp_skin_test *list, gp_skin_test *near)
{
    const gp_contacts *c = &s->contacts;
    const gp_near *nl = &c->near;
    if (c->builds == 0 || !nl->valid || nl->relayout || nl->n_particles != s->p.n || !s->skin_part)
        return 0;
    gp_skin_test_set(list, &c->box_at_build, &s->box, c->list_cut, c->contact_cut);
    gp_skin_test_set(near, &nl->box_at_build, &s->box, nl->cut, c->contact_cut);
    memcpy(pc->list_a, list->a, sizeof list->a);
    memcpy(pc->near_a, near->a, sizeof near->a);
    pc->lx0 = s->p.x0, pc->ly0 = s->p.y0, pc->lz0 = s->p.z0;
    pc->nx0 = nl->x0, pc->ny0 = nl->y0, pc->nz0 = nl->z0;
    pc->skin = s->skin_part;
    return 1;
}

/* The drift pass's skin tests: whether the list must be rebuilt, and the
 * near list's answer left for the force evaluation (near.h). */
static int skin_tests_result(gp_sim *s, const gp_skin_test *list, const gp_skin_test *near)
{
    const int runs = (s->p.n + GP_PACK_RUN - 1) / GP_PACK_RUN;
    double u_list = 0.0, u_near = 0.0;
    for (int r = 0; r < runs; r++) {
        u_list = fmax(u_list, s->skin_part[2 * r]);
        u_near = fmax(u_near, s->skin_part[2 * r + 1]);
    }
    s->contacts.near.stale_known = near->always || u_near >= near->limit ? 2 : 1;
    return list->always || u_list >= list->limit;
}

static gp_sim_status step(gp_sim *s)
{
    gp_barostat *b = &s->baro;
    const int baro = s->barostat_on;
    gp_velocity_scaling vs = {{0, 0, 0}, 0, 0, 0, 0, 0};
    gp_box old = s->box;
    if (s->work_n != s->p.n && ensure_work(s))
        return GP_SIM_NOMEM;

    const gp_step_passes *pass = &gp_step_passes_for(gp_isa_active())[!baro ? 0 : b->triclinic ? 2 : 1];
    if (baro) {
        double kin[6];
        gp_sim_kinetic_tensor(s, kin);
        gp_barostat_half_kick(b, &s->p, kin, s->virial, &s->box); /* 1-2: K, P(n); box half-kick */
        gp_barostat_velocity_scaling(b, &vs);
        gp_barostat_remap_box(b, &s->box, &old);
    }
    /* Both halves of the box remap depend on the barostat alone, so both
     * passes' constants are known before either pass runs. */
    gp_pass_consts kick, pc;
    pass_consts_set(&kick, s, &vs, &old);                       /* 3, 4, 5 */
    if (baro)
        gp_barostat_remap_box(b, &s->box, &old);
    pass_consts_set(&pc, s, &vs, &old);                         /* 6, 7 */
    gp_near *nl = &s->contacts.near;
    if (nl->state && nl->n_particles == s->p.n) /* allocated for these particles */
        pc.state = nl->state;
    gp_skin_test list_test, near_test;
    const int tested = skin_tests_set(s, &pc, &list_test, &near_test);
    kick_drift(s, pass, &kick, &pc);                            /* 3-7 */
    nl->state_fresh = pc.state != NULL;
    const int list_stale = tested && skin_tests_result(s, &list_test, &near_test);
    gp_sim_status st = rebuild_if_needed(s, tested, list_stale); /* 8 */
    if (st != GP_SIM_OK)
        return st;
    /* The scaling of step 11 is the one of step 3: nothing since has
     * changed the barostat's rates. */
    pass_consts_set(&pc, s, &vs, &old);
    kick_ctx kick_of = {s, pass, &pc};
    const gp_force_then then = {kick_after_forces, &kick_of};
    if ((st = compute_forces(s, GP_FORCE_STEP, &then)) != GP_SIM_OK) /* 9; 10, 11 as each part's are done */
        return st;
    sum_kinetic_blocks(s, (s->p.n + GP_KINETIC_BLOCK - 1) / GP_KINETIC_BLOCK);
    if (baro)
        gp_barostat_half_kick(b, &s->p, s->kin, s->virial, &s->box); /* 12-13: K, P(n+1); box half-kick */
    s->step++;
    s->time += s->law.dt;
    if (baro && !box_is_finite(&s->box))
        return GP_SIM_NOT_FINITE;
    return GP_SIM_OK;
}

gp_sim_status gp_sim_step(gp_sim *s)
{
    if (!s->governor)
        return step(s);
    s->threads = gp_governor_step_begin(s->governor, gp_governor_clock());
    gp_sim_status st = step(s);
    gp_governor_step_end(s->governor, gp_governor_clock());
    return st;
}

void gp_sim_free(gp_sim *s)
{
    free(s->dtfm);
    free(s->dtir);
    free(s->kin_part);
    free(s->skin_part);
    s->dtfm = s->dtir = s->kin_part = s->skin_part = NULL;
    s->work_n = 0;
    gp_contacts_free(&s->contacts);
    gp_particles_free(&s->p);
}
