/* test_visibility.c - every shadow-segment back-end (brute-force block kernel, BVH, Embree) against
 * the plain double loop over all primitives (pn_world_occluded on a brute-force world), on
 * segments chosen to break them: random, surface to surface (the exclusion and plane rules),
 * aimed within 1e-12..1e-3 of edges, grazing, and in contact; then whole renders, Embree vs BVH.
 * The brute-force kernel and the BVH must agree exactly. Embree may only miss (never invent) a
 * blocker, and only where its float traversal is documented to (visibility_embree.h): within the
 * fattening margin of an edge scaled by the grazing factor, or at a sharp vertex. Those misses
 * are counted and bounded. Fixed seeds: every outcome is deterministic (no false alarms). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "pn_skip.h"
#include "test_scene_util.h"

#include "penumbra/integrators/integrator.h"
#include "geometry/intersect.h"
#include "penumbra/render/render.h"
#include "penumbra/util/rng.h"
#include "geometry/shadow_block.h"
#include "geometry/visibility_embree.h"
#include "penumbra/geometry/world.h"

/* Embree's cases are skipped without it, and so is the test (pn_skip.h; a failure with CI=true). */
#define PN_EMBREE_PKG "Embree 3 (libembree-dev)"

static pn_scene load(const char *json) { return pn_test_scene(json); }

static size_t append(char *buf, size_t len, size_t cap, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(buf + len, cap - len, fmt, ap);
    va_end(ap);
    assert_true(k >= 0 && (size_t)k < cap - len);
    return len + (size_t)k;
}

/* The start of both test scenes' JSON: an orthographic camera over a 4 x 4 ground parallelogram,
 * one grey material, a film of film x film pixels; the shapes list is left open. */
static size_t scene_head(char *buf, size_t len, size_t cap, int film) {
    return append(buf, len, cap,
                 "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
                 "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":%d,\"height\":%d},"
                 "\"materials\":{\"m\":{\"albedo\":[0.5,0.5,0.5]}},\"shapes\":["
                 "{\"type\":\"parallelogram\",\"origin\":[-2,-2,0],\"edge1\":[4,0,0],\"edge2\":[0,4,0],\"material\":\"m\"},", film, film);
}

/* Every primitive type, standalone and in a closed mesh (an octahedron: interior edges), a wall
 * standing on the ground (contact), three kinds of light, and 40 small scattered shapes so that
 * some non-mesh primitives share an Embree geometry (only 31 get their own). */
