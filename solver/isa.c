/* isa.c: run-time choice of the kernel's instruction-set path (see isa.h). */
#include "isa.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const names[GP_ISA_COUNT] = {"scalar", "avx2", "avx512"};

const char *gp_isa_name(gp_isa isa)
{
    return isa >= 0 && isa < GP_ISA_COUNT ? names[isa] : "unknown";
}

int gp_isa_supported(gp_isa isa)
{
    __builtin_cpu_init();
    switch (isa) {
    case GP_ISA_SCALAR: return 1;
    case GP_ISA_AVX2: return __builtin_cpu_supports("avx2");
    case GP_ISA_AVX512:
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
               __builtin_cpu_supports("avx512dq");
    default: return 0;
    }
}

static int from_name(const char *s, gp_isa *isa)
{
    for (int k = 0; k < GP_ISA_COUNT; k++)
        if (strcmp(s, names[k]) == 0) {
            *isa = (gp_isa)k;
            return 0;
        }
    return -1;
}

int gp_isa_check_env(char *err, int errlen)
{
    const char *s = getenv("GRANPACK_ISA");
    gp_isa isa;
    if (!s || !*s)
        return 0;
    if (from_name(s, &isa)) {
        snprintf(err, (size_t)errlen, "GRANPACK_ISA: unknown path '%s' (expected scalar, avx2 or avx512)", s);
        return -1;
    }
    if (!gp_isa_supported(isa)) {
        snprintf(err, (size_t)errlen, "GRANPACK_ISA: this CPU cannot run the %s path", s);
        return -1;
    }
    return 0;
}

gp_isa gp_isa_active(void)
{
    static int chosen = -1;
    if (chosen >= 0)
        return (gp_isa)chosen;
    gp_isa isa = GP_ISA_SCALAR;
    const char *s = getenv("GRANPACK_ISA");
    if (s && *s && from_name(s, &isa) == 0 && gp_isa_supported(isa)) {
        chosen = (int)isa;
        return isa;
    }
    /* Unset (or refused by gp_isa_check_env, which the programs call first). */
    for (int k = GP_ISA_COUNT - 1; k >= 0; k--)
        if (gp_isa_supported((gp_isa)k)) {
            chosen = k;
            break;
        }
    return (gp_isa)chosen;
}
