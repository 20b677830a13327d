/* test_report_html.c: the report's index.html as a person sees it.  The
 * page of a campaign run with the stand-in solver (one seed failing) holds
 * what issue 16 asks of it (figures, means and SDs, fits, seeds per point,
 * failed jobs with their reason, solver versions, hosts, the campaign file)
 * and nothing from outside its directory; then Debian's headless chromium
 * opens it: every image must load and no console message may appear (a
 * check page in the same directory looks into it, which works from file://
 * only with --allow-file-access-from-files), and a screenshot is saved as
 * GP_BUILD_DIR/tests/report-index.png to look at.  The checker is shown to
 * see a broken image first, so a pass is not an empty one.  Without chromium
 * the browser part skips loudly (cmocka skip); gnuplot likewise. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"
#include "require.h"

#include <dirent.h>

#include "report/plot.h"
#include "test_sched_util.h"

#define SCREENSHOT GP_BUILD_DIR "/tests/report-index.png"

/* One report for both tests, made by the group's setup. */
typedef struct {
    char *dir, *db, *out;
    int made;
} fixture;

static void make_report(fixture *f);

static int group_setup(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    f->dir = sched_tmpdir();
    f->db = sched_fmt("%s/g.db", f->dir);
    f->out = sched_fmt("%s/report", f->dir);
    if (gp_plot_available())
        make_report(f);
    *state = f;
    return 0;
}

static int group_teardown(void **state)
{
    fixture *f = *state;
    sched_rm_rf(f->dir);
    free(f);
    return 0;
}

/* chromium's path on PATH, or NULL. */
static const char *chromium(void)
{
    static char found[4096];
    const char *path = getenv("PATH");
    for (const char *p = path ? path : "/usr/bin"; p && *p;) {
        size_t n = strcspn(p, ":");
        snprintf(found, sizeof found, "%.*s/chromium", (int)n, p);
        if (access(found, X_OK) == 0)
            return found;
        p += n + (p[n] == ':');
    }
    return NULL;
}

/* The demo campaign, seed 2 of every point failing, reported as the report
 * of every campaign (DIR/demo/index.html and DIR/index.html). */
static void make_report(fixture *f)
{
    const char *env[] = {"FAKE_SOLVE_MS=0", "FAKE_SOLVE_FAIL_SEEDS=2", NULL};
    char *out = NULL;
    assert_int_equal(sched_gp(f->db, env, &out, "submit", "campaigns/demo.json", NULL), 0);
    free(out);
    sched_gp(f->db, env, &out, "run", "-j", "2", NULL); /* exit 1: jobs failed, as meant */
    free(out);
    int rc = sched_gp(f->db, NULL, &out, "report", "-o", f->out, NULL);
    if (rc != 0)
        fprintf(stderr, "report: exit %d: %s\n", rc, out);
    f->made = rc == 0;
    free(out);
}

/* Every src="..." and href="..." of the page: relative, and the file is there. */
static int check_links(const fixture *f, const char *dir, const char *page)
{
    int n = 0;
    for (const char *p = page; (p = strstr(p, "src=\"")) || 0;) {
        p += 5;
        size_t len = strcspn(p, "\"");
        char *name = strndup(p, len), *path = sched_fmt("%s/%s", dir, name);
        assert_null(strstr(name, "://"));
        assert_true(name[0] != '/');
        if (!sched_exists(path))
            fail_msg("%s: image %s is not there", dir, name);
        free(name);
        free(path);
        n++;
    }
    for (const char *p = page; (p = strstr(p, "href=\""));) {
        p += 6;
        size_t len = strcspn(p, "\"");
        char *name = strndup(p, len), *path = sched_fmt("%s/%s", dir, name);
        assert_null(strstr(name, "://"));
        if (name[0] != '#' && !sched_exists(path))
            fail_msg("%s: link %s leads nowhere", dir, name);
        free(name);
        free(path);
    }
    (void)f;
    return n;
}

