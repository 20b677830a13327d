/* axes.c: the table of campaign axes (see axes.h).  The names, column
 * headers, widths and digits are those granpack printed before the table
 * existed: an export of an old campaign keeps its bytes. */
#include "axes.h"

#include <math.h>
#include <string.h>

static const char *const method_names[] = {"I", "II", "III", "IV", "V", NULL};
static const char *const stress_names[] = {"tri", "tri-couple", "ortho", "iso", NULL};

const gp_axis gp_axes[GP_N_AXES] = {
    [GP_AXIS_METHOD] = {
        .name = "method", .at = GP_AXIS_AT_ENTRY, .single = 1, .job_path = "protocol.method",
        .kind = GP_AXIS_TEXT, .range = GP_RANGE_CHOICE, .choices = method_names,
        .choices_text = "I, II, III, IV or V", .doc = "compression protocol (paper section 2.3)",
        .expand_rank = 110, .column_rank = 10, .table_head = "method", .table_width = -6,
        .dim_title = "method %s", .dim_tag = "", .legacy_column = 1},
    [GP_AXIS_P_INITIAL] = {
        .name = "p_initial", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.p_initial",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_GT0,
        .doc = "initial applied pressure P_a,0 of methods II-V (reduced units)",
        .expand_rank = 60, .column_rank = 40, .table_head = "p_initial", .table_width = 9,
        .table_digits = 4, .dim_title = "P_{a,0} = %s", .dim_tag = "p0-", .legacy_column = 1},
    [GP_AXIS_PRESSURE] = {
        .name = "pressure", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.pressure",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_GT0,
        .doc = "target applied pressure P_a (reduced units)",
        .expand_rank = 70, .column_rank = 30, .table_head = "pressure", .table_width = 9,
        .table_digits = 4, .dim_title = "P_a = %s", .dim_tag = "p-", .legacy_column = 1},
    [GP_AXIS_CYCLES] = {
        .name = "cycles", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.cycles",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_CYCLES,
        .doc = "method III: compression-decompression cycles",
        .expand_rank = 80, .column_rank = 50, .table_group = 1, .table_head = "cycles",
        .table_width = 6, .dim_title = "%s cycles", .dim_tag = "cycles-", .legacy_column = 1},
    [GP_AXIS_STEPS] = {
        .name = "steps", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.steps",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_STEPS,
        .doc = "method IV: pressure steps from p_initial to pressure",
        .expand_rank = 90, .column_rank = 60, .table_group = 1, .table_head = "steps",
        .table_width = 5, .dim_title = "%s steps", .dim_tag = "steps-", .legacy_column = 1},
    [GP_AXIS_DPHI] = {
        .name = "dphi", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.dphi",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_BELOW_HALF,
        .doc = "method V: volume-fraction step",
        .expand_rank = 100, .column_rank = 70, .table_group = 1, .table_head = "dphi",
        .table_width = 6, .table_digits = 3, .dim_title = "Δφ = %s", .dim_tag = "dphi-",
        .legacy_column = 1},
    [GP_AXIS_FRICTION] = {
        .name = "friction", .at = GP_AXIS_AT_TOP, .job_path = "friction",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_GE0, .doc = "interparticle friction coefficient mu",
        .expand_rank = 10, .column_rank = 20, .table_head = "friction", .table_width = 8,
        .table_digits = 4, .dim_title = "μ = %s", .dim_tag = "mu-", .legacy_column = 1},
    [GP_AXIS_KE] = {
        .name = "initial_kinetic_energy", .at = GP_AXIS_AT_TOP, .job_path = "initial.kinetic_energy",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_GE0,
        .doc = "kinetic energy of the initial configuration U_i^kin (reduced units)",
        .expand_rank = 20, .column_rank = 110, .table_head = "init_ke", .table_width = 8,
        .table_digits = 4, .dim_title = "U_i^{kin} = %s", .dim_tag = "ke-", .legacy_column = 1},
    [GP_AXIS_PDAMP] = {
        .name = "pdamp", .at = GP_AXIS_AT_BAROSTAT, .job_path = "barostat.pdamp",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_GT0, .doc = "barostat damping time P_damp",
        .expand_rank = 30, .column_rank = 80, .table_head = "pdamp", .table_width = 6,
        .table_digits = 4, .dim_title = "P_{damp} = %s", .dim_tag = "pdamp-", .legacy_column = 1},
    [GP_AXIS_DRAG] = {
        .name = "drag", .at = GP_AXIS_AT_BAROSTAT, .job_path = "barostat.drag",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_GE0, .doc = "barostat drag factor f_drag",
        .expand_rank = 40, .column_rank = 90, .table_head = "drag", .table_width = 6,
        .table_digits = 4, .dim_title = "f_{drag} = %s", .dim_tag = "drag-", .legacy_column = 1},
    [GP_AXIS_STRESS] = {
        .name = "stress", .at = GP_AXIS_AT_BAROSTAT, .job_path = "barostat.stress",
        .kind = GP_AXIS_TEXT, .range = GP_RANGE_CHOICE, .choices = stress_names,
        .choices_text = "tri, tri-couple, ortho or iso", .doc = "barostat stress mode",
        .expand_rank = 50, .column_rank = 100, .table_head = "stress", .table_width = -10,
        .dim_title = "stress %s", .dim_tag = "", .legacy_column = 1},
    /* A list sweeps it; one number stays the fixed job field it was (the same job keys). */
    [GP_AXIS_KN] = {
        .name = "kn", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "kn",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_GT0,
        .doc = "normal spring constant k_n of the contact law (reduced units)",
        .expand_rank = 55, .column_rank = 120, .csv_when_set = 1, .table_group = 2,
        .table_head = "kn", .table_width = 8, .table_digits = 4, .dim_title = "k_n = %s",
        .dim_tag = "kn-"},
};

static void by_rank(int out[GP_N_AXES], int expansion)
{
    int n = 0;
    for (int a = 0; a < GP_N_AXES; a++) { /* insertion sort: a dozen rows */
        int rank = expansion ? gp_axes[a].expand_rank : gp_axes[a].column_rank, i = n++;
        for (; i > 0; i--) {
            int prev = expansion ? gp_axes[out[i - 1]].expand_rank : gp_axes[out[i - 1]].column_rank;
            if (prev <= rank)
                break;
            out[i] = out[i - 1];
        }
        out[i] = a;
    }
}

void gp_axes_by_expansion(int out[GP_N_AXES]) { by_rank(out, 1); }

void gp_axes_by_column(int out[GP_N_AXES]) { by_rank(out, 0); }

int gp_axis_find(gp_axis_at at, const char *name)
{
    for (int a = 0; a < GP_N_AXES; a++)
        if (gp_axes[a].at == at && strcmp(gp_axes[a].name, name) == 0)
            return a;
    return -1;
}

void gp_axis_values_clear(gp_axis_values *v)
{
    for (int a = 0; a < GP_N_AXES; a++) {
        v->num[a] = NAN;
        v->text[a] = NULL;
    }
}

int gp_axis_values_has(const gp_axis_values *v, int a)
{
    return gp_axes[a].kind == GP_AXIS_TEXT ? v->text[a] != NULL : !isnan(v->num[a]);
}