static pn_scene test_scene(void) {
    size_t cap = 1 << 16, len = 0;
    char *j = malloc(cap);
    len = scene_head(j, len, cap, 24);
    len = append(j, len, cap,
                 "{\"type\":\"parallelogram\",\"origin\":[1,-1.5,0],\"edge1\":[0,1.2,0],\"edge2\":[0,0,0.8],\"material\":\"m\"},"
                 "{\"type\":\"parallelogram\",\"origin\":[-0.6,-0.4,1.0],\"edge1\":[0.5,0.1,0.05],\"edge2\":[-0.1,0.6,0.1],\"material\":\"m\"},"
                 "{\"type\":\"triangle\",\"vertices\":[[0.2,0.3,0.7],[0.9,0.4,0.9],[0.4,1.1,0.8]],\"material\":\"m\"},"
                 "{\"type\":\"disk\",\"center\":[-0.8,0.7,0.9],\"normal\":[0.2,-0.3,1],\"radius\":0.35,\"material\":\"m\"},"
                 "{\"type\":\"sphere\",\"center\":[0.5,-0.6,0.6],\"radius\":0.3,\"material\":\"m\"},"
                 "{\"type\":\"mesh\",\"positions\":[[-0.3,-1.2,0.5],[0.1,-1.2,0.5],[-0.1,-1.0,0.5],[-0.1,-1.4,0.5],"
                 "[-0.1,-1.2,0.8],[-0.1,-1.2,0.2]],\"indices\":[[0,2,4],[2,1,4],[1,3,4],[3,0,4],[2,0,5],[1,2,5],[3,1,5],[0,3,5]],"
                 "\"material\":\"m\"}");
    pn_rng rng = pn_rng_make(99);
    for (int i = 0; i < 40; ++i) {
        double cx = 3.2 * pn_rng_next(&rng) - 1.6, cy = 3.2 * pn_rng_next(&rng) - 1.6, cz = 0.3 + 1.2 * pn_rng_next(&rng);
        double s = 0.05 + 0.1 * pn_rng_next(&rng);
        if (i % 3 == 0)
            len = append(j, len, cap, ",{\"type\":\"triangle\",\"vertices\":[[%.17g,%.17g,%.17g],[%.17g,%.17g,%.17g],[%.17g,%.17g,%.17g]],\"material\":\"m\"}",
                         cx, cy, cz, cx + s, cy, cz + 0.3 * s, cx, cy + s, cz - 0.2 * s);
        else if (i % 3 == 1)
            len = append(j, len, cap, ",{\"type\":\"parallelogram\",\"origin\":[%.17g,%.17g,%.17g],\"edge1\":[%.17g,0,%.17g],\"edge2\":[0,%.17g,0],\"material\":\"m\"}",
                         cx, cy, cz, s, 0.4 * s, s);
        else
            len = append(j, len, cap, ",{\"type\":\"disk\",\"center\":[%.17g,%.17g,%.17g],\"normal\":[0.3,0.1,1],\"radius\":%.17g,\"material\":\"m\"}",
                         cx, cy, cz, 0.5 * s);
    }
    len = append(j, len, cap,
                 "],\"lights\":["
                 "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]},"
                 "{\"type\":\"disk\",\"center\":[1.5,1.5,1.6],\"normal\":[-0.4,-0.4,-1],\"radius\":0.3,\"radiance\":[5,5,5]},"
                 "{\"type\":\"sphere\",\"center\":[-1.5,1.4,1.5],\"radius\":0.2,\"radiance\":[5,5,5]}]}");
    pn_scene s = load(j);
    free(j);
    return s;
}

/* A uniformly random point on primitive p. */
static pn_vec3 point_on(const pn_prim *p, pn_rng *rng) {
    double u = pn_rng_next(rng), v = pn_rng_next(rng);
    switch (p->type) {
    case PN_PRIM_TRIANGLE:
        if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
        /* fall through */
    case PN_PRIM_PARALLELOGRAM: return pn_add(p->p, pn_add(pn_scale(p->a, u), pn_scale(p->b, v)));
    case PN_PRIM_DISK: {
        pn_vec3 t, b;
        pn_basis(p->n, &t, &b);
        double r = p->r * sqrt(u), phi = 2.0 * PN_PI * v;
        return pn_add(p->p, pn_add(pn_scale(t, r * cos(phi)), pn_scale(b, r * sin(phi))));
    }
    case PN_PRIM_SPHERE: {
        double z = 2.0 * u - 1.0, s = sqrt(fmax(0.0, 1.0 - z * z)), phi = 2.0 * PN_PI * v;
        return pn_madd(p->p, pn_v3(s * cos(phi), s * sin(phi), z), p->r);
    }
    }
    return p->p;
}

/* A point on the boundary of planar primitive p (a rim point for a disk), moved in its plane by
 * off (negative: inside, positive: outside) along the outward normal of that edge. */
static pn_vec3 near_edge(const pn_prim *p, double off, pn_rng *rng) {
    double u = pn_rng_next(rng);
    if (p->type == PN_PRIM_DISK) {
        pn_vec3 t, b;
        pn_basis(p->n, &t, &b);
        double phi = 2.0 * PN_PI * u;
        pn_vec3 dir = pn_add(pn_scale(t, cos(phi)), pn_scale(b, sin(phi)));
        return pn_madd(p->p, dir, p->r + off);
    }
    pn_vec3 v[4] = {p->p, pn_add(p->p, p->a), pn_add(p->p, p->b), pn_add(pn_add(p->p, p->a), p->b)};
    int nv = p->type == PN_PRIM_TRIANGLE ? 3 : 4;
    /* counter-clockwise order around n */
    pn_vec3 poly[4] = {v[0], v[1], nv == 3 ? v[2] : v[3], v[2]};
    int e = (int)(pn_rng_next(rng) * nv) % nv;
    pn_vec3 a = poly[e], b = poly[(e + 1) % nv];
    pn_vec3 out = pn_normalize(pn_cross(pn_sub(b, a), p->n));
    return pn_madd(pn_madd(a, pn_sub(b, a), u), out, off);
}

