/* test_docs.c: the documentation names only what exists.
 *
 * - Every `granpack SUBCOMMAND` that README.md or docs/guide.md names in code
 *   (a code span, a code block line) is a command of `granpack --help`, and
 *   every --option is in the --help of the command it is given to (`granpack
 *   SUB ... --opt`: SUB's; `granpack-solve ... --opt`: the solver's; `granpack
 *   --opt SUB`: granpack's own).  An option named on its own (`--cores`, or in
 *   prose) must be an option of some granpack command.  Options given to
 *   other programs (`make ...`, `sbatch --requeue`, `git describe --dirty`)
 *   are theirs, and not looked at.
 * - The README's layout table lists every folder at the top of the repository,
 *   and only paths that exist.
 * - Every link of README.md and of docs/ to a file of the repository points
 *   to one that exists, and a link to a heading (FILE.md#anchor) to a heading
 *   that exists; nothing points to ../shared/ (users do not have it).
 * Runs from the repository root, as every test; the programs are those of the
 * build the test belongs to (GP_BUILD_DIR). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include "test_main.h"

#include <ctype.h>
#include <dirent.h>

#include "test_sched_util.h"

#define SOLVE GP_BUILD_DIR "/granpack-solve"

/* ---- a set of strings ----------------------------------------------------- */

typedef struct {
    char **v;
    size_t n, cap;
} strset;

static int set_has(const strset *s, const char *x)
{
    for (size_t i = 0; i < s->n; i++)
        if (strcmp(s->v[i], x) == 0)
            return 1;
    return 0;
}

static void set_add(strset *s, const char *x, size_t len)
{
    char *c = strndup(x, len);
    assert_non_null(c);
    if (set_has(s, c)) {
        free(c);
        return;
    }
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 16;
        s->v = realloc(s->v, s->cap * sizeof *s->v);
        assert_non_null(s->v);
    }
    s->v[s->n++] = sched_keep(c);
}

static int is_opt_char(int c)
{
    return islower(c) || isdigit(c) || c == '-';
}

/* Adds every --name of [b, e) to s. */
static void add_options_in(strset *s, const char *b, const char *e)
{
    for (const char *p = b; p + 2 < e && (p = strstr(p, "--")) && p + 2 < e;) {
        const char *q = p + 2;
        if ((p == b || !is_opt_char((unsigned char)p[-1])) && islower((unsigned char)*q)) {
            while (q < e && is_opt_char((unsigned char)*q))
                q++;
            set_add(s, p, (size_t)(q - p));
        }
        p = q;
    }
}

/* Adds the options a --help output declares to s: those of its usage lines
 * (the "usage:" paragraph, and lines that start with the program's name or
 * with "[-") and of the lines that describe one, at most two spaces in
 * ("  --db FILE  database", "  -j, --jobs N ..."; a line further in goes on
 * with the help of the one before).  An option its prose only mentions
 * ("each a separate granpack-solve process with --threads T") is another
 * program's. */
static void add_options(strset *s, const char *text)
{
    int usage = 0;
    for (const char *line = text; *line;) {
        const char *eol = strchr(line, '\n');
        if (!eol)
            eol = line + strlen(line);
        const char *t = line;
        while (t < eol && *t == ' ')
            t++;
        if (!strncmp(t, "usage:", 6))
            usage = 1;
        else if (t == eol)
            usage = 0;
        if (usage || !strncmp(t, "granpack", 8) || !strncmp(t, "[-", 2)) {
            add_options_in(s, t, eol);
        } else if (t - line <= 2 && t + 2 < eol && t[0] == '-' &&
                   (t[1] == '-' || (isalpha((unsigned char)t[1]) && !strncmp(t + 2, ", --", 4)))) {
            const char *o = t[1] == '-' ? t : t + 4, *oe = o + 2;
            while (oe < eol && is_opt_char((unsigned char)*oe))
                oe++;
            add_options_in(s, o, oe);
        }
        line = *eol ? eol + 1 : eol;
    }
}

/* ---- what the programs say they have ---------------------------------------- */

#define MAX_COMMANDS 32

typedef struct {
    strset commands;              /* granpack's subcommands */
    strset options[MAX_COMMANDS]; /* per subcommand, same order */
    strset top, solve, any;       /* granpack's own; granpack-solve's; all of them */
} known;

static char *help_of(char *const argv[])
{
    char *out = NULL;
    int rc = sched_run(argv, NULL, &out);
    if (rc != 0)
        fail_msg("%s %s exited %d", argv[0], argv[1], rc);
    assert_non_null(out);
    return sched_keep(out);
}

