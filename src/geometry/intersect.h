/* intersect.h - ray / primitive intersection, one routine per primitive type.
 *
 * All routines take a ray org + t*dir (dir need not be unit length) and return the ray
 * parameter of the nearest hit in (tmin, tmax), or INFINITY for a miss. Double precision;
 * edges are inclusive, so a ray through a shared edge of two triangles hits one of them (no
 * cracks between mesh triangles). Inline: they sit in the shadow-ray loop. */
#ifndef PN_INTERSECT_H
#define PN_INTERSECT_H

#include "penumbra/geometry/world.h"

/* Plane of a planar primitive: hit parameter of org + t dir with the plane through p with unit
 * normal n, or INFINITY when the ray is parallel, t is outside (tmin, tmax), or the ray starts
 * (or, for a finite tmax, ends) within eps of the plane: such a ray meets the plane only at that
 * end, so it is not blocked there. This replaces the usual epsilon offset of ray origins. */
static inline double pn_plane_hit(pn_vec3 p, pn_vec3 n, double eps, pn_vec3 org, pn_vec3 dir, double tmin,
                                  double tmax) {
    double denom = pn_dot(n, dir);
    double num = pn_dot(n, pn_sub(p, org)); /* signed distance of org to the plane */
    double t = num / denom;                 /* +-inf or NaN when parallel: rejected below */
    if (!(t > tmin && t < tmax) || fabs(num) <= eps || fabs(num - tmax * denom) <= eps) return INFINITY;
    return t;
}

static inline double pn_intersect_parallelogram(const pn_prim *pr, pn_vec3 org, pn_vec3 dir, double tmin, double tmax) {
    double t = pn_plane_hit(pr->p, pr->n, pr->eps, org, dir, tmin, tmax);
    if (t == INFINITY) return t;
    pn_vec3 q = pn_sub(pn_madd(org, dir, t), pr->p);
    double u = pn_dot(q, pr->ua), v = pn_dot(q, pr->va);
    return (u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0) ? t : INFINITY;
}

static inline double pn_intersect_triangle(const pn_prim *pr, pn_vec3 org, pn_vec3 dir, double tmin, double tmax) {
    double t = pn_plane_hit(pr->p, pr->n, pr->eps, org, dir, tmin, tmax);
    if (t == INFINITY) return t;
    pn_vec3 q = pn_sub(pn_madd(org, dir, t), pr->p);
    double u = pn_dot(q, pr->ua), v = pn_dot(q, pr->va);
    return (u >= 0.0 && v >= 0.0 && u + v <= 1.0) ? t : INFINITY;
}

static inline double pn_intersect_disk(const pn_prim *pr, pn_vec3 org, pn_vec3 dir, double tmin, double tmax) {
    double t = pn_plane_hit(pr->p, pr->n, pr->eps, org, dir, tmin, tmax);
    if (t == INFINITY) return t;
    pn_vec3 q = pn_sub(pn_madd(org, dir, t), pr->p);
    return pn_length2(q) <= pr->r * pr->r ? t : INFINITY;
}

double pn_intersect_sphere(const pn_prim *pr, pn_vec3 org, pn_vec3 dir, double tmin, double tmax);

static inline double pn_intersect_prim(const pn_prim *p, pn_vec3 org, pn_vec3 dir, double tmin, double tmax) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: return pn_intersect_parallelogram(p, org, dir, tmin, tmax);
    case PN_PRIM_TRIANGLE: return pn_intersect_triangle(p, org, dir, tmin, tmax);
    case PN_PRIM_DISK: return pn_intersect_disk(p, org, dir, tmin, tmax);
    case PN_PRIM_SPHERE: return pn_intersect_sphere(p, org, dir, tmin, tmax);
    }
    return INFINITY;
}

/* Unit geometric normal of the primitive's front side at point q on it. */
static inline pn_vec3 pn_prim_normal(const pn_prim *p, pn_vec3 q) {
    if (p->type == PN_PRIM_SPHERE) return pn_normalize(pn_sub(q, p->p));
    return p->n;
}

/* Axis-aligned bounds of a primitive. */
void pn_prim_bounds(const pn_prim *p, pn_vec3 *lo, pn_vec3 *hi);

#endif
