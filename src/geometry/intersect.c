/* intersect.c - the out-of-line intersection routines: spheres, and the bounds of every primitive
 * (see intersect.h). */
#include "geometry/intersect.h"

double pn_intersect_sphere(const pn_prim *pr, pn_vec3 org, pn_vec3 dir, double tmin, double tmax) {
    /* Robust quadratic (Haines et al., Ray Tracing Gems ch. 7): the discriminant from the
     * distance of the centre to the ray avoids the cancellation of b^2 - 4ac for far spheres. */
    pn_vec3 f = pn_sub(org, pr->p);
    double a = pn_dot(dir, dir);
    double b = -pn_dot(f, dir); /* half of -b in the usual notation */
    pn_vec3 l = pn_madd(f, dir, b / a); /* f minus its projection on dir */
    double disc = pr->r * pr->r - pn_length2(l);
    if (disc < 0.0) return INFINITY;
    double c = pn_dot(f, f) - pr->r * pr->r;
    if (fabs(c) <= 2.0 * pr->r * pr->eps) {
        /* The ray starts on the surface: roots 0 and 2b/a; only the second is a hit. */
        double t = 2.0 * b / a;
        return (t > tmin && t < tmax) ? t : INFINITY;
    }
    double q = b + copysign(sqrt(a * disc), b);
    double t0 = c / q, t1 = q / a;
    if (q == 0.0) t0 = t1 = 0.0;
    if (t0 > t1) { double s = t0; t0 = t1; t1 = s; }
    if (t0 > tmin && t0 < tmax) return t0;
    if (t1 > tmin && t1 < tmax) return t1;
    return INFINITY;
}

void pn_prim_bounds(const pn_prim *p, pn_vec3 *lo, pn_vec3 *hi) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: {
        pn_vec3 c1 = pn_add(p->p, p->a), c2 = pn_add(p->p, p->b), c3 = pn_add(c1, p->b);
        *lo = pn_vmin(pn_vmin(p->p, c1), pn_vmin(c2, c3));
        *hi = pn_vmax(pn_vmax(p->p, c1), pn_vmax(c2, c3));
        break;
    }
    case PN_PRIM_TRIANGLE: {
        pn_vec3 c1 = pn_add(p->p, p->a), c2 = pn_add(p->p, p->b);
        *lo = pn_vmin(p->p, pn_vmin(c1, c2));
        *hi = pn_vmax(p->p, pn_vmax(c1, c2));
        break;
    }
    case PN_PRIM_DISK: {
        /* Exact box of a disk: half-extent along axis k is r * sqrt(1 - n_k^2). */
        pn_vec3 e = pn_v3(p->r * sqrt(fmax(0.0, 1.0 - p->n.x * p->n.x)),
                          p->r * sqrt(fmax(0.0, 1.0 - p->n.y * p->n.y)),
                          p->r * sqrt(fmax(0.0, 1.0 - p->n.z * p->n.z)));
        *lo = pn_sub(p->p, e);
        *hi = pn_add(p->p, e);
        break;
    }
    case PN_PRIM_SPHERE: {
        pn_vec3 e = pn_v3(p->r, p->r, p->r);
        *lo = pn_sub(p->p, e);
        *hi = pn_add(p->p, e);
        break;
    }
    }
}
