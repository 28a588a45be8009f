#include "shadow_block.h"

#include <math.h>

#include "intersect.h"
#include "simd.h"

/* One planar occluder against the block, for one kind (0 parallelogram, 1 triangle, 2 disk) as a
 * compile-time constant, so each instance is a straight loop that the compiler vectorises. */
static inline __attribute__((always_inline)) void planar_block_kind(const pn_prim *p, int32_t idx, pn_vec3 x,
                                                                    const pn_segment_block *restrict b,
                                                                    unsigned char *restrict blocked, const int kind) {
    double num = pn_dot(p->n, pn_sub(p->p, x)); /* n.(p - x): the same for every segment */
    if (fabs(num) <= p->eps) return;            /* x lies in its plane: it blocks nothing */
    const double nx = p->n.x, ny = p->n.y, nz = p->n.z, eps = p->eps;
    const double ox = x.x - p->p.x, oy = x.y - p->p.y, oz = x.z - p->p.z;
    const double ax = p->ua.x, ay = p->ua.y, az = p->ua.z, bx = p->va.x, by = p->va.y, bz = p->va.z;
    const double r2 = p->r * p->r;
    const int n = b->n; /* a local: blocked (a char pointer) could otherwise alias b->n */
    for (int j = 0; j < n; ++j) {
        double dx = b->yx[j] - x.x, dy = b->yy[j] - x.y, dz = b->yz[j] - x.z;
        double denom = nx * dx + ny * dy + nz * dz;
        double t = num / denom;
        double qx = ox + t * dx, qy = oy + t * dy, qz = oz + t * dz;
        double u = qx * ax + qy * ay + qz * az, v = qx * bx + qy * by + qz * bz;
        int inside;
        if (kind == 0) inside = (u >= 0.0) & (u <= 1.0) & (v >= 0.0) & (v <= 1.0);
        else if (kind == 1) inside = (u >= 0.0) & (v >= 0.0) & (u + v <= 1.0);
        else inside = qx * qx + qy * qy + qz * qz <= r2;
        int hit = (t > 0.0) & (t < 1.0) & (fabs(num - denom) > eps) & inside & (b->target[j] != idx);
        blocked[j] |= (unsigned char)hit;
    }
}

static inline __attribute__((always_inline)) void planar_block(const pn_prim *p, int32_t idx, pn_vec3 x, const pn_segment_block *b, unsigned char *blocked) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: planar_block_kind(p, idx, x, b, blocked, 0); break;
    case PN_PRIM_TRIANGLE: planar_block_kind(p, idx, x, b, blocked, 1); break;
    default: planar_block_kind(p, idx, x, b, blocked, 2); break;
    }
}

PN_VECTOR_CLONES void pn_occluded_block(const pn_world *w, pn_vec3 x, int32_t self, const pn_segment_block *b,
                                        unsigned char *blocked) {
    if (pn_world_visibility(w) != PN_VIS_BRUTE_FORCE) {
        pn_world_occluded_segments(w, x, self, b->n, b->yx, b->yy, b->yz, b->target, b->g, blocked);
        return;
    }
    for (int j = 0; j < b->n; ++j) blocked[j] = 0;
    const pn_prim *prims = pn_world_prims(w);
    size_t np = pn_world_prim_count(w);
    for (size_t i = 0; i < np; ++i) {
        if ((int32_t)i == self || (int32_t)i == b->common_target) continue;
        const pn_prim *p = &prims[i];
        if (p->type != PN_PRIM_SPHERE) {
            planar_block(p, (int32_t)i, x, b, blocked);
            continue;
        }
        for (int j = 0; j < b->n; ++j) {
            if (blocked[j] || b->g[j] == 0.0 || b->target[j] == (int32_t)i) continue;
            pn_vec3 d = pn_sub(pn_v3(b->yx[j], b->yy[j], b->yz[j]), x);
            blocked[j] = pn_intersect_sphere(p, x, d, 0.0, 1.0) < 1.0;
        }
    }
}
