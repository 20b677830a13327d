/* spec_diff.c: see spec_diff.h. */
#include "spec_diff.h"
#include "util.h"

#include <cjson/cJSON.h>

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const gp_spec_scheduler_keys[] = {"max_attempts", "time_limit", "task_time_limit", "threads",
                                              "output", "slurm", NULL};

/* The spec parsed, its scheduler fields removed; NULL when it does not parse. */
static cJSON *comparable(const char *spec)
{
    cJSON *root = cJSON_Parse(spec);
    if (root && cJSON_IsObject(root))
        for (int i = 0; gp_spec_scheduler_keys[i]; i++)
            cJSON_DeleteItemFromObjectCaseSensitive(root, gp_spec_scheduler_keys[i]);
    return root;
}

int gp_spec_same_jobs(const char *old_spec, const char *new_spec)
{
    cJSON *a = comparable(old_spec), *b = comparable(new_spec);
    int rc = a && b ? cJSON_Compare(a, b, 1) != 0 : -1;
    cJSON_Delete(a);
    cJSON_Delete(b);
    return rc;
}

/* A value as compact JSON: a new string ("?" when out of memory). */
static char *show(const cJSON *v)
{
    char *s = cJSON_PrintUnformatted(v);
    return s ? s : strdup("?");
}

static int scalar(const cJSON *v)
{
    return !cJSON_IsObject(v) && !cJSON_IsArray(v);
}

static int all_scalars(const cJSON *arr)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, arr) if (!scalar(e)) return 0;
    return 1;
}

static int in_array(const cJSON *arr, const cJSON *v)
{
    const cJSON *e;
    cJSON_ArrayForEach(e, arr) if (cJSON_Compare(e, v, 1)) return 1;
    return 0;
}

/* The items of `from` not in `other`, comma-separated, after "word " (nothing when none). */
static void missing(gp_util_text *b, const cJSON *from, const cJSON *other, const char *word, int *first)
{
    int any = 0;
    const cJSON *e;
    cJSON_ArrayForEach(e, from)
    {
        if (in_array(other, e))
            continue;
        if (!any)
            gp_util_text_printf(b, "%s%s ", *first ? "" : "; ", word);
        char *s = show(e);
        gp_util_text_printf(b, "%s%s", any ? ", " : "", s);
        free(s);
        any = 1;
        *first = 0;
    }
}

static void diff(gp_util_text *b, const char *path, const cJSON *a, const cJSON *n)
{
    if (cJSON_Compare(a, n, 1))
        return;
    if (cJSON_IsObject(a) && cJSON_IsObject(n)) {
        /* canonical specs have sorted keys: a merge of the two key lists */
        const cJSON *x = a->child, *y = n->child;
        while (x || y) {
            int c = !x ? 1 : !y ? -1 : strcmp(x->string, y->string);
            const char *key = c <= 0 ? x->string : y->string;
            char *sub = NULL;
            if (asprintf(&sub, "%s.%s", path, key) < 0) {
                b->failed = 1;
                return;
            }
            if (c == 0) {
                diff(b, sub, x, y);
            } else {
                char *s = show(c < 0 ? x : y);
                gp_util_text_printf(b, "  %s: %s %s\n", sub, c < 0 ? "removed" : "added", s);
                free(s);
            }
            free(sub);
            if (c <= 0)
                x = x->next;
            if (c >= 0)
                y = y->next;
        }
        return;
    }
    if (cJSON_IsArray(a) && cJSON_IsArray(n) && all_scalars(a) && all_scalars(n)) {
        int first = 1;
        gp_util_text_printf(b, "  %s: ", path);
        missing(b, a, n, "removed", &first);
        missing(b, n, a, "added", &first);
        gp_util_text_printf(b, "%s\n", first ? "same values, another order" : "");
        return;
    }
    if (cJSON_IsArray(a) && cJSON_IsArray(n)) { /* protocols: item by item */
        int na = cJSON_GetArraySize(a), nn = cJSON_GetArraySize(n);
        for (int i = 0; i < na || i < nn; i++) {
            char *sub = NULL;
            if (asprintf(&sub, "%s[%d]", path, i) < 0) {
                b->failed = 1;
                return;
            }
            if (i < na && i < nn) {
                diff(b, sub, cJSON_GetArrayItem(a, i), cJSON_GetArrayItem(n, i));
            } else {
                char *s = show(cJSON_GetArrayItem(i < na ? a : n, i));
                gp_util_text_printf(b, "  %s: %s %s\n", sub, i < na ? "removed" : "added", s);
                free(s);
            }
            free(sub);
        }
        return;
    }
    char *s = show(a), *t = show(n);
    gp_util_text_printf(b, "  %s: was %s, now %s\n", path, s, t);
    free(s);
    free(t);
}

char *gp_spec_diff(const char *old_spec, const char *new_spec)
{
    cJSON *a = comparable(old_spec), *n = comparable(new_spec);
    gp_util_text b = {0};
    if (a && n) {
        gp_util_text_printf(&b, "%s", "");
        diff(&b, "$", a, n);
    } else {
        b.failed = 1;
    }
    cJSON_Delete(a);
    cJSON_Delete(n);
    if (b.failed) {
        free(b.p);
        return NULL;
    }
    return b.p;
}