static void test_report_page_holds_the_campaign(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    assert_true(f->made);
    char *dir = sched_fmt("%s/demo", f->out), *path = sched_fmt("%s/index.html", dir);
    char *page = sched_read(path, NULL);
    assert_non_null(page);
    const char *sections[] = {"id=\"figures\"", "id=\"means\"", "id=\"fits\"", "id=\"seeds\"", "id=\"failed\"",
                              "id=\"provenance\"", "id=\"campaign\""};
    for (size_t i = 0; i < sizeof sections / sizeof sections[0]; i++)
        assert_non_null(strstr(page, sections[i]));
    /* every figure of the directory is on the page, with its other formats */
    DIR *d = opendir(dir);
    int pngs = 0;
    for (struct dirent *de; (de = readdir(d));) {
        size_t len = strlen(de->d_name);
        if (len > 4 && strcmp(de->d_name + len - 4, ".png") == 0) {
            char *img = sched_fmt("<img src=\"%s\"", de->d_name);
            assert_non_null(strstr(page, img));
            free(img);
            pngs++;
        }
    }
    closedir(d);
    assert_true(pngs >= 5);
    assert_int_equal(check_links(f, dir, page), pngs);
    assert_non_null(strstr(page, "phi_pressure.pdf\">pdf</a>"));
    /* failed jobs with the fake solver's reason; seeds done 5 of 6 */
    assert_non_null(strstr(page, "did not jam within max_time (on purpose)"));
    assert_int_equal(sched_count_in_file(path, "<td>5</td><td>6</td></tr>"), 2);
    /* provenance: the solver of the results, this host, the attempts' run time */
    assert_non_null(strstr(page, "fake_solve 1"));
    char host[256];
    gethostname(host, sizeof host);
    assert_non_null(strstr(page, host));
    /* the campaign file: its name and a parameter of it */
    assert_non_null(strstr(page, "&quot;name&quot;:\t&quot;demo&quot;"));
    assert_non_null(strstr(page, "campaigns/demo.json"));
    /* no script, no outside resource */
    assert_null(strstr(page, "<script"));
    assert_null(strstr(page, "http://"));
    assert_null(strstr(page, "https://"));
    free(page);
    /* the top-level index links the campaign's page */
    char *top = sched_fmt("%s/index.html", f->out), *tp = sched_read(top, NULL);
    assert_non_null(strstr(tp, "href=\"demo/index.html\""));
    check_links(f, f->out, tp);
    free(tp);
    free(top);
    free(path);
    free(dir);
}

/* The check page: loads index.html in a frame, then logs how many images it
 * has and which did not load. */
static const char check_page[] =
    "<!DOCTYPE html><html><head><meta charset=\"utf-8\"></head><body>"
    "<iframe id=\"f\" src=\"%s\" width=\"1280\" height=\"900\"></iframe><script>\n"
    "window.addEventListener('load', function () {\n"
    "  var d = document.getElementById('f').contentDocument;\n"
    "  if (!d) { console.log('GPCHECK no access to the page'); return; }\n"
    "  var im = d.images, bad = [];\n"
    "  for (var i = 0; i < im.length; i++)\n"
    "    if (!(im[i].complete && im[i].naturalWidth > 0)) bad.push(im[i].getAttribute('src'));\n"
    "  console.log('GPCHECK images=' + im.length + ' broken=' + bad.length + ' ' + bad.join(' '));\n"
    "});\n</script></body></html>\n";

/* Runs chromium on the page with its log in *log; returns the exit status. */
static int browse(const fixture *f, const char *url, const char *extra, const char *extra2, char **log)
{
    char *profile = sched_fmt("%s/chromium-profile", f->dir);
    char *prof_arg = sched_fmt("--user-data-dir=%s", profile);
    char *argv[] = {"/usr/bin/timeout", "90", (char *)chromium(), "--headless", "--no-sandbox", "--disable-gpu",
                    "--no-first-run", "--allow-file-access-from-files", "--enable-logging=stderr", "--v=0",
                    "--virtual-time-budget=10000", prof_arg, (char *)extra, (char *)extra2, (char *)url, NULL};
    const char *env[] = {sched_fmt("HOME=%s", f->dir), NULL};
    int rc = sched_run(argv, env, log);
    free(prof_arg);
    free(profile);
    return rc;
}

/* The console lines of chromium's log ("...:CONSOLE:N] "message", source: ..."). */
static int console_lines(const char *log, char *first, size_t len)
{
    int n = 0;
    first[0] = '\0';
    for (const char *p = log; (p = strstr(p, ":CONSOLE")); p++) {
        const char *q = strchr(p, '"');
        if (q && strncmp(q + 1, "GPCHECK", 7) == 0)
            continue;
        if (!n++)
            snprintf(first, len, "%.*s", (int)strcspn(p, "\n"), p);
    }
    return n;
}

/* What the check page logged: images and broken ones; -1 when it did not. */
static int checked(const char *log, int *broken)
{
    const char *p = strstr(log, "GPCHECK images=");
    int images = -1;
    if (!p || sscanf(p, "GPCHECK images=%d broken=%d", &images, broken) != 2)
        return -1;
    return images;
}

/* The page leads with the main figures, phi and Z against P_a, and ends
 * with the force-ratio densities; every figure has a caption naming what it
 * shows, the campaign, the seeds per point and what its bars are. */
