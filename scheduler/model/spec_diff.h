/* spec_diff.h: comparing two canonical campaign texts (gp_campaign.spec),
 * for granpack submit's refusal of a changed campaign.  The scheduler's own
 * fields (gp_spec_scheduler_keys: max_attempts, time_limit, task_time_limit,
 * threads, output, slurm) go into no job, so they are left out of the comparison: a
 * campaign resubmitted with only them changed is the same campaign. */
#ifndef GP_SPEC_DIFF_H
#define GP_SPEC_DIFF_H

extern const char *const gp_spec_scheduler_keys[]; /* NULL-terminated */

/* 1 when the two canonical specs differ only in scheduler fields (or not at
 * all), 0 when they differ in anything else, -1 when one does not parse. */
int gp_spec_same_jobs(const char *old_spec, const char *new_spec);

/* What changed from old_spec to new_spec, scheduler fields left out: one
 * line per JSON path, "  PATH: removed A, B; added C" for arrays of values
 * (axes), "  PATH: was A, now B" for other values, "  PATH: added A" or
 * "  PATH: removed A" for a key or array item present on one side only.
 * A new string (free()), "" when nothing changed, NULL when out of memory
 * or a spec does not parse. */
char *gp_spec_diff(const char *old_spec, const char *new_spec);

#endif
