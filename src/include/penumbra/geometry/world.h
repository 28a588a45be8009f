/* world.h - the scene flattened into primitives for ray queries.
 *
 * Every shape and every light becomes one or more primitives (a mesh: one per triangle). First-hit
 * queries serve camera rays and directional light sampling; segment queries serve shadow rays.
 * No ray is offset by an epsilon. Shadow rays exclude the primitives at both ends by index, and a
 * planar primitive whose plane contains the start or the end of a segment is not a blocker (a
 * segment meets such a plane only at that end point): so there is no self-intersection acne,
 * also on neighbouring mesh triangles, and no light leak where an occluder touches a receiver
 * (a point 1e-11 scene units from a wall's foot is still shadowed by it). */
#ifndef PN_WORLD_H
#define PN_WORLD_H

#include <stdbool.h>
#include <stdint.h>

#include "penumbra/scene/scene.h"

typedef enum pn_prim_type { PN_PRIM_PARALLELOGRAM, PN_PRIM_TRIANGLE, PN_PRIM_DISK, PN_PRIM_SPHERE } pn_prim_type;

/* A primitive in ready-to-intersect form. */
typedef struct pn_prim {
    pn_prim_type type;
    int32_t shape; /* index into scene.shapes, or -1 */
    int32_t light; /* index into scene.lights, or -1 */
    int32_t tri;   /* triangle index within a mesh, or -1 */
    int32_t id;    /* its own index in pn_world_prims */
    bool visible_to_camera;
    /* Field order: what the triangle and parallelogram tests read (type, p, n, ua, va, eps) comes
     * first, in 128 bytes: two cache lines of the 64-byte aligned arrays (world.c), not three; in
     * a 100k-triangle scene the records of an exact test are mostly cache misses. */
    /* parallelogram: p = origin, a = edge1, b = edge2; triangle: p = v0, a = v1 - v0, b = v2 - v0;
     * disk: p = centre, n = unit normal, r = radius; sphere: p = centre, r = radius */
    pn_vec3 p;
    pn_vec3 n;      /* unit geometric normal (front side) for planar primitives */
    /* Planar primitives: the dual basis of (a, b) in the plane, so a point q = p + s a + t b has
     * s = (q - p).ua and t = (q - p).va: the inside test costs two dot products, no division. */
    pn_vec3 ua, va;
    /* Distance below which a point counts as lying on the primitive's plane (sphere: surface):
     * a segment that starts or ends there cannot be blocked by it (see intersect.h). */
    double eps;
    pn_vec3 a, b;
    double r;
    double area;
} pn_prim;

typedef struct pn_hit {
    double t;
    pn_vec3 p;   /* hit point */
    pn_vec3 n;   /* unit geometric normal of the primitive's front side (not flipped) */
    int32_t prim;
} pn_hit;

typedef struct pn_world pn_world;

/* Visibility back-end for shadow-segment queries. AUTO chooses per scene: brute force
 * (shadow_block.c's vectorised block test) up to 48 primitives, beyond that Embree (our BVH in a
 * build without Embree): measured crossover ~50 primitives; on the 99,840-triangle benchmark
 * Embree is about 2x faster than our BVH (README's table). Every back-end decides in double with
 * the same rules; Embree's only documented deviation is visibility_embree.h's float misses. */
typedef enum pn_visibility { PN_VIS_AUTO, PN_VIS_BRUTE_FORCE, PN_VIS_BVH, PN_VIS_EMBREE } pn_visibility;
/* Parses "auto", "brute-force", "bvh", "embree"; returns -1 for anything else. */
int pn_visibility_parse(const char *s, pn_visibility *out);
const char *pn_visibility_name(pn_visibility v);

int pn_world_build(const pn_scene *scene, pn_world **out, pn_error *err); /* PN_VIS_AUTO */
int pn_world_build_ex(const pn_scene *scene, pn_visibility vis, pn_world **out, pn_error *err);
/* The back-end in use (never PN_VIS_AUTO). */
pn_visibility pn_world_visibility(const pn_world *w);
void pn_world_free(pn_world *w);

size_t pn_world_prim_count(const pn_world *w);
const pn_prim *pn_world_prims(const pn_world *w);
/* True when first-hit queries (and exact segment queries) go through our BVH; false for small
 * scenes (<= 8 primitives) and --visibility brute-force, tested by a flat loop. */
bool pn_world_uses_bvh(const pn_world *w);
/* Scene scale: the diagonal of the bounding box of all primitives (for relative tolerances). */
double pn_world_scale(const pn_world *w);

/* Nearest hit with t in (tmin, tmax) (tmin 0 for rays leaving a surface), skipping primitive `skip` (-1: none); camera rays also skip
 * primitives with visible_to_camera false. Returns false when nothing is hit. */
bool pn_world_intersect(const pn_world *w, pn_vec3 org, pn_vec3 dir, double tmin, double tmax,
                        int32_t skip, bool camera_ray, pn_hit *hit);

/* True when the open segment org + t*(to-org), t in (0, 1), is blocked by a primitive other
 * than skip0 and skip1 (-1: none). Through Embree when that is the back-end, else our BVH or
 * the flat loop. */
bool pn_world_occluded(const pn_world *w, pn_vec3 org, pn_vec3 to, int32_t skip0, int32_t skip1);

/* Many segments from one origin (a block of shadow rays of one shading point, structure of
 * arrays): blocked[j] = 1 when segment org -> y[j] is blocked by a primitive other than self and
 * target[j]; segments with g[j] == 0 are not tested (blocked[j] = 0). Back-end queries (BVH
 * one segment at a time, Embree in rtcOccluded16 packets); shadow_block.h handles brute-force
 * scenes itself. Thread-safe. */
void pn_world_occluded_segments(const pn_world *w, pn_vec3 org, int32_t self, int n, const double *yx,
                                const double *yy, const double *yz, const int32_t *target, const double *g,
                                unsigned char *blocked);

#endif
