/* render_memory.c - what a render will need before it allocates it: the scene, its primitives,
 * the ray-query structures (render.h, pn_render_memory_world). */
#include <stdint.h>

#include "penumbra/render/render.h"
#include "geometry/bvh.h"
#include "penumbra/geometry/world.h"

#define MEM_EMBREE_PER_PRIM ((uint64_t)128) /* measured 88 B + margin: docs/hardening.md */
#define MEM_BVH_MIN 9     /* world.c: a BVH (first hits) from 9 primitives on, unless brute force */
#define MEM_AUTO_EMBREE 49 /* world.c: AUTO takes Embree from 49 primitives on (where built) */

uint64_t pn_render_scene_prims(const pn_scene *sc, uint64_t *mesh_bytes) {
    uint64_t n = 0, bytes = 0;
    for (int pass = 0; pass < 2; ++pass) {
        size_t count = pass ? sc->nlights : sc->nshapes;
        for (size_t i = 0; i < count; ++i) {
            const pn_geometry *g = pass ? &sc->lights[i].geom : &sc->shapes[i].geom;
            if (g->type != PN_SHAPE_MESH) {
                ++n;
                continue;
            }
            n += g->u.mesh.ntriangles;
            bytes += (uint64_t)g->u.mesh.npositions * sizeof(pn_vec3) +
                     (uint64_t)g->u.mesh.ntriangles * sizeof *g->u.mesh.indices;
        }
    }
    if (mesh_bytes) *mesh_bytes = bytes;
    return n;
}

void pn_render_memory_world(const pn_scene *sc, pn_visibility vis, pn_mem_estimate *m) {
    uint64_t mesh_bytes, n = pn_render_scene_prims(sc, &mesh_bytes);
    pn_mem_add(m, "scene", mesh_bytes + sc->nshapes * sizeof(pn_shape) + sc->nlights * sizeof(pn_light));
    bool bvh = vis != PN_VIS_BRUTE_FORCE && (vis == PN_VIS_BVH || n >= MEM_BVH_MIN);
    /* the prims, their bounds while the BVH is built, and the leaf-ordered copy it traverses */
    pn_mem_add(m, "primitives", n * (sizeof(pn_prim) + 2 * sizeof(pn_vec3) + (bvh ? sizeof(pn_prim) : 0)));
    if (bvh) pn_mem_add(m, "BVH", 2 * n * sizeof(pn_bvh_node) + n * (sizeof(pn_vec3) + sizeof(uint32_t)));
    /* AUTO: counted as if Embree were built (an upper bound for builds without it) */
    if (vis == PN_VIS_EMBREE || (vis == PN_VIS_AUTO && n >= MEM_AUTO_EMBREE))
        pn_mem_add(m, "Embree", n * MEM_EMBREE_PER_PRIM);
}