static const known *known_programs(void)
{
    static known k;
    static int done;
    if (done)
        return &k;
    char *top = help_of((char *[]){SCHED_GRANPACK, "--help", NULL});
    add_options(&k.top, top);
    set_add(&k.top, "--help", 6);
    set_add(&k.top, "--version", 9);
    /* the command list: lines "  NAME   what it does" */
    for (const char *line = top; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        if (line[0] != ' ' || line[1] != ' ' || !islower((unsigned char)line[2]))
            continue;
        const char *e = line + 2;
        while (is_opt_char((unsigned char)*e))
            e++;
        if (*e == ' ')
            set_add(&k.commands, line + 2, (size_t)(e - line - 2));
    }
    assert_true(k.commands.n >= 10 && k.commands.n <= MAX_COMMANDS);
    assert_true(set_has(&k.commands, "submit") && set_has(&k.commands, "run") && set_has(&k.commands, "report"));
    for (size_t i = 0; i < k.commands.n; i++) {
        char *h = help_of((char *[]){SCHED_GRANPACK, k.commands.v[i], "--help", NULL});
        add_options(&k.options[i], h);
        set_add(&k.options[i], "--help", 6);
        add_options(&k.any, h);
    }
    add_options(&k.solve, help_of((char *[]){SOLVE, "--help", NULL}));
    set_add(&k.solve, "--help", 6);
    set_add(&k.solve, "--version", 9);
    add_options(&k.any, top);
    for (size_t i = 0; i < k.solve.n; i++)
        set_add(&k.any, k.solve.v[i], strlen(k.solve.v[i]));
    set_add(&k.any, "--help", 6);
    set_add(&k.any, "--version", 9);
    done = 1;
    return &k;
}

static const strset *options_of(const known *k, const char *command)
{
    for (size_t i = 0; i < k->commands.n; i++)
        if (strcmp(k->commands.v[i], command) == 0)
            return &k->options[i];
    return NULL;
}

/* ---- the check of one text ------------------------------------------------------ */

typedef struct {
    const char *file;
    int line;
    int errors;
} doc_pos;

