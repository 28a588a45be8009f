/* spherical_rect.h - uniform sampling of a rectangle by the solid angle it subtends.
 *
 * Urena, Fajardo & King 2013, "An area-preserving parametrization for spherical rectangles"
 * (EGSR 2013, Computer Graphics Forum 32(4)). In the rectangle's frame (x along edge e1, y along
 * e2, z towards the viewpoint's side) the viewpoint is the origin and the rectangle spans
 * [x0, x1] x [y0, y1] at height z0 < 0. u0 picks xu so that the sub-rectangle [x0, xu] holds
 * the fraction u0 of the solid angle (closed form through the rectangle's interior angles); u1
 * picks yv uniformly in h = y / sqrt(xu^2 + z0^2 + y^2) along the strip at xu.
 * Deviations from the paper (and from pbrt-v4's SampleSphericalRectangle), for double precision:
 *   - interior angles by atan2 in closed form (g0 = atan2(|z0| |v10|, x1 y0), ...) instead of
 *     acos of normal dot products, which lose ~1e-8 absolute near 0 and pi;
 *   - the solid angle S (and that of the strips [x0, xu]) by Van Oosterom-Strackee on the two
 *     halves (exact |det| = |z0| |e1| |e2|), or, when the foot of x lies inside, as the sum of
 *     the four corner rectangles atan2(a b, h sqrt(h^2 + a^2 + b^2)) (no cancellation near the
 *     plane), not by the angle excess, which cancels for small rectangles;
 *   - one Newton step on Omega([x0, xu]) = u0 S polishes xu where a condition estimate says
 *     the closed form has lost digits (x near the plane beside the rectangle: au = u0 S + k
 *     resolves u0 only to eps |au| / S, and cos(au) b0 - b1 cancels as b0, b1 -> +-1);
 *   - the sample is returned as rectangle coordinates (s, t) in [0,1]^2 and as the point
 *     origin + s e1 + t e2, so it lies exactly in the light's plane, and the direction is taken
 *     from that point;
 *   - the inverse computes u0 directly as Omega([x0, xu] x [y0, y1]) / S (the definition of the
 *     parametrisation) and u1 = (h - h0) / (h1 - h0).
 * Requires e1 . e2 = 0 (a rectangle) and a viewpoint off the rectangle's plane (z0 != 0). */
#ifndef PN_SPHERICAL_RECT_H
#define PN_SPHERICAL_RECT_H

#include <stdbool.h>

#include "penumbra/sampling/sampling.h"
#include "penumbra/util/vec.h"

typedef struct pn_sph_rect {
    pn_vec3 x, o, e1, e2;   /* viewpoint, rectangle origin and edges */
    pn_vec3 ex, ey, ez;     /* unit frame: ex = e1/|e1|, ey = e2/|e2|, ez towards -x side */
    double x0, y0, x1, y1, z0; /* rectangle in the frame, viewpoint at the origin, z0 < 0 */
    double b0, b1, k;       /* Urena's constants (b0 = n0.z, b1 = n2.z, k = 2 pi - g2 - g3) */
    double area;            /* solid angle S, sr */
} pn_sph_rect;

/* Prepares the rectangle o + s e1 + t e2 (s, t in [0,1]) seen from x. Returns false when x is in
 * the rectangle's plane, an edge has zero length, or the solid angle is 0. The caller checks
 * that e1 and e2 are orthogonal (pn_sa_sample_parallelogram does). */
bool pn_sph_rect_init(pn_sph_rect *r, pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2);
/* Rectangle coordinates (s, t) of a point distributed uniformly in solid angle seen from x;
 * the point is o + s e1 + t e2 (pn_sph_rect_point). pdf of its direction: 1 / r->area. */
pn_vec2 pn_sph_rect_sample(const pn_sph_rect *r, pn_vec2 u);
static inline pn_vec3 pn_sph_rect_point(const pn_sph_rect *r, pn_vec2 st) {
    return pn_add(r->o, pn_add(pn_scale(r->e1, st.x), pn_scale(r->e2, st.y)));
}
/* The u that pn_sph_rect_sample maps to rectangle coordinates st (clamped to [0,1]^2). */
pn_vec2 pn_sph_rect_invert(const pn_sph_rect *r, pn_vec2 st);
/* Solid angle of the sub-rectangle [x0, xa] x [y0, y1] in r's frame (x0 <= xa <= x1). */
double pn_sph_rect_strip_solid_angle(const pn_sph_rect *r, double xa);

#endif
