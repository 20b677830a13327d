/* solve_job.c: see solve_job.h. */
#include "solve_job.h"

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "run_capture.h"

void gp_test_write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

char *gp_test_slurp(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return NULL;
    size_t cap = 1 << 16, n = 0, got;
    char *buf = malloc(cap);
    while (buf && (got = fread(buf + n, 1, cap - n - 1, f)) > 0)
        if ((n += got) + 1 == cap)
            buf = realloc(buf, cap *= 2);
    fclose(f);
    if (buf)
        buf[n] = '\0';
    return buf;
}

cJSON *gp_test_read_json(const char *path)
{
    char *text = gp_test_slurp(path);
    assert_non_null(text);
    cJSON *r = cJSON_Parse(text);
    free(text);
    assert_non_null(r);
    return r;
}

long gp_test_progress_steps(const char *ckpt)
{
    char path[700];
    snprintf(path, sizeof path, "%s.progress", ckpt);
    char *text = gp_test_slurp(path);
    long steps = -1;
    if (text && sscanf(text, "steps %ld", &steps) != 1)
        steps = -1;
    free(text);
    return steps;
}

int gp_test_solve(const char *dir, const char *name, const char *job, const char *const *extra, cJSON **result,
                  char *err, size_t errlen)
{
    char jp[512], rp[512], scratch[4096];
    snprintf(jp, sizeof jp, "%s/%s.json", dir, name);
    snprintf(rp, sizeof rp, "%s/%s.result.json", dir, name);
    gp_test_write_text(jp, job);
    unlink(rp);
    const char *argv[16] = {GP_BUILD_DIR "/granpack-solve", jp, "-o", rp};
    int argc = 4;
    for (int k = 0; extra && extra[k] && argc < 15; k++)
        argv[argc++] = extra[k];
    argv[argc] = NULL;
    int rc = gp_test_run_stderr((char *const *)argv, err ? err : scratch, err ? errlen : sizeof scratch);
    char *text = gp_test_slurp(rp);
    *result = text ? cJSON_Parse(text) : NULL;
    free(text);
    return rc;
}

void gp_test_expect_rejected(const char *dir, const char *name, const char *job, const char *path_in_message)
{
    char jp[512], err[4096];
    cJSON *r;
    snprintf(jp, sizeof jp, "%s/%s.json", dir, name);
    int rc = gp_test_solve(dir, name, job, NULL, &r, err, sizeof err);
    printf("  %s", err);
    assert_int_equal(rc, 2);
    assert_int_equal(gp_test_count_lines(err), 1);
    assert_non_null(strstr(err, jp));
    assert_non_null(strstr(err, path_in_message));
    assert_null(r); /* no result written */
}

void gp_test_drop_timing(cJSON *result)
{
    cJSON_DeleteItemFromObject(result, "wall_seconds");
    cJSON_DeleteItemFromObject(result, "us_per_particle_step");
    cJSON_DeleteItemFromObject(result, "threads");
    /* Of provenance, what differs between two runs of one build here. */
    cJSON *prov = cJSON_GetObjectItemCaseSensitive(result, "provenance");
    cJSON_DeleteItemFromObject(prov, "threads");
    cJSON_DeleteItemFromObject(prov, "isa");
    cJSON_DeleteItemFromObject(prov, "started");
    cJSON_DeleteItemFromObject(prov, "ended");
}

cJSON *gp_test_state(const cJSON *result, int k)
{
    return cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(result, "states"), k);
}

double gp_test_number(const cJSON *object, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(object, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}