static void complain(doc_pos *at, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void complain(doc_pos *at, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s:%d: ", at->file, at->line);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    at->errors++;
}

enum ctx { CTX_NONE, CTX_FOREIGN, CTX_TOP, CTX_SUB, CTX_SOLVE };

/* The token [b, e) without the punctuation around it ([--db -> --db, FILE] -> FILE). */
static void strip(const char **b, const char **e)
{
    while (*b < *e && strchr("[(`'\"", **b))
        (*b)++;
    while (*e > *b && strchr("])`'\",;:.|", (*e)[-1]))
        (*e)--;
}

static int word_is(const char *b, const char *e, const char *w)
{
    size_t n = strlen(w);
    if ((size_t)(e - b) < n || memcmp(e - n, w, n) != 0)
        return 0;
    return (size_t)(e - b) == n || e[-(long)n - 1] == '/'; /* granpack or build/granpack */
}

/* One piece of code (a code span or a code block line): commands and options. */
static void check_code(const known *k, const char *b, const char *end, doc_pos *at)
{
    enum ctx ctx = CTX_NONE;
    const strset *sub = NULL;
    char subname[64] = "";
    int first = 1, skip_arg = 0, comment = 0;
    while (b < end) {
        while (b < end && isspace((unsigned char)*b))
            b++;
        const char *e = b;
        while (e < end && !isspace((unsigned char)*e))
            e++;
        if (b == e)
            break;
        const char *wb = b, *we = e;
        b = e;
        if ((we - wb == 2 && (!memcmp(wb, "&&", 2) || !memcmp(wb, "||", 2))) || (we - wb == 1 && *wb == '|')) {
            first = 1; /* a new command follows */
            continue;
        }
        if (*wb == '#') {
            comment = 1; /* a shell comment: its options are still the command's */
            continue;
        }
        strip(&wb, &we);
        if (wb == we)
            continue;
        if (word_is(wb, we, "granpack")) {
            ctx = CTX_TOP, first = 0, skip_arg = 0;
            continue;
        }
        if (word_is(wb, we, "granpack-solve")) {
            ctx = CTX_SOLVE, first = 0, skip_arg = 0;
            continue;
        }
        int is_option = we - wb > 2 && wb[0] == '-' && wb[1] == '-' && islower((unsigned char)wb[2]);
        if (first) { /* the command word: another program's options are its own */
            first = 0;
            if (!is_option) {
                ctx = CTX_FOREIGN;
                continue;
            }
            ctx = CTX_NONE;
        }
        if (skip_arg) {
            skip_arg = 0;
            continue;
        }
        if (is_option) {
            const char *oe = wb + 2;
            while (oe < we && is_opt_char((unsigned char)*oe))
                oe++;
            char opt[64];
            snprintf(opt, sizeof opt, "%.*s", (int)(oe - wb), wb);
            switch (ctx) {
            case CTX_FOREIGN:
                break;
            case CTX_NONE:
                if (!set_has(&k->any, opt))
                    complain(at, "%s is an option of no granpack command", opt);
                break;
            case CTX_TOP:
                if (!set_has(&k->top, opt))
                    complain(at, "granpack %s: not in granpack --help", opt);
                skip_arg = strcmp(opt, "--db") == 0 && oe == we; /* --db FILE */
                break;
            case CTX_SUB:
                if (!set_has(sub, opt))
                    complain(at, "granpack %s %s: not in granpack %s --help", subname, opt, subname);
                break;
            case CTX_SOLVE:
                if (!set_has(&k->solve, opt))
                    complain(at, "granpack-solve %s: not in granpack-solve --help", opt);
                break;
            }
            continue;
        }
        if (ctx == CTX_TOP && !comment) {
            int lower = 1;
            for (const char *p = wb; p < we; p++)
                lower &= is_opt_char((unsigned char)*p);
            if (!lower || !islower((unsigned char)*wb))
                continue; /* COMMAND, FILE, ...: a placeholder */
            snprintf(subname, sizeof subname, "%.*s", (int)(we - wb), wb);
            sub = options_of(k, subname);
            if (!sub) {
                complain(at, "granpack %s: no such command (granpack --help)", subname);
                ctx = CTX_FOREIGN;
            } else {
                ctx = CTX_SUB;
            }
        }
    }
}

/* Options outside code: each must be some granpack command's. */
static void check_prose(const known *k, const char *b, const char *e, doc_pos *at)
{
    for (const char *p = b; p + 3 < e; p++) {
        if (p[0] != '-' || p[1] != '-' || !islower((unsigned char)p[2]) || (p > b && is_opt_char((unsigned char)p[-1])))
            continue;
        const char *q = p + 2;
        while (q < e && is_opt_char((unsigned char)*q))
            q++;
        char opt[64];
        snprintf(opt, sizeof opt, "%.*s", (int)(q - p), p);
        if (!set_has(&k->any, opt))
            complain(at, "%s is an option of no granpack command", opt);
        p = q - 1;
    }
}

/* Checks the commands and options of a Markdown text; returns the complaints. */
static int check_commands(const char *file, const char *text)
{
    const known *k = known_programs();
    doc_pos at = {file, 0, 0};
    int fenced = 0, prev_blank = 1, indented = 0;
    for (const char *line = text; *line;) {
        const char *eol = strchr(line, '\n');
        if (!eol)
            eol = line + strlen(line);
        at.line++;
        int blank = 1;
        for (const char *p = line; p < eol; p++)
            blank &= isspace((unsigned char)*p) != 0;
        if (eol - line >= 3 && !memcmp(line, "```", 3)) {
            fenced = !fenced;
        } else if (fenced) {
            check_code(k, line, eol, &at);
        } else if (!blank && eol - line > 4 && !memcmp(line, "    ", 4) && (prev_blank || indented)) {
            indented = 1;
            check_code(k, line, eol, &at);
        } else if (!blank && strncmp(line, "<!--", 4) != 0) {
            indented = 0;
            /* code spans are code; the rest is prose */
            const char *p = line;
            while (p < eol) {
                const char *tick = memchr(p, '`', (size_t)(eol - p));
                const char *close = tick ? memchr(tick + 1, '`', (size_t)(eol - tick - 1)) : NULL;
                if (!close) {
                    check_prose(k, p, eol, &at);
                    break;
                }
                check_prose(k, p, tick, &at);
                check_code(k, tick + 1, close, &at);
                p = close + 1;
            }
        } else if (!blank) {
            indented = 0;
        }
        prev_blank = blank;
        line = *eol ? eol + 1 : eol;
    }
    return at.errors;
}

/* ---- links ------------------------------------------------------------------------ */

/* GitHub's anchor of a heading: lower case, letters, digits, '-' and '_' kept,
 * spaces made '-', everything else dropped. */
static void slug(const char *b, const char *e, char *out, size_t len)
{
    size_t n = 0;
    for (const char *p = b; p < e && n + 1 < len; p++) {
        unsigned char c = (unsigned char)*p;
        if (isalnum(c) || c == '-' || c == '_')
            out[n++] = (char)tolower(c);
        else if (c == ' ')
            out[n++] = '-';
        else if (c >= 0x80)
            out[n++] = (char)c; /* UTF-8 letters stay */
    }
    out[n] = '\0';
}

static int has_anchor(const char *path, const char *anchor)
{
    char *text = sched_read(path, NULL);
    if (!text)
        return 0;
    int found = 0, fenced = 0;
    for (char *line = text; line && *line && !found;) {
        char *eol = strchr(line, '\n');
        char *end = eol ? eol : line + strlen(line);
        if (!strncmp(line, "```", 3))
            fenced = !fenced;
        if (!fenced && *line == '#') {
            char *h = line;
            while (*h == '#')
                h++;
            while (*h == ' ')
                h++;
            char s[512];
            slug(h, end, s, sizeof s);
            found = strcmp(s, anchor) == 0;
        }
        line = eol ? eol + 1 : NULL;
    }
    free(text);
    return found;
}

/* Checks the links of the Markdown file at path (relative to the repository root). */
static int check_links(const char *path, const char *text)
{
    doc_pos at = {path, 0, 0};
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash)
        slash[1] = '\0';
    else
        dir[0] = '\0';
    if (strstr(text, "../shared/") || strstr(text, "](shared/")) {
        doc_pos whole = {path, 1, 0};
        complain(&whole, "points to shared/, which users do not have");
        at.errors += whole.errors;
    }
    int fenced = 0;
    for (const char *line = text; *line;) {
        const char *eol = strchr(line, '\n');
        if (!eol)
            eol = line + strlen(line);
        at.line++;
        if (!strncmp(line, "```", 3))
            fenced = !fenced;
        for (const char *p = line; !fenced && (p = strstr(p, "](")) && p < eol;) {
            const char *t = p + 2, *te = t;
            while (te < eol && *te != ')' && !isspace((unsigned char)*te))
                te++;
            p = te;
            if (te == eol || *te != ')' || te == t)
                continue;
            char target[PATH_MAX];
            snprintf(target, sizeof target, "%.*s", (int)(te - t), t);
            if (strstr(target, "://") || !strncmp(target, "mailto:", 7))
                continue;
            char *hash = strchr(target, '#');
            if (hash)
                *hash++ = '\0';
            char file[2 * PATH_MAX];
            if (*target)
                snprintf(file, sizeof file, "%s%s", dir, target);
            else
                snprintf(file, sizeof file, "%s", path);
            if (!sched_exists(file)) {
                complain(&at, "links to %s, which does not exist", target);
                continue;
            }
            size_t fl = strlen(file);
            if (hash && *hash && fl > 3 && !strcmp(file + fl - 3, ".md") && !has_anchor(file, hash))
                complain(&at, "links to %s#%s: no such heading in %s", target, hash, file);
        }
        line = *eol ? eol + 1 : eol;
    }
    return at.errors;
}

