/* pattern.h - the 2D sample patterns of a pixel's shadow rays (and eye rays).
 *
 * A pattern of `count` points in [0,1)^2 is a pure function of its kind and a stream key; the
 * caller makes the key from (seed, pixel, purpose), or from (seed, purpose) alone for a "fixed"
 * pattern that repeats in every pixel (the lecture's structured artefacts).
 *   independent  count independent uniform points; point k is both 32-bit halves of the one
 *                mixer output of counter k (rng.h pn_rng_hi32/lo32: resolution 2^-32).
 *   grid         nx x ny cell centres (nx ny = count, nx the largest divisor <= sqrt(count)); with
 *                per-pixel randomisation the whole grid is shifted by one uniform offset modulo 1
 *                (Cranley-Patterson rotation), which keeps each pixel's estimate unbiased; fixed,
 *                it is the unshifted grid: a deterministic quadrature (biased, no noise).
 *   stratified   one uniform point in each of the nx x ny cells (jittered grid), its offsets in
 *                the cell drawn like an independent point.
 *   halton       Halton points in bases 2, 3, nested random digit permutations from the key
 *                (lowdisc.h), sample order permuted per key (padding: each 2D pair of a path is
 *                decorrelated from the others).
 *   sobol        Sobol points (dimensions 0, 1), Owen-scrambled from the key, likewise padded.
 * A fixed pattern uses one key for every pixel: the same scrambled points everywhere. */
#ifndef PN_PATTERN_H
#define PN_PATTERN_H

#include <math.h>
#include <stdint.h>

#include "penumbra/util/rng.h"
#include "penumbra/util/simd.h"
#include "penumbra/sampling/sampling.h"
#include "penumbra/scene/scene.h"

typedef struct pn_pattern_gen {
    pn_pattern kind;
    int count, nx, ny;
    double inv_nx, inv_ny; /* 1/nx, 1/ny: set with the shape, so a per-pixel fill divides never */
    uint64_t key;
    pn_vec2 shift; /* grid: Cranley-Patterson offset (0.5-cell centring is separate) */
} pn_pattern_gen;

/* randomise: per-stream randomisation (the grid shift); false gives the plain grid. */
void pn_pattern_init(pn_pattern_gen *g, pn_pattern kind, int count, uint64_t key, bool randomise);
/* The grid's Cranley-Patterson shift for a stream key (two uniforms). */
pn_vec2 pn_pattern_grid_shift(uint64_t key);
/* Gives g (initialised) another stream key: the same as pn_pattern_init with the same kind and
 * count, without recomputing the grid shape (per-pixel loops set the shape up once). Inline:
 * it runs once per shading point. Only the grid uses a shift: the other kinds skip its two
 * uniforms. */
static inline void pn_pattern_rekey(pn_pattern_gen *g, uint64_t key, bool randomise) {
    g->key = key;
    g->shift = randomise && g->kind == PN_PATTERN_GRID ? pn_pattern_grid_shift(key) : pn_v2(0.0, 0.0);
}
pn_vec2 pn_pattern_point(const pn_pattern_gen *g, int k);
/* Points k0 .. k0+n-1 into ux[], uy[] (structure of arrays, for the block estimators): exactly
 * the values pn_pattern_point gives, one loop per kind so the compiler can vectorise it. */
void pn_pattern_fill(const pn_pattern_gen *g, int k0, int n, double *ux, double *uy);
/* Stratified point k, given as kd = (double)k and the mixer input z = pn_rng_input(key, k):
 * its cell (k mod nx, k div nx) in double arithmetic, exact for k < 2^52, so a loop over k has
 * no integer division and vectorises, scaled by the reciprocals instead of divided (a division
 * costs the vector units ~10x a multiply). The one formula of pn_pattern_point, pn_pattern_fill
 * and the many-point kernel (integrator_area.c), in two parts: the cell, which depends only on
 * k (that kernel computes it once for all its points), and the jitter in it from the key. */
static inline void pn_pattern_stratified_cell(double kd, double nx, double inv_nx, double *col, double *row) {
    double r = floor((kd + 0.5) * inv_nx);
    *row = r;
    *col = kd - r * nx;
}
static inline void pn_pattern_stratified_jitter(double col, double row, uint64_t z, double inv_nx, double inv_ny,
                                                double *ux, double *uy) {
    uint64_t b = pn_mix64(z);
    double x = (col + pn_rng_hi32(b)) * inv_nx;
    double y = (row + pn_rng_lo32(b)) * inv_ny;
    *ux = x < 1.0 ? x : PN_ONE_MINUS_EPSILON;
    *uy = y < 1.0 ? y : PN_ONE_MINUS_EPSILON;
}
static inline void pn_pattern_stratified_at(double kd, uint64_t z, double nx, double inv_nx, double inv_ny,
                                            double *ux, double *uy) {
    double col, row;
    pn_pattern_stratified_cell(kd, nx, inv_nx, &col, &row);
    pn_pattern_stratified_jitter(col, row, z, inv_nx, inv_ny, ux, uy);
}

/* Single precision, for the area kernel's one-light fast path (integrator_area.c): stratified
 * and independent points from the same mixer output b as their double forms. Each half's top
 * 23 bits h give the odd integer o = 2h + 1 < 2^24 (exact in float) and the uniform o 2^-24,
 * strictly inside (0, 1) with mean exactly 1/2 (resolution 1.2e-7: a 0.1 um lattice on a 1 m
 * light, below any footprint that matters to the estimate). A stratified point is
 * fma(o, step, x0) in cell origin x0 = col/nx and step = 2^-24/nx (both rounded to float once,
 * per cell and per pattern), then clamped below 1: one fused operation per coordinate. Sixteen
 * float lanes to a vector instead of eight doubles: the kernel's points and weights cost half
 * as much. */
#define PN_ONE_MINUS_EPSILON_F 0x1.fffffep-1f
static inline float pn_rng_hi_odd24(uint64_t b) { return (float)((uint32_t)(b >> 40) | 1u); }
static inline float pn_rng_lo_odd24(uint64_t b) { return (float)(((uint32_t)b >> 8) | 1u); }
static inline void pn_pattern_stratified_jitter_f(float x0, float y0, uint64_t z, float step_x, float step_y,
                                                  float *ux, float *uy) {
    uint64_t b = pn_mix64(z);
    float x = pn_fmaf(pn_rng_hi_odd24(b), step_x, x0), y = pn_fmaf(pn_rng_lo_odd24(b), step_y, y0);
    /* min(x, 1 - eps): the same as x < 1 ? x : 1 - eps, written as one min instruction */
    *ux = x < PN_ONE_MINUS_EPSILON_F ? x : PN_ONE_MINUS_EPSILON_F;
    *uy = y < PN_ONE_MINUS_EPSILON_F ? y : PN_ONE_MINUS_EPSILON_F;
}

/* The grid shape used for `count` points: nx = largest divisor of count not above sqrt(count). */
void pn_pattern_grid_shape(int count, int *nx, int *ny);

#endif