typedef struct counts {
    long tested, blocked;           /* segments tested, of which blocked in the reference */
    long brute_diff, bvh_diff;      /* must stay 0 */
    long embree_fp, embree_fn;      /* Embree invented / missed a blocker */
    long embree_fn_unexplained;     /* misses outside the documented float band: must stay 0 */
} counts;

/* Distance of q (in the plane of planar primitive p) to p's boundary. */
static double boundary_distance(const pn_prim *p, pn_vec3 q) {
    if (p->type == PN_PRIM_DISK) return fabs(p->r - pn_length(pn_sub(q, p->p)));
    pn_vec3 v[4];
    int nv = p->type == PN_PRIM_TRIANGLE ? 3 : 4;
    v[0] = p->p, v[1] = pn_add(p->p, p->a);
    if (nv == 3) v[2] = pn_add(p->p, p->b);
    else v[2] = pn_add(v[1], p->b), v[3] = pn_add(p->p, p->b);
    double best = INFINITY;
    for (int i = 0; i < nv; ++i) {
        pn_vec3 a = v[i], e = pn_sub(v[(i + 1) % nv], a);
        double s = fmin(1.0, fmax(0.0, pn_dot(pn_sub(q, a), e) / pn_dot(e, e)));
        best = fmin(best, pn_length(pn_sub(q, pn_madd(a, e, s))));
    }
    return best;
}

/* A miss Embree is allowed (visibility_embree.h): every primitive that blocks in double is a
 * triangle or parallelogram, and the segment either runs nearly in its plane (cos <= 1e-4, cos
 * between the segment and the plane normal: float cannot place the crossing; the misses
 * measured here all have cos < 3e-6) or crosses it within 8 x (margin / cos) of its boundary;
 * margin = 2^-17 x (far + diagonal). */
static bool explained_miss(const pn_world *w, double margin, pn_vec3 x, pn_vec3 y, int32_t self, int32_t target) {
    const pn_prim *prims = pn_world_prims(w);
    pn_vec3 d = pn_sub(y, x);
    for (size_t i = 0; i < pn_world_prim_count(w); ++i) {
        if ((int32_t)i == self || (int32_t)i == target) continue;
        const pn_prim *p = &prims[i];
        double t = pn_intersect_prim(p, x, d, 0.0, 1.0);
        if (!(t < 1.0)) continue;
        if (p->type != PN_PRIM_TRIANGLE && p->type != PN_PRIM_PARALLELOGRAM) return false;
        double c = fabs(pn_dot(p->n, d)) / pn_length(d);
        if (c > 1e-4 && boundary_distance(p, pn_madd(x, d, t)) * c > 8.0 * margin) return false;
    }
    return true;
}

