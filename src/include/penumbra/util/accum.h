/* accum.h - per-pixel mean and variance of RGB samples, accumulated as shifted sums.
 *
 * Sums of (y - K) and (y - K)^2 with K the first sample: one add and one multiply per sample
 * (no division as in Welford's update, which matters in the shadow-ray loop), and no catastrophic
 * cancellation, because K is a typical value of the same samples (Chan, Golub & LeVeque 1983). */
#ifndef PN_ACCUM_H
#define PN_ACCUM_H

#include <stdint.h>
#include <string.h>

typedef struct pn_accum3 {
    uint64_t n;
    double k[3], s1[3], s2[3];
} pn_accum3;

static inline void pn_accum3_reset(pn_accum3 *a) {
    a->n = 0;
    for (int c = 0; c < 3; ++c) a->k[c] = a->s1[c] = a->s2[c] = 0.0;
}

static inline void pn_accum3_add(pn_accum3 *a, const double y[3]) {
    if (a->n == 0)
        for (int c = 0; c < 3; ++c) a->k[c] = y[c];
    a->n++;
    for (int c = 0; c < 3; ++c) {
        double d = y[c] - a->k[c];
        a->s1[c] += d;
        a->s2[c] += d * d;
    }
}

/* Adds `count` copies of y (a pixel whose eye ray sees no shading: every shadow sample equals y). */
static inline void pn_accum3_add_constant(pn_accum3 *a, const double y[3], uint64_t count) {
    if (count == 0) return;
    if (a->n == 0)
        for (int c = 0; c < 3; ++c) a->k[c] = y[c];
    a->n += count;
    for (int c = 0; c < 3; ++c) {
        double d = y[c] - a->k[c];
        a->s1[c] += (double)count * d;
        a->s2[c] += (double)count * d * d;
    }
}

/* Adds b's samples to a (Chan et al.'s merge of shifted sums: b's deviations from its own K are
 * moved to a's K). With a empty, a becomes a copy of b. */
static inline void pn_accum3_merge(pn_accum3 *a, const pn_accum3 *b) {
    if (b->n == 0) return;
    if (a->n == 0) {
        *a = *b;
        return;
    }
    double n = (double)b->n;
    for (int c = 0; c < 3; ++c) {
        double dk = b->k[c] - a->k[c];
        a->s2[c] += b->s2[c] + 2.0 * dk * b->s1[c] + n * dk * dk;
        a->s1[c] += b->s1[c] + n * dk;
    }
    a->n += b->n;
}

/* Adds a call's samples given as shifted sums (n samples, shift k, sums s1 and s2 of the
 * deviations from k): what pn_accum3_merge of an accumulator holding them gives, bit for bit
 * (pn_lanes3_merge_into and the area kernel's one-channel path both end here).
 * Into an empty acc the sums are written directly (what the merge would copy): building a
 * temporary and copying it reads the freshly stored sums with wide loads that stall on store
 * forwarding (11 % of the shadow kernel). */
static inline void pn_accum3_add_sums(pn_accum3 *acc, uint64_t n, const double k[3], const double s1[3],
                                      const double s2[3]) {
    if (n == 0) return;
    pn_accum3 tmp, *dst = acc->n == 0 ? acc : &tmp;
    dst->n = n;
    for (int c = 0; c < 3; ++c) dst->k[c] = k[c], dst->s1[c] = s1[c], dst->s2[c] = s2[c];
    if (dst == &tmp) pn_accum3_merge(acc, &tmp);
}

/* Shifted sums of one scalar in PN_ACCUM_LANES interleaved lanes, for the vectorised sample
 * loops: sample k of a call always goes to lane k mod PN_ACCUM_LANES, every lane uses the same
 * shift K, and the lanes are summed in a fixed order at the end. So the bits do not depend on
 * how the samples are cut into blocks (any block size that is a multiple of PN_ACCUM_LANES) or
 * on the thread count, and the inner loop is a vector add per PN_ACCUM_LANES samples instead
 * of a chain of dependent scalar adds. */
#define PN_ACCUM_LANES 8

typedef struct pn_lanes {
    double s1[PN_ACCUM_LANES], s2[PN_ACCUM_LANES];
} pn_lanes;

static inline void pn_lanes_reset(pn_lanes *l) {
    for (int i = 0; i < PN_ACCUM_LANES; ++i) l->s1[i] = l->s2[i] = 0.0;
}

/* Adds y[0 .. n-1], samples k0 .. k0+n-1 of the call with k0 a multiple of PN_ACCUM_LANES,
 * shifted by k. */
#if defined(__GNUC__)
/* The lanes as one GCC/Clang vector: the compiler keeps the sums in a register (a zmm with
 * AVX-512, two ymm with AVX2, four xmm with SSE2: the same IEEE operations per lane, so the same
 * bits). Written as a plain loop, GCC 12 transposed it into per-lane scalar reductions. */
typedef double pn_lanes_vec __attribute__((vector_size(PN_ACCUM_LANES * sizeof(double))));
#endif

