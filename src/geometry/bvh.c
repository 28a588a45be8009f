/* bvh.c - bounding volume hierarchy: binned-SAH build over boxes into a flat node array (see
 * bvh.h). */
#include "geometry/bvh.h"

#include <stdlib.h>
#include <string.h>

#define NBINS 16

typedef struct build_ctx {
    const pn_vec3 *lo, *hi;
    pn_vec3 *centroid;
    uint32_t *order;
    pn_bvh_node *nodes;
    size_t nnodes, cap;
    int max_leaf, depth;
} build_ctx;

static double box_area(pn_vec3 lo, pn_vec3 hi) {
    pn_vec3 d = pn_sub(hi, lo);
    if (d.x < 0) return 0.0;
    return 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x);
}

static void node_bounds(build_ctx *c, uint32_t begin, uint32_t end, pn_vec3 *lo, pn_vec3 *hi,
                        pn_vec3 *clo, pn_vec3 *chi) {
    *lo = *clo = pn_v3(INFINITY, INFINITY, INFINITY);
    *hi = *chi = pn_v3(-INFINITY, -INFINITY, -INFINITY);
    for (uint32_t i = begin; i < end; ++i) {
        uint32_t p = c->order[i];
        *lo = pn_vmin(*lo, c->lo[p]);
        *hi = pn_vmax(*hi, c->hi[p]);
        *clo = pn_vmin(*clo, c->centroid[p]);
        *chi = pn_vmax(*chi, c->centroid[p]);
    }
}

static void build(build_ctx *c, uint32_t node, uint32_t begin, uint32_t end, int depth) {
    pn_vec3 lo, hi, clo, chi;
    node_bounds(c, begin, end, &lo, &hi, &clo, &chi);
    pn_bvh_node *nd = &c->nodes[node];
    nd->lo = lo;
    nd->hi = hi;
    if (depth > c->depth) c->depth = depth;
    uint32_t n = end - begin;
    if (n <= (uint32_t)c->max_leaf) {
        nd->offset = begin;
        nd->count = n;
        return;
    }
    /* Split axis: the widest extent of the centroids. */
    pn_vec3 ext = pn_sub(chi, clo);
    int axis = (ext.x >= ext.y && ext.x >= ext.z) ? 0 : (ext.y >= ext.z ? 1 : 2);
    double cmin = pn_v3_get(clo, axis), cext = pn_v3_get(ext, axis);
    uint32_t mid = begin;
    int best = -1;
    /* Past depth 48 split by count only: SAH splits can be lopsided, and the count split keeps
     * the recursion (and the traversal stack) bounded by 48 + log2(n). */
    if (cext > 0.0 && depth < 48) {
        int count[NBINS] = {0};
        pn_vec3 blo[NBINS], bhi[NBINS];
        for (int b = 0; b < NBINS; ++b) {
            blo[b] = pn_v3(INFINITY, INFINITY, INFINITY);
            bhi[b] = pn_v3(-INFINITY, -INFINITY, -INFINITY);
        }
        double scale = NBINS / cext;
        for (uint32_t i = begin; i < end; ++i) {
            uint32_t p = c->order[i];
            int b = (int)((pn_v3_get(c->centroid[p], axis) - cmin) * scale);
            if (b >= NBINS) b = NBINS - 1;
            count[b]++;
            blo[b] = pn_vmin(blo[b], c->lo[p]);
            bhi[b] = pn_vmax(bhi[b], c->hi[p]);
        }
        /* Sweep: cost of splitting after bin b = A_left N_left + A_right N_right. */
        double right_area[NBINS];
        int right_count[NBINS];
        pn_vec3 rlo = pn_v3(INFINITY, INFINITY, INFINITY), rhi = pn_v3(-INFINITY, -INFINITY, -INFINITY);
        int rc = 0;
        for (int b = NBINS - 1; b > 0; --b) {
            rlo = pn_vmin(rlo, blo[b]);
            rhi = pn_vmax(rhi, bhi[b]);
            rc += count[b];
            right_area[b] = box_area(rlo, rhi);
            right_count[b] = rc;
        }
        pn_vec3 llo = pn_v3(INFINITY, INFINITY, INFINITY), lhi = pn_v3(-INFINITY, -INFINITY, -INFINITY);
        int lc = 0;
        double best_cost = INFINITY;
        for (int b = 0; b < NBINS - 1; ++b) {
            llo = pn_vmin(llo, blo[b]);
            lhi = pn_vmax(lhi, bhi[b]);
            lc += count[b];
            if (lc == 0 || right_count[b + 1] == 0) continue;
            double cost = box_area(llo, lhi) * lc + right_area[b + 1] * right_count[b + 1];
            if (cost < best_cost) {
                best_cost = cost;
                best = b;
            }
        }
        /* Traversal costs about one primitive test: a small node stays a leaf when no split
         * pays for the extra box test. */
        double leaf_cost = box_area(lo, hi) * n;
        if (best >= 0 && n <= 4u * (uint32_t)c->max_leaf && best_cost + box_area(lo, hi) >= leaf_cost) {
            nd->offset = begin;
            nd->count = n;
            return;
        }
        if (best >= 0) {
            uint32_t i = begin, j = end;
            while (i < j) {
                uint32_t p = c->order[i];
                int b = (int)((pn_v3_get(c->centroid[p], axis) - cmin) * scale);
                if (b >= NBINS) b = NBINS - 1;
                if (b <= best) {
                    ++i;
                } else {
                    --j;
                    c->order[i] = c->order[j];
                    c->order[j] = p;
                }
            }
            mid = i;
        }
    }
    /* All centroids equal, or no bin boundary separates them: split by count, which halves n
     * and so bounds the depth by log2(n). */
    if (mid == begin || mid == end) mid = begin + n / 2;
    uint32_t left = (uint32_t)c->nnodes++;
    uint32_t right = (uint32_t)c->nnodes++;
    /* Children are allocated as a pair: left = offset, right = offset + 1. */
    nd = &c->nodes[node];
    nd->offset = left;
    nd->count = 0;
    build(c, left, begin, mid, depth + 1);
    build(c, right, mid, end, depth + 1);
}

