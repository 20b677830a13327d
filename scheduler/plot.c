/* plot.c: gnuplot figures (see plot.h).
 *
 * Flow of every plot: validate -> mkdtemp -> write data.dat (one block per
 * drawn element, blocks separated by two blank lines so "index k" selects
 * one) -> write plot.gp -> fork/exec "gnuplot -c plot.gp PNG SVG DATA" with
 * output in gnuplot.log -> check both images exist -> remove the directory.
 * Invariants: no caller string reaches the script unquoted, and no file name
 * reaches it at all (the script reads ARG1..ARG3). */
#include "plot.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

/* Canvas and font: 1200x800 at 16 pt keeps tick labels readable when the
 * PNG is shrunk into a report column. */
#define PLOT_WIDTH 1200
#define PLOT_HEIGHT 800
#define PLOT_FONT "DejaVu Sans,16"
#define PLOT_LINE_WIDTH 2.0
#define PLOT_POINT_SIZE 1.6
/* Samples of a fitted curve: smooth at 1200 px width. */
#define CURVE_SAMPLES 300

/* Okabe & Ito (2008), "Color Universal Design": distinguishable with
 * colour-blindness; paired with distinct filled symbols for print. */
static const char *const COLOURS[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                      "#E69F00", "#56B4E9", "#000000", "#F0E442"};
static const int POINT_TYPES[] = {7, 5, 9, 13, 11, 15, 4, 6};
#define N_STYLES (sizeof COLOURS / sizeof COLOURS[0])

typedef struct {
    char dir[256];
    char script[300], data[300], log[300];
    char png[4096], svg[4096];
} plot_files;

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
    if (!err || errlen == 0) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
}

/* s as a gnuplot single-quoted string: ' doubled, every control character
 * blanked except a line break, which becomes a line break of the figure:
 * the string is then a parenthesised expression ('a'."\n".'b'). */
static void put_quoted(FILE *f, const char *s)
{
    int lines = s && strchr(s, '\n');
    fputs(lines ? "('" : "'", f);
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
        if (*p == '\'')
            fputs("''", f);
        else if (*p == '\n')
            fputs("'.\"\\n\".'", f);
        else
            fputc(*p < 0x20 || *p == 0x7f ? ' ' : *p, f);
    }
    fputs(lines ? "')" : "'", f);
}

/* ---- running gnuplot ------------------------------------------------- */

/* Runs gnuplot with argv[1..] (argv[0] is set here), stdin from /dev/null,
 * stdout and stderr to log (or /dev/null).  Returns the exit status, 127 when
 * gnuplot could not be executed, -1 when fork failed. */
static int run_gnuplot(char **argv, const char *log)
{
    argv[0] = "gnuplot";
    pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        int in = open("/dev/null", O_RDONLY);
        int out = open(log ? log : "/dev/null", O_WRONLY | O_CREAT | O_TRUNC, 0600);
        if (in < 0 || out < 0) _exit(126);
        dup2(in, STDIN_FILENO);
        dup2(out, STDOUT_FILENO);
        dup2(out, STDERR_FILENO);
        execvp("gnuplot", argv);
        _exit(127);
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR) return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

int gp_plot_available(void)
{
    char *argv[] = {NULL, "--version", NULL};
    return run_gnuplot(argv, NULL) == 0;
}

/* ---- temporary files ------------------------------------------------- */

