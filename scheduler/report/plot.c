/* report/plot.c: gnuplot figures (see report/plot.h).
 *
 * Flow of every plot: validate -> mkdtemp -> write data.dat (one block per
 * drawn element, blocks separated by two blank lines so "index k" selects
 * one) and the figure's commands (once, in memory) -> write plot.gp: those
 * commands after each terminal's set-up (PNG, SVG, PDF: a multiplot cannot be
 * replotted) -> fork/exec "gnuplot -c plot.gp PNG SVG DATA PDF" with output
 * in gnuplot.log -> check the images exist -> remove the directory.  A
 * single plot is one panel without set origin/size.
 * Invariants: no caller string reaches the script unquoted, and no file name
 * reaches it at all (the script reads ARG1..ARG4). */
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
    char png[4096], svg[4096], pdf[4096], kept[4096], kept_data[4104];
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

/* Whether this gnuplot has the pdfcairo terminal (asked once). */
int gp_plot_pdf_available(void)
{
    static int known = -1;
    if (known < 0) {
        char *argv[] = {NULL, "-e", "set terminal pdfcairo", NULL};
        known = run_gnuplot(argv, NULL) == 0;
    }
    return known;
}

char *gp_plot_literal(const char *s, char *out, size_t len)
{
    size_t n = 0;
    for (const char *c = s ? s : ""; *c && n + 3 < len; c++) {
        if (strchr("_^{}@&~\\", *c))
            out[n++] = '\\';
        out[n++] = *c;
    }
    if (len)
        out[n < len ? n : len - 1] = '\0';
    return out;
}

/* ---- temporary files ------------------------------------------------- */

