/* lammps_io.h: LAMMPS text formats the solver reads and writes, so that a
 * packing can go back and forth between granpack and `lmp`:
 *  - data files, atom_style sphere, triclinic (read_data / write_data),
 *  - dump custom frames (id x y z vx vy vz omegax omegay omegaz fx fy fz
 *    tqx tqy tqz, with LAMMPS's triclinic BOX BOUNDS header).
 * All numbers are written with 17 significant digits (exact round trip). */
#ifndef GP_LAMMPS_IO_H
#define GP_LAMMPS_IO_H

#include <stdio.h>

#include "box.h"
#include "particles.h"

/* Reads a data file into *box and *p (allocated here, ordered by atom id).
 * Atom lines may end in image flags (ix iy iz, as write_data writes them):
 * x is kept as written, and the simulation's setup wraps it into the cell
 * as read_data does.  Only a regular file of at most GP_LIMIT_DATA_BYTES
 * with lines of at most GP_LIMIT_LINE_CHARS is read (gp_limits.h).  The
 * Atoms and Velocities lines are parsed on `threads` threads; what is read
 * does not depend on it.  Returns 0, or -1 with one line "FILE:LINE: what
 * is wrong" in err (the first wrong line's, as read line by line). */
int gp_lammps_read_data(const char *path, gp_box *box, gp_particles *p, int threads, char *err, size_t errlen);

/* Writes a data file that `lmp` read_data accepts (Atoms # sphere with
 * diameter and density, Velocities with angular velocities), atoms in id
 * order, formatted on `threads` threads (the same bytes on any count).
 * Returns 0 or -1 (errno set). */
int gp_lammps_write_data(const char *path, const gp_box *box, const gp_particles *p, const char *title,
                         int threads);

/* Gives f, just opened and before any other operation on it, a buffer of
 * GP_LAMMPS_STREAM_BUFFER bytes for the frames written to it: with stdio's
 * own (a page), a frame of 32000 particles takes some 2400 write calls,
 * each a trip into the kernel.  Returns the buffer, to free after fclose;
 * NULL (out of memory) leaves f stdio's and is no error. */
enum { GP_LAMMPS_STREAM_BUFFER = 1 << 20 };
char *gp_lammps_stream_buffer(FILE *f);

/* Appends one dump custom frame for timestep `step`, atoms in id order.
 * Formatted on `threads` threads, the same bytes on any count.  Returns 0,
 * or -1 if out of memory. */
int gp_lammps_write_dump_frame(FILE *f, long step, const gp_box *box, const gp_particles *p, int threads);

#endif
