/* bvh.h - bounding volume hierarchy over axis-aligned boxes, built by binned SAH
 * (Wald 2007, "On fast construction of SAH-based bounding volume hierarchies").
 *
 * The builder knows only boxes; the caller owns the primitives and traverses the flat node
 * array itself, so the traversal loop can call the right intersection routine inline. */
#ifndef PN_BVH_H
#define PN_BVH_H

#include <stddef.h>
#include <stdint.h>

#include "penumbra/util/error.h"
#include "penumbra/util/vec.h"

typedef struct pn_bvh_node {
    pn_vec3 lo, hi;
    /* Interior: count == 0, children at `offset` (left) and `offset` + 1 (right).
     * Leaf: prims order[offset .. offset+count). */
    uint32_t offset;
    uint32_t count;
} pn_bvh_node;

typedef struct pn_bvh {
    pn_bvh_node *nodes;
    size_t nnodes;
    uint32_t *order; /* primitive indices in leaf order */
    size_t nprims;
    int depth;
} pn_bvh;

/* Builds over n boxes (lo[i], hi[i]). max_leaf: most primitives per leaf. */
int pn_bvh_build(pn_bvh *bvh, const pn_vec3 *lo, const pn_vec3 *hi, size_t n, int max_leaf, pn_error *err);
void pn_bvh_free(pn_bvh *bvh);

static inline double pn_min_d(double a, double b) { return a < b ? a : b; }
static inline double pn_max_d(double a, double b) { return a > b ? a : b; }

/* Slab test of a ray with precomputed reciprocal direction against a node's box; true when the
 * box is entered at some t in [tmin, tmax]. Plain compares instead of fmin/fmax: those are
 * library calls here (NaN rules), and this is the inner loop of every BVH query. A NaN slab
 * value (a ray parallel to a face and starting in its plane: 0 * inf) drops out of the
 * comparisons, which keeps the box (conservative). */
static inline int pn_bvh_node_hit(const pn_bvh_node *nd, pn_vec3 org, pn_vec3 inv, double tmin, double tmax) {
    double tx0 = (nd->lo.x - org.x) * inv.x, tx1 = (nd->hi.x - org.x) * inv.x;
    double ty0 = (nd->lo.y - org.y) * inv.y, ty1 = (nd->hi.y - org.y) * inv.y;
    double tz0 = (nd->lo.z - org.z) * inv.z, tz1 = (nd->hi.z - org.z) * inv.z;
    double t0 = pn_max_d(pn_max_d(pn_min_d(tx0, tx1), pn_min_d(ty0, ty1)), pn_max_d(pn_min_d(tz0, tz1), tmin));
    double t1 = pn_min_d(pn_min_d(pn_max_d(tx0, tx1), pn_max_d(ty0, ty1)), pn_min_d(pn_max_d(tz0, tz1), tmax));
    /* Robustness: widen the exit by 2 ulp-ish (Ize 2013) so a ray grazing a flat box is kept. */
    return t0 <= t1 * (1.0 + 4.5e-16) + 1e-300;
}

#endif