/* One block: origin x on `self`, ends y[j] on target[j]; all back-ends against the reference. */
static void check_block(pn_world *ref, pn_world *const *w, int nw, double margin, pn_vec3 x, int32_t self,
                        const pn_segment_block *b, counts *c) {
    unsigned char expect[PN_BLOCK], got[PN_BLOCK];
    for (int j = 0; j < b->n; ++j)
        expect[j] = b->g[j] != 0.0 && pn_world_occluded(ref, x, pn_v3(b->yx[j], b->yy[j], b->yz[j]), self, b->target[j]);
    for (int k = 0; k < nw; ++k) {
        memset(got, 0xAA, sizeof got);
        pn_occluded_block(w[k], x, self, b, got);
        pn_visibility v = pn_world_visibility(w[k]);
        for (int j = 0; j < b->n; ++j) {
            /* Untested (g == 0) segments must come back unblocked from every back-end (world.h):
             * expect[j] is 0 for them. */
            if (got[j] == expect[j]) continue;
            if (v == PN_VIS_BRUTE_FORCE) c->brute_diff++;
            else if (v == PN_VIS_BVH) c->bvh_diff++;
            else if (got[j]) c->embree_fp++;
            else {
                c->embree_fn++;
                pn_vec3 y = pn_v3(b->yx[j], b->yy[j], b->yz[j]);
                if (!explained_miss(ref, margin, x, y, self, b->target[j])) {
                    c->embree_fn_unexplained++;
                    print_error("embree missed x=(%.17g,%.17g,%.17g) y=(%.17g,%.17g,%.17g) self %d target %d\n", x.x, x.y,
                                x.z, y.x, y.y, y.z, self, b->target[j]);
                }
            }
        }
    }
    for (int j = 0; j < b->n; ++j) c->tested += b->g[j] != 0.0, c->blocked += expect[j];
}

static void set_end(pn_segment_block *b, int j, pn_vec3 y, int32_t target) {
    b->yx[j] = y.x, b->yy[j] = y.y, b->yz[j] = y.z;
    b->target[j] = target;
    b->g[j] = 1.0;
}

static double log_uniform(pn_rng *rng, double lo, double hi) { return lo * pow(hi / lo, pn_rng_next(rng)); }