static void test_report_page_leads_with_the_main_figure_and_captions_each(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    assert_true(f->made);
    char *path = sched_fmt("%s/demo/index.html", f->out), *page = sched_read(path, NULL);
    assert_non_null(page);
    const char *order[] = {"src=\"phi_pressure.png\"", "src=\"z_pressure.png\"", "src=\"coarse_series.png\"",
                           "src=\"stress", "src=\"force_ratio"};
    const char *last = page;
    for (size_t i = 0; i < sizeof order / sizeof order[0]; i++) {
        const char *at = strstr(page, order[i]);
        if (!at || at < last)
            fail_msg("%s is not on the page after the figures before it", order[i]);
        last = at;
    }
    int figures = 0;
    for (const char *p = page; (p = strstr(p, "<figure>")); p++) {
        const char *end = strstr(p, "</figure>");
        assert_non_null(end);
        char *fig = strndup(p, (size_t)(end - p));
        char *cap = strstr(fig, "<br>");
        if (!cap || !strstr(cap, "Campaign demo") || !strstr(cap, "per point") ||
            !strstr(cap, "error bars"))
            fail_msg("a figure without its caption: %s", fig);
        free(fig);
        figures++;
    }
    assert_true(figures >= 5);
    /* two points, five seeds each done (one failed on purpose), bars the SD */
    const char *phi = strstr(page, "src=\"phi_pressure.png\"");
    assert_non_null(strstr(phi, "Campaign demo; 5 seeds per point; error bars: one SD over seeds."));
    free(page);
    free(path);
}

static void test_report_page_in_headless_chromium(void **state)
{
    fixture *f = *state;
    REQUIRE_GNUPLOT();
    GP_TEST_REQUIRE("chromium", chromium() != NULL,
                    "install Debian's chromium (.ci/packages) to check the page in a browser");
    assert_true(f->made);
    char *dir = sched_fmt("%s/demo", f->out);

    /* first the checker against a page with a missing image: it must say so */
    char *bad = sched_fmt("%s/broken.html", dir), *bad_check = sched_fmt("%s/check-broken.html", dir);
    sched_write(bad, "<!DOCTYPE html><html><body><img src=\"phi_pressure.png\"><img src=\"nosuch.png\">"
                     "</body></html>\n");
    sched_write(bad_check, sched_fmt(check_page, "broken.html"));
    char *log = NULL, url[4200], first[512];
    snprintf(url, sizeof url, "file://%s", bad_check);
    browse(f, url, "--dump-dom", "--window-size=1280,900", &log);
    int broken = 0, images = checked(log, &broken);
    if (images < 0)
        fail_msg("chromium ran no check page: %.2000s", log);
    assert_int_equal(images, 2);
    assert_int_equal(broken, 1);
    free(log);
    unlink(bad);
    unlink(bad_check);

    /* the report's page: every image loads, no console message */
    char *check = sched_fmt("%s/check.html", dir), *page = sched_fmt("%s/index.html", dir);
    sched_write(check, sched_fmt(check_page, "index.html"));
    snprintf(url, sizeof url, "file://%s", check);
    browse(f, url, "--dump-dom", "--window-size=1280,900", &log);
    images = checked(log, &broken);
    print_message("chromium: %d images, %d broken\n", images, broken);
    if (images < 0)
        fail_msg("chromium ran no check page: %.2000s", log);
    assert_int_equal(images, sched_count_in_file(page, "<img "));
    if (broken)
        fail_msg("images that did not load: %s", strstr(log, "GPCHECK"));
    if (console_lines(log, first, sizeof first))
        fail_msg("console message: %s", first);
    free(log);
    unlink(check);

    /* the screenshot, to look at */
    unlink(SCREENSHOT);
    snprintf(url, sizeof url, "file://%s", page);
    char *shot = SCREENSHOT[0] == '/' ? sched_fmt("--screenshot=%s", SCREENSHOT)
                                      : sched_fmt("--screenshot=%s/%s", getcwd(first, sizeof first), SCREENSHOT);
    int rc = browse(f, url, shot, "--window-size=1280,2400", &log);
    if (rc != 0 || !sched_exists(SCREENSHOT))
        fail_msg("chromium --screenshot: exit %d: %.2000s", rc, log);
    if (console_lines(log, first, sizeof first))
        fail_msg("console message: %s", first);
    size_t len = 0;
    char *png = sched_read(SCREENSHOT, &len);
    assert_true(len > 10000);
    assert_memory_equal(png, "\x89PNG", 4);
    print_message("screenshot: %s (%zu bytes)\n", SCREENSHOT, len);
    free(png);
    free(log);
    free(shot);
    free(page);
    free(check);
    free(dir);
}

GP_TEST_MAIN("report_html", group_setup, group_teardown,
             cmocka_unit_test(test_report_page_holds_the_campaign),
             cmocka_unit_test(test_report_page_leads_with_the_main_figure_and_captions_each),
             cmocka_unit_test(test_report_page_in_headless_chromium))