static inline void pn_lanes_add(pn_lanes *restrict l, const double *restrict y, int n, double k) {
    int j = 0;
#if defined(__GNUC__)
    pn_lanes_vec s1, s2, v;
    memcpy(&s1, l->s1, sizeof s1);
    memcpy(&s2, l->s2, sizeof s2);
    for (; j + PN_ACCUM_LANES <= n; j += PN_ACCUM_LANES) {
        memcpy(&v, y + j, sizeof v);
        v -= k;
        s1 += v;
        s2 += v * v;
    }
    memcpy(l->s1, &s1, sizeof s1);
    memcpy(l->s2, &s2, sizeof s2);
#endif
    for (; j < n; j += PN_ACCUM_LANES)
        for (int i = 0; i < PN_ACCUM_LANES && j + i < n; ++i) {
            double d = y[j + i] - k;
            l->s1[i] += d;
            l->s2[i] += d * d;
        }
}

/* The lanes' sums in a fixed tree order: lane i + 4 added to lane i, then i + 2 to i, then 1 to
 * 0 (halving a vector at each step). The sequential sum was a chain of eight dependent adds per
 * sum, latency the pixel waited for. */
_Static_assert(PN_ACCUM_LANES == 8, "pn_lanes_total's tree is written for 8 lanes");
static inline double pn_lanes_tree(const double *v) {
    double a0 = v[0] + v[4], a1 = v[1] + v[5], a2 = v[2] + v[6], a3 = v[3] + v[7];
    return (a0 + a2) + (a1 + a3);
}
static inline void pn_lanes_total(const pn_lanes *l, double *s1, double *s2) {
    *s1 = pn_lanes_tree(l->s1), *s2 = pn_lanes_tree(l->s2);
}

/* RGB samples of one call in lanes (the estimators' block loops): channel c's lanes are shifted
 * by the call's first sample of c, blocks come in sample order. */
typedef struct pn_lanes3 {
    pn_lanes lanes[3];
    double k[3];
    uint64_t n;
} pn_lanes3;

static inline void pn_lanes3_reset(pn_lanes3 *a) {
    for (int c = 0; c < 3; ++c) pn_lanes_reset(&a->lanes[c]), a->k[c] = 0.0;
    a->n = 0;
}

/* Adds the next n samples (y[c][0 .. n-1], n a multiple of PN_ACCUM_LANES except in the last
 * block), each multiplied by scale[c] first (in place). */
static inline void pn_lanes3_add(pn_lanes3 *a, double *const y[3], int n, const double scale[3]) {
    for (int c = 0; c < 3; ++c) {
        for (int j = 0; j < n; ++j) y[c][j] *= scale[c];
        if (a->n == 0) a->k[c] = y[c][0];
        pn_lanes_add(&a->lanes[c], y[c], n, a->k[c]);
    }
    a->n += (uint64_t)n;
}

/* Merges the call's samples into acc (shifted sums, accum.h's merge). */
static inline void pn_lanes3_merge_into(const pn_lanes3 *a, pn_accum3 *acc) {
    double s1[3], s2[3];
    for (int c = 0; c < 3; ++c) pn_lanes_total(&a->lanes[c], &s1[c], &s2[c]);
    pn_accum3_add_sums(acc, a->n, a->k, s1, s2);
}

static inline double pn_accum3_mean(const pn_accum3 *a, int c) {
    return a->n ? a->k[c] + a->s1[c] / (double)a->n : 0.0;
}

/* Unbiased sample variance (n - 1 denominator); 0 with fewer than two samples. */
static inline double pn_accum3_variance(const pn_accum3 *a, int c) {
    if (a->n < 2) return 0.0;
    double n = (double)a->n;
    double v = (a->s2[c] - a->s1[c] * a->s1[c] / n) / (n - 1.0);
    return v > 0.0 ? v : 0.0;
}

/* pn_accum3_moments with the reciprocals given: inv_n = 1.0 / n and inv_n1 = 1.0 / (n - 1.0)
 * for n = a->n >= 2, computed once by a caller whose pixels all have the same n (the render:
 * a pixel's two scalar divisions were ~2% of a soft-shadow frame). Same bits as
 * pn_accum3_moments. */
static inline void pn_accum3_moments_inv(const pn_accum3 *a, double inv_n, double inv_n1, double mean[3],
                                         double var_of_mean[3]) {
    for (int c = 0; c < 3; ++c) {
        mean[c] = a->k[c] + a->s1[c] * inv_n;
        double v = (a->s2[c] - a->s1[c] * a->s1[c] * inv_n) * inv_n1;
        var_of_mean[c] = (v > 0.0 ? v : 0.0) * inv_n;
    }
}

/* Mean and variance of the mean (variance / n) of all three channels, once per pixel: with the
 * reciprocals of n and n - 1 computed once (two divisions instead of nine: the divisions were
 * the largest item of the per-pixel bookkeeping). Agrees with pn_accum3_mean and
 * pn_accum3_variance / n to a few ulps (not bit for bit). */
static inline void pn_accum3_moments(const pn_accum3 *a, double mean[3], double var_of_mean[3]) {
    if (a->n < 2) {
        for (int c = 0; c < 3; ++c) mean[c] = pn_accum3_mean(a, c), var_of_mean[c] = 0.0;
        return;
    }
    double n = (double)a->n;
    pn_accum3_moments_inv(a, 1.0 / n, 1.0 / (n - 1.0), mean, var_of_mean);
}

#endif