static int files_open(plot_files *pf, const char *out_base, char *err, size_t errlen)
{
    /* a relative name starting with '|' or '<' would make gnuplot open a pipe */
    const char *pre = out_base[0] == '/' ? "" : "./";
    int a = snprintf(pf->png, sizeof pf->png, "%s%s.png", pre, out_base);
    int b = snprintf(pf->svg, sizeof pf->svg, "%s%s.svg", pre, out_base);
    if (a < 0 || (size_t)a >= sizeof pf->png || b < 0 || (size_t)b >= sizeof pf->svg) {
        set_err(err, errlen, "plot: output name '%.60s...' is too long", out_base);
        return GP_PLOT_EINVAL;
    }
    const char *tmp = getenv("TMPDIR");
    if (!tmp || !*tmp || strlen(tmp) > 200) tmp = "/tmp";
    snprintf(pf->dir, sizeof pf->dir, "%s%s/gpplot.XXXXXX", tmp[0] == '/' ? "" : "./", tmp);
    if (!mkdtemp(pf->dir)) {
        set_err(err, errlen, "plot: cannot create a temporary directory under %s: %s (set TMPDIR)", tmp,
                strerror(errno));
        return GP_PLOT_EIO;
    }
    snprintf(pf->script, sizeof pf->script, "%s/plot.gp", pf->dir);
    snprintf(pf->data, sizeof pf->data, "%s/data.dat", pf->dir);
    snprintf(pf->log, sizeof pf->log, "%s/gnuplot.log", pf->dir);
    return GP_PLOT_OK;
}

static void files_close(plot_files *pf)
{
    unlink(pf->script);
    unlink(pf->data);
    unlink(pf->log);
    rmdir(pf->dir);
}

/* ---- validation ------------------------------------------------------ */

static int check_spec(const gp_plot_spec *spec, size_t ns, char *err, size_t errlen)
{
    if (!spec || !spec->out_base || !*spec->out_base) {
        set_err(err, errlen, "plot: no output name (gp_plot_spec.out_base)");
        return GP_PLOT_EINVAL;
    }
    if (!spec->xlabel || !*spec->xlabel || !spec->ylabel || !*spec->ylabel) {
        set_err(err, errlen, "plot %s: both axis labels (with units) are required", spec->out_base);
        return GP_PLOT_EINVAL;
    }
    if (ns == 0) {
        set_err(err, errlen, "plot %s: no series to draw", spec->out_base);
        return GP_PLOT_EINVAL;
    }
    return GP_PLOT_OK;
}

/* Every series needs a title and at least one drawable point; log axes need
 * positive values at every drawable point. */
static int check_points(const gp_plot_spec *spec, const char *title, size_t k, const double *x,
                        const double *y, size_t n, char *err, size_t errlen)
{
    if (!title || !*title || !x || !y) {
        set_err(err, errlen, "plot %s: series %zu needs a title, x and y", spec->out_base, k);
        return GP_PLOT_EINVAL;
    }
    size_t drawable = 0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]) || !isfinite(y[i])) continue;
        if ((spec->logx && x[i] <= 0) || (spec->logy && y[i] <= 0)) {
            set_err(err, errlen, "plot %s: series '%s' point %zu (x = %g, y = %g) cannot go on a log axis",
                    spec->out_base, title, i, x[i], y[i]);
            return GP_PLOT_EINVAL;
        }
        drawable++;
    }
    if (drawable == 0) {
        set_err(err, errlen, "plot %s: series '%s' has no finite point", spec->out_base, title);
        return GP_PLOT_EINVAL;
    }
    return GP_PLOT_OK;
}

/* ---- data blocks ----------------------------------------------------- */

/* Columns: x, y, y error, x error (0 where absent). */
static void block_points(FILE *f, const double *x, const double *y, const double *e, const double *ex,
                         size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]) || !isfinite(y[i])) continue;
        double ei = e && isfinite(e[i]) ? e[i] : 0.0;
        double exi = ex && isfinite(ex[i]) ? ex[i] : 0.0;
        fprintf(f, "%.17g %.17g %.17g %.17g\n", x[i], y[i], ei, exi);
    }
    fputs("\n\n", f);
}

/* The curve sampled over [min x, max x] of the series, log-spaced on a log axis. */
static void block_curve(FILE *f, const gp_plot_spec *spec, const gp_plot_series *s)
{
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < s->n; i++) {
        if (!isfinite(s->x[i]) || !isfinite(s->y[i])) continue;
        lo = fmin(lo, s->x[i]);
        hi = fmax(hi, s->x[i]);
    }
    for (int i = 0; i < CURVE_SAMPLES; i++) {
        double t = i / (CURVE_SAMPLES - 1.0);
        double x = spec->logx ? lo * pow(hi / lo, t) : lo + (hi - lo) * t;
        double y = s->curve(x, s->curve_ctx);
        if (isfinite(y) && !(spec->logy && y <= 0)) fprintf(f, "%.17g %.17g\n", x, y);
    }
    fputs("\n\n", f);
}

