/* world.c - flattening a scene into primitives and the first-hit and shadow-segment queries over
 * them (see world.h). */
#include "penumbra/geometry/world.h"

#include <stdlib.h>
#include <string.h>

#include "geometry/bvh.h"
#include "geometry/intersect.h"
#include "geometry/visibility_embree.h"

/* Below this many primitives a flat loop beats the BVH for one ray (no box tests, no stack). */
#define PN_BRUTE_FORCE_MAX 8
/* AUTO: up to this many primitives the vectorised block test of shadow_block.c beats Embree;
 * beyond it Embree (or, without Embree, our BVH). Measured 2026-12-14 on the soft-shadow scene
 * with its occluder replaced by N small triangles (256x256, 64 area rays, 1 thread, M samples per
 * CPU-second, best of 3 under load ~5): N+2 = 34 prims: brute force 58, Embree 43, BVH 20;
 * 50: 42 / 44 / 26; 66: 33 / 44 / 27; 130: 18 / 40 / 24. Crossover at ~50. */
#define PN_AUTO_BRUTE_FORCE_MAX 48
#define PN_STACK_MAX 128

struct pn_world {
    pn_prim *prims;
    size_t nprims;
    pn_bvh bvh;
    pn_prim *leaf_prims; /* copies of prims in BVH leaf order: each leaf reads contiguous memory */
    bool use_bvh;      /* first-hit queries through the BVH (else a flat loop) */
    pn_visibility vis; /* the shadow-segment back-end */
    pn_embree *embree; /* when vis is PN_VIS_EMBREE */
    double scale;
};

/* The CLI / JSON names, indexed by pn_visibility. */
static const char *const visibility_names[] = {"auto", "brute-force", "bvh", "embree"};
#define VIS_COUNT (int)(sizeof visibility_names / sizeof visibility_names[0])

int pn_visibility_parse(const char *s, pn_visibility *out) {
    for (int i = 0; i < VIS_COUNT; ++i)
        if (strcmp(s, visibility_names[i]) == 0) return *out = (pn_visibility)i, 0;
    return -1;
}

const char *pn_visibility_name(pn_visibility v) {
    return (int)v >= 0 && (int)v < VIS_COUNT ? visibility_names[v] : "auto";
}

static void prim_from_geometry(pn_prim *out, const pn_geometry *g, size_t tri) {
    switch (g->type) {
    case PN_SHAPE_PARALLELOGRAM:
        out->type = PN_PRIM_PARALLELOGRAM;
        out->p = g->u.parallelogram.origin;
        out->a = g->u.parallelogram.edge1;
        out->b = g->u.parallelogram.edge2;
        break;
    case PN_SHAPE_TRIANGLE:
        out->type = PN_PRIM_TRIANGLE;
        out->p = g->u.triangle.v[0];
        out->a = pn_sub(g->u.triangle.v[1], g->u.triangle.v[0]);
        out->b = pn_sub(g->u.triangle.v[2], g->u.triangle.v[0]);
        break;
    case PN_SHAPE_MESH: {
        const uint32_t *ix = g->u.mesh.indices[tri];
        const pn_vec3 *pos = g->u.mesh.positions;
        out->type = PN_PRIM_TRIANGLE;
        out->p = pos[ix[0]];
        out->a = pn_sub(pos[ix[1]], pos[ix[0]]);
        out->b = pn_sub(pos[ix[2]], pos[ix[0]]);
        break;
    }
    case PN_SHAPE_DISK:
        out->type = PN_PRIM_DISK;
        out->p = g->u.disk.center;
        out->n = pn_normalize(g->u.disk.normal);
        out->r = g->u.disk.radius;
        out->area = PN_PI * out->r * out->r;
        return;
    case PN_SHAPE_SPHERE:
        out->type = PN_PRIM_SPHERE;
        out->p = g->u.sphere.center;
        out->r = g->u.sphere.radius;
        out->area = 4.0 * PN_PI * out->r * out->r;
        return;
    }
    pn_vec3 c = pn_cross(out->a, out->b);
    double len = pn_length(c);
    out->n = pn_scale(c, 1.0 / len);
    out->area = out->type == PN_PRIM_TRIANGLE ? 0.5 * len : len;
    /* (q x b).n / |a x b| = q.(b x n) / |a x b|, and likewise for t. */
    out->ua = pn_scale(pn_cross(out->b, out->n), 1.0 / len);
    out->va = pn_scale(pn_cross(out->n, out->a), 1.0 / len);
}

static size_t geometry_prim_count(const pn_geometry *g) {
    return g->type == PN_SHAPE_MESH ? g->u.mesh.ntriangles : 1;
}

