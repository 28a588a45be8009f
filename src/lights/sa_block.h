/* sa_block.h - solid-angle sampling of a block of directions at once.
 *
 * The scalar samplers (spherical_rect.c, spherical_triangle.c) cost ~0.3 us per sample: six
 * divisions, five square roots and libm's sin/cos, none of which vectorise behind a call. Here a
 * prepared light (pn_sa_light, solid-angle branch) maps n pattern points to n directions and
 * points in structure-of-arrays loops the compiler vectorises (simd.h clones), with
 * pn_sa_sincos (sa_math.h) for the trigonometry. Supported: spherical rectangles (Urena et al.
 * 2013), spherical triangles (Arvo 1995), and the first attempt of the disk's rejection from its
 * bounding spherical rectangle; and the area branch (the tiny / near-plane fallback, or the switch
 * of pn_sa_switch_to_area) of triangles (Heitz's map) and parallelograms, with the exact area
 * density in solid angle, dist^2 / (area |cos_y|). The map is the scalar one, computed with these
 * deviations:
 *   - sin/cos by pn_sa_sincos instead of libm (<= 2^-52 absolute apart);
 *   - triangle: Arvo's half-angle phi/2 = atan2(Y, X) (spherical_triangle.h) is never formed:
 *     sin and cos of it are Y / |(X, Y)| and X / |(X, Y)|, and the clamp phi/2 <= half arc a-c
 *     is the sign test sin(phi/2 - H) = cos H sin(phi/2) - sin H cos(phi/2) > 0, with
 *     sin H = |c - a| / 2, cos H = |c + a| / 2 (identities, not approximations), so no acos or
 *     atan2 is needed at all;
 *   - rectangle: the point is o + (xu - x0) ex + (yv - y0) ey and the direction comes from the
 *     frame coordinates (xu, yv, z0) directly (one square root for both w and the distance).
 * Lanes the closed forms cannot serve exactly are done by the scalar code (so their result is the
 * scalar one): rectangle lanes whose condition estimate asks for spherical_rect.c's Newton step
 * (x near the plane beside the rectangle), and disk lanes whose first attempt is rejected (they
 * continue the scalar rejection loop: pn_sa_light_sample with the caller's rng).
 *
 * Why the density is still exactly 1/Omega (the pdf the samplers and pn_sa_light_pdf report):
 * the map u -> w is the composition of the exact inverse CDFs with trigonometric values perturbed
 * by e(a) <= 2^-52. Such a map is F^-1(u + d(u)) for a perturbation d of the same order, whose
 * density is the exact one times 1 / (1 + d'(u)); the polynomial kernels are smooth inside each
 * quadrant piece, so d' is of the order of e (1e-15 relative), and at the piece boundaries (every
 * pi/4 of the angle) d may jump by ~1e-16, which folds or leaves a gap on a set of u of measure
 * ~1e-16. The map stays a bijection up to those sets and its Jacobian is the exact one to ~1e-15
 * relative: the same order as libm's own rounding in the scalar code (correctly rounded sin and
 * cos are also step functions of the angle). The chi-square tests of every configuration
 * (test_solid_angle_block) and the scalar-vs-block comparison (points within 1e-9 relative of
 * the light's size) check it. */
#ifndef PN_SA_BLOCK_H
#define PN_SA_BLOCK_H

#include <stdbool.h>

#include "penumbra/lights/solid_angle.h"

/* Whether pn_sa_sample_block can sample this prepared light (solid-angle branch of a triangle,
 * a rectangle, or a disk; area branch of a triangle or a parallelogram). */
bool pn_sa_block_supported(const pn_sa_light *L);

/* Directions of n pattern points (ux[j], uy[j]) in [0,1)^2 through the prepared light L
 * (pn_sa_block_supported): unit direction w, point y on the light and distance |y - x| per lane,
 * each with solid-angle density pdf[j] (1 / L->omega, or the disk's exact mixture density);
 * pdf[j] = 0 for a lane with no sample. rng: the disk's source of extra uniforms for lanes whose
 * first attempt is rejected (as in pn_sa_light_sample; NULL: keyed by u); it is called with
 * rng[j] when not NULL (one stream per lane). Returns the lanes done by the scalar code. */
int pn_sa_sample_block(const pn_sa_light *L, int n, const double *ux, const double *uy, pn_rng *rng,
                       double *wx, double *wy, double *wz, double *yx, double *yy, double *yz, double *dist,
                       double *pdf);

#endif
