/* pattern.c - the 2D sample patterns of a pixel (see pattern.h). */
#include "penumbra/sampling/pattern.h"

#include <math.h>

#include "penumbra/testing/defect.h"
#include "penumbra/sampling/lowdisc.h"
#include "penumbra/util/simd.h"
#include "penumbra/util/rng.h"

void pn_pattern_grid_shape(int count, int *nx, int *ny) {
    int n = (int)floor(sqrt((double)count));
    while (n > 1 && count % n != 0) --n;
    if (n < 1) n = 1;
    *nx = n;
    *ny = count / n;
}

void pn_pattern_init(pn_pattern_gen *g, pn_pattern kind, int count, uint64_t key, bool randomise) {
    g->kind = kind;
    g->count = count;
    pn_pattern_grid_shape(count, &g->nx, &g->ny);
    g->inv_nx = 1.0 / g->nx, g->inv_ny = 1.0 / g->ny;
    pn_pattern_rekey(g, key, randomise);
}

pn_vec2 pn_pattern_grid_shift(uint64_t key) {
    /* The shift uses counters past any sample's, so it is independent of the points. */
    return pn_v2(pn_rng_uniform(key, UINT64_MAX - 1), pn_rng_uniform(key, UINT64_MAX - 2));
}

static inline double wrap01(double x) {
    x -= floor(x);
    return x < 1.0 ? x : PN_ONE_MINUS_EPSILON;
}

#ifdef PN_TEST_DEFECTS
/* The planted off-by-one stratum (defect.h): sample k jittered in stratum k + 1 with its own
 * jitter, the last one past the grid's top row clamped onto its edge. */
static void off_by_one(const pn_pattern_gen *g, int k, double *x, double *y) {
    pn_pattern_stratified_at((double)(k + 1), pn_rng_input(g->key, (uint64_t)k), g->nx, g->inv_nx, g->inv_ny, x, y);
    if (*y >= 1.0) *y = PN_ONE_MINUS_EPSILON;
}
#else
#define off_by_one(g, k, x, y) ((void)0)
#endif

pn_vec2 pn_pattern_point(const pn_pattern_gen *g, int k) {
    switch (g->kind) {
    case PN_PATTERN_GRID: {
        int i = k % g->nx, j = k / g->nx;
        return pn_v2(wrap01((i + 0.5) / g->nx + g->shift.x), wrap01((j + 0.5) / g->ny + g->shift.y));
    }
    case PN_PATTERN_STRATIFIED: {
        double x, y;
        pn_pattern_stratified_at((double)k, pn_rng_input(g->key, (uint64_t)k), g->nx, g->inv_nx, g->inv_ny, &x, &y);
        if (PN_DEFECT(STRATUM_OFF_BY_ONE)) off_by_one(g, k, &x, &y);
        return pn_v2(x, y);
    }
    case PN_PATTERN_HALTON: return pn_halton_2d((uint64_t)k, (uint64_t)g->count, g->key);
    case PN_PATTERN_SOBOL: return pn_sobol_2d((uint64_t)k, (uint64_t)g->count, g->key);
    case PN_PATTERN_INDEPENDENT:
    default: {
        /* Both coordinates from one mixer output of counter k (rng.h, pn_rng_hi32). */
        uint64_t b = pn_rng_bits(g->key, (uint64_t)k);
        return pn_v2(pn_rng_hi32(b), pn_rng_lo32(b));
    }
    }
}

PN_VECTOR_CLONES void pn_pattern_fill(const pn_pattern_gen *g, int k0, int n, double *ux, double *uy) {
    switch (g->kind) {
    case PN_PATTERN_INDEPENDENT:
        /* Counter k, both coordinates from its one output (rng.h: stepping the mixer's input,
         * not multiplying). */
        for (uint64_t j = 0, z = pn_rng_input(g->key, (uint64_t)k0); j < (uint64_t)n; ++j, z += PN_RNG_GAMMA) {
            uint64_t b = pn_mix64(z);
            ux[j] = pn_rng_hi32(b);
            uy[j] = pn_rng_lo32(b);
        }
        break;
    case PN_PATTERN_STRATIFIED: {
        const double nx = g->nx, inv_nx = g->inv_nx, inv_ny = g->inv_ny;
        uint64_t z = pn_rng_input(g->key, (uint64_t)k0); /* counter k, one output per point */
        for (int j = 0; j < n; ++j, z += PN_RNG_GAMMA)
            pn_pattern_stratified_at((double)(k0 + j), z, nx, inv_nx, inv_ny, &ux[j], &uy[j]);
        if (PN_DEFECT(STRATUM_OFF_BY_ONE))
            for (int j = 0; j < n; ++j) off_by_one(g, k0 + j, &ux[j], &uy[j]);
        break;
    }
    default:
        for (int j = 0; j < n; ++j) {
            pn_vec2 u = pn_pattern_point(g, k0 + j);
            ux[j] = u.x;
            uy[j] = u.y;
        }
        break;
    }
}
