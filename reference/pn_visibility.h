/* pn_visibility.h - the exactly visible part of one light from one receiver point (C API of
 * the CGAL code in vis_*.cpp; docs/reference.md "Method" and "Exactness").
 *
 * The light lives in its own plane, P(s, t) = o + s e1 + t e2 (e1 x e2 facing x). Its region in
 * (s, t) is a convex polygon (a parallelogram is the unit square, a triangle the unit triangle:
 * exact) or the unit disk (then e1 = r u, e2 = r v with u, v orthonormal). For the receiver x with
 * normal n the module
 *   1. clips the region to the horizon {n.(P - x) >= 0},
 *   2. clips every occluder to the slab between x's level and the light plane and to the frustum
 *      of a slightly enlarged light, and projects it centrally from x onto the light plane
 *      (homogeneous coordinates: the projection is linear, so clipping there is clipping in 3D),
 *   3. computes visible = clipped light minus the union of the shadows with CGAL's Boolean set
 *      operations in an exact kernel (Epeck; circle-segment traits when a disk is involved).
 * Steps 1-2 run in double (the hybrid path, default) or in exact rationals (PN_VIS_EXACT, the
 * fully exact pipeline the hybrid is tested against). Early outs decided with exact predicates on
 * the very coordinates the Boolean would see (shadow disjoint from the light: dropped; shadow
 * containing the light: umbra) give the same answer as the Boolean, only sooner.
 *
 * Result: PN_VIS_FULL when nothing casts a shadow on the clipped light (the caller integrates the
 * unoccluded light in closed form), PN_VIS_EMPTY when nothing is visible, else the boundary of
 * the visible region as directed edges (outer loops counter-clockwise, holes clockwise, in
 * (s, t)): segments and circular arcs, integrated by the caller. */
#ifndef PN_VISIBILITY_H
#define PN_VISIBILITY_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" { /* error.h and vec.h are C headers */
#endif

#include "penumbra/util/error.h"
#include "penumbra/util/vec.h"

typedef enum pn_vis_region { PN_VIS_REGION_POLYGON, PN_VIS_REGION_DISK } pn_vis_region;

#define PN_VIS_MAX_LIGHT_VERTS 4

typedef struct pn_vis_light {
    pn_vis_region region;
    pn_vec3 o, e1, e2;   /* P(s,t) = o + s e1 + t e2; e1 x e2 points to x's side */
    int nverts;          /* polygon: vertices in (s,t), counter-clockwise */
    double st[PN_VIS_MAX_LIGHT_VERTS][2];
} pn_vis_light;

typedef enum pn_vis_occ_type { PN_VIS_OCC_POLYGON, PN_VIS_OCC_DISK } pn_vis_occ_type;

/* A planar convex occluder: a polygon (3 or 4 vertices), or a disk whose plane is parallel to the
 * light's (its shadow is then a circle; the caller refuses other disks). */
typedef struct pn_vis_occluder {
    pn_vis_occ_type type;
    int nverts;
    pn_vec3 v[4];
    pn_vec3 center; /* disk */
    double radius;
} pn_vis_occluder;

typedef struct pn_vis_edge {
    int arc;             /* 0: segment p0 -> p1; 1: arc about c of radius r from phi0 to phi1 */
    double p0[2], p1[2]; /* endpoints in (s,t), in traversal order */
    double c[2], r;      /* arc: centre and radius in (s,t) */
    double phi0, phi1;   /* arc: angles of p0 and p1 about c; phi1 - phi0 is the signed sweep */
    double line[3];      /* segment: its supporting line a s + b t + c = 0 */
    double opd, omd;     /* arc: 1 + D and 1 - D, D = |c|^2 - r^2, rounded from exact values
                          * (D cancels badly in double for large circles) */
} pn_vis_edge;

typedef enum pn_vis_status { PN_VIS_FULL, PN_VIS_EMPTY, PN_VIS_EDGES } pn_vis_status;

typedef struct pn_vis_result {
    pn_vis_status status;
    pn_vis_edge *edges; /* malloc'ed, reused across calls */
    size_t nedges, cap;
    size_t nshadows;    /* shadows that reached the Boolean (statistics) */
} pn_vis_result;

enum { PN_VIS_EXACT = 1 };

/* Computes the visible region. x must lie strictly on the side e1 x e2 points to. Returns 0, or
 * -1 with err set (PN_EXIT_RUNTIME: allocation or a CGAL failure). */
int pn_vis_visible(const pn_vis_light *light, pn_vec3 x, pn_vec3 n, const pn_vis_occluder *occ,
                   size_t nocc, int flags, pn_vis_result *out, pn_error *err);

void pn_vis_result_free(pn_vis_result *r);

/* ---- Directions: the engine for sphere occluders -------------------------------------------
 *
 * A sphere's shadow on a plane is a conic, but the set of directions it covers seen from x is a
 * spherical cap, and so is a sphere light; a convex polygon covers an intersection of
 * hemispheres (one per edge). Stereographic projection from -n (the nadir of the receiver) maps
 * the receiver's upper hemisphere onto the unit disk and every circle of directions onto a circle
 * or a line of the plane, with the cap or hemisphere onto its inside, its outside or a
 * half-plane. So lights, horizon and shadows are exact circle-segment regions there:
 *     visible = (light region) n (unit disk) minus the union of the occluder regions,
 * P = (d.t, d.b) / (1 + d.n), d = (2 P_x t + 2 P_y b + (1 - |P|^2) n) / (1 + |P|^2). Each edge of the
 * result lies on a circle of directions {d : N.d = k}, integrated by the caller in the contour
 * form, which depends only on directions. Occluder polygons must already be clipped to the part
 * between x and the light (the caller does that in double); caps must lie wholly in front of it.
 * The circles are always constructed in exact rationals from the double inputs (a great circle
 * seen nearly edge-on is a plane circle of huge radius, whose position rounding would spoil), so
 * `flags` has no effect here. */

typedef enum pn_vis_dir_type { PN_VIS_DIR_POLYGON, PN_VIS_DIR_CAP } pn_vis_dir_type;

#define PN_VIS_MAX_DIR_VERTS 12

typedef struct pn_vis_dir_region {
    pn_vis_dir_type type;
    int nverts;                       /* polygon: convex, 3D points, either orientation */
    pn_vec3 v[PN_VIS_MAX_DIR_VERTS];
    pn_vec3 axis;                     /* cap: unit axis ...                       */
    double cos_radius;                /* ... and the directions d with axis.d >= cos_radius */
} pn_vis_dir_region;

/* Visible region in the stereographic plane of the frame (t, b, n) (orthonormal, n the receiver
 * normal), as edges with their supporting circle (arc) or line (segment): outer loops
 * counter-clockwise in the plane. Status PN_VIS_EMPTY or PN_VIS_EDGES. */
int pn_vis_directions(pn_vec3 x, pn_vec3 t, pn_vec3 b, pn_vec3 n, const pn_vis_dir_region *light,
                      const pn_vis_dir_region *occ, size_t nocc, int flags, pn_vis_result *out, pn_error *err);

#ifdef __cplusplus
}
#endif

#endif