int pn_bvh_build(pn_bvh *bvh, const pn_vec3 *lo, const pn_vec3 *hi, size_t n, int max_leaf, pn_error *err) {
    memset(bvh, 0, sizeof *bvh);
    if (n == 0) return 0;
    if (n > 0x7fffffffu) return pn_error_set(err, PN_EXIT_BAD_INPUT, "too many primitives for the BVH: %zu", n);
    build_ctx c = {lo, hi, NULL, NULL, NULL, 0, 2 * n, max_leaf < 1 ? 1 : max_leaf, 0};
    c.centroid = malloc(n * sizeof *c.centroid);
    c.order = malloc(n * sizeof *c.order);
    c.nodes = malloc(c.cap * sizeof *c.nodes);
    if (!c.centroid || !c.order || !c.nodes) {
        free(c.centroid), free(c.order), free(c.nodes);
        return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory building the BVH over %zu primitives", n);
    }
    for (size_t i = 0; i < n; ++i) {
        c.centroid[i] = pn_scale(pn_add(lo[i], hi[i]), 0.5);
        c.order[i] = (uint32_t)i;
    }
    c.nnodes = 1;
    build(&c, 0, 0, (uint32_t)n, 1);
    free(c.centroid);
    bvh->nodes = c.nodes;
    bvh->nnodes = c.nnodes;
    bvh->order = c.order;
    bvh->nprims = n;
    bvh->depth = c.depth;
    return 0;
}

void pn_bvh_free(pn_bvh *bvh) {
    free(bvh->nodes);
    free(bvh->order);
    memset(bvh, 0, sizeof *bvh);
}
