/* ref_emitter.h - one emitting primitive as seen from one receiver point.
 *
 * Sets up the light's plane frame for the visibility module (e1 x e2 toward x, so that its
 * counter-clockwise loops are counter-clockwise as seen from x), gives the unoccluded closed
 * form, a conservative test of whether an occluder can reach the light's frustum at all, and the
 * integral of a visible region returned by pn_vis_visible. Sphere lights are replaced by their
 * equivalent disk (ref_sphere.h) except in the unoccluded closed form, which is Snyder's. */
#ifndef PN_REF_EMITTER_H
#define PN_REF_EMITTER_H

#include <stdbool.h>

#include "pn_visibility.h"
#include "penumbra/geometry/world.h"

typedef enum pn_ref_kind { PN_REF_POLYGON, PN_REF_DISK, PN_REF_SPHERE } pn_ref_kind;

typedef struct pn_ref_view {
    pn_ref_kind kind;
    bool isotropic;     /* no emitter cosine (planar polygons only) */
    pn_vis_light vis;   /* frame and region */
    pn_vec3 m;          /* unit normal of the light plane, toward x */
    double hx;          /* height of x above the light plane (> 0) */
    pn_vec3 u, v;       /* disks (and conformal polygon frames): orthonormal axes, u x v = m */
    double radius;      /* disk radius (equivalent disk for a sphere) */
    pn_vec3 sphere_c;   /* sphere lights: the sphere itself, for Snyder */
    double sphere_r;
    pn_vec3 outline[4]; /* the light inside this convex outline (disk: circumscribed square) */
    int noutline;
} pn_ref_view;

/* Prepares the view of `light` from x. Returns true when the light can send light to x at all
 * (false: behind a one-sided light, x in its plane, x inside a sphere light). */
bool pn_ref_view_init(pn_ref_view *view, const pn_prim *light, bool two_sided, bool isotropic, pn_vec3 x);

/* Switches a polygon view to an orthonormal frame (needed when a disk occluder's circular shadow
 * must stay a circle in (s, t)). */
void pn_ref_view_conformal(pn_ref_view *view);

/* E/L of the whole light (clipped to the horizon), in closed form, in double. */
double pn_ref_view_unoccluded(const pn_ref_view *view, pn_vec3 x, pn_vec3 n);

/* False when no point of the convex set spanned by pts[0..n-1] can lie between x and the light:
 * all behind the light plane, all at or beyond x's level, or all outside one side of the
 * frustum x -> outline. Conservative by a relative margin `tol`; true otherwise. */
bool pn_ref_view_may_block(const pn_ref_view *view, pn_vec3 x, const pn_vec3 *pts, int n, double tol);
/* The same for a ball (sphere occluder, or a disk's bounding ball). */
bool pn_ref_view_may_block_ball(const pn_ref_view *view, pn_vec3 x, pn_vec3 c, double r, double tol);

/* E/L of the visible region: the sum of the contour terms of its edges. */
double pn_ref_view_integrate(const pn_ref_view *view, pn_vec3 x, pn_vec3 n, const pn_vis_result *res);

#endif
