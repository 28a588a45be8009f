/* simd.h - one binary for every x86-64: the hot loops are compiled three times (baseline SSE2,
 * AVX2 with FMA as x86-64-v3, AVX-512 as x86-64-v4) and the loader picks the widest the CPU runs
 * (GCC function multi-versioning, resolved once through an ifunc). The loops are written so the
 * compiler vectorises them; with FMA contraction off (CMakeLists.txt) every version computes the
 * same IEEE operations per element, so the output is bit-identical whichever version runs.
 *
 * pn_fma: a fused multiply-add written out where the hot loops want one. It is one correctly
 * rounded IEEE operation, so every version gives the same bits: an instruction in the v3 and v4
 * versions, libm's fma (correct, slow, the same bits) in the SSE2 one, which no machine the
 * project measures runs. Contraction stays off, so only these explicit ones are fused. */
#ifndef PN_SIMD_H
#define PN_SIMD_H

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(PN_NO_CLONES)
#define PN_VECTOR_CLONES __attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4")))
#else
#define PN_VECTOR_CLONES
#endif

#if defined(__GNUC__)
#define pn_fma(a, b, c) __builtin_fma((a), (b), (c))
#define pn_fmaf(a, b, c) __builtin_fmaf((a), (b), (c))
#else
#include <math.h>
#define pn_fma(a, b, c) fma((a), (b), (c))
#define pn_fmaf(a, b, c) fmaf((a), (b), (c))
#endif

#endif
