/* eye_rows.c - first hits of a row of camera rays at once, vectorised over the row (see
 * eye_rows.h). */
#include "geometry/eye_rows.h"

#include <math.h>

#include "geometry/intersect.h"
#include "penumbra/util/simd.h"

/* One planar primitive of kind 0 (parallelogram), 1 (triangle) or 2 (disk), a compile-time
 * constant, against the row, then world.c's "t < best" update. The test is intersect.h's
 * pn_plane_hit and inside test with tmin 0 and tmax the ray's best so far, written without
 * branches (GCC does not if-convert the inline routines' early returns): every condition is
 * the same comparison, negated the same way (NaN-safe), so the decisions and t are the same. */
static inline __attribute__((always_inline)) void planar_row(const pn_prim *p, int n, const double *restrict ox,
                                                             const double *restrict oy, const double *restrict oz,
                                                             const double *restrict dx, const double *restrict dy,
                                                             const double *restrict dz, double *restrict best,
                                                             int32_t *restrict hit, const int kind) {
    const int32_t id = p->id;
    const pn_vec3 pp = p->p, pn = p->n, ua = p->ua, va = p->va;
    const double eps = p->eps, r2 = p->r * p->r;
    for (int k = 0; k < n; ++k) {
        pn_vec3 o = pn_v3(ox[k], oy[k], oz[k]), d = pn_v3(dx[k], dy[k], dz[k]);
        double b = best[k];
        double denom = pn_dot(pn, d);
        double num = pn_dot(pn, pn_sub(pp, o));
        double t = num / denom;
        int plane = (t > 0.0) & (t < b) & !(fabs(num) <= eps) & !(fabs(num - b * denom) <= eps);
        pn_vec3 q = pn_sub(pn_madd(o, d, t), pp);
        int inside;
        if (kind == 2) {
            inside = pn_length2(q) <= r2;
        } else {
            double u = pn_dot(q, ua), v = pn_dot(q, va);
            inside = kind == 0 ? (u >= 0.0) & (u <= 1.0) & (v >= 0.0) & (v <= 1.0)
                               : (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0);
        }
        /* t < b holds for every hit (the plane test demands it): world.c's update. */
        int take = plane & inside;
        best[k] = take ? t : b;
        hit[k] = take ? id : hit[k];
    }
}

PN_VECTOR_CLONES bool pn_eye_row_intersect(const pn_world *w, int n, const double *ox, const double *oy,
                                           const double *oz, const double *dx, const double *dy, const double *dz,
                                           double *t, int32_t *prim) {
    if (pn_world_uses_bvh(w)) return false;
    for (int k = 0; k < n; ++k) t[k] = INFINITY, prim[k] = -1;
    const pn_prim *prims = pn_world_prims(w);
    size_t np = pn_world_prim_count(w);
    for (size_t i = 0; i < np; ++i) {
        const pn_prim *p = &prims[i];
        if (!p->visible_to_camera) continue; /* camera rays skip them; no primitive is skipped by id */
        switch (p->type) {
        case PN_PRIM_PARALLELOGRAM: planar_row(p, n, ox, oy, oz, dx, dy, dz, t, prim, 0); break;
        case PN_PRIM_TRIANGLE: planar_row(p, n, ox, oy, oz, dx, dy, dz, t, prim, 1); break;
        case PN_PRIM_DISK: planar_row(p, n, ox, oy, oz, dx, dy, dz, t, prim, 2); break;
        case PN_PRIM_SPHERE:
            for (int k = 0; k < n; ++k) {
                double s = pn_intersect_sphere(p, pn_v3(ox[k], oy[k], oz[k]), pn_v3(dx[k], dy[k], dz[k]), 0.0, t[k]);
                if (s < t[k]) t[k] = s, prim[k] = p->id;
            }
            break;
        }
    }
    return true;
}

/* The row's rays for a camera of one type, a compile-time constant in a local copy of the
 * frame: pn_camera_ray's type test is then known, and the loop has no branch. The orthographic
 * loop vectorises; the perspective one does not (the square root's errno path is a branch
 * without -fno-math-errno), which costs no more than the calls it replaces. */
static inline __attribute__((always_inline)) void row_rays(pn_camera_frame fr, const pn_camera_type type, int n,
                                                           const double *restrict px, const double *restrict py,
                                                           double *restrict ox, double *restrict oy,
                                                           double *restrict oz, double *restrict dx,
                                                           double *restrict dy, double *restrict dz) {
    fr.type = type;
    for (int k = 0; k < n; ++k) {
        pn_vec3 o, d;
        pn_camera_ray(&fr, px[k], py[k], &o, &d);
        ox[k] = o.x, oy[k] = o.y, oz[k] = o.z, dx[k] = d.x, dy[k] = d.y, dz[k] = d.z;
    }
}

PN_VECTOR_CLONES void pn_eye_row_rays(const pn_camera_frame *f, int n, const double *px, const double *py,
                                      double *ox, double *oy, double *oz, double *dx, double *dy, double *dz) {
    if (f->type == PN_CAMERA_ORTHOGRAPHIC) row_rays(*f, PN_CAMERA_ORTHOGRAPHIC, n, px, py, ox, oy, oz, dx, dy, dz);
    else row_rays(*f, PN_CAMERA_PERSPECTIVE, n, px, py, ox, oy, oz, dx, dy, dz);
}
