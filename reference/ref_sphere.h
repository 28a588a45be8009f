/* ref_sphere.h - the unoccluded sphere light (Snyder 1996, MSR-TR-96-11) and its equivalent disk
 * (docs/reference.md "Method").
 *
 * A uniform Lambertian sphere seen from x radiates exactly like its silhouette ("right") disk:
 * the disk in the plane perpendicular to x -> centre at distance d cos^2(sigma) from x, radius
 * R cos(sigma), sin(sigma) = R/d. Occluded sphere lights use that disk and the disk machinery. */
#ifndef PN_REF_SPHERE_H
#define PN_REF_SPHERE_H

#include "penumbra/util/vec.h"

/* E/L at x (normal n) from a sphere (centre c, radius R), x outside it; NAN when inside. */
double pn_ref_sphere_irradiance(pn_vec3 x, pn_vec3 n, pn_vec3 c, double R);

/* The equivalent disk seen from x: centre, unit normal pointing at x, radius. Returns -1 when x
 * is not strictly outside the sphere. */
int pn_ref_sphere_disk(pn_vec3 x, pn_vec3 c, double R, pn_vec3 *dc, pn_vec3 *dm, double *dr);

#endif
