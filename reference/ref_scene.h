/* ref_scene.h - exact irradiance at a point of a scene, and the reference value of a pixel.
 *
 * Every light is summed emitter primitive by emitter primitive (a mesh light triangle by
 * triangle); everything else in the scene, other lights included, occludes. An occluder is left
 * out when its plane passes through the receiver (within 1e-10 of the scene size: seen edge-on
 * it hides nothing; this is what excludes the receiver's own surface and surfaces it lies on),
 * or when it cannot reach the light's frustum (conservative culling). Supported occluders:
 * parallelograms, triangles, mesh triangles, disks parallel to the light, and spheres wholly in
 * front of the light (then the region of directions is solved in the stereographic plane,
 * pn_vis_directions) for polygon and sphere lights. Refused (PN_EXIT_BAD_INPUT), never
 * approximated, when they can reach the frustum: a disk tilted against the light (its shadow is
 * an ellipse), a sphere occluding a disk light or crossing the light's plane, spheres together
 * with disk occluders. Isotropic emission has a closed form for planar polygons only (without
 * sphere occluders); isotropic disks and spheres are refused when the scene is opened. */
#ifndef PN_REF_SCENE_H
#define PN_REF_SCENE_H

#include <stdint.h>

#include "penumbra/geometry/camera.h"
#include "pn_visibility.h"
#include "penumbra/scene/scene.h"
#include "penumbra/geometry/world.h"

typedef struct pn_ref_scene {
    const pn_scene *scene;
    pn_world *world;
    const pn_prim *prims;
    size_t nprims;
    double tol;   /* 1e-10 x the scene size */
    /* Per primitive, the primitives that can ever occlude it when it emits (those reaching in
     * front of its emitting side(s)): cand[cand_off[k] .. cand_off[k+1]). Coplanar pieces of a
     * flat mesh light never occlude each other and are left out once, not per point. */
    size_t *cand_off, *cand;
    int vis_flags; /* PN_VIS_EXACT: the fully exact pipeline (tests) */
} pn_ref_scene;

typedef struct pn_ref_stats {
    uint64_t points;     /* receiver points evaluated */
    uint64_t closed;     /* emitter evaluations done by the unoccluded closed form */
    uint64_t umbra;      /* ... found fully hidden */
    uint64_t boolean;    /* ... that needed the exact Boolean operations */
} pn_ref_stats;

/* Per-process scratch space (occluder list, visibility result) and counters. */
typedef struct pn_ref_work {
    pn_vis_occluder *occ;
    size_t cap;
    pn_vis_dir_region *dirs; /* sphere occluders (caps), then polygons, for pn_vis_directions */
    size_t dcap;
    pn_vis_result vis;
    pn_ref_stats stats;
    /* Sum over every emitter evaluated of its unoccluded irradiance, summed over channels: with
     * the visible E this gives a pixel's visible fraction (reference --visible-fraction). */
    double unoccluded;
} pn_ref_work;

/* Builds the ray-query world and checks what can be checked up front (isotropic curved
 * lights). Keeps a pointer to scene. */
int pn_ref_scene_init(pn_ref_scene *rs, const pn_scene *scene, pn_error *err);
void pn_ref_scene_free(pn_ref_scene *rs);
void pn_ref_work_free(pn_ref_work *w);

/* Irradiance at x for receiver normal n (unit), per light: E[3 l + c] for light l, channel c
 * (radiance x E/L). Primitive `skip` (-1: none) is never an occluder. */
int pn_ref_irradiance(const pn_ref_scene *rs, pn_vec3 x, pn_vec3 n, int32_t skip, double *E,
                      pn_ref_work *w, pn_error *err);

/* The reference value of pixel (i, j): the camera ray through its centre; rho/pi E at the first
 * hit on a shape (normal facing the camera), a light's emission where a light is seen. E is
 * scratch of 3 x nlights doubles. */
int pn_ref_pixel(const pn_ref_scene *rs, const pn_camera_frame *cam, int i, int j, double rgb[3],
                 double *E, pn_ref_work *w, pn_error *err);
/* The same, and *emitter = whether the camera sees a light there. */
int pn_ref_pixel_seen(const pn_ref_scene *rs, const pn_camera_frame *cam, int i, int j, double rgb[3],
                      double *E, bool *emitter, pn_ref_work *w, pn_error *err);

#endif
