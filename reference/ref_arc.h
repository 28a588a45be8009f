/* ref_arc.h - circular arcs in the contour form, and the unoccluded disk light
 * (docs/reference.md "The arc closed form").
 *
 * An arc is p(phi) = c + r (cos(phi) u + sin(phi) v), u and v orthonormal; phi runs from phi0 to
 * phi1, so phi1 > phi0 turns counter-clockwise about u x v. Its contour term (same convention as
 * pn_ref_edge_contour: outer loops counter-clockwise as seen from x) has a closed form in
 * A = |c - x|^2 + r^2 and B = 2 r |(c - x) projected on the disk plane|; near the rim the
 * cancelling difference A - B is evaluated as (r - |d_par|)^2 + (d . m)^2, and the 1/B terms of the
 * textbook antiderivatives are rewritten so that they stay exact as B -> 0 (receiver on the axis).
 * Gauss-Legendre quadrature on adaptively graded panels is the independent cross-check. */
#ifndef PN_REF_ARC_H
#define PN_REF_ARC_H

#include "penumbra/util/vec.h"

/* Closed form of the arc's contour term. */
double pn_ref_arc_contour(pn_vec3 x, pn_vec3 n, pn_vec3 c, pn_vec3 u, pn_vec3 v, double r,
                          double phi0, double phi1);

/* The same integral by 16-point Gauss-Legendre on panels refined until the integrand's nearest
 * complex singularity lies outside the Bernstein ellipse of radius 4 of every panel (error below
 * ~1e-19 per panel relative to the integrand's scale) and no panel is wider than pi/4.
 * Returns NAN if the refinement limit is hit (x on the circle itself). */
double pn_ref_arc_contour_gl(pn_vec3 x, pn_vec3 n, pn_vec3 c, pn_vec3 u, pn_vec3 v, double r,
                             double phi0, double phi1);

/* Nodes and weights of the n-point Gauss-Legendre rule on [-1, 1] (n <= 64), by Newton's
 * iteration on the Legendre recurrence. */
void pn_ref_gauss_legendre(int n, double *node, double *weight);

/* The orthonormal frame (u, v) of a disk whose unit normal is m, with u x v = m exactly as the
 * arcs above expect. */
void pn_ref_disk_frame(pn_vec3 m, pn_vec3 *u, pn_vec3 *v);

/* E/L from an unoccluded uniform Lambertian disk (centre c, radius r, unit normal m on the side
 * facing x, i.e. m.(x - c) > 0): the disk is cut by the receiver's horizon into a circular
 * segment (arc + chord) when it straddles it. */
double pn_ref_disk_irradiance(pn_vec3 x, pn_vec3 n, pn_vec3 c, pn_vec3 m, double r);

#endif