static void test_backends_agree(void **st) {
    (void)st;
    pn_scene s = test_scene();
    pn_error err = {0};
    pn_world *ref, *w[3];
    int nw = 0;
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_BRUTE_FORCE, &ref, &err), 0);
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_BRUTE_FORCE, &w[nw++], &err), 0);
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_BVH, &w[nw++], &err), 0);
    if (pn_skip_have(pn_embree_available(), "embree", PN_EMBREE_PKG)) assert_int_equal(pn_world_build_ex(&s, PN_VIS_EMBREE, &w[nw++], &err), 0);
    else if (!pn_embree_available()) assert_int_not_equal(pn_world_build_ex(&s, PN_VIS_EMBREE, &w[2], &err), 0);
    const pn_prim *prims = pn_world_prims(ref);
    int32_t np = (int32_t)pn_world_prim_count(ref);
    double far = 0.0;
    for (int32_t i = 0; i < np; ++i) {
        pn_vec3 lo, hi;
        pn_prim_bounds(&prims[i], &lo, &hi);
        far = fmax(far, fmax(pn_length(lo), pn_length(hi)));
    }
    double margin = ldexp(far + pn_world_scale(ref), -17);
    pn_rng rng = pn_rng_make(2026);
    counts c[5] = {{0}};
    for (int kind = 0; kind < 5; ++kind)
        for (int blk = 0; blk < 400; ++blk) {
            pn_segment_block b;
            b.n = PN_BLOCK;
            b.common_target = -1;
            int32_t self = -1;
            pn_vec3 x;
            if (kind == 0) { /* free points anywhere */
                x = pn_v3(5 * pn_rng_next(&rng) - 2.5, 5 * pn_rng_next(&rng) - 2.5, 3.5 * pn_rng_next(&rng) - 0.5);
                for (int j = 0; j < b.n; ++j)
                    set_end(&b, j, pn_v3(5 * pn_rng_next(&rng) - 2.5, 5 * pn_rng_next(&rng) - 2.5, 3.5 * pn_rng_next(&rng) - 0.5), -1);
            } else if (kind == 1) { /* surface to surface, ends excluded by index */
                self = (int32_t)(pn_rng_next(&rng) * np) % np;
                x = point_on(&prims[self], &rng);
                for (int j = 0; j < b.n; ++j) {
                    int32_t t = (int32_t)(pn_rng_next(&rng) * np) % np;
                    set_end(&b, j, point_on(&prims[t], &rng), t);
                }
            } else if (kind == 2) { /* aimed at edges, 1e-12 .. 1e-3 inside or outside */
                x = pn_v3(5 * pn_rng_next(&rng) - 2.5, 5 * pn_rng_next(&rng) - 2.5, 2.5 + pn_rng_next(&rng));
                for (int j = 0; j < b.n; ++j) {
                    int32_t k;
                    do k = (int32_t)(pn_rng_next(&rng) * np) % np;
                    while (prims[k].type == PN_PRIM_SPHERE);
                    double off = log_uniform(&rng, 1e-12, 1e-3) * (pn_rng_next(&rng) < 0.5 ? -1 : 1);
                    pn_vec3 q = near_edge(&prims[k], off, &rng);
                    set_end(&b, j, pn_madd(x, pn_sub(q, x), 1.0 + pn_rng_next(&rng)), -1);
                }
            } else if (kind == 3) { /* grazing: both ends within a sliver of a primitive's plane */
                int32_t k;
                do k = (int32_t)(pn_rng_next(&rng) * np) % np;
                while (prims[k].type == PN_PRIM_SPHERE);
                pn_vec3 c0 = point_on(&prims[k], &rng), t, bb;
                pn_basis(prims[k].n, &t, &bb);
                double h = log_uniform(&rng, 1e-9, 1e-1);
                x = pn_madd(pn_madd(c0, t, -0.8), prims[k].n, h);
                for (int j = 0; j < b.n; ++j) {
                    pn_vec3 y = pn_madd(pn_madd(c0, t, 0.8), bb, 0.4 * pn_rng_next(&rng) - 0.2);
                    set_end(&b, j, pn_madd(y, prims[k].n, -h * log_uniform(&rng, 0.1, 10)), -1);
                }
            } else { /* contact: on the ground 10^-k behind the wall (prim 1, foot at x = 1) */
                self = 0;
                double gap = pow(10.0, -(1 + blk % 11));
                x = pn_v3(1.0 + (blk % 2 ? gap : -gap), -1.5 + 1.2 * pn_rng_next(&rng), 0.0);
                for (int j = 0; j < b.n; ++j) {
                    int32_t t = np - 3; /* the square light */
                    set_end(&b, j, point_on(&prims[t], &rng), t);
                    if (j % 2 && x.x < 1.0) b.yx[j] += 2.5; /* beyond the wall, seen from its left */
                }
            }
            for (int j = 0; j < b.n; ++j)
                if (pn_rng_next(&rng) < 0.05) b.g[j] = 0.0; /* untested segments stay unblocked */
            check_block(ref, w, nw, margin, x, self, &b, &c[kind]);
        }
    const char *names[] = {"random", "surface-to-surface", "edge-aimed", "grazing", "contact"};
    for (int k = 0; k < 5; ++k) {
        print_message("%-18s %6ld segments, %6ld blocked; brute %ld bvh %ld differ; embree false +%ld -%ld (%ld unexplained)\n",
                      names[k], c[k].tested, c[k].blocked, c[k].brute_diff, c[k].bvh_diff, c[k].embree_fp, c[k].embree_fn,
                      c[k].embree_fn_unexplained);
        /* Each kind exercised both outcomes. */
        assert_true(c[k].blocked > c[k].tested / 50 && c[k].blocked < c[k].tested - c[k].tested / 50);
        assert_int_equal(c[k].brute_diff, 0);
        assert_int_equal(c[k].bvh_diff, 0);
        assert_int_equal(c[k].embree_fp, 0);
        assert_int_equal(c[k].embree_fn_unexplained, 0);
        /* Away from edges and grazing angles Embree is exact; at edges (1e-12 .. 1e-3) it missed
         * none here (bound 1 in 1000); of the grazing segments (half of them within 1e-4 of
         * parallel to the plane they cross) it missed 130 of 24317 (bound 1 in 100). */
        if (k == 0 || k == 1 || k == 4) assert_int_equal(c[k].embree_fn, 0);
        else assert_true(c[k].embree_fn * (k == 2 ? 1000 : 100) <= c[k].tested);
    }
    for (int k = 0; k < nw; ++k) pn_world_free(w[k]);
    pn_world_free(ref);
    pn_scene_free(&s);
}

