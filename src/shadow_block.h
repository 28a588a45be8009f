/* shadow_block.h - visibility of a block of shadow segments from one shading point.
 *
 * The shadow samples of one shading point share their origin x, so per occluder the plane
 * offset n.(p - x) and x - p are computed once, and the per-sample test is a short branch-free
 * loop over structure-of-arrays end points that the compiler vectorises. Scenes with few
 * primitives are tested by brute force this way; larger ones go through the BVH one segment at
 * a time. Same rules as pn_world_occluded (world.h): segments (0, 1), the primitive `self` and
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

/* Sets blocked[j] = 1 for every segment j (with g[j] != 0) from x to y[j] that is blocked, 0 for
 * the others. */
void pn_occluded_block(const pn_world *w, pn_vec3 x, int32_t self, const pn_segment_block *b, unsigned char *blocked);

#endif
