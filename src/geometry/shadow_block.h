/* shadow_block.h - visibility of a block of shadow segments from one shading point.
 *
 * The shadow samples of one shading point share their origin x, so per occluder the plane
 * offset n.(p - x) and x - p are computed once, and the per-sample test is a short branch-free
 * loop over structure-of-arrays end points that the compiler vectorises. Scenes with few
 * primitives are tested by brute force this way; larger ones go to the world's back-end
 * (pn_world_occluded_segments: Embree packets or our BVH). Same rules as pn_world_occluded (world.h): segments (0, 1), the primitive `self` and
 * each segment's own target primitive excluded, planes through an end point never block. */
#ifndef PN_SHADOW_BLOCK_H
#define PN_SHADOW_BLOCK_H

#include <stdint.h>

#include "penumbra/util/simd.h"
#include "penumbra/geometry/world.h"

#ifndef PN_BLOCK /* tests build the kernels again with another size: the output must not change */
#define PN_BLOCK 64
#endif

typedef struct pn_segment_block {
    int n;                      /* segments in use, <= PN_BLOCK */
    double yx[PN_BLOCK], yy[PN_BLOCK], yz[PN_BLOCK]; /* end points */
    int32_t target[PN_BLOCK];   /* primitive each segment ends on (excluded) */
    int32_t common_target;      /* the target of every segment when they share one, else -1 */
    double g[PN_BLOCK];         /* the caller's weights: segments with g == 0 need no test */
} pn_segment_block;

/* A fan: the segments from one shading point x to points y_j = o + s_j e1 + t_j e2 of one plane
 * (a planar light, every segment ending on its primitive `target`), given by their plane
 * coordinates (s_j, t_j). Against a planar occluder the segment parameter and the occluder
 * coordinates of the crossing point are ratios of functions linear in (s, t) with one common
 * denominator (a projective map), so one segment costs three linear forms and a few compares,
 * no division and no 3D point: the leanest brute-force test there is. */
typedef struct pn_fan {
    pn_vec3 o, e1, e2;
    int32_t target;
    /* A box that contains every (s_j, t_j), e.g. [0,1]^2 for pattern points: an occluder whose
     * conditions fail over the whole box is skipped for the block (checked in debug builds). */
    double s0, s1, t0, t1;
} pn_fan;

/* One planar occluder against the fans from one shading point, division-free (shadow_block.c
 * explains the forms): with D(s,t) = D[0] + s D[1] + t D[2] and likewise U, V, W, segment (s, t)
 * is blocked when D > dmin and (U, V) lies inside in the kind's sense: parallelogram
 * 0 <= U, V <= D; triangle U, V >= 0, U + V <= D; disk U^2 + V^2 + W^2 <= r2 D^2. */
typedef struct pn_fan_occluder {
    int kind; /* 0 parallelogram, 1 triangle, 2 disk */
    double dmin, D[3], U[3], V[3], W[3], r2;
} pn_fan_occluder;

/* The forms of one planar primitive for the fans from m <= PN_FAN_POINTS shading points (of
 * one fan: o, e1, e2 and box shared), structure of arrays; keep[i] = 0 when it blocks none of
 * point i's segments (the point lies in its plane, or the primitive is culled over the box). */
#define PN_FAN_POINTS 16
typedef struct pn_fan_forms {
    int kind;
    double r2;
    int64_t keep[PN_FAN_POINTS]; /* 64-bit like the forms: the loop then vectorises 8 points wide */
    double dmin[PN_FAN_POINTS], D[3][PN_FAN_POINTS], U[3][PN_FAN_POINTS], V[3][PN_FAN_POINTS], W[3][PN_FAN_POINTS];
} pn_fan_forms;

/* The forms of primitive p (not a sphere) for the points (px[i], py[i], pz[i]), i < m, in one
 * vectorised loop; and point i's form as one occluder. */
void pn_fan_occluder_forms(const pn_prim *p, const pn_fan *f, int m, const double *px, const double *py,
                           const double *pz, pn_fan_forms *o);
void pn_fan_forms_get(const pn_fan_forms *fo, int i, pn_fan_occluder *o);

/* The test of one kind as a compile-time constant: a straight loop the compiler vectorises. */
static inline __attribute__((always_inline)) void pn_fan_occluder_apply_kind(const pn_fan_occluder *o, int n,
                                                                             const double *restrict s,
                                                                             const double *restrict t,
                                                                             double *restrict g, const int kind) {
    const double D0 = o->D[0], D1 = o->D[1], D2 = o->D[2], dmin = o->dmin, r2 = o->r2;
    const double u0 = o->U[0], u1 = o->U[1], u2 = o->U[2], v0 = o->V[0], v1 = o->V[1], v2 = o->V[2];
    const double w0 = o->W[0], w1 = o->W[1], w2 = o->W[2];
    /* The linear forms as fused multiply-adds (simd.h: the same bits in every version, and
     * each form rounded twice instead of four times, well inside the culling's margin). */
    for (int j = 0; j < n; ++j) {
        double D = pn_fma(t[j], D2, pn_fma(s[j], D1, D0));
        double U = pn_fma(t[j], u2, pn_fma(s[j], u1, u0)), V = pn_fma(t[j], v2, pn_fma(s[j], v1, v0));
        int inside;
        if (kind == 0) inside = (U >= 0.0) & (U <= D) & (V >= 0.0) & (V <= D);
        else if (kind == 1) inside = (U >= 0.0) & (V >= 0.0) & (U + V <= D);
        else {
            double W = pn_fma(t[j], w2, pn_fma(s[j], w1, w0));
            inside = U * U + V * V + W * W <= r2 * (D * D);
        }
        g[j] = (D > dmin) & inside ? 0.0 : g[j];
    }
}

/* Sets g[j] = 0 for the segments j < n that o blocks; the others keep g[j]. */
static inline __attribute__((always_inline)) void pn_fan_occluder_apply(const pn_fan_occluder *o, int n,
                                                                        const double *s, const double *t,
                                                                        double *g) {
    switch (o->kind) {
    case 0: pn_fan_occluder_apply_kind(o, n, s, t, g, 0); break;
    case 1: pn_fan_occluder_apply_kind(o, n, s, t, g, 1); break;
    default: pn_fan_occluder_apply_kind(o, n, s, t, g, 2); break;
    }
}

/* Sets g[j] = 0 for every blocked segment j < n (n <= PN_BLOCK) of the fan; segments with
 * g[j] == 0 stay 0. Same rules as pn_occluded_block; up to rounding the same decisions. */
void pn_occlude_fan(const pn_world *w, pn_vec3 x, int32_t self, const pn_fan *fan, int n, const double *s,
                    const double *t, double *g);

/* Sets blocked[j] = 1 for every segment j (with g[j] != 0) from x to y[j] that is blocked, 0 for
 * the others. */
void pn_occluded_block(const pn_world *w, pn_vec3 x, int32_t self, const pn_segment_block *b, unsigned char *blocked);

#endif