static void render_with(pn_scene *s, pn_visibility v, pn_image *img) {
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build_ex(s, v, &w, &err), 0);
    assert_int_equal(pn_world_visibility(w), v);
    pn_integrator it;
    assert_int_equal(pn_integrator_init(&it, s, w, &s->render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err), 0);
    pn_render_stats rs;
    assert_int_equal(pn_render_image(&it, 2, true, img, &rs, &err), 0);
    pn_integrator_free(&it);
    pn_world_free(w);
}

/* Whole renders through Embree and through the BVH: bit-identical images (both decide in double;
 * a float miss of Embree would show as a differing pixel), on the test scene and the canonical
 * heavy mesh scene, area and solid-angle sampling. */
static void test_render_embree_matches_bvh(void **st) {
    (void)st;
    PN_REQUIRE(pn_embree_available(), "embree", PN_EMBREE_PKG);
    for (int scene = 0; scene < 2; ++scene)
        for (int k = 0; k < 2; ++k) {
            pn_scene s;
            if (scene == 0) {
                s = test_scene();
            } else {
                pn_error err = {0};
                if (pn_scene_load(PN_SOURCE_DIR "/scenes/bench_heavy.json", &s, &err)) {
                    print_error("%s\n", err.msg);
                    fail();
                }
            }
            s.film.width = s.film.height = 32;
            s.render.spp = 1, s.render.shadow_rays = 64;
            s.render.light_sampling = k ? PN_LS_SOLID_ANGLE : PN_LS_AREA;
            pn_image a, b;
            render_with(&s, PN_VIS_BVH, &a);
            render_with(&s, PN_VIS_EMBREE, &b);
            size_t n = pn_image_plane_floats(&a), differ = 0;
            double sum = 0.0;
            for (size_t p = 0; p < n; ++p) differ += a.rgb[p] != b.rgb[p] || a.var[p] != b.var[p], sum += a.rgb[p];
            if (differ) print_error("scene %d sampling %d: %zu of %zu values differ\n", scene, k, differ, n);
            assert_true(sum > 0.0);
            assert_int_equal(differ, 0);
            pn_image_free(&a);
            pn_image_free(&b);
            pn_scene_free(&s);
        }
}

/* A mesh of 2 x 30 x 30 triangles, tilted and bumpy (normals vary), with one row of slivers
 * (aspect ~20), over the ground, under a light: the scale of the heavy benchmark. */
static pn_scene certain_scene(void) {
    enum { G = 30 };
    size_t cap = 1 << 20, len = 0;
    char *j = malloc(cap);
    len = scene_head(j, len, cap, 8);
    len = append(j, len, cap,
                 "{\"type\":\"mesh\",\"material\":\"m\",\"positions\":[");
    /* Triangle soup: each triangle shrunk by 5 % towards its centroid, so that a segment just
     * outside an edge passes through a gap, not through the neighbour. */
    static const int corner[2][3][2] = {{{0, 0}, {1, 0}, {1, 1}}, {{0, 0}, {1, 1}, {0, 1}}};
    for (int r = 0; r < G; ++r)
        for (int c = 0; c < G; ++c)
            for (int h = 0; h < 2; ++h) {
                pn_vec3 v[3], m = pn_v3(0, 0, 0);
                for (int k = 0; k < 3; ++k) {
                    int rr = r + corner[h][k][1], cc = c + corner[h][k][0];
                    double x = -0.6 + 1.2 * cc / G, y = -0.6 + 1.2 * rr / G;
                    if (rr == G / 2 + 1) y = -0.6 + 1.2 * (G / 2) / G + 0.003; /* the sliver row */
                    v[k] = pn_v3(x, y, 1.0 + 0.3 * x + 0.05 * sin(9.0 * x) * cos(7.0 * y));
                    m = pn_add(m, pn_scale(v[k], 1.0 / 3.0));
                }
                for (int k = 0; k < 3; ++k) {
                    pn_vec3 w = pn_add(m, pn_scale(pn_sub(v[k], m), 0.95));
                    len = append(j, len, cap, "%s[%.17g,%.17g,%.17g]", r || c || h || k ? "," : "", w.x, w.y, w.z);
                }
            }
    len = append(j, len, cap, "],\"indices\":[");
    for (int i = 0; i < 2 * G * G; ++i) len = append(j, len, cap, "%s[%d,%d,%d]", i ? "," : "", 3 * i, 3 * i + 1, 3 * i + 2);
    len = append(j, len, cap,
                 "]}],\"lights\":[{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],"
                 "\"edge2\":[1,0,0],\"radiance\":[20,20,20]}]}");
    pn_scene s = load(j);
    free(j);
    return s;
}

