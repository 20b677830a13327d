/* result.c: parses the solver's result file (see result.h).  Only the fields
 * the tables need are read; the whole text is stored as it came. */
#include "result.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int number(const cJSON *st, const char *key, size_t i, int nullable, double *out, char *err,
                  size_t errlen)
{
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(st, key);
    if (nullable && (!x || cJSON_IsNull(x))) {
        *out = NAN;
        return 0;
    }
    if (!cJSON_IsNumber(x)) {
        snprintf(err, errlen, "result: $.states[%zu].%s: %s", i, key,
                 x ? "expected a number" : "missing");
        return -1;
    }
    *out = x->valuedouble;
    return 0;
}

int gp_result_parse(const char *text, gp_result *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    cJSON *root = cJSON_Parse(text);
    if (!cJSON_IsObject(root)) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: $: not a JSON object");
        return -1;
    }
    const cJSON *status = cJSON_GetObjectItemCaseSensitive(root, "status");
    if (!cJSON_IsString(status) ||
        (strcmp(status->valuestring, "ok") != 0 && strcmp(status->valuestring, "error") != 0)) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: $.status: expected \"ok\" or \"error\"");
        return -1;
    }
    r->ok = strcmp(status->valuestring, "ok") == 0;
    const cJSON *e = cJSON_GetObjectItemCaseSensitive(root, "error");
    if (cJSON_IsString(e))
        snprintf(r->error, sizeof r->error, "%s", e->valuestring);
    const cJSON *states = cJSON_GetObjectItemCaseSensitive(root, "states");
    if (!r->ok) {
        cJSON_Delete(root);
        return 0;
    }
    size_t n = cJSON_IsArray(states) ? (size_t)cJSON_GetArraySize(states) : 0;
    if (n == 0) {
        cJSON_Delete(root);
        snprintf(err, errlen, "result: $.states: %s", states ? "no states" : "missing");
        return -1;
    }
    r->states = calloc(n, sizeof *r->states);
    r->labels = calloc(n, sizeof *r->labels);
    if (!r->states || !r->labels) {
        cJSON_Delete(root);
        gp_result_free(r);
        snprintf(err, errlen, "result: out of memory");
        return -1;
    }
    size_t i = 0;
    for (const cJSON *st = states->child; st; st = st->next, i++) {
        gp_state_row *row = &r->states[i];
        const cJSON *label = cJSON_GetObjectItemCaseSensitive(st, "label");
        const cJSON *index = cJSON_GetObjectItemCaseSensitive(st, "index");
        const cJSON *contacts = cJSON_GetObjectItemCaseSensitive(st, "contacts");
        if (!cJSON_IsString(label) || !cJSON_IsNumber(index) || !cJSON_IsNumber(contacts)) {
            snprintf(err, errlen, "result: $.states[%zu]: needs a string label, a number index "
                     "and a number contacts", i);
            goto bad;
        }
        /* Converted to long long below: a count, in its range. */
        if (!(contacts->valuedouble >= 0 && contacts->valuedouble < 9e18)) {
            snprintf(err, errlen, "result: $.states[%zu].contacts: %g is not a number of contacts", i,
                     contacts->valuedouble);
            goto bad;
        }
        r->labels[i] = strdup(label->valuestring);
        if (!r->labels[i]) {
            snprintf(err, errlen, "result: out of memory");
            goto bad;
        }
        row->label = r->labels[i];
        row->idx = index->valueint;
        row->contacts = (long long)contacts->valuedouble;
        if (number(st, "pressure_applied", i, 1, &row->pressure_applied, err, errlen) != 0 ||
            number(st, "pressure_measured", i, 0, &row->pressure_measured, err, errlen) != 0 ||
            number(st, "phi", i, 0, &row->phi, err, errlen) != 0 ||
            number(st, "z", i, 0, &row->z, err, errlen) != 0 ||
            number(st, "z_all", i, 0, &row->z_all, err, errlen) != 0 ||
            number(st, "rattler_fraction", i, 0, &row->rattler_fraction, err, errlen) != 0 ||
            number(st, "f_slide", i, 0, &row->f_slide, err, errlen) != 0 ||
            number(st, "t_jam", i, 1, &row->t_jam, err, errlen) != 0)
            goto bad;
        r->n_states = i + 1;
        for (size_t j = 0; j < i; j++)
            if (r->states[j].idx == row->idx) {
                snprintf(err, errlen, "result: $.states[%zu].index: %d repeats", i, row->idx);
                goto bad;
            }
    }
    cJSON_Delete(root);
    return 0;
bad:
    r->n_states = n;
    cJSON_Delete(root);
    gp_result_free(r);
    return -1;
}

void gp_result_free(gp_result *r)
{
    if (r->labels)
        for (size_t i = 0; i < r->n_states; i++)
            free(r->labels[i]);
    free(r->labels);
    free(r->states);
    memset(r, 0, sizeof *r);
}
