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

#include "world.h"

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

/* Sets g[j] = 0 for every blocked segment j < n (n <= PN_BLOCK) of the fan; segments with
 * g[j] == 0 stay 0. Same rules as pn_occluded_block; up to rounding the same decisions. */
void pn_occlude_fan(const pn_world *w, pn_vec3 x, int32_t self, const pn_fan *fan, int n, const double *s,
                    const double *t, double *g);

/* Sets blocked[j] = 1 for every segment j (with g[j] != 0) from x to y[j] that is blocked, 0 for
 * the others. */
void pn_occluded_block(const pn_world *w, pn_vec3 x, int32_t self, const pn_segment_block *b, unsigned char *blocked);

#endif