/* Embree's float hits taken without the double re-test (visibility_embree.c's certain_hit) must
 * be certain: segments through mesh triangles at 1e-11 .. 1e-4 inside or outside an edge (near a
 * vertex half the time), and segments ending or starting 1e-12 .. 1e-4 before or past a
 * triangle's plane, at angles down to cos 0.05. Embree must agree with the exact double loop on
 * every one: a too-loose rule (no fattening margin in tri_fast, no float error bound, no end
 * rule) reports false blockers here. Fixed seed: deterministic. */
static void test_embree_certain_hits(void **st) {
    (void)st;
    PN_REQUIRE(pn_embree_available(), "embree", PN_EMBREE_PKG);
    pn_scene s = certain_scene();
    pn_error err = {0};
    pn_world *ref, *emb;
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_BRUTE_FORCE, &ref, &err), 0);
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_EMBREE, &emb, &err), 0);
    const pn_prim *prims = pn_world_prims(ref);
    pn_rng rng = pn_rng_make(77);
    long tested[2] = {0}, blocked[2] = {0}, fp[2] = {0}, fn[2] = {0};
    for (int i = 0; i < 40000; ++i) {
        int kind = i % 2; /* 0: near an edge, 1: near an end */
        int32_t k = 1 + (int32_t)(pn_rng_next(&rng) * 1800) % 1800;
        const pn_prim *p = &prims[k];
        pn_vec3 q;
        if (kind == 0) {
            double off = log_uniform(&rng, 1e-11, 1e-4) * (pn_rng_next(&rng) < 0.5 ? -1 : 1);
            q = near_edge(p, off, &rng);
            if (pn_rng_next(&rng) < 0.5) { /* near a vertex: pull q along the edge towards p->p */
                double f = log_uniform(&rng, 1e-6, 1e-1);
                q = pn_add(pn_scale(q, f), pn_scale(p->p, 1.0 - f));
                q = pn_madd(q, pn_normalize(pn_add(p->a, p->b)), off);
            }
        } else {
            q = point_on(p, &rng);
        }
        /* a direction at |cos| 0.05 .. 1 to the normal, either side */
        pn_vec3 t, b;
        pn_basis(p->n, &t, &b);
        double c = 0.05 + 0.95 * pn_rng_next(&rng), sn = sqrt(1.0 - c * c), phi = 2.0 * PN_PI * pn_rng_next(&rng);
        pn_vec3 dir = pn_add(pn_scale(p->n, pn_rng_next(&rng) < 0.5 ? c : -c),
                             pn_add(pn_scale(t, sn * cos(phi)), pn_scale(b, sn * sin(phi))));
        double l1 = 0.2 + 0.8 * pn_rng_next(&rng), l2 = 0.2 + 0.8 * pn_rng_next(&rng);
        if (kind == 1) l2 = log_uniform(&rng, 1e-12, 1e-4) * (pn_rng_next(&rng) < 0.5 ? -1 : 1);
        pn_vec3 x = pn_madd(q, dir, l1), y = pn_madd(q, dir, -l2);
        if (kind == 1 && pn_rng_next(&rng) < 0.5) { pn_vec3 tmp = x; x = y, y = tmp; } /* starts near the plane */
        bool want = pn_world_occluded(ref, x, y, -1, -1), got = pn_world_occluded(emb, x, y, -1, -1);
        tested[kind]++, blocked[kind] += want;
        if (got && !want) {
            fp[kind]++;
            if (fp[kind] <= 3)
                print_error("false blocker: x=(%.17g,%.17g,%.17g) y=(%.17g,%.17g,%.17g) via triangle %d\n", x.x, x.y, x.z,
                            y.x, y.y, y.z, k);
        }
        fn[kind] += want && !got;
    }
    for (int kind = 0; kind < 2; ++kind) {
        print_message("%s: %ld segments, %ld blocked, embree false +%ld -%ld\n", kind ? "near an end" : "near an edge",
                      tested[kind], blocked[kind], fp[kind], fn[kind]);
        assert_true(blocked[kind] > tested[kind] / 4 && blocked[kind] < tested[kind] * 3 / 4);
        assert_int_equal(fp[kind], 0);
        assert_int_equal(fn[kind], 0);
    }
    pn_world_free(emb);
    pn_world_free(ref);
    pn_scene_free(&s);
}

