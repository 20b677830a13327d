/* sbatch.c: a campaign's `slurm` block (sbatch.h). */
#include "sbatch.h"
#include "gp_limits.h"

#include <stdio.h>
#include <string.h>

/* The block's keys and the sbatch option each becomes. */
static const char *const keys[][2] = {
    {"account", "--account"}, {"qos", "--qos"}, {"mem", "--mem"}, {"constraint", "--constraint"}};
#define N_KEYS (sizeof keys / sizeof keys[0])

/* Characters a value may hold: Slurm's names, sizes and constraint
 * expressions ("a&b", "[x|y]*2"), none a shell or a batch script's line would
 * take apart. */
static int allowed(unsigned char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           strchr("._-+:,@%/|&!*()[]", c) != NULL;
}

/* --mem's value: a whole number, with an optional unit K, M, G or T. */
static int is_size(const char *v)
{
    size_t n = strspn(v, "0123456789");
    return n > 0 && (v[n] == '\0' || (strchr("KMGTkmgt", v[n]) && v[n + 1] == '\0'));
}

int gp_sbatch_read(const cJSON *slurm, char *out, size_t len, char *key, size_t keylen, char *err,
                   size_t errlen)
{
    out[0] = key[0] = '\0';
    if (!slurm)
        return 0;
    if (!cJSON_IsObject(slurm)) {
        snprintf(err, errlen, "expected an object with account, qos, mem, constraint");
        return -1;
    }
    const cJSON *item;
    cJSON_ArrayForEach(item, slurm) {
        size_t k = 0;
        while (k < N_KEYS && strcmp(item->string, keys[k][0]) != 0)
            k++;
        if (k == N_KEYS) {
            snprintf(key, keylen, "%.40s", item->string);
            snprintf(err, errlen, "unknown key (allowed: account, qos, mem, constraint; other sbatch "
                     "options: granpack run --sbatch-option)");
            return -1;
        }
    }
    size_t at = 0;
    for (size_t k = 0; k < N_KEYS; k++) {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(slurm, keys[k][0]);
        if (!v)
            continue;
        snprintf(key, keylen, "%s", keys[k][0]);
        if (!cJSON_IsString(v)) {
            snprintf(err, errlen, "expected a string");
            return -1;
        }
        size_t n = strlen(v->valuestring);
        if (n == 0 || n > GP_LIMIT_STRING_CHARS) {
            snprintf(err, errlen, "expected 1 to %d characters, got %zu", GP_LIMIT_STRING_CHARS, n);
            return -1;
        }
        for (size_t i = 0; i < n; i++)
            if (!allowed((unsigned char)v->valuestring[i])) {
                snprintf(err, errlen, "character %zu is not allowed (letters, digits and ._-+:,@%%/|&!*()[])",
                         i + 1);
                return -1;
            }
        if (k == 2 && !is_size(v->valuestring)) {
            snprintf(err, errlen, "expected a size such as 4000, 4000M or 4G, got \"%.40s\"", v->valuestring);
            return -1;
        }
        int w = snprintf(out + at, len - at, "%s=%s\n", keys[k][1], v->valuestring);
        if (w < 0 || (size_t)w >= len - at) {
            snprintf(err, errlen, "too long");
            return -1;
        }
        at += (size_t)w;
    }
    key[0] = '\0';
    return 0;
}

void gp_sbatch_from_spec(const char *spec, char *out, size_t len)
{
    char key[64], err[256];
    cJSON *root = spec ? cJSON_Parse(spec) : NULL;
    if (!root || gp_sbatch_read(cJSON_GetObjectItemCaseSensitive(root, "slurm"), out, len, key, sizeof key, err,
                                sizeof err) != 0)
        out[0] = '\0';
    cJSON_Delete(root);
}