/* ---- the tests ----------------------------------------------------------------------- */

static char *read_doc(const char *path)
{
    char *t = sched_read(path, NULL);
    if (!t)
        fail_msg("cannot read %s (the tests run from the repository root)", path);
    return sched_keep(t);
}

static void test_readme_names_only_commands_and_options_that_exist(void **state)
{
    (void)state;
    assert_int_equal(check_commands("README.md", read_doc("README.md")), 0);
}

static void test_guide_names_only_commands_and_options_that_exist(void **state)
{
    (void)state;
    assert_int_equal(check_commands("docs/guide.md", read_doc("docs/guide.md")), 0);
}

static void test_every_link_points_to_a_file_that_exists(void **state)
{
    (void)state;
    int errors = check_links("README.md", read_doc("README.md")), files = 1;
    DIR *d = opendir("docs");
    assert_non_null(d);
    for (struct dirent *e; (e = readdir(d));) {
        size_t n = strlen(e->d_name);
        if (n > 3 && !strcmp(e->d_name + n - 3, ".md")) {
            char *path = sched_fmt("docs/%s", e->d_name);
            errors += check_links(path, read_doc(path));
            files++;
        }
    }
    closedir(d);
    assert_true(files >= 5); /* README and guide, design, physics, database, ... */
    assert_int_equal(errors, 0);
}

/* The README's links include the docs it promises. */
static void test_readme_links_the_docs(void **state)
{
    (void)state;
    const char *text = read_doc("README.md");
    const char *docs[] = {"docs/guide.md", "docs/design.md", "docs/physics.md", "docs/database.md",
                          "docs/benchmarks.md", "docs/validation.md"};
    for (size_t i = 0; i < sizeof docs / sizeof docs[0]; i++) {
        char *link = sched_fmt("](%s)", docs[i]);
        if (!strstr(text, link))
            fail_msg("README.md does not link %s", docs[i]);
    }
}

