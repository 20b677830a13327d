/* version.h: the release version of granpack and granpack-solve, recorded
 * in every result file.  The version scheme (README, "Citing"): a release
 * is the commit tagged vX.Y.Z whose GP_VERSION is X.Y.Z (set in that
 * commit, with CITATION.cff's version); `--version` prints GP_VERSION and
 * the revision, `git describe` by those tags ("v0.1.0-3-gabc1234": three
 * commits after 0.1.0).  tests/test_release.c checks that the two agree. */
#ifndef GP_VERSION_H
#define GP_VERSION_H

#define GP_VERSION "0.1.0"
#define GP_SOLVER_VERSION "granpack-solve " GP_VERSION

#endif
