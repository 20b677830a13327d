/* provenance.h: what made a result: the solver's source revision and build,
 * the libraries it runs with, and the machine and times of the run.  Every
 * result carries it (schemas/result.schema.json, "provenance"), and a
 * checkpoint carries the revision, so that a table can tell results of two
 * solver builds apart and a resumed run never mixes them.
 *
 * The revision is fixed at build time: `git describe --always --dirty` of
 * the source tree, or the RELEASE file of a tarball, else "unknown"
 * (Makefile: build/gen/gp_revision.h). */
#ifndef GP_PROVENANCE_H
#define GP_PROVENANCE_H

#include <stddef.h>
#include <time.h>

/* The build's source revision ("a1b2c3d", "v0.2-4-ga1b2c3d-dirty"). */
const char *gp_provenance_revision(void);

/* The compiler ("gcc 12.2.0") and the flags the solver was compiled with. */
const char *gp_provenance_compiler(void);
const char *gp_provenance_flags(void);

/* The versions of the libraries linked at run time ("1.7.15", "2.7.1"). */
const char *gp_provenance_cjson_version(void);
const char *gp_provenance_gsl_version(void);

/* This machine's host name and CPU model ("unknown" when they cannot be
 * read), into out[len]. */
void gp_provenance_host(char *out, size_t len);
void gp_provenance_cpu(char *out, size_t len);

/* t as UTC ISO 8601 to the second ("2026-12-15T11:50:07Z"), into out[len]. */
void gp_provenance_utc(time_t t, char *out, size_t len);

#endif
