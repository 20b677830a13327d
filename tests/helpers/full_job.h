/* full_job.h: a job that gives every field of the solver's job a value
 * other than its default, for the parser and schema tests.  GP_TEST_FULL_JOB
 * (extra) is its text, with `extra` (a string literal of more fields, each
 * after a space and before a comma, or "") before its last field. */
#ifndef GP_TEST_FULL_JOB_H
#define GP_TEST_FULL_JOB_H

#define GP_TEST_FULL_JOB(extra)                                                                                       \
    "{\"n_particles\": 4000, \"seed\": 9007199254740991, \"friction\": 0.30000000000000004,\n"                        \
    " \"barostat\": {\"pdamp\": 2, \"drag\": 0.1, \"stress\": \"tri-couple\"},\n"                                     \
    " \"protocol\": {\"method\": \"III\", \"pressure\": 1e-4, \"p_initial\": 0.1, \"cycles\": 100},\n"                \
    " \"dt\": 0.01, \"phi0\": 0.1, \"kn\": 2, \"kt\": 0.5, \"gamma_n\": 0.25, \"gamma_t\": 0.125,\n"                  \
    " \"initial\": {\"placement\": \"overlapping\", \"kinetic_pressure\": 9.5e-4},\n"                                 \
    " \"jamming\": {\"ke_tol\": 1e-5, \"stress_tol\": 0.001, \"phi_tol\": 1e-5, \"check_interval\": 5,\n"             \
    "             \"window\": 100, \"max_time\": 1e6},\n"                                                             \
    " \"rattlers\": {\"z_min_frictionless\": 3, \"z_min_frictional\": 1, \"friction_threshold\": 0.1},\n"             \
    " \"histogram_bins\": 10000," extra "\n"                                                                          \
    " \"output\": {\"time_series\": \"ts.csv\", \"time_series_interval\": 0.5, \"final_data\": \"final.data\",\n"     \
    "            \"trajectory\": \"traj.dump\", \"trajectory_interval\": 2.5}}"

#endif
