/* lmp_compare.h: test helpers for step-by-step comparison with LAMMPS:
 * make a small triclinic sphere system, write the matching lmp input, run
 * programs without a shell, and compare two dump files frame by frame. */
#ifndef GP_TEST_LMP_COMPARE_H
#define GP_TEST_LMP_COMPARE_H

#include <stdio.h>

typedef struct {
    int cells;          /* cells^3 spheres on a (tilted) lattice */
    double spacing;     /* lattice spacing along each axis, in d */
    double tilt[3];     /* xy, xz, yz as fractions of the box length */
    double jitter;      /* uniform random displacement amplitude */
    double speed;       /* velocity component amplitude */
    double spin;        /* angular velocity component amplitude */
    double shear_flow;  /* adds vx += shear_flow * vy: a kinetic xy stress */
    unsigned long seed;
} gp_test_lattice;

typedef struct {
    const char *stress;   /* tri, tri-couple, ortho, iso, none */
    double pressure, pdamp, drag, mu, dt;
    long steps;
} gp_test_run_spec;

/* Writes a LAMMPS data file (atom_style sphere, d = 1, density 6/pi). */
int gp_test_write_lattice(const char *path, const gp_test_lattice *lat);

/* Writes an lmp input that runs spec on `data` and dumps every step to `dump`. */
int gp_test_write_lmp_input(const char *path, const char *data, const char *dump, const gp_test_run_spec *spec);

/* Runs argv[0] with argv (no shell), stdout and stderr to `log` (or
 * /dev/null); returns its exit status, or -1 if it could not run / crashed. */
int gp_test_run_program(char *const argv[], const char *log);

/* 1 if `lmp` is on PATH. */
int gp_test_have_lmp(void);

typedef struct {
    double pos, vel, omega, box; /* largest absolute deviation of each */
    double momentum;             /* largest |sum v_k| of the first file (unit masses) */
    long frames;                 /* frames compared */
    long worst_step;             /* timestep of the largest deviation */
    int flipped;                 /* some frame's tilt jumped by a box length */
} gp_test_dump_diff;

/* Compares two dump files frame by frame (positions through the minimum
 * image).  Returns 0, or -1 if a file is unreadable or frames disagree in
 * step or atom count (message in err). */
int gp_test_compare_dumps(const char *a, const char *b, gp_test_dump_diff *out, char *err, size_t errlen);

/* A fresh temporary directory (mkdtemp under /tmp); path in buf. */
int gp_test_tempdir(char *buf, size_t len);

#endif
