/* report/csv.h: RFC 4180 CSV text built in memory (CRLF line ends; a field with a
 * comma, quote or line break is quoted, quotes doubled), and the parameter
 * columns of a point.  `granpack export` and `granpack report` both write
 * through here, so a number has the same text in every CSV granpack writes. */
#ifndef GP_CSV_H
#define GP_CSV_H

#include <stddef.h>
#include "store.h"
#include "util.h"

/* Significant digits of every number in a CSV (%.10g). */
#define GP_CSV_DIGITS 10

/* The text (p, n bytes); `failed`: out of memory, the text is incomplete. */
typedef gp_util_text gp_csv;

/* One field; the first field of a row gets no leading comma. */
void gp_csv_field(gp_csv *o, int first, const char *s);

/* A number with GP_CSV_DIGITS digits, or an empty field for NaN. */
void gp_csv_num(gp_csv *o, double v);

/* An integer, or an empty field when !present. */
void gp_csv_int(gp_csv *o, long long v, int present);

void gp_csv_eol(gp_csv *o);

/* The point's parameter columns: campaign, then the axes (axes.h) in
 * column order (method, friction, pressure, p_initial, cycles, steps, dphi,
 * pdamp, drag, stress, initial_kinetic_energy, then those added later,
 * which have a column only where set[axis], i.e. some point of the output
 * sets them: gp_stats.axis_set).  Header and values; `first` when they
 * start the row. */
void gp_csv_point_header(gp_csv *o, int first, const int set[GP_N_AXES]);
void gp_csv_point_fields(gp_csv *o, int first, const gp_point_row *r, const int set[GP_N_AXES]);

/* Writes the text to path atomically.  Returns 0, or -1 with errno set
 * (ENOMEM when the text is incomplete). */
int gp_csv_write(const gp_csv *o, const char *path);

void gp_csv_free(gp_csv *o);

#endif
