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

/* Streaming (non-temporal) stores of finished output: the render's image rows, written once and
 * not read again until the file is written. A plain store first reads the line it writes (read
 * for ownership); measured on this 2-vCPU VM, with two threads those reads cost 25-30 % of a
 * soft-shadow frame's CPU time (two one-thread processes lose nothing), and streaming stores
 * take it back (README, Performance). pn_stream_floats copies n floats from src to dst: in
 * 16-byte streaming stores when dst is 16-byte aligned and n a multiple of 4, else a plain copy.
 * They are weakly ordered: a thread calls pn_stream_fence after its last one, before another
 * thread may read what it wrote (the render: each thread at its end, before it reports to the
 * caller through an atomic release, threads.h). */
#include <stdint.h>
#include <string.h>
#if defined(__x86_64__) || defined(__SSE2__)
#include <xmmintrin.h>
static inline void pn_stream_floats(float *dst, const float *src, int n) {
    if (((uintptr_t)dst & 15) != 0 || (n & 3) != 0) {
        memcpy(dst, src, sizeof(float) * (size_t)n);
        return;
    }
    for (int q = 0; q < n; q += 4) _mm_stream_ps(dst + q, _mm_loadu_ps(src + q));
}
static inline void pn_stream_fence(void) { _mm_sfence(); }
#else
static inline void pn_stream_floats(float *dst, const float *src, int n) { memcpy(dst, src, sizeof(float) * (size_t)n); }
static inline void pn_stream_fence(void) {}
#endif

#endif