/* ---- script ---------------------------------------------------------- */

static void script_head(FILE *f, const gp_plot_spec *spec)
{
    fputs("# generated by granpack (scheduler/plot.c); run: gnuplot -c plot.gp OUT.png OUT.svg DATA\n"
          "set encoding utf8\n", f);
    /* pngcairo when this gnuplot has it, else the libgd png terminal */
    fprintf(f,
            "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
            "  set terminal pngcairo size %d,%d font '%s' enhanced linewidth 1\n"
            "} else {\n"
            "  set terminal png size %d,%d enhanced\n"
            "}\n"
            "set output ARG1\n",
            PLOT_WIDTH, PLOT_HEIGHT, PLOT_FONT, PLOT_WIDTH, PLOT_HEIGHT);
    for (size_t k = 0; k < N_STYLES; k++)
        fprintf(f, "set linetype %zu linecolor rgb '%s' linewidth %g pointtype %d pointsize %g\n", k + 1,
                COLOURS[k], PLOT_LINE_WIDTH, POINT_TYPES[k], PLOT_POINT_SIZE);
    fprintf(f, "set linetype cycle %zu\n", N_STYLES);
    if (spec->title) {
        fputs("set title ", f);
        put_quoted(f, spec->title);
        fputs(" noenhanced\n", f);
    }
    /* an empty second line under the x label keeps the legend box below from
     * touching its descenders (gnuplot 5.4 places the key by estimated text height) */
    fputs("set xlabel (", f);
    put_quoted(f, spec->xlabel);
    fputs(".\"\\n\") noenhanced\nset ylabel ", f);
    put_quoted(f, spec->ylabel);
    fputs(" noenhanced\n"
          /* below the axes: never covers data, leaves the full width to the plot */
          "set key below center horizontal Left reverse box spacing 1.3 width 2\n"
          "set grid linetype 1 linecolor rgb '#e4e4e4' linewidth 1\n"
          "set border lw 1.5\n"
          "set bars 1.5\n"
          "set mxtics\n",
          f);
    /* log axes: decade ticks as 10^n (enhanced text, the only markup used) */
    if (spec->logx) fputs("set logscale x\nset format x '10^{%T}'\n", f);
    if (spec->logy) fputs("set logscale y\nset format y '10^{%T}'\n", f);
    if (spec->xtics) {
        fputs("set xtics noenhanced (", f);
        for (size_t i = 0; i < spec->n_xtics; i++) {
            fputs(i ? ", " : "", f);
            put_quoted(f, spec->xtics[i]);
            fprintf(f, " %zu", i + 1);
        }
        fputs(")\nunset mxtics\n", f);
    }
    /* data never sits on the frame: x range fixed to the data plus 4% each side */
    fputs("set autoscale xfix\nset offsets graph 0.04, graph 0.04, graph 0.04, graph 0.04\n", f);
    if (spec->xmin < spec->xmax)
        fprintf(f, "set xrange [%.17g:%.17g]\n", spec->xmin, spec->xmax);
    fputs("dat = ARG3\n", f);
}

static void script_tail(FILE *f)
{
    fprintf(f, "set terminal svg size %d,%d font '%s' enhanced fixed background rgb 'white'\n"
               "set output ARG2\nreplot\nunset output\n",
            PLOT_WIDTH, PLOT_HEIGHT, PLOT_FONT);
}

/* One plot element: "dat index K using U with W lt L title '...'". */
static void plot_item(FILE *f, int *first, int index, const char *using, const char *with, size_t style,
                      const char *title)
{
    fputs(*first ? "plot " : ", \\\n     ", f);
    *first = 0;
    fprintf(f, "dat index %d using %s with %s lt %zu ", index, using, with, style % N_STYLES + 1);
    if (title) {
        fputs("title ", f);
        put_quoted(f, title);
        fputs(" noenhanced", f);
    } else {
        fputs("notitle", f);
    }
}

/* ---- driver ---------------------------------------------------------- */

