/* axes.c: the table of campaign axes (see axes.h).  The names, column
 * headers, widths and digits are those granpack printed before the table
 * existed: an export of an old campaign keeps its bytes.  What a text axis
 * may be (its choices) is the solver's enum names (job_fields.h): only the
 * presentation is written here. */
#include "axes.h"
#include "job_fields.h"

#include <math.h>
#include <string.h>


const gp_axis gp_axes[GP_N_AXES] = {
    [GP_AXIS_METHOD] = {
        .name = "method", .at = GP_AXIS_AT_ENTRY, .single = 1, .job_path = "protocol.method",
        .kind = GP_AXIS_TEXT, .range = GP_RANGE_CHOICE, .choices = gp_method_names,
        .choices_text = "I, II, III, IV or V", .doc = "compression protocol (paper section 2.3)",
        .expand_rank = 110, .column_rank = 10, .table_head = "method", .table_width = -6,
        .dim_title = "method %s", .dim_tag = "", .legacy_column = 1},
    [GP_AXIS_P_INITIAL] = {
        .name = "p_initial", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.p_initial",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD,
        .doc = "initial applied pressure P_a,0 of methods II-V (reduced units)",
        .expand_rank = 60, .column_rank = 40, .table_head = "p_initial", .table_width = 9,
        .table_digits = 4, .dim_title = "P_{a,0} = %s", .dim_tag = "p0-", .legacy_column = 1},
    [GP_AXIS_PRESSURE] = {
        .name = "pressure", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.pressure",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD,
        .doc = "target applied pressure P_a (reduced units)",
        .expand_rank = 70, .column_rank = 30, .table_head = "pressure", .table_width = 9,
        .table_digits = 4, .dim_title = "P_a = %s", .dim_tag = "p-", .legacy_column = 1},
    [GP_AXIS_CYCLES] = {
        .name = "cycles", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.cycles",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_JOB_FIELD,
        .doc = "method III: compression-decompression cycles",
        .expand_rank = 80, .column_rank = 50, .table_group = 1, .table_head = "cycles",
        .table_width = 6, .dim_title = "%s cycles", .dim_tag = "cycles-", .legacy_column = 1},
    [GP_AXIS_STEPS] = {
        .name = "steps", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.steps",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_JOB_FIELD,
        .doc = "method IV: pressure steps from p_initial to pressure",
        .expand_rank = 90, .column_rank = 60, .table_group = 1, .table_head = "steps",
        .table_width = 5, .dim_title = "%s steps", .dim_tag = "steps-", .legacy_column = 1},
    [GP_AXIS_DPHI] = {
        .name = "dphi", .at = GP_AXIS_AT_ENTRY, .job_path = "protocol.dphi",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD,
        .doc = "method V: volume-fraction step",
        .expand_rank = 100, .column_rank = 70, .table_group = 1, .table_head = "dphi",
        .table_width = 6, .table_digits = 3, .dim_title = "Δφ = %s", .dim_tag = "dphi-",
        .legacy_column = 1},
    [GP_AXIS_FRICTION] = {
        .name = "friction", .at = GP_AXIS_AT_TOP, .job_path = "friction",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .doc = "interparticle friction coefficient mu",
        .expand_rank = 10, .column_rank = 20, .table_head = "friction", .table_width = 8,
        .table_digits = 4, .dim_title = "μ = %s", .dim_tag = "mu-", .legacy_column = 1},
    [GP_AXIS_KE] = {
        .name = "initial_kinetic_energy", .at = GP_AXIS_AT_TOP, .job_path = "initial.kinetic_energy",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD,
        .doc = "kinetic energy of the initial configuration U_i^kin (reduced units)",
        .expand_rank = 20, .column_rank = 110, .table_head = "init_ke", .table_width = 8,
        .table_digits = 4, .dim_title = "U_i^{kin} = %s", .dim_tag = "ke-", .legacy_column = 1},
    [GP_AXIS_PDAMP] = {
        .name = "pdamp", .at = GP_AXIS_AT_BAROSTAT, .job_path = "barostat.pdamp",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .doc = "barostat damping time P_damp",
        .expand_rank = 30, .column_rank = 80, .table_head = "pdamp", .table_width = 6,
        .table_digits = 4, .dim_title = "P_{damp} = %s", .dim_tag = "pdamp-", .legacy_column = 1},
    [GP_AXIS_DRAG] = {
        .name = "drag", .at = GP_AXIS_AT_BAROSTAT, .job_path = "barostat.drag",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .doc = "barostat drag factor f_drag",
        .expand_rank = 40, .column_rank = 90, .table_head = "drag", .table_width = 6,
        .table_digits = 4, .dim_title = "f_{drag} = %s", .dim_tag = "drag-", .legacy_column = 1},
    [GP_AXIS_STRESS] = {
        .name = "stress", .at = GP_AXIS_AT_BAROSTAT, .job_path = "barostat.stress",
        .kind = GP_AXIS_TEXT, .range = GP_RANGE_CHOICE, .choices = gp_stress_names,
        .choices_text = "tri, tri-couple, ortho or iso", .doc = "barostat stress mode",
        .expand_rank = 50, .column_rank = 100, .table_head = "stress", .table_width = -10,
        .dim_title = "stress %s", .dim_tag = "", .legacy_column = 1},
    /* A list sweeps it; one number stays the fixed job field it was (the same job keys). */
    [GP_AXIS_KN] = {
        .name = "kn", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "kn",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD,
        .doc = "normal spring constant k_n of the contact law (reduced units)",
        .expand_rank = 55, .column_rank = 120, .csv_when_set = 1, .table_group = 2,
        .table_head = "kn", .table_width = 8, .table_digits = 4, .dim_title = "k_n = %s",
        .dim_tag = "kn-"},
    /* The other job fields, each as its solver row says (range, doc, units:
     * gp_job_field_find(job_path)).  A scalar is a fixed job field as before;
     * n_particles is a CSV column always (its campaign value when fixed). */
    [GP_AXIS_N_PARTICLES] = {
        .name = "n_particles", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "n_particles",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 56, .column_rank = 125,
        .csv_when_set = 0, .table_group = 3, .table_head = "N", .table_width = 6,
        .dim_title = "N = %s", .dim_tag = "n-particles-"},
    [GP_AXIS_P_UNJAM] = {
        .name = "p_unjam", .at = GP_AXIS_AT_ENTRY, .fixed_scalar = 1, .job_path = "protocol.p_unjam",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 105, .column_rank = 140,
        .csv_when_set = 1, .table_group = 4, .table_head = "p_unjam", .table_width = 8, .table_digits = 4,
        .dim_title = "P_{unjam} = %s", .dim_tag = "p-unjam-"},
    [GP_AXIS_DT] = {
        .name = "dt", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "dt",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 562, .column_rank = 150,
        .csv_when_set = 1, .table_group = 5, .table_head = "dt", .table_width = 7, .table_digits = 4,
        .dim_title = "dt = %s", .dim_tag = "dt-"},
    [GP_AXIS_PHI0] = {
        .name = "phi0", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "phi0",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 563, .column_rank = 160,
        .csv_when_set = 1, .table_group = 6, .table_head = "phi0", .table_width = 6, .table_digits = 4,
        .dim_title = "φ_0 = %s", .dim_tag = "phi0-"},
    [GP_AXIS_KT] = {
        .name = "kt", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "kt",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 564, .column_rank = 170,
        .csv_when_set = 1, .table_group = 7, .table_head = "kt", .table_width = 7, .table_digits = 4,
        .dim_title = "k_t = %s", .dim_tag = "kt-"},
    [GP_AXIS_GAMMA_N] = {
        .name = "gamma_n", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "gamma_n",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 565, .column_rank = 180,
        .csv_when_set = 1, .table_group = 8, .table_head = "gamma_n", .table_width = 7, .table_digits = 4,
        .dim_title = "γ_n = %s", .dim_tag = "gamma-n-"},
    [GP_AXIS_GAMMA_T] = {
        .name = "gamma_t", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "gamma_t",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 566, .column_rank = 190,
        .csv_when_set = 1, .table_group = 9, .table_head = "gamma_t", .table_width = 7, .table_digits = 4,
        .dim_title = "γ_t = %s", .dim_tag = "gamma-t-"},
    [GP_AXIS_PLACEMENT] = {
        .name = "initial_placement", .key = "placement", .at = GP_AXIS_AT_INITIAL, .fixed_scalar = 1, .job_path = "initial.placement",
        .kind = GP_AXIS_TEXT, .range = GP_RANGE_CHOICE, .choices = gp_placement_names,
        .choices_text = "nonoverlapping or overlapping", .expand_rank = 567, .column_rank = 200,
        .csv_when_set = 1, .table_group = 10, .table_head = "placement", .table_width = -14,
        .dim_title = "placement %s", .dim_tag = ""},
    [GP_AXIS_KP] = {
        .name = "initial_kinetic_pressure", .key = "kinetic_pressure", .at = GP_AXIS_AT_INITIAL, .fixed_scalar = 1, .job_path = "initial.kinetic_pressure",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 568, .column_rank = 210,
        .csv_when_set = 1, .table_group = 11, .table_head = "init_kp", .table_width = 8, .table_digits = 4,
        .dim_title = "P_i^{kin} = %s", .dim_tag = "kp-"},
    [GP_AXIS_KE_TOL] = {
        .name = "jamming_ke_tol", .key = "ke_tol", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.ke_tol",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 569, .column_rank = 220,
        .csv_when_set = 1, .table_group = 12, .table_head = "ke_tol", .table_width = 8, .table_digits = 4,
        .dim_title = "ke_{tol} = %s", .dim_tag = "ke-tol-"},
    [GP_AXIS_STRESS_TOL] = {
        .name = "jamming_stress_tol", .key = "stress_tol", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.stress_tol",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 570, .column_rank = 230,
        .csv_when_set = 1, .table_group = 13, .table_head = "stress_tol", .table_width = 10, .table_digits = 4,
        .dim_title = "stress_{tol} = %s", .dim_tag = "stress-tol-"},
    [GP_AXIS_SHEAR_TOL] = {
        .name = "jamming_shear_tol", .key = "shear_tol", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.shear_tol",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 571, .column_rank = 240,
        .csv_when_set = 1, .table_group = 14, .table_head = "shear_tol", .table_width = 9, .table_digits = 4,
        .dim_title = "shear_{tol} = %s", .dim_tag = "shear-tol-"},
    [GP_AXIS_PHI_TOL] = {
        .name = "jamming_phi_tol", .key = "phi_tol", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.phi_tol",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 572, .column_rank = 250,
        .csv_when_set = 1, .table_group = 15, .table_head = "phi_tol", .table_width = 8, .table_digits = 4,
        .dim_title = "φ_{tol} = %s", .dim_tag = "phi-tol-"},
    [GP_AXIS_CHECK_INTERVAL] = {
        .name = "jamming_check_interval", .key = "check_interval", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.check_interval",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 573, .column_rank = 260,
        .csv_when_set = 1, .table_group = 16, .table_head = "check", .table_width = 7, .table_digits = 4,
        .dim_title = "check interval %s", .dim_tag = "check-"},
    [GP_AXIS_WINDOW] = {
        .name = "jamming_window", .key = "window", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.window",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 574, .column_rank = 270,
        .csv_when_set = 1, .table_group = 17, .table_head = "window", .table_width = 7, .table_digits = 4,
        .dim_title = "window %s", .dim_tag = "window-"},
    [GP_AXIS_MAX_TIME] = {
        .name = "jamming_max_time", .key = "max_time", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.max_time",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 575, .column_rank = 280,
        .csv_when_set = 1, .table_group = 18, .table_head = "max_time", .table_width = 8, .table_digits = 4,
        .dim_title = "t_{max} = %s", .dim_tag = "max-time-"},
    /* Ranks after histogram_bins': the older axes keep theirs (and so their order). */
    [GP_AXIS_HOLD_TIME] = {
        .name = "jamming_hold_time", .key = "hold_time", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.hold_time",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 580, .column_rank = 330,
        .csv_when_set = 1, .table_group = 23, .table_head = "hold", .table_width = 8, .table_digits = 4,
        .dim_title = "t_{hold} = %s", .dim_tag = "hold-"},
    [GP_AXIS_HOLD_PRESSURE_TIME] = {
        .name = "jamming_hold_pressure_time", .key = "hold_pressure_time", .at = GP_AXIS_AT_JAMMING, .fixed_scalar = 1, .job_path = "jamming.hold_pressure_time",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 581, .column_rank = 340,
        .csv_when_set = 1, .table_group = 24, .table_head = "hold_P", .table_width = 8, .table_digits = 4,
        .dim_title = "P t_{hold} = %s", .dim_tag = "hold-p-"},
    [GP_AXIS_Z_MIN_FRICTIONLESS] = {
        .name = "rattlers_z_min_frictionless", .key = "z_min_frictionless", .at = GP_AXIS_AT_RATTLERS, .fixed_scalar = 1, .job_path = "rattlers.z_min_frictionless",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 576, .column_rank = 290,
        .csv_when_set = 1, .table_group = 19, .table_head = "zmin0", .table_width = 5,
        .dim_title = "z_{min,0} = %s", .dim_tag = "zmin0-"},
    [GP_AXIS_Z_MIN_FRICTIONAL] = {
        .name = "rattlers_z_min_frictional", .key = "z_min_frictional", .at = GP_AXIS_AT_RATTLERS, .fixed_scalar = 1, .job_path = "rattlers.z_min_frictional",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 577, .column_rank = 300,
        .csv_when_set = 1, .table_group = 20, .table_head = "zmin", .table_width = 5,
        .dim_title = "z_{min,μ} = %s", .dim_tag = "zmin-"},
    [GP_AXIS_FRICTION_THRESHOLD] = {
        .name = "rattlers_friction_threshold", .key = "friction_threshold", .at = GP_AXIS_AT_RATTLERS, .fixed_scalar = 1, .job_path = "rattlers.friction_threshold",
        .kind = GP_AXIS_NUMBER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 578, .column_rank = 310,
        .csv_when_set = 1, .table_group = 21, .table_head = "mu_ratt", .table_width = 8, .table_digits = 4,
        .dim_title = "μ_{rattler} = %s", .dim_tag = "mu-rattler-"},
    [GP_AXIS_HISTOGRAM_BINS] = {
        .name = "histogram_bins", .at = GP_AXIS_AT_TOP, .fixed_scalar = 1, .job_path = "histogram_bins",
        .kind = GP_AXIS_INTEGER, .range = GP_RANGE_JOB_FIELD, .expand_rank = 579, .column_rank = 320,
        .csv_when_set = 1, .table_group = 22, .table_head = "bins", .table_width = 5,
        .dim_title = "%s bins", .dim_tag = "bins-"},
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

const char *gp_axis_key(int a)
{
    return gp_axes[a].key ? gp_axes[a].key : gp_axes[a].name;
}

int gp_axis_find(gp_axis_at at, const char *key)
{
    for (int a = 0; a < GP_N_AXES; a++)
        if (gp_axes[a].at == at && strcmp(gp_axis_key(a), key) == 0)
            return a;
    return -1;
}

int gp_axis_by_name(const char *name)
{
    for (int a = 0; a < GP_N_AXES; a++)
        if (strcmp(gp_axes[a].name, name) == 0)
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
