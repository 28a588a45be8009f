/* ref_isotropic.h - closed form for a planar polygon light with `emission: isotropic`
 * (every area element radiates L in all directions: no emitter cosine).
 *
 * E/L = int n.(p - x) / |p - x|^3 dA over the (horizon-clipped, visible) region. With m the unit
 * normal of the light plane toward x, H the height of x above it and n_t = n - (n.m) m:
 *     E/L = -(n.m) Omega - closed-integral (n_t . nu) / |p - x| ds
 * (Omega: solid angle of the region; nu: outward in-plane normal of the boundary), both sums
 * over directed boundary edges: Omega by Van Oosterom-Strackee triangles fanned from the foot of
 * x, int ds/r by the stable logarithm. Disks and spheres would need elliptic integrals: refused. */
#ifndef PN_REF_ISOTROPIC_H
#define PN_REF_ISOTROPIC_H

#include <stddef.h>

#include "penumbra/util/vec.h"

/* Contribution of the directed edge p0 -> p1 of a region in the plane with unit normal m
 * (toward x), for loops counter-clockwise about m. */
double pn_ref_iso_edge(pn_vec3 x, pn_vec3 n, pn_vec3 m, pn_vec3 p0, pn_vec3 p1);

/* E/L of an unoccluded isotropic polygon (vertices counter-clockwise about m, m toward x),
 * clipped to the receiver's horizon first. */
double pn_ref_iso_polygon_irradiance(pn_vec3 x, pn_vec3 n, pn_vec3 m, const pn_vec3 *p, size_t count);

#endif