typedef void (*write_fn)(FILE *data, FILE *script, const gp_plot_spec *spec, const void *items, size_t n);

/* The line of gnuplot's log worth showing: its error report ("file" line N:
 * message), else the last non-empty line. */
static void error_line(const char *path, char *buf, size_t len)
{
    char cur[256];
    FILE *f = fopen(path, "r");
    buf[0] = 0;
    if (!f) return;
    while (fgets(cur, sizeof cur, f)) {
        cur[strcspn(cur, "\n")] = 0;
        if (!cur[0] || strspn(cur, " ^") == strlen(cur)) continue;  /* blank or the caret marker */
        snprintf(buf, len, "%s", cur);
        if (strstr(cur, " line ")) break;
    }
    fclose(f);
}

static int image_ok(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

static int draw(const gp_plot_spec *spec, write_fn write, const void *items, size_t n, char *err,
                size_t errlen)
{
    plot_files pf;
    int rc = files_open(&pf, spec->out_base, err, errlen);
    if (rc != GP_PLOT_OK) return rc;
    FILE *data = fopen(pf.data, "w"), *script = fopen(pf.script, "w");
    if (data && script) {
        script_head(script, spec);
        write(data, script, spec, items, n);
        script_tail(script);
    }
    int bad = !data || !script;
    if (data) bad |= fclose(data) != 0;
    if (script) bad |= fclose(script) != 0;
    if (bad) {
        set_err(err, errlen, "plot %s: cannot write temporary files in %s: %s", spec->out_base, pf.dir,
                strerror(errno));
        files_close(&pf);
        return GP_PLOT_EIO;
    }
    char *argv[] = {NULL, "-c", pf.script, pf.png, pf.svg, pf.data, NULL};
    int st = run_gnuplot(argv, pf.log);
    char line[256];
    if (st == 127) {
        set_err(err, errlen, "plot %s: gnuplot not found on PATH (install gnuplot-nox)", spec->out_base);
        rc = GP_PLOT_ENOGNUPLOT;
    } else if (st != 0 || !image_ok(pf.png) || !image_ok(pf.svg)) {
        error_line(pf.log, line, sizeof line);
        set_err(err, errlen, "plot %s: gnuplot exit status %d, %s: %s", spec->out_base, st,
                image_ok(pf.png) && image_ok(pf.svg) ? "images written" : "images missing",
                line[0] ? line : "(no message)");
        rc = GP_PLOT_EGNUPLOT;
    }
    files_close(&pf);
    return rc;
}

/* ---- the three figures ----------------------------------------------- */

static void write_series(FILE *data, FILE *script, const gp_plot_spec *spec, const void *items, size_t n,
                         int with_curves)
{
    const gp_plot_series *s = items;
    int first = 1, index = 0;
    for (size_t k = 0; k < n; k++) {
        block_points(data, s[k].x, s[k].y, s[k].yerr, s[k].xerr, s[k].n);
        const char *using = s[k].xerr ? (s[k].yerr ? "1:2:4:3" : "1:2:4") : s[k].yerr ? "1:2:3" : "1:2";
        const char *with = s[k].xerr ? (s[k].yerr ? "xyerrorbars" : "xerrorbars")
                                     : s[k].yerr ? "yerrorbars" : "points";
        if (spec->lines && !with_curves)
            with = s[k].xerr ? (s[k].yerr ? "xyerrorlines" : "xerrorlines")
                             : s[k].yerr ? "yerrorlines" : "linespoints";
        plot_item(script, &first, index++, using, with, k, s[k].title);
        if (with_curves && s[k].curve) {
            block_curve(data, spec, &s[k]);
            plot_item(script, &first, index++, "1:2", "lines", k, s[k].curve_title);
        }
    }
    if (with_curves && spec->curve_legend) {
        fputs(", \\\n     keyentry with lines linecolor rgb 'black' linewidth 2 title ", script);
        put_quoted(script, spec->curve_legend);
        fputs(" noenhanced", script);
    }
    fputc('\n', script);
}

static void write_points(FILE *data, FILE *script, const gp_plot_spec *spec, const void *items, size_t n)
{
    write_series(data, script, spec, items, n, 0);
}

static void write_fits(FILE *data, FILE *script, const gp_plot_spec *spec, const void *items, size_t n)
{
    write_series(data, script, spec, items, n, 1);
}

/* Histogram block: centre, mean, std, and the centre shifted by a small
 * per-series "dodge" so the error bars of different series do not overlap. */
static void block_histo(FILE *f, const gp_plot_histo_series *h, double dodge)
{
    for (size_t b = 0; b < h->nbins; b++) {
        if (!isfinite(h->centre[b]) || !isfinite(h->mean[b])) continue;
        double e = h->std && isfinite(h->std[b]) ? h->std[b] : 0.0;
        fprintf(f, "%.17g %.17g %.17g %.17g\n", h->centre[b], h->mean[b], e, h->centre[b] + dodge);
    }
    fputs("\n\n", f);
}

static void write_histos(FILE *data, FILE *script, const gp_plot_spec *spec, const void *items, size_t n)
{
    (void)spec;
    const gp_plot_histo_series *h = items;
    int first = 1;
    /* probabilities: the baseline is 0, with no margin below it */
    fputs("set offsets graph 0.04, graph 0.04, graph 0.04, 0\nset yrange [0:*]\n", script);
    for (size_t k = 0; k < n; k++) {
        /* bars spread over the middle 30% of a bin */
        double w = h[k].nbins > 1 ? fabs(h[k].centre[1] - h[k].centre[0]) : 0.0;
        double dodge = n > 1 ? 0.3 * w * ((double)k / (double)(n - 1) - 0.5) : 0.0;
        if (!isfinite(dodge)) dodge = 0.0;
        block_histo(data, &h[k], dodge);
        plot_item(script, &first, (int)k, "1:2", "histeps", k, h[k].title);
        /* one std as a plain vertical segment: yerrorbars would punch a hole at the (absent) point */
        if (h[k].std) plot_item(script, &first, (int)k, "4:($2-$3):(0):(2*$3)", "vectors nohead", k, NULL);
    }
    fputc('\n', script);
}

static int check_series(const gp_plot_spec *spec, const gp_plot_series *s, size_t ns, char *err,
                        size_t errlen)
{
    int rc = check_spec(spec, ns, err, errlen);
    if (rc == GP_PLOT_OK && !s) {
        set_err(err, errlen, "plot %s: NULL series", spec->out_base);
        rc = GP_PLOT_EINVAL;
    }
    for (size_t k = 0; rc == GP_PLOT_OK && k < ns; k++)
        rc = check_points(spec, s[k].title, k, s[k].x, s[k].y, s[k].n, err, errlen);
    return rc;
}

gp_plot_code gp_plot_errorbars(const gp_plot_spec *spec, const gp_plot_series *s, size_t ns, char *err,
                               size_t errlen)
{
    int rc = check_series(spec, s, ns, err, errlen);
    return rc != GP_PLOT_OK ? rc : draw(spec, write_points, s, ns, err, errlen);
}

gp_plot_code gp_plot_fits(const gp_plot_spec *spec, const gp_plot_series *s, size_t ns, char *err,
                          size_t errlen)
{
    int rc = check_series(spec, s, ns, err, errlen);
    return rc != GP_PLOT_OK ? rc : draw(spec, write_fits, s, ns, err, errlen);
}

gp_plot_code gp_plot_histogram(const gp_plot_spec *spec, const gp_plot_histo_series *h, size_t nh, char *err,
                               size_t errlen)
{
    int rc = check_spec(spec, nh, err, errlen);
    if (rc == GP_PLOT_OK && !h) {
        set_err(err, errlen, "plot %s: NULL histogram series", spec->out_base);
        rc = GP_PLOT_EINVAL;
    }
    for (size_t k = 0; rc == GP_PLOT_OK && k < nh; k++)
        rc = check_points(spec, h[k].title, k, h[k].centre, h[k].mean, h[k].nbins, err, errlen);
    return rc != GP_PLOT_OK ? rc : draw(spec, write_histos, h, nh, err, errlen);
}