static void add_geometry(pn_world *w, const pn_geometry *g, int32_t shape, int32_t light, bool visible) {
    size_t n = geometry_prim_count(g);
    for (size_t t = 0; t < n; ++t) {
        pn_prim *p = &w->prims[w->nprims++];
        memset(p, 0, sizeof *p);
        prim_from_geometry(p, g, t);
        p->shape = shape;
        p->light = light;
        p->tri = g->type == PN_SHAPE_MESH ? (int32_t)t : -1;
        p->visible_to_camera = visible;
        p->id = (int32_t)(w->nprims - 1);
    }
}

int pn_world_build(const pn_scene *scene, pn_world **out, pn_error *err) {
    return pn_world_build_ex(scene, PN_VIS_AUTO, out, err);
}

/* n primitives (at least one), 64-byte aligned: a record's first 128 bytes, all that the planar
 * tests read, are then two cache lines (world.h). */
static pn_prim *prim_array(size_t n) {
    size_t bytes = (n ? n : 1) * sizeof(pn_prim);
    return aligned_alloc(64, (bytes + 63) / 64 * 64);
}

int pn_world_build_ex(const pn_scene *scene, pn_visibility vis, pn_world **out, pn_error *err) {
    *out = NULL;
    if (vis == PN_VIS_EMBREE && !pn_embree_available())
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "--visibility embree: this build has no Embree back-end");
    size_t total = 0;
    for (size_t i = 0; i < scene->nshapes; ++i) total += geometry_prim_count(&scene->shapes[i].geom);
    for (size_t i = 0; i < scene->nlights; ++i) total += geometry_prim_count(&scene->lights[i].geom);
    if (total > PN_MAX_PRIMITIVES)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: scene has %zu primitives, limit %d",
                            scene->path ? scene->path : "scene", total, PN_MAX_PRIMITIVES);
    pn_world *w = calloc(1, sizeof *w);
    if (!w || !(w->prims = prim_array(total))) {
        free(w);
        return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu primitives", total);
    }
    for (size_t i = 0; i < scene->nshapes; ++i)
        add_geometry(w, &scene->shapes[i].geom, (int32_t)i, -1, scene->shapes[i].visible_to_camera);
    for (size_t i = 0; i < scene->nlights; ++i)
        add_geometry(w, &scene->lights[i].geom, -1, (int32_t)i, scene->lights[i].visible_to_camera);

    pn_vec3 *lo = malloc((total ? total : 1) * sizeof *lo), *hi = malloc((total ? total : 1) * sizeof *hi);
    if (!lo || !hi) {
        free(lo), free(hi), pn_world_free(w);
        return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu primitive bounds", total);
    }
    pn_vec3 slo = pn_v3(INFINITY, INFINITY, INFINITY), shi = pn_v3(-INFINITY, -INFINITY, -INFINITY);
    for (size_t i = 0; i < total; ++i) {
        pn_prim_bounds(&w->prims[i], &lo[i], &hi[i]);
        slo = pn_vmin(slo, lo[i]);
        shi = pn_vmax(shi, hi[i]);
    }
    w->scale = total ? pn_length(pn_sub(shi, slo)) : 1.0;
    /* Rounding in n.(p - org) is ~1e-16 of the coordinates' magnitude; 1e-12 of the scene's
     * extent (and of its distance from the origin) is far above that and far below any
     * meaningful gap. */
    double far = fmax(pn_length(slo), pn_length(shi));
    for (size_t i = 0; i < total; ++i) w->prims[i].eps = 1e-12 * (w->scale + (isfinite(far) ? far : 0.0));
    /* First-hit queries (camera rays, directional sampling) always use our exact BVH beyond a
     * handful of primitives; "brute-force" means brute force for every query. */
    w->use_bvh = vis == PN_VIS_BRUTE_FORCE ? false : vis == PN_VIS_BVH || total > PN_BRUTE_FORCE_MAX;
    if (vis == PN_VIS_AUTO)
        vis = total <= PN_AUTO_BRUTE_FORCE_MAX ? PN_VIS_BRUTE_FORCE : pn_embree_available() ? PN_VIS_EMBREE : PN_VIS_BVH;
    w->vis = vis;
    int rc = vis == PN_VIS_EMBREE ? pn_embree_build(w->prims, total, &w->embree, err) : 0;
    if (rc) {
        free(lo), free(hi), pn_world_free(w);
        return -1;
    }
    if (w->use_bvh) rc = pn_bvh_build(&w->bvh, lo, hi, total, 2, err);
    free(lo);
    free(hi);
    if (rc || (w->use_bvh && !(w->leaf_prims = prim_array(total)))) {
        if (!rc) pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu primitives", total);
        pn_world_free(w);
        return -1;
    }
    if (w->use_bvh)
        for (size_t i = 0; i < total; ++i) w->leaf_prims[i] = w->prims[w->bvh.order[i]];
    *out = w;
    return 0;
}

