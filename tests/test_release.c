/* test_release.c: the version scheme and the files a citation needs
 * (README, "Citing"): CITATION.cff's version is the program's
 * (common/version.h), a revision that names a release tag names this
 * version's, and LICENSE is the one the README names.  Reads the files from
 * the repository root (the tests' working directory). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>

#include <cmocka.h>
#include "test_main.h"

#include "provenance.h"
#include "solve_job.h"
#include "version.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void test_citation_names_this_version(void **state)
{
    (void)state;
    char *cff = gp_test_slurp("CITATION.cff");
    assert_non_null(cff);
    char want[64];
    snprintf(want, sizeof want, "\nversion: %s\n", GP_VERSION);
    if (!strstr(cff, want))
        fail_msg("CITATION.cff has no line \"version: %s\" (common/version.h)", GP_VERSION);
    assert_non_null(strstr(cff, "\ncff-version: 1.2.0\n"));
    assert_non_null(strstr(cff, "\nlicense: BSD-3-Clause\n"));
    assert_non_null(strstr(GP_SOLVER_VERSION, GP_VERSION));
    free(cff);
}

/* Whether revision `rev` fits version `version`: "v0.1.0", "v0.1.0-3-gabc1234",
 * "v0.1.0-dirty" name the tag v0.1.0, which must be "v" + version; a
 * revision without a tag ("abc1234", a build before any release) fits. */
static int tag_fits(const char *rev, const char *version)
{
    if (rev[0] != 'v' || rev[1] < '0' || rev[1] > '9')
        return 1;
    size_t n = strlen(version);
    return strncmp(rev + 1, version, n) == 0 && (rev[1 + n] == '\0' || rev[1 + n] == '-');
}

static void test_revision_tag_is_this_version(void **state)
{
    (void)state;
    assert_true(tag_fits("v0.1.0", "0.1.0"));
    assert_true(tag_fits("v0.1.0-3-gabc1234-dirty", "0.1.0"));
    assert_true(tag_fits("abc1234", "0.1.0"));
    assert_false(tag_fits("v0.1.0-3-gabc1234", "0.2.0"));
    assert_false(tag_fits("v0.1.01", "0.1.0"));
    const char *rev = gp_provenance_revision();
    if (!tag_fits(rev, GP_VERSION))
        fail_msg("revision %s: its tag is not v%s (common/version.h's GP_VERSION)", rev, GP_VERSION);
}

static void test_license_is_the_readmes(void **state)
{
    (void)state;
    char *license = gp_test_slurp("LICENSE"), *readme = gp_test_slurp("README.md");
    assert_non_null(license);
    assert_non_null(readme);
    assert_true(strncmp(license, "BSD 3-Clause License\n", 21) == 0);
    assert_non_null(strstr(readme, "[LICENSE](LICENSE)"));
    assert_non_null(strstr(readme, "BSD 3-Clause"));
    assert_non_null(strstr(readme, "[CITATION.cff](CITATION.cff)"));
    free(license);
    free(readme);
}

GP_TEST_MAIN("release", NULL, NULL,
             cmocka_unit_test(test_citation_names_this_version),
             cmocka_unit_test(test_revision_tag_is_this_version),
             cmocka_unit_test(test_license_is_the_readmes))
