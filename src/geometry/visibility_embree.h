/* visibility_embree.h - shadow-segment queries through Embree 3 (rtcOccluded16 packets), with our
 * double-precision rules kept exact (world.h).
 *
 * Embree traverses in float; penumbra decides in double. The Embree scene is a conservative
 * superset of ours, and every candidate Embree reports is re-tested by pn_intersect_* in double
 * before it counts:
 *   - triangles and parallelograms (triangle / quad geometry) are fattened in their plane: every
 *     edge moves outward by a margin m = 2^-17 (|far corner| + scene diagonal), about 128 float
 *     ulps of the scene's coordinates, which covers the rounding of vertices and ray to float and
 *     Embree's float arithmetic for rays that are not grazing (vertex moves are capped at 8 m, so
 *     at vertices sharper than ~14 degrees the margin shrinks to about 8 m sin(angle/2));
 *   - disks and spheres are user geometry: Embree only traverses their boxes (padded by m), our
 *     callback does the double test;
 *   - the float ray starts m before the shading point and ends m past the light sample, so a
 *     blocker in contact with either end (t ~ 1e-11) is still a candidate;
 *   - a filter callback rejects the excluded primitives (self, each segment's target), planes
 *     through an end point, and everything the double test misses. A triangle hit that is
 *     certain (far enough inside our triangle and from both segment ends, in units of a bound
 *     on Embree's float error; visibility_embree.c's certain_hit) skips the double test: the
 *     test would pass, so the decision is the same. The first 31 non-mesh
 *     primitives (lights first) have a geometry of their own with a one-bit mask, so a ray
 *     excludes its own self and target by the ray mask, without a callback.
 * What remains: a segment the double test says is blocked but no float candidate is reported
 * for: only rays grazing a primitive (the float hit point's error grows as 1/cos of the angle to
 * the plane) within ~m of its edge, or near a vertex sharper than ~14 degrees. No false
 * positives are possible: every blocked answer passed the double test (or was certain to).
 * MXCSR: FTZ/DAZ are set for the Embree calls (Embree's recommendation) and the caller's MXCSR is
 * restored around every callback's double test and before returning, so our double arithmetic is
 * bit-identical to the other back-ends'. */
#ifndef PN_VISIBILITY_EMBREE_H
#define PN_VISIBILITY_EMBREE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "penumbra/util/error.h"
#include "penumbra/geometry/world.h"

typedef struct pn_embree pn_embree;

/* True when this build links Embree. */
bool pn_embree_available(void);

/* Builds the Embree scene over prims[0..n) (which must outlive it). Errors: PN_EXIT_BAD_INPUT
 * when the build has no Embree, PN_EXIT_RUNTIME when Embree fails. */
int pn_embree_build(const pn_prim *prims, size_t n, pn_embree **out, pn_error *err);
void pn_embree_free(pn_embree *e);

/* Test hook (visibility_embree.c's packed thresholds): of the triangles that can have certain
 * hits, how many have packed thresholds, and how many of those are below the triangle's own in
 * some field (must be 0). */
void pn_embree_packing_stats(const pn_embree *e, size_t *triangles, size_t *packed, size_t *loose);

/* As pn_world_occluded_segments (world.h). Thread-safe: the scene is shared read-only. */
void pn_embree_occluded_segments(const pn_embree *e, pn_vec3 org, int32_t self, int n, const double *yx,
                                 const double *yy, const double *yz, const int32_t *target, const double *g,
                                 unsigned char *blocked);

#endif
