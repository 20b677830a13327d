/* particles.h: the spheres, as a structure of arrays so that every phase
 * of the time step streams the arrays it needs.  Indices 0..n-1 change only
 * when the solver sorts the particles in space (integrate.c, at neighbour
 * rebuilds: neighbours then sit close in memory); the atom id is what
 * identifies a sphere, and files list spheres in id order. */
#ifndef GP_PARTICLES_H
#define GP_PARTICLES_H

/* Moment of inertia of a solid sphere, I = 0.4 m R^2 (LAMMPS INERTIA). */
#define GP_INERTIA_FACTOR 0.4

typedef struct {
    int n;
    long *id;                 /* LAMMPS atom id, for data files and dumps */
    double *x, *y, *z;
    double *vx, *vy, *vz;
    double *wx, *wy, *wz;     /* angular velocities */
    double *fx, *fy, *fz;
    double *tx, *ty, *tz;     /* torques */
    double *radius, *mass;
    double *x0, *y0, *z0;     /* positions at the last neighbour build */
} gp_particles;

/* Fewer particles (or pairs) than this run on one thread whatever the
 * thread count asks: a parallel region costs more than it saves there, and
 * the numbers do not depend on it. */
enum { GP_PARALLEL_MIN = 2048 };

/* Particles per block of the blocked sums (the kinetic tensor, stress.h;
 * the virial, near.h): each block is summed in order, and the blocks in
 * order, so the sums do not depend on which thread sums which block.  A
 * thread's share of the particles is whole blocks, so the block is also the
 * grain of the threads' balance: at 256, N = 4000 was 16 blocks and two
 * threads differed by 10 %; at 128, by 2 %, at no cost on one thread. */
enum { GP_ROW_BLOCK = 128 };

/* Allocates n particles, all fields zero.  Returns 0, or -1 if out of memory. */
int gp_particles_alloc(gp_particles *p, int n);
void gp_particles_free(gp_particles *p);

/* Mass of a sphere of the given density as LAMMPS computes it from a data
 * file (density * 4 pi / 3 R^3, in LAMMPS's order of operations). */
double gp_particles_sphere_mass(double density, double radius);

/* Reorders the particles: new index k holds old particle order[k].
 * Returns 0, or -1 if out of memory (nothing changed). */
int gp_particles_permute(gp_particles *p, const int *order);

/* order[k] = index of the particle with the k-th smallest id.  Returns 0,
 * or -1 if out of memory. */
int gp_particles_id_order(const gp_particles *p, int **order);

/* Total linear momentum. */
void gp_particles_momentum(const gp_particles *p, double mom[3]);

#endif