/* The README's layout table: every path it lists exists, and every folder at
 * the top of the repository (git's, where this is a checkout) is listed. */
static void test_layout_table_lists_the_folders(void **state)
{
    (void)state;
    char *text = read_doc("README.md");
    char *at = strstr(text, "\n## Layout\n");
    assert_non_null(at);
    char *end = strstr(at + 1, "\n## ");
    if (end)
        *end = '\0';
    strset listed = {0};
    doc_pos pos = {"README.md (Layout)", 0, 0};
    for (char *line = at; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        if (strncmp(line, "| `", 3) != 0)
            continue;
        char *b = line + 3, *e = strchr(b, '`');
        assert_non_null(e);
        set_add(&listed, b, (size_t)(e - b));
        char *path = sched_fmt("%.*s", (int)(e - b), b);
        if (!sched_exists(path))
            complain(&pos, "lists %s, which does not exist", path);
    }
    assert_true(listed.n >= 8);
    char *out = NULL;
    char *argv[] = {"/usr/bin/env", "git", "ls-tree", "-d", "--name-only", "HEAD", NULL};
    if (sched_run(argv, NULL, &out) != 0) {
        printf("  not a git checkout: the folders are not compared with the table\n");
    } else {
        for (char *name = out; name && *name;) {
            char *eol = strchr(name, '\n');
            if (eol)
                *eol = '\0';
            char *dir = sched_fmt("%s/", name);
            if (*name && !set_has(&listed, dir))
                complain(&pos, "the folder %s is not in the table", dir);
            name = eol ? eol + 1 : NULL;
        }
    }
    free(out);
    free(listed.v); /* (its strings are the sched_keep list's) */
    assert_int_equal(pos.errors, 0);
}

/* The checks themselves find what they are for. */
static void test_the_checks_find_what_does_not_exist(void **state)
{
    (void)state;
    assert_int_equal(check_commands("good", "Run `granpack run --cores 2` or\n\n"
                                            "    build/granpack [--db FILE] submit --dry-run CAMPAIGN.json\n\n"
                                            "with `--campaign`; `make check`, `sbatch --requeue` and\n"
                                            "`build/granpack-solve job.json --checkpoint C`.\n"),
                     0);
    assert_int_equal(check_commands("bad option", "`granpack run --no-such-option`\n"), 1);
    assert_int_equal(check_commands("option of another command", "`granpack status --cores 2`\n"), 1);
    /* run's --help mentions sbatch's --cpus-per-task, which is not run's */
    assert_int_equal(check_commands("an option a --help only mentions", "`granpack run --cpus-per-task 2`\n"), 1);
    assert_int_equal(check_commands("bad command", "`build/granpack frobnicate --db x`\n"), 1);
    assert_int_equal(check_commands("bare option", "give `--no-such-option` to it\n"), 1);
    assert_int_equal(check_commands("prose option", "give it --no-such-option\n"), 1);
    assert_int_equal(check_commands("solver option", "```\nbuild/granpack-solve job.json --cores 2\n```\n"), 1);
    assert_int_equal(check_commands("after &&", "    make && build/granpack run --frob\n"), 1);
    assert_int_equal(check_commands("comment", "    build/granpack --version   # the revision; see --frob\n"), 1);

    char *dir = sched_tmpdir();
    char *doc = sched_fmt("%s/a.md", dir);
    sched_write(doc, "# A heading\n");
    assert_int_equal(check_links(doc, "[a](a.md) [b](a.md#a-heading) [c](https://example.org/x)\n"), 0);
    assert_int_equal(check_links(doc, "[a](missing.md)\n"), 1);
    assert_int_equal(check_links(doc, "[a](a.md#no-heading)\n"), 1);
    assert_int_equal(check_links(doc, "see [s](../shared/notes.md)\n"), 2);
    sched_done(dir, doc);
}

GP_TEST_MAIN("docs", NULL, NULL,
             cmocka_unit_test(test_readme_names_only_commands_and_options_that_exist),
             cmocka_unit_test(test_guide_names_only_commands_and_options_that_exist),
             cmocka_unit_test(test_every_link_points_to_a_file_that_exists),
             cmocka_unit_test(test_readme_links_the_docs),
             cmocka_unit_test(test_layout_table_lists_the_folders),
             cmocka_unit_test(test_the_checks_find_what_does_not_exist))
