/* spherical_triangle.h - solid angle of a triangle and uniform sampling of it by solid angle.
 *
 * Solid angle: Van Oosterom & Strackee 1983 ("The solid angle of a plane triangle", IEEE Trans.
 * Biomed. Eng. 30(2)): tan(Omega/2) = |A . (B x C)| / (|A||B||C| + (A.B)|C| + (A.C)|B| +
 * (B.C)|A|) for the vectors A, B, C from the viewpoint to the vertices, evaluated with atan2, so it
 * keeps full relative precision for tiny and for nearly hemispherical triangles (the angle-excess
 * form alpha + beta + gamma - pi loses everything below ~1e-8 sr in double).
 *
 * Sampling: Arvo 1995, "Stratified sampling of spherical triangles" (SIGGRAPH 95): u0 picks the
 * sub-triangle (a, b, c') of area u0 Omega, c' on the arc a-c; u1 picks the point on the arc
 * b-c' uniformly in 1 - cos. The same map as Arvo's (and pbrt-v4's SampleSphericalTriangle /
 * InvertSphericalTriangleSample), computed differently where double precision needs it:
 *   - c' = cos(phi) a + sin(phi) c_perp is found from the Van Oosterom-Strackee relation
 *     sin(A'/2) D(phi) = cos(A'/2) N(phi) for the sub-triangle instead of Arvo's closed form for
 *     cos(phi). With N = sin(phi) K, K = |a . (b x c_perp)|, and D = (1 + a.b)(1 + cos phi) +
 *     sin(phi) b.c_perp it solves to
 *         phi / 2 = atan2(sin(A'/2) (1 + a.b), cos(A'/2) K - sin(A'/2) b.c_perp),
 *     which never divides by sin(alpha): Arvo's form loses ~1e-7 when the vertex angles near pi
 *     (a point 1e-5 above a light), this keeps ~1e-12;
 *   - the sub-area is u0 times the Van Oosterom-Strackee Omega, not u0 (alpha+beta+gamma-pi), and
 *     K comes from the caller's exact |det| when given;
 *   - 1 - cos of arcs is |p - q|^2 / 2 and 1 + a.b is |a + b|^2 / 2 (no cancellation).
 * The inverse maps w back to (u0, u1): u0 = Omega(a, b, c') / Omega with c' = the intersection
 * of the great circles b-w and a-c, u1 = |w - b|^2 / |c' - b|^2. */
#ifndef PN_SPHERICAL_TRIANGLE_H
#define PN_SPHERICAL_TRIANGLE_H

#include <stdbool.h>

#include "penumbra/sampling/sampling.h"
#include "penumbra/util/vec.h"

/* Solid angle subtended at the origin by the triangle with vertex vectors A, B, C (any length
 * > 0). abs_det = |A . (B x C)| when the caller can compute it more accurately (e.g. as
 * |n . (v0 - x)| with the light's exact normal n = (v1-v0) x (v2-v0)); pass a negative value to
 * have it computed here. */
double pn_vos_solid_angle(pn_vec3 A, pn_vec3 B, pn_vec3 C, double abs_det);

/* A spherical triangle prepared for sampling. */
typedef struct pn_sph_tri {
    pn_vec3 a, b, c;    /* unit vertices */
    pn_vec3 c_perp;     /* unit, c with its a-component removed: the arc a->c is cos a + sin c_perp */
    double area;        /* solid angle, sr */
    double k;           /* |a . (b x c_perp)| */
    double one_plus_ab; /* 1 + a.b */
    double b_cperp;     /* b . c_perp */
    double half_arc_ac; /* half the arc length from a to c */
} pn_sph_tri;

/* Prepares the spherical triangle seen from the origin with vertex vectors A, B, C (any length,
 * need not be normalised; any order). abs_det as above (negative: computed). Returns false for a
 * degenerate triangle (zero-length vertex, coincident or collinear directions). */
bool pn_sph_tri_init(pn_sph_tri *t, pn_vec3 A, pn_vec3 B, pn_vec3 C, double abs_det);
/* A unit direction uniformly distributed over the triangle's solid angle (pdf 1 / t->area). */
pn_vec3 pn_sph_tri_sample(const pn_sph_tri *t, pn_vec2 u);
/* The u with pn_sph_tri_sample(t, u) = w, for a unit w inside the triangle (clamped to [0,1]). */
pn_vec2 pn_sph_tri_invert(const pn_sph_tri *t, pn_vec3 w);
/* The same when the caller knows c' (unit) and the sub-triangle's solid angle Omega(a, b, c')
 * more accurately: for a planar triangle seen from near its plane the great circles b-w and a-c
 * nearly coincide, but c' is also where the line from v1 through w's hit point meets the edge
 * v0-v2, a well-conditioned intersection in the light's plane (solid_angle.c does that). */
pn_vec2 pn_sph_tri_invert_at(const pn_sph_tri *t, pn_vec3 w, pn_vec3 cp, double sub_area);

#endif
