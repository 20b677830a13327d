/* step_passes.c: the time step's passes over the particles (see
 * step_passes.h and docs/physics.md section 2).  The Makefile compiles this
 * file once per instruction-set path, with GP_STEP_PASSES naming the path's
 * table and the path's flags: the same operations in every lane of every
 * path. */
#include "step_passes.h"

#include <string.h>

#include "contacts.h"
#include "near.h"
#include "stress.h"

#define RANGE_PARAMS                                                                                       \
    double *restrict x, double *restrict y, double *restrict z, double *restrict vx, double *restrict vy,  \
        double *restrict vz, double *restrict wx, double *restrict wy, double *restrict wz,                \
        const double *restrict fx, const double *restrict fy, const double *restrict fz,                   \
        const double *restrict tx, const double *restrict ty, const double *restrict tz,                   \
        const double *restrict dtfm, const double *restrict dtir, const gp_pass_consts *pc, int i0, int i1

#define RANGE_ARGS(a)                                                                                      \
    (a)->p->x, (a)->p->y, (a)->p->z, (a)->p->vx, (a)->p->vy, (a)->p->vz, (a)->p->wx, (a)->p->wy,          \
        (a)->p->wz, (a)->p->fx, (a)->p->fy, (a)->p->fz, (a)->p->tx, (a)->p->ty, (a)->p->tz, (a)->dtfm,     \
        (a)->dtir

#define CONSTS_LOCALS(pc) const gp_pass_consts c = *(pc)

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

/* The barostat's velocity scaling (barostat.h), in LAMMPS's operations. */
#define SCALE(BARO, TRI, i)                                                                                \
    do {                                                                                                   \
        if (BARO) {                                                                                        \
            vx[i] *= c.g0;                                                                                 \
            vy[i] *= c.g1;                                                                                 \
            vz[i] *= c.g2;                                                                                 \
            if (TRI) {                                                                                     \
                vx[i] += -c.dthalf * (vy[i] * c.e5 + vz[i] * c.e4);                                        \
                vy[i] += -c.dthalf * vz[i] * c.e3;                                                         \
            }                                                                                              \
            vx[i] *= c.g0;                                                                                 \
            vy[i] *= c.g1;                                                                                 \
            vz[i] *= c.g2;                                                                                 \
        }                                                                                                  \
    } while (0)

#define REMAP(BARO, i)                                                                                     \
    do {                                                                                                   \
        if (BARO) {                                                                                        \
            const double d0 = x[i] - c.olo0, d1 = y[i] - c.olo1, d2 = z[i] - c.olo2;                       \
            const double s0 = c.oi0 * d0 + c.oi5 * d1 + c.oi4 * d2;                                        \
            const double s1 = c.oi1 * d1 + c.oi3 * d2, s2 = c.oi2 * d2;                                    \
            x[i] = c.nh0 * s0 + c.nh5 * s1 + c.nh4 * s2 + c.nlo0;                                          \
            y[i] = c.nh1 * s1 + c.nh3 * s2 + c.nlo1;                                                       \
            z[i] = c.nh2 * s2 + c.nlo2;                                                                    \
        }                                                                                                  \
    } while (0)

#define UNUSED_RANGE_PARAMS                                                                                \
    (void)x, (void)y, (void)z, (void)wx, (void)wy, (void)wz, (void)fx, (void)fy, (void)fz, (void)tx,      \
        (void)ty, (void)tz, (void)dtfm, (void)dtir

