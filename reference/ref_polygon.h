/* ref_polygon.h - Lambert's closed form for polygonal boundaries (docs/reference.md "Method").
 *
 * Everything the reference integrates is written as the contour (Stokes) form
 *     E/L = -1/2 * closed-integral n . ((p - x) x dp) / |p - x|^2
 * over the boundary of the visible part of a light, with outer loops counter-clockwise as seen
 * from x (holes clockwise). A straight edge contributes -1/2 * gamma * n.N in closed form
 * (Lambert 1760; Arvo 1994), so polygons, disks and mixed segment/arc boundaries all add edge by
 * edge. gamma comes from atan2(|a x b|, a . b): acos loses up to 4e-4 relative on small or
 * far lights, atan2 stays at rounding level. */
#ifndef PN_REF_POLYGON_H
#define PN_REF_POLYGON_H

#include <stddef.h>

#include "penumbra/util/vec.h"

/* Most vertices a polygon can have after clipping a light or occluder (a quad clipped by the
 * horizon, a slab and four frustum planes gains at most one vertex per plane). */
#define PN_REF_MAX_POLY 16

/* Contour term of the straight edge p0 -> p1 seen from x with receiver normal n. 0 when the
 * edge is collinear with x. */
double pn_ref_edge_contour(pn_vec3 x, pn_vec3 n, pn_vec3 p0, pn_vec3 p1);

/* Sum of the edge terms of the closed loop p[0..count-1]: E/L of a planar polygon lying wholly
 * in the receiver's upper half-space, positive when counter-clockwise as seen from x. */
double pn_ref_loop_contour(pn_vec3 x, pn_vec3 n, const pn_vec3 *p, size_t count);

/* Clips the convex or simple polygon in[0..count-1] to the half-space {p : n.(p - x) >= 0}
 * (Sutherland-Hodgman). Writes at most count + 1 vertices to out (which must not alias in) and
 * returns their number (0 when nothing is left). */
size_t pn_ref_clip_halfspace(pn_vec3 x, pn_vec3 n, const pn_vec3 *in, size_t count, pn_vec3 *out);

/* E/L from an unoccluded uniform Lambertian polygon light with vertices p[0..count-1]
 * (count <= PN_REF_MAX_POLY - 1), counter-clockwise about the normal of its side facing x:
 * clipped to the receiver's horizon first, as Lambert's formula requires. */
double pn_ref_polygon_irradiance(pn_vec3 x, pn_vec3 n, const pn_vec3 *p, size_t count);

#endif