static int files_open(plot_files *pf, const char *out_base, char *err, size_t errlen)
{
    /* a relative name starting with '|' or '<' would make gnuplot open a pipe */
    const char *pre = out_base[0] == '/' ? "" : "./";
    int a = snprintf(pf->png, sizeof pf->png, "%s%s.png", pre, out_base);
    int b = snprintf(pf->svg, sizeof pf->svg, "%s%s.svg", pre, out_base);
    int c = snprintf(pf->pdf, sizeof pf->pdf, "%s%s.pdf", pre, out_base);
    int d = snprintf(pf->kept, sizeof pf->kept, "%s%s.gp", pre, out_base);
    snprintf(pf->kept_data, sizeof pf->kept_data, "%s.dat", pf->kept); /* no longer than kept + 4 */
    if (a < 0 || (size_t)a >= sizeof pf->png || b < 0 || (size_t)b >= sizeof pf->svg || c < 0 ||
        (size_t)c >= sizeof pf->pdf || d < 0 || (size_t)d >= sizeof pf->kept) {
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
    const char *keep = getenv("GRANPACK_PLOT_SCRIPTS");
    if (!(keep && *keep && rename(pf->script, pf->kept) == 0))
        unlink(pf->script);
    /* its data too: what a test reads the drawn x values from */
    if (!(keep && *keep && rename(pf->data, pf->kept_data) == 0))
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

/* Columns: x, y, y error, x error (0 where absent), and the ends of the
 * horizontal bar (x - x error, x + x error unless xlo, xhi give them). */
static void block_points(FILE *f, const gp_plot_series *s)
{
    for (size_t i = 0; i < s->n; i++) {
        if (!isfinite(s->x[i]) || !isfinite(s->y[i])) continue;
        double ei = s->yerr && isfinite(s->yerr[i]) ? s->yerr[i] : 0.0;
        double exi = s->xerr && isfinite(s->xerr[i]) ? s->xerr[i] : 0.0;
        double lo = s->xlo && isfinite(s->xlo[i]) ? s->xlo[i] : s->x[i] - exi;
        double hi = s->xhi && isfinite(s->xhi[i]) ? s->xhi[i] : s->x[i] + exi;
        fprintf(f, "%.17g %.17g %.17g %.17g %.17g %.17g\n", s->x[i], s->y[i], ei, exi, lo, hi);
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

/* ---- script ---------------------------------------------------------- */

/* What one figure's body needs while it is written: the data file, the
 * next data block, and whether a plot command is open. */
typedef struct {
    FILE *data, *body;
    int index, first;
} writer;

static void script_head(FILE *f)
{
    fputs("# generated by granpack (scheduler/plot.c); run: gnuplot -c plot.gp OUT.png OUT.svg DATA OUT.pdf\n"
          "set encoding utf8\n", f);
    for (size_t k = 0; k < N_STYLES; k++)
        fprintf(f, "set linetype %zu linecolor rgb '%s' linewidth %g pointtype %d pointsize %g\n", k + 1,
                COLOURS[k], PLOT_LINE_WIDTH, POINT_TYPES[k], PLOT_POINT_SIZE);
    fprintf(f, "set linetype cycle %zu\n", N_STYLES);
    fputs("dat = ARG3\n", f);
}

/* The axes of one panel, every setting given so that nothing carries over
 * from the panel before.  multi: a panel of a multiplot at (x, y, w, h). */
static void panel_head(FILE *f, const gp_plot_spec *spec, const gp_plot_panel *p, int histo)
{
    fputs("unset logscale\nunset label\nunset object\nset autoscale\nset format x '% h'\nset format y '% h'\n"
          "set xtics autofreq\nset ytics autofreq mirror\nunset y2tics\nunset y2label\nset mxtics\nset mytics\n",
          f);
    if (p) {
        fprintf(f, "set origin %.4f,%.4f\nset size %.4f,%.4f\n", p->x, p->y, p->w, p->hgt);
        if (p->inset) {
            /* a white ground under the inset, so the main panel's grid does not show through */
            fprintf(f, "set object 1 rectangle from screen %.4f,%.4f to screen %.4f,%.4f behind "
                       "fillcolor rgb 'white' fillstyle solid 1.0 border linecolor rgb '#999999'\n",
                    p->x, p->y, p->x + p->w, p->y + p->hgt);
            /* margins on the canvas: in characters of the figure's font they would leave the inset no plot */
            fprintf(f, "set lmargin at screen %.4f\nset rmargin at screen %.4f\nset bmargin at screen %.4f\n"
                       "set tmargin at screen %.4f\n", p->x + 0.22 * p->w,
                    p->x + p->w * (spec->y2label ? 0.83 : 0.97), p->y + 0.33 * p->hgt, p->y + 0.95 * p->hgt);
            fputs("set tics font ',11'\nset xlabel font ',12'\nset ylabel font ',12'\nset y2label font ',12'\n", f);
        } else {
            fputs("set tics font ''\nset xlabel font ''\nset ylabel font ''\nset y2label font ''\n", f);
            fprintf(f, "set lmargin 12\nset rmargin %d\nset tmargin 2.5\n", spec->y2label ? 12 : 3);
            if (p->hide_xtics)
                fputs("set bmargin 1\n", f);
            else
                fputs("set bmargin\n", f);
        }
        if (p->letter) {
            fputs("set label 1 ", f);
            put_quoted(f, p->letter);
            /* above the top left corner, clear of data and key */
            fputs(" at graph 0, graph 1.06 left front font ',18'\n", f);
        }
    }
    if (spec->title && !p) {
        fputs("set title ", f);
        put_quoted(f, spec->title);
        fputs(" enhanced\n", f);
    } else {
        fputs("unset title\n", f);
    }
    if (p && p->hide_xtics) {
        fputs("unset xlabel\nset format x ''\n", f);
    } else {
        /* an empty second line under the x label keeps the legend box below from
         * touching its descenders (gnuplot 5.4 places the key by estimated text height) */
        fputs("set xlabel (", f);
        put_quoted(f, spec->xlabel);
        fputs(spec->key_inside ? ") enhanced\n" : ".\"\\n\") enhanced\n", f);
    }
    fputs("set ylabel ", f);
    put_quoted(f, spec->ylabel);
    fputs(" enhanced\n", f);
    if (spec->y2label) {
        fputs("set y2label ", f);
        put_quoted(f, spec->y2label);
        fputs(" enhanced\nset y2tics\nset ytics nomirror\n", f);
    }
    if (spec->key_inside)
        fputs("set key inside top left Left reverse nobox spacing 1.0 samplen 2 font ',11'\n", f);
    else
        /* below the axes: never covers data, leaves the full width to the plot */
        fputs("set key below center horizontal Left reverse box spacing 1.3 width 2\n", f);
    if (spec->curve_legend) {
        fputs("set key title ", f);
        put_quoted(f, spec->curve_legend);
        fputs(" enhanced\n", f);
    } else {
        fputs("set key notitle\n", f);
    }
    fputs("set grid linetype 1 linecolor rgb '#e4e4e4' linewidth 1\nset border lw 1.5\nset bars 1.5\n", f);    if (p && p->hide_xtics) /* the panel below, sharing the axis and the series, has the key */
        fputs("unset key\n", f);

    /* log axes: decade ticks as 10^n */
    if (spec->logx) fputs("set logscale x\nset format x '10^{%T}'\n", f);
    if (spec->logy) fputs("set logscale y\nset format y '10^{%T}'\n", f);
    if (p && p->hide_xtics) fputs("set format x ''\n", f);
    if (spec->xtics) {
        fputs("set xtics (", f);
        for (size_t i = 0; i < spec->n_xtics; i++) {
            fputs(i ? ", " : "", f);
            put_quoted(f, spec->xtics[i]);
            fprintf(f, " %zu", i + 1);
        }
        fputs(")\nunset mxtics\n", f);
    }
    /* data never sits on the frame: x range fixed to the data plus 4% each side;
     * probabilities start at 0, with no margin below */
    fputs("set autoscale xfix\n", f);
    fputs(histo ? "set offsets graph 0.04, graph 0.04, graph 0.04, 0\nset yrange [0:*]\n"
                : "set offsets graph 0.04, graph 0.04, graph 0.04, graph 0.04\n", f);
    if (spec->xmin < spec->xmax)
        fprintf(f, "set xrange [%.17g:%.17g]\n", spec->xmin, spec->xmax);
    if (spec->ymin < spec->ymax)
        fprintf(f, "set yrange [%.17g:%.17g]\n", spec->ymin, spec->ymax);
}

static size_t style_of(int style, size_t k)
{
    return (style > 0 ? (size_t)(style - 1) : k) % N_STYLES + 1;
}

/* One plot element: "dat index K using U with W lt L [dt D] [axes] title '...'". */
static void plot_item(writer *w, const char *using, const char *with, size_t lt, int dash, int y2,
                      const char *title)
{
    FILE *f = w->body;
    fputs(w->first ? "plot " : ", \\\n     ", f);
    w->first = 0;
    fprintf(f, "dat index %d using %s with %s lt %zu ", w->index, using, with, lt);
    if (dash > 0) fprintf(f, "dt %d ", dash + 1);
    if (y2) fputs("axes x1y2 ", f);
    if (title) {
        fputs("title ", f);
        put_quoted(f, title);
        fputs(" enhanced", f);
    } else {
        fputs("notitle", f);
    }
}

/* A legend entry with no data: the key shows what is drawn (a symbol for
 * unjoined points, a line for a curve, both for both). */
static void key_item(writer *w, const char *with, size_t lt, int dash, const char *title)
{
    fputs(w->first ? "plot " : ", \\\n     ", w->body);
    w->first = 0;
    fprintf(w->body, "keyentry with %s lt %zu ", with, lt);
    if (dash > 0) fprintf(w->body, "dt %d ", dash + 1);
    fputs("title ", w->body);
    put_quoted(w->body, title);
    fputs(" enhanced", w->body);
}

static void write_series(writer *w, const gp_plot_spec *spec, const gp_plot_series *s, size_t n, int with_curves)
{
    for (size_t k = 0; k < n; k++) {
        size_t lt = style_of(s[k].style, k);
        int xbars = s[k].xerr || s[k].xlo;
        block_points(w->data, &s[k]);
        const char *using = xbars ? (s[k].yerr ? "1:2:5:6:($2-$3):($2+$3)" : "1:2:5:6") : s[k].yerr ? "1:2:3" : "1:2";
        const char *with = xbars ? (s[k].yerr ? "xyerrorbars" : "xerrorbars") : s[k].yerr ? "yerrorbars" : "points";
        int joined = (spec->lines && !with_curves) || s[k].lines;
        if (s[k].lines && !s[k].yerr && !xbars)
            with = "lines";
        else if (joined)
            with = xbars ? (s[k].yerr ? "xyerrorlines" : "xerrorlines") : s[k].yerr ? "yerrorlines" : "linespoints";
        /* drawn without a title; the key entry below shows only what is drawn */
        plot_item(w, using, with, lt, s[k].dash, s[k].y2, NULL);
        w->index++;
        int curve = with_curves && s[k].curve;
        if (curve) {
            block_curve(w->data, spec, &s[k]);
            plot_item(w, "1:2", "lines", lt, s[k].dash, s[k].y2, s[k].curve_title);
            w->index++;
        }
        if (!s[k].nokey)
            key_item(w, s[k].lines && !s[k].yerr && !xbars ? "lines" : joined || curve ? "linespoints" : "points",
                     lt, s[k].dash, s[k].title);
    }
}

static void write_histos(writer *w, const gp_plot_histo_series *h, size_t n)
{
    for (size_t k = 0; k < n; k++) {
        size_t lt = style_of(h[k].style, k);
        /* bars spread over the middle 30% of a bin */
        double bw = h[k].nbins > 1 ? fabs(h[k].centre[1] - h[k].centre[0]) : 0.0;
        double dodge = n > 1 ? 0.3 * bw * ((double)k / (double)(n - 1) - 0.5) : 0.0;
        if (!isfinite(dodge)) dodge = 0.0;
        block_histo(w->data, &h[k], dodge);
        plot_item(w, "1:2", "histeps", lt, h[k].dash, 0, NULL);
        /* one std as a plain vertical segment: yerrorbars would punch a hole at the (absent) point */
        if (h[k].std) plot_item(w, "4:($2-$3):(0):(2*$3)", "vectors nohead", lt, h[k].dash, 0, NULL);
        w->index++;
        key_item(w, "lines", lt, h[k].dash, h[k].title);
    }
}

/* The commands of one panel (or of the whole figure when p is NULL). */
static void write_panel(writer *w, const gp_plot_spec *axes, const gp_plot_panel *p, gp_plot_panel_kind kind,
                        const void *items, size_t n)
{
    panel_head(w->body, axes, p, kind == GP_PANEL_HISTO);
    w->first = 1;
    if (kind == GP_PANEL_HISTO)
        write_histos(w, items, n);
    else
        write_series(w, axes, items, n, kind == GP_PANEL_FITS);
    fputc('\n', w->body);
}

/* ---- driver ---------------------------------------------------------- */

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

/* The figure: the panels (one, p NULL, for the single-plot calls). */
typedef struct {
    const gp_plot_spec *spec;
    const gp_plot_panel *p;
    size_t np;
    gp_plot_panel_kind kind; /* single plot */
    const void *items;
    size_t n;
    int width, height;
} figure_def;

/* The body once, for all terminals: the data blocks are written with it. */
static char *write_body(const figure_def *d, FILE *data, size_t *len)
{
    char *buf = NULL;
    FILE *body = open_memstream(&buf, len);
    if (!body) return NULL;
    writer w = {data, body, 0, 1};
    if (!d->p) {
        write_panel(&w, d->spec, NULL, d->kind, d->items, d->n);
    } else {
        fputs("set multiplot", body);
        if (d->spec->title) {
            fputs(" title ", body);
            put_quoted(body, d->spec->title);
            fputs(" enhanced", body);
        }
        fputc('\n', body);
        for (size_t i = 0; i < d->np; i++)
            write_panel(&w, &d->p[i].axes, &d->p[i], d->p[i].kind,
                        d->p[i].kind == GP_PANEL_HISTO ? (const void *)d->p[i].h : (const void *)d->p[i].s, d->p[i].n);
        fputs("unset multiplot\n", body);
    }
    if (fclose(body) != 0) {
        free(buf);
        return NULL;
    }
    return buf;
}

static void script_terminals(FILE *f, const figure_def *d, const char *body, int pdf)
{
    int wd = d->width, ht = d->height;
    fprintf(f,
            "# PNG: pngcairo when this gnuplot has it, else the libgd png terminal\n"
            "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
            "  set terminal pngcairo size %d,%d font '%s' enhanced linewidth 1\n"
            "} else {\n"
            "  set terminal png size %d,%d enhanced\n"
            "}\n"
            "set output ARG1\n%sunset output\n",
            wd, ht, PLOT_FONT, wd, ht, body);
    fprintf(f, "set terminal svg size %d,%d font '%s' enhanced fixed background rgb 'white'\n"
               "set output ARG2\n%sunset output\n",
            wd, ht, PLOT_FONT, body);
    /* the PDF at 150 px to the inch, its font scaled alike (16 pt on 1200 px) */
    if (pdf)
        fprintf(f, "set terminal pdfcairo size %.3fin,%.3fin font 'DejaVu Sans,%.1f' enhanced linewidth 0.5\n"
                   "set output ARG4\n%sunset output\n",
                wd / 150.0, ht / 150.0, 7.7, body);
}

static int draw(const figure_def *d, char *err, size_t errlen)
{
    const gp_plot_spec *spec = d->spec;
    plot_files pf;
    int rc = files_open(&pf, spec->out_base, err, errlen);
    if (rc != GP_PLOT_OK) return rc;
    int pdf = gp_plot_pdf_available();
    FILE *data = fopen(pf.data, "w"), *script = fopen(pf.script, "w");
    size_t len = 0;
    char *body = data && script ? write_body(d, data, &len) : NULL;
    if (body) {
        script_head(script);
        script_terminals(script, d, body, pdf);
    }
    int bad = !body;
    free(body);
    if (data) bad |= fclose(data) != 0;
    if (script) bad |= fclose(script) != 0;
    if (bad) {
        set_err(err, errlen, "plot %s: cannot write temporary files in %s: %s", spec->out_base, pf.dir,
                strerror(errno));
        files_close(&pf);
        return GP_PLOT_EIO;
    }
    if (!pdf) unlink(pf.pdf); /* no stale PDF of an earlier gnuplot beside the new images */
    char *argv[] = {NULL, "-c", pf.script, pf.png, pf.svg, pf.data, pf.pdf, NULL};
    int st = run_gnuplot(argv, pf.log);
    char line[256];
    int images = image_ok(pf.png) && image_ok(pf.svg) && (!pdf || image_ok(pf.pdf));
    if (st == 127) {
        set_err(err, errlen, "plot %s: gnuplot not found on PATH (install gnuplot-nox)", spec->out_base);
        rc = GP_PLOT_ENOGNUPLOT;
    } else if (st != 0 || !images) {
        error_line(pf.log, line, sizeof line);
        set_err(err, errlen, "plot %s: gnuplot exit status %d, %s: %s", spec->out_base, st,
                images ? "images written" : "images missing", line[0] ? line : "(no message)");
        rc = GP_PLOT_EGNUPLOT;
    }
    files_close(&pf);
    return rc;
}

/* ---- the figures ----------------------------------------------------- */

/* Checks the spec and each of the n series or histograms (kind) in items. */
static int check_items(const gp_plot_spec *spec, gp_plot_panel_kind kind, const void *items, size_t n, char *err,
                       size_t errlen)
{
    int rc = check_spec(spec, n, err, errlen);
    if (rc == GP_PLOT_OK && !items) {
        set_err(err, errlen, "plot %s: NULL %s", spec->out_base, kind == GP_PANEL_HISTO ? "histogram series" : "series");
        rc = GP_PLOT_EINVAL;
    }
    const gp_plot_series *s = items;
    const gp_plot_histo_series *h = items;
    for (size_t k = 0; rc == GP_PLOT_OK && k < n; k++)
        rc = kind == GP_PANEL_HISTO ? check_points(spec, h[k].title, k, h[k].centre, h[k].mean, h[k].nbins, err, errlen)
                                    : check_points(spec, s[k].title, k, s[k].x, s[k].y, s[k].n, err, errlen);
    return rc;
}

static int single(const gp_plot_spec *spec, gp_plot_panel_kind kind, const void *items, size_t n,
                           char *err, size_t errlen)
{
    figure_def d = {spec, NULL, 0, kind, items, n, PLOT_WIDTH, PLOT_HEIGHT};
    return draw(&d, err, errlen);
}

static gp_plot_code checked(const gp_plot_spec *spec, gp_plot_panel_kind kind, const void *items, size_t n,
                            char *err, size_t errlen)
{
    int rc = check_items(spec, kind, items, n, err, errlen);
    return rc != GP_PLOT_OK ? (gp_plot_code)rc : (gp_plot_code)single(spec, kind, items, n, err, errlen);
}

gp_plot_code gp_plot_errorbars(const gp_plot_spec *spec, const gp_plot_series *s, size_t ns, char *err,
                               size_t errlen)
{
    return checked(spec, GP_PANEL_POINTS, s, ns, err, errlen);
}

gp_plot_code gp_plot_fits(const gp_plot_spec *spec, const gp_plot_series *s, size_t ns, char *err,
                          size_t errlen)
{
    return checked(spec, GP_PANEL_FITS, s, ns, err, errlen);
}

gp_plot_code gp_plot_histogram(const gp_plot_spec *spec, const gp_plot_histo_series *h, size_t nh, char *err,
                               size_t errlen)
{
    return checked(spec, GP_PANEL_HISTO, h, nh, err, errlen);
}

gp_plot_code gp_plot_panels(const gp_plot_spec *spec, int width, int height, const gp_plot_panel *p, size_t np,
                            char *err, size_t errlen)
{
    int rc = GP_PLOT_OK;
    if (!spec || !spec->out_base || !*spec->out_base || !p || np == 0) {
        set_err(err, errlen, "plot: a figure needs an output name and at least one panel");
        rc = GP_PLOT_EINVAL;
    }
    for (size_t i = 0; rc == GP_PLOT_OK && i < np; i++) {
        gp_plot_spec a = p[i].axes;
        a.out_base = spec->out_base;
        rc = check_items(&a, p[i].kind, p[i].kind == GP_PANEL_HISTO ? (const void *)p[i].h : (const void *)p[i].s,
                         p[i].n, err, errlen);
    }
    figure_def d = {spec, p, np, GP_PANEL_POINTS, NULL, 0, width > 0 ? width : PLOT_WIDTH,
                    height > 0 ? height : PLOT_HEIGHT};
    return rc != GP_PLOT_OK ? rc : draw(&d, err, errlen);
}
