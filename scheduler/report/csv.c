/* report/csv.c: CSV text in memory (see report/csv.h). */
#include "csv.h"
#include "util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void put(gp_csv *o, const char *s, size_t n)
{
    gp_util_text_put(o, s, n);
}

void gp_csv_field(gp_csv *o, int first, const char *s)
{
    if (!first)
        put(o, ",", 1);
    if (strpbrk(s, ",\"\r\n") == NULL) {
        put(o, s, strlen(s));
        return;
    }
    put(o, "\"", 1);
    for (const char *p = s; *p; p++)
        put(o, p, 1), (*p == '"' ? put(o, "\"", 1) : (void)0);
    put(o, "\"", 1);
}

void gp_csv_num(gp_csv *o, double v)
{
    char b[40] = ""; /* NaN: an empty field */
    if (!isnan(v))
        snprintf(b, sizeof b, "%.*g", GP_CSV_DIGITS, v);
    gp_csv_field(o, 0, b);
}

void gp_csv_int(gp_csv *o, long long v, int present)
{
    char b[32];
    snprintf(b, sizeof b, "%lld", v);
    gp_csv_field(o, 0, present ? b : "");
}

void gp_csv_eol(gp_csv *o)
{
    put(o, "\r\n", 2);
}

/* Whether axis a has a column: always, or when some point of the output sets it. */
static int has_column(int a, const int set[GP_N_AXES])
{
    return !gp_axes[a].csv_when_set || set[a];
}

void gp_csv_point_header(gp_csv *o, int first, const int set[GP_N_AXES])
{
    int order[GP_N_AXES];
    gp_axes_by_column(order);
    gp_csv_field(o, first, "campaign");
    for (int k = 0; k < GP_N_AXES; k++)
        if (has_column(order[k], set))
            gp_csv_field(o, 0, gp_axes[order[k]].name);
}

void gp_csv_point_fields(gp_csv *o, int first, const gp_point_row *r, const int set[GP_N_AXES])
{
    int order[GP_N_AXES];
    gp_axes_by_column(order);
    gp_csv_field(o, first, r->campaign_name);
    for (int k = 0; k < GP_N_AXES; k++) {
        int a = order[k];
        if (!has_column(a, set))
            continue;
        double v = r->v.num[a];
        switch (gp_axes[a].kind) {
        case GP_AXIS_TEXT: gp_csv_field(o, 0, r->v.text[a] ? r->v.text[a] : ""); break;
        case GP_AXIS_INTEGER: gp_csv_int(o, isnan(v) ? 0 : (long long)v, !isnan(v)); break;
        case GP_AXIS_NUMBER: gp_csv_num(o, v); break;
        }
    }
}

int gp_csv_write(const gp_csv *o, const char *path)
{
    if (o->failed) {
        errno = ENOMEM;
        return -1;
    }
    return gp_util_write_atomic(path, o->p ? o->p : "", o->n);
}

void gp_csv_free(gp_csv *o)
{
    free(o->p);
    memset(o, 0, sizeof *o);
}