void pn_world_free(pn_world *w) {
    if (!w) return;
    pn_embree_free(w->embree);
    pn_bvh_free(&w->bvh);
    free(w->leaf_prims);
    free(w->prims);
    free(w);
}

size_t pn_world_prim_count(const pn_world *w) { return w->nprims; }
const pn_prim *pn_world_prims(const pn_world *w) { return w->prims; }
double pn_world_scale(const pn_world *w) { return w->scale; }
bool pn_world_uses_bvh(const pn_world *w) { return w->use_bvh; }
pn_visibility pn_world_visibility(const pn_world *w) { return w->vis; }

static inline pn_vec3 safe_inverse(pn_vec3 d) {
    /* 1/0 = inf is what the slab test wants; -0 gives -inf, also right. */
    return pn_v3(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
}

/* One ray query, nearest hit or any hit: the primitives skip0 and skip1 are left out, and camera
 * rays leave out those not visible to the camera. */
typedef struct ray_query {
    pn_vec3 org, dir;
    double tmin, best; /* best: tmax, shrinking to the nearest hit found */
    int32_t skip0, skip1, hit;
    bool camera_ray, any_hit;
} ray_query;

/* Tests prims[0..n) (ids from p->id); true when an any-hit query is done. */
static inline bool scan_prims(const pn_prim *prims, size_t n, ray_query *q) {
    for (size_t k = 0; k < n; ++k) {
        const pn_prim *p = &prims[k];
        if (p->id == q->skip0 || p->id == q->skip1 || (q->camera_ray && !p->visible_to_camera)) continue;
        double t = pn_intersect_prim(p, q->org, q->dir, q->tmin, q->best);
        if (t < q->best) {
            q->best = t, q->hit = p->id;
            if (q->any_hit) return true;
        }
    }
    return false;
}

/* The one traversal of our BVH (or the flat loop in a small scene), shared by first-hit and
 * shadow queries; any_hit is a constant at each call site, so each use compiles to its own loop. */
static inline void world_query(const pn_world *w, ray_query *q) {
    if (!w->use_bvh) {
        scan_prims(w->prims, w->nprims, q);
        return;
    }
    pn_vec3 inv = safe_inverse(q->dir);
    uint32_t stack[PN_STACK_MAX];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const pn_bvh_node *nd = &w->bvh.nodes[stack[--sp]];
        if (!pn_bvh_node_hit(nd, q->org, inv, q->tmin, q->best)) continue;
        if (nd->count == 0) {
            stack[sp++] = nd->offset + 1;
            stack[sp++] = nd->offset;
        } else if (scan_prims(&w->leaf_prims[nd->offset], nd->count, q)) {
            return;
        }
    }
}

bool pn_world_intersect(const pn_world *w, pn_vec3 org, pn_vec3 dir, double tmin, double tmax,
                        int32_t skip, bool camera_ray, pn_hit *hit) {
    ray_query q = {org, dir, tmin, tmax, skip, skip, -1, camera_ray, false};
    world_query(w, &q);
    if (q.hit < 0) return false;
    hit->t = q.best;
    hit->prim = q.hit;
    hit->p = pn_madd(org, dir, q.best);
    hit->n = pn_prim_normal(&w->prims[q.hit], hit->p);
    return true;
}

static bool occluded_exact(const pn_world *w, pn_vec3 org, pn_vec3 to, int32_t skip0, int32_t skip1) {
    ray_query q = {org, pn_sub(to, org), 0.0, 1.0, skip0, skip1, -1, false, true};
    world_query(w, &q);
    return q.hit >= 0;
}

bool pn_world_occluded(const pn_world *w, pn_vec3 org, pn_vec3 to, int32_t skip0, int32_t skip1) {
    if (w->embree) {
        double g = 1.0;
        unsigned char blocked;
        pn_embree_occluded_segments(w->embree, org, skip0, 1, &to.x, &to.y, &to.z, &skip1, &g, &blocked);
        return blocked;
    }
    return occluded_exact(w, org, to, skip0, skip1);
}

void pn_world_occluded_segments(const pn_world *w, pn_vec3 org, int32_t self, int n, const double *yx,
                                const double *yy, const double *yz, const int32_t *target, const double *g,
                                unsigned char *blocked) {
    if (w->embree) {
        pn_embree_occluded_segments(w->embree, org, self, n, yx, yy, yz, target, g, blocked);
        return;
    }
    for (int j = 0; j < n; ++j)
        blocked[j] = g[j] != 0.0 && occluded_exact(w, org, pn_v3(yx[j], yy[j], yz[j]), self, target[j]);
}