/* The filter's per-triangle thresholds are packed into 4-bit levels of per-geometry tables
 * (visibility_embree.c, geom_desc): every packed level must be >= the triangle's own threshold
 * (else a hit could be taken as certain too early), and most triangles must be packed (else the
 * packing is useless). test_embree_certain_hits cannot see a looseness of one level: the bounds
 * have a wide safety factor. Checked on the sliver mesh and the test scene. */
static void test_embree_packed_thresholds(void **st) {
    (void)st;
    PN_REQUIRE(pn_embree_available(), "embree", PN_EMBREE_PKG);
    pn_scene scenes[2] = {certain_scene(), test_scene()};
    for (int k = 0; k < 2; ++k) {
        pn_error err = {0};
        pn_world *w;
        assert_int_equal(pn_world_build_ex(&scenes[k], PN_VIS_BRUTE_FORCE, &w, &err), 0);
        pn_embree *e;
        assert_int_equal(pn_embree_build(pn_world_prims(w), pn_world_prim_count(w), &e, &err), 0);
        size_t tris, packed, loose;
        pn_embree_packing_stats(e, &tris, &packed, &loose);
        print_message("scene %d: %zu triangles that can be certain, %zu packed, %zu loose\n", k, tris, packed, loose);
        assert_true(tris > 0);
        assert_int_equal(loose, 0);
        assert_true(packed * 10 >= tris * 9);
        pn_embree_free(e);
        pn_world_free(w);
        pn_scene_free(&scenes[k]);
    }
}

/* AUTO picks brute force up to 48 primitives and Embree (or the BVH without it) beyond. */
static void test_auto_choice(void **st) {
    (void)st;
    pn_scene s = test_scene();
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    assert_true(pn_world_prim_count(w) > 48);
    assert_int_equal(pn_world_visibility(w), pn_embree_available() ? PN_VIS_EMBREE : PN_VIS_BVH);
    pn_world_free(w);
    s.nshapes = 2, s.nlights = 1; /* ground and wall, one light */
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    assert_int_equal(pn_world_visibility(w), PN_VIS_BRUTE_FORCE);
    pn_world_free(w);
    s.nshapes = 7 + 37; /* 14 primitives in the first 7 shapes (the mesh has 8), 37 more, one light */
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    assert_int_equal(pn_world_prim_count(w), 52);
    assert_int_equal(pn_world_visibility(w), pn_embree_available() ? PN_VIS_EMBREE : PN_VIS_BVH);
    pn_world_free(w);
    s.nshapes = 7 + 33; /* 48 primitives */
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    assert_int_equal(pn_world_prim_count(w), 48);
    assert_int_equal(pn_world_visibility(w), PN_VIS_BRUTE_FORCE);
    pn_world_free(w);
    s.nshapes = 47, s.nlights = 3;
    pn_scene_free(&s);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_backends_agree),
        cmocka_unit_test(test_render_embree_matches_bvh),
        cmocka_unit_test(test_embree_certain_hits),
        cmocka_unit_test(test_embree_packed_thresholds),
        cmocka_unit_test(test_auto_choice),
    };
    return pn_skip_exit("test_visibility", cmocka_run_group_tests(tests, NULL, NULL));
}
