/* isa.h: the instruction-set paths of the force kernel and of the step's
 * passes (pair_kernel.h, step_passes.h), chosen at run time.
 *
 * The default build runs on any x86-64 CPU; both are compiled once per
 * path and the fastest one the CPU has is taken, unless GRANPACK_ISA names
 * one.  Every path does the same IEEE operations in the same order (no
 * contraction into FMA, no reassociation), so they give the same numbers
 * bit for bit: the path is a speed setting, never part of a result. */
#ifndef GP_ISA_H
#define GP_ISA_H

typedef enum { GP_ISA_SCALAR, GP_ISA_AVX2, GP_ISA_AVX512, GP_ISA_COUNT } gp_isa;

/* The path in use: GRANPACK_ISA (scalar, avx2, avx512) if set, else the
 * fastest the CPU supports.  Decided once, on the first call. */
gp_isa gp_isa_active(void);

const char *gp_isa_name(gp_isa isa);

/* Nonzero when this CPU can run the path. */
int gp_isa_supported(gp_isa isa);

/* Checks GRANPACK_ISA: 0 when unset or usable, else -1 with one line in err
 * (an unknown name, or a path this CPU lacks). */
int gp_isa_check_env(char *err, int errlen);

#endif
