/* integrate.h: a simulation (box, particles, contacts, barostat) and its
 * velocity-Verlet time step in exactly the order of docs/physics.md section 2.
 * Everything is allocated by gp_sim_setup (or the first step after a
 * checkpoint is restored), except at a neighbour rebuild: gp_sim_step then
 * sorts the particles through scratch arrays (freed before it returns) and
 * grows the pair arrays when the rebuild outgrows them. */
#ifndef GP_INTEGRATE_H
#define GP_INTEGRATE_H

#include "barostat.h"
#include "box.h"
#include "contacts.h"
#include "force.h"
#include "governor.h"
#include "particles.h"

typedef struct {
    gp_box box;
    gp_particles p;
    gp_contacts contacts;
    gp_contact_law law;
    gp_barostat baro;
    int barostat_on;          /* 0: fixed box (validation of the contact law) */
    int threads;              /* threads of the time step (0 or 1: one); results do not
                                 depend on it, bit for bit */
    gp_governor *governor;    /* when set, it chooses `threads` before each step (governor.h);
                                 NULL: `threads` as set */
    int keep_order;           /* 1: never sort the particles in space (for code that follows
                                 them by index); 0, the default: sort at every rebuild */
    double skin;              /* Verlet skin of the neighbour list */
    double virial[6];         /* of the last force evaluation */
    int record_forces;        /* force evaluations store |F_n|, |F_t| per pair: set it for
                                 the step whose contacts are to be measured */
    long step;
    double time;
    long flips, rebuilds;
    /* Derived state, never checkpointed: a function of the state above. */
    double kin[6];            /* kinetic tensor of the current velocities, when kin_valid */
    int kin_valid;
    int work_n;               /* particles the per-particle factors below are for */
    double *dtfm, *dtir;      /* (dt/2) / m and (dt/2) / I of each particle */
    double *kin_part;         /* 6 per block of GP_KINETIC_BLOCK particles */
    double *skin_part;        /* 2 per block of GP_ROW_BLOCK particles: the largest squared
                                 displacements of the drift pass's skin tests (list, near) */
} gp_sim;

typedef enum {
    GP_SIM_OK = 0,
    GP_SIM_NOMEM = -1,
    GP_SIM_BOX_TOO_SMALL = -2, /* cell thinner than twice the neighbour cutoff */
    GP_SIM_NOT_FINITE = -3,    /* the box or a position became NaN/Inf */
} gp_sim_status;

/* Builds the neighbour list for the particles and box already in *s
 * (law, skin, barostat set by the caller) and evaluates the initial forces
 * without advancing shear histories, as LAMMPS's run setup does. */
gp_sim_status gp_sim_setup(gp_sim *s);

/* The setup of a new LAMMPS run on the current state: the list rebuilt and
 * the forces re-evaluated without advancing histories. */
gp_sim_status gp_sim_resetup(gp_sim *s);

/* Dilates the cell about its centre by `factor` in every length, the
 * particles following affinely (fractional coordinates kept, velocities and
 * histories unchanged), then rebuilds the list and re-evaluates the forces
 * without advancing histories (a new run's setup). */
gp_sim_status gp_sim_dilate(gp_sim *s, double factor);

/* One time step n -> n + 1, on s->threads threads (chosen by s->governor
 * first when there is one). */
gp_sim_status gp_sim_step(gp_sim *s);

/* The kinetic tensor of the current velocities (stress.h), which the time
 * step leaves computed.  Code that changes velocities outside gp_sim_step
 * must call gp_sim_setup or gp_sim_resetup before stepping again. */
void gp_sim_kinetic_tensor(gp_sim *s, double k[6]);

/* Maps every particle into the primary cell through fractional coordinates. */
void gp_sim_wrap(gp_sim *s);

/* Flips the box if a tilt is past its limit, wraps and rebuilds the list. */
gp_sim_status gp_sim_rebuild(gp_sim *s);

void gp_sim_free(gp_sim *s);

/* Message for a status code. */
const char *gp_sim_status_text(gp_sim_status st);

/* Whether a failure with this status repeats on every run of the same job
 * (the run is deterministic: a non-finite state, a cell too thin); out of
 * memory may not. */
int gp_sim_status_repeats(gp_sim_status st);

#endif