#define STEP_PASSES(SUFFIX, BARO, TRI)                                                                     \
    /* Steps 3-5: barostat scaling, kick, remap. */                                                        \
    static void scale_kick_remap_range_##SUFFIX(RANGE_PARAMS)                                              \
    {                                                                                                      \
        CONSTS_LOCALS(pc);                                                                                 \
        UNUSED_RANGE_PARAMS;                                                                               \
        for (int i = i0; i < i1; i++) {                                                                    \
            SCALE(BARO, TRI, i);                                                                           \
            KICK(i);                                                                                       \
            REMAP(BARO, i);                                                                                \
        }                                                                                                  \
    }                                                                                                      \
    /* Steps 6-7: drift, remap; and the near list's state packed from the                                \
     * new positions, a run at a time while they are in cache. */                                          \
    static void drift_remap_range_##SUFFIX(RANGE_PARAMS)                                                   \
    {                                                                                                      \
        CONSTS_LOCALS(pc);                                                                                 \
        UNUSED_RANGE_PARAMS;                                                                               \
        for (int r0 = i0; r0 < i1; r0 += GP_PACK_RUN) {                                                       \
            const int r1 = r0 + GP_PACK_RUN < i1 ? r0 + GP_PACK_RUN : i1;                                        \
            for (int i = r0; i < r1; i++) {                                                                \
                x[i] += c.dtv * vx[i];                                                                     \
                y[i] += c.dtv * vy[i];                                                                     \
                z[i] += c.dtv * vz[i];                                                                     \
                REMAP(BARO, i);                                                                            \
            }                                                                                              \
            for (int i = r0; i < r1 && c.state; i++)                                                       \
                gp_near_pack_fields(c.state + GP_NEAR_STATE * i, x[i], y[i], z[i], c.radius[i], c.mass[i], \
                                    vx[i], vy[i], vz[i], wx[i], wy[i], wz[i]);                             \
            if (c.skin) {                                                                                  \
                double u_list = 0.0, u_near = 0.0;                                                         \
                _Pragma("omp simd reduction(max : u_list, u_near)")                                        \
                for (int i = r0; i < r1; i++) {                                                            \
                    const double ul = gp_skin_u2(c.list_a, x[i], y[i], z[i], c.lx0[i], c.ly0[i], c.lz0[i]); \
                    const double un = gp_skin_u2(c.near_a, x[i], y[i], z[i], c.nx0[i], c.ny0[i], c.nz0[i]); \
                    u_list = ul > u_list ? ul : u_list;                                                    \
                    u_near = un > u_near ? un : u_near;                                                    \
                }                                                                                          \
                c.skin[2 * (r0 / GP_PACK_RUN)] = u_list;                                                      \
                c.skin[2 * (r0 / GP_PACK_RUN) + 1] = u_near;                                                  \
            }                                                                                              \
        }                                                                                                  \
    }                                                                                                      \
    /* Steps 10-11. */                                                                                     \
    static void kick_scale_range_##SUFFIX(RANGE_PARAMS)                                                    \
    {                                                                                                      \
        CONSTS_LOCALS(pc);                                                                                 \
        UNUSED_RANGE_PARAMS;                                                                               \
        for (int i = i0; i < i1; i++) {                                                                    \
            KICK(i);                                                                                       \
            SCALE(BARO, TRI, i);                                                                           \
        }                                                                                                  \
    }                                                                                                      \
    static void scale_kick_remap_##SUFFIX(const gp_pass_arrays *a, const gp_pass_consts *pc, int i0, int i1)  \
    {                                                                                                      \
        scale_kick_remap_range_##SUFFIX(RANGE_ARGS(a), pc, i0, i1);                                        \
    }                                                                                                      \
    static void drift_remap_##SUFFIX(const gp_pass_arrays *a, const gp_pass_consts *pc, int i0, int i1)   \
    {                                                                                                      \
        drift_remap_range_##SUFFIX(RANGE_ARGS(a), pc, i0, i1);                                             \
    }                                                                                                      \
    /* The kinetic tensor after the kick's range function has returned (its                             \
     * restrict arrays are then no longer the only way to them). */                                        \
    static void kick_scale_kinetic_##SUFFIX(const gp_pass_arrays *a, const gp_pass_consts *pc, int i0,     \
                                            int i1, double kin[6])                                         \
    {                                                                                                      \
        kick_scale_range_##SUFFIX(RANGE_ARGS(a), pc, i0, i1);                                              \
        double t[6] = {0, 0, 0, 0, 0, 0};                                                                  \
        for (int i = i0; i < i1; i++)                                                                      \
            gp_stress_kinetic_add(a->p, i, t);                                                             \
        memcpy(kin, t, sizeof t);                                                                          \
    }

STEP_PASSES(fixed_box, 0, 0)
STEP_PASSES(ortho, 1, 0)
STEP_PASSES(tri, 1, 1)

const gp_step_passes GP_STEP_PASSES[3] = {
    {scale_kick_remap_fixed_box, drift_remap_fixed_box, kick_scale_kinetic_fixed_box},
    {scale_kick_remap_ortho, drift_remap_ortho, kick_scale_kinetic_ortho},
    {scale_kick_remap_tri, drift_remap_tri, kick_scale_kinetic_tri},
};
