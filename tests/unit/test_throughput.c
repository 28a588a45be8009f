/* test_throughput.c - the batched shadow-sample kernel (integrator_area.c, shadow_block.c,
 * accum.h, eye_rows.c): the output does not depend on the block size, the fan test decides like
 * the exact segment test, a row of eye rays hits what each ray hits alone, the interleaved lanes
 * give the same sums however the samples are cut, and the pattern points made from the two
 * halves of one mixer output are exact and uniform.
 *
 * This file is built twice (tests/cmake/throughput.cmake): test_throughput with the library's
 * kernels (PN_BLOCK 64), and test_throughput_b24, whose own copies of integrator_area.c and
 * shadow_block.c are compiled with PN_BLOCK=24 and linked ahead of the library. The b24 build
 * only dumps the renders of a fixed list of configurations (area sampling only: the solid-angle
 * code in the library keeps its own block layout); the cmocka test renders the same list and
 * demands identical bytes. Nothing here is statistical: every check is exact (the fan check
 * draws random segments with a fixed seed; a correct kernel disagrees with the exact test only
 * for a segment within rounding of an occluder's edge, probability ~1e-9 over the whole run). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "geometry/eye_rows.h"
#include "penumbra/sampling/pattern.h"
#include "penumbra/render/render.h"
#include "penumbra/util/rng.h"
#include "geometry/shadow_block.h"

#ifndef PN_TP_DUMP
#include <cmocka.h>
#endif

static const char *head =
    "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
    "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":12,\"height\":12},"
    "\"materials\":{\"g\":{\"albedo\":[0.5,0.4,0.3]}},"
    "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-2,-2,0],\"edge1\":[4,0,0],\"edge2\":[0,4,0],\"material\":\"g\"}%s],"
    "\"lights\":[%s]}";

static const char *square_light = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],"
                                  "\"edge2\":[1,0,0],\"radiance\":[20,18,16]}";
static const char *square_occluder = ",{\"type\":\"parallelogram\",\"origin\":[-0.0129,-0.2363,1],\"edge1\":[0.5,0,0],"
                                     "\"edge2\":[0,0.5,0],\"material\":\"g\"}";
static const char *mixed_occluders =
    ",{\"type\":\"triangle\",\"vertices\":[[-0.6,-0.4,1.2],[0.1,-0.5,1.1],[-0.2,0.3,1.3]],\"material\":\"g\"}"
    ",{\"type\":\"disk\",\"center\":[0.4,0.3,0.9],\"normal\":[0.2,0.1,1],\"radius\":0.3,\"material\":\"g\"}"
    ",{\"type\":\"sphere\",\"center\":[-0.5,0.6,0.7],\"radius\":0.25,\"material\":\"g\"}"
    ",{\"type\":\"parallelogram\",\"origin\":[0.5,-0.9,0.5],\"edge1\":[0.3,0.1,0.2],\"edge2\":[-0.1,0.4,0.3],\"material\":\"g\"}";
static const char *two_lights =
    "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]},"
    "{\"type\":\"disk\",\"center\":[1,1,1],\"normal\":[-1,-1,-1],\"radius\":0.2,\"radiance\":[50,40,30]}";
static const char *tri_light = "{\"type\":\"triangle\",\"vertices\":[[-0.5,-0.5,2],[-0.5,0.5,2],[0.5,-0.5,2]],"
                               "\"radiance\":[20,20,20],\"two_sided\":true}";

typedef struct config {
    const char *shapes, *lights;
    pn_pattern pattern;
    pn_light_selection selection;
    pn_pixel_sampling pixels;
    int spp, rays;
    pn_visibility vis;
    bool probes; /* also probes (spp calls into one accumulator) */
} config;

/* Block tails (rays not a multiple of 8, 24 or 64, fewer than 8), every area-sampling path:
 * the fan (single light, several passes), the general per-sample path (disk, triangle lights,
 * per-sample light choice), all occluder kinds, the BVH back-end. */
static const config configs[] = {
    {"", NULL, PN_PATTERN_STRATIFIED, PN_SELECT_POWER, PN_PIXEL_CENTER, 1, 64, PN_VIS_BRUTE_FORCE, true},
    {"", NULL, PN_PATTERN_STRATIFIED, PN_SELECT_POWER, PN_PIXEL_JITTERED, 3, 100, PN_VIS_BRUTE_FORCE, true},
    {"", NULL, PN_PATTERN_INDEPENDENT, PN_SELECT_POWER, PN_PIXEL_CENTER, 2, 7, PN_VIS_BRUTE_FORCE, false},
    {"", NULL, PN_PATTERN_SOBOL, PN_SELECT_POWER, PN_PIXEL_CENTER, 1, 50, PN_VIS_BVH, false},
    {"mixed", NULL, PN_PATTERN_STRATIFIED, PN_SELECT_POWER, PN_PIXEL_CENTER, 1, 81, PN_VIS_BRUTE_FORCE, true},
    {"mixed", NULL, PN_PATTERN_INDEPENDENT, PN_SELECT_POWER, PN_PIXEL_CENTER, 1, 33, PN_VIS_BVH, false},
    {"", "two", PN_PATTERN_INDEPENDENT, PN_SELECT_ALL, PN_PIXEL_CENTER, 1, 37, PN_VIS_BRUTE_FORCE, true},
    {"mixed", "two", PN_PATTERN_STRATIFIED, PN_SELECT_POWER, PN_PIXEL_CENTER, 2, 50, PN_VIS_BRUTE_FORCE, false},
    {"mixed", "tri", PN_PATTERN_HALTON, PN_SELECT_POWER, PN_PIXEL_CENTER, 1, 65, PN_VIS_BRUTE_FORCE, false},
};
#define NCONFIGS (sizeof configs / sizeof configs[0])

static int load(const config *c, pn_scene *s, pn_error *err) {
    char json[8192];
    const char *shapes = !*c->shapes ? square_occluder : mixed_occluders;
    const char *lights = !c->lights ? square_light : strcmp(c->lights, "two") == 0 ? two_lights : tri_light;
    snprintf(json, sizeof json, head, shapes, lights);
    if (pn_scene_load_string(json, "test_throughput", s, err)) return -1;
    s->render.light_sampling = PN_LS_AREA;
    s->render.pattern = c->pattern;
    s->render.light_selection = c->selection;
    s->render.pixel_sampling = c->pixels;
    s->render.spp = c->spp;
    s->render.shadow_rays = c->rays;
    s->render.seed = 7;
    return 0;
}

typedef struct buffer {
    unsigned char *p;
    size_t n, cap;
} buffer;

static void put(buffer *b, const void *data, size_t n) {
    if (b->n + n > b->cap) {
        b->cap = 2 * (b->n + n);
        b->p = realloc(b->p, b->cap);
        if (!b->p) abort();
    }
    memcpy(b->p + b->n, data, n);
    b->n += n;
}

/* Renders configuration i (image, and probes where asked) with 2 threads, appending the raw
 * bytes of every output to *out. Returns -1 on failure, with a message on stderr. */
static int render_config(size_t i, buffer *out) {
    const config *c = &configs[i];
    pn_scene s;
    pn_error err = {0};
    pn_world *w = NULL;
    pn_integrator it;
    if (load(c, &s, &err) || pn_world_build_ex(&s, c->vis, &w, &err) ||
        pn_integrator_init(&it, &s, w, &s.render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err)) {
        fprintf(stderr, "config %zu: %s\n", i, err.msg);
        return -1;
    }
    pn_image img;
    pn_render_stats st;
    int rc = pn_render_image(&it, 2, true, &img, &st, &err);
    if (rc == 0) {
        size_t np = 3 * (size_t)img.width * (size_t)img.height;
        put(out, img.rgb, np * sizeof img.rgb[0]);
        put(out, img.var, np * sizeof img.var[0]);
        pn_image_free(&img);
    }
    if (rc == 0 && c->probes) {
        enum { NP = 40 };
        pn_probe p[NP];
        double E[NP][3], se[NP][3];
        for (int k = 0; k < NP; ++k) {
            p[k].p = pn_v3(-1.5 + 3.0 * k / NP, 0.7 - 0.03 * k, 0.0);
            p[k].n = pn_normalize(pn_v3(0.1 * (k % 3), -0.05 * (k % 5), 1.0));
        }
        rc = pn_render_probes(&it, p, NP, 2, true, E, se, &st, &err);
        if (rc == 0) put(out, E, sizeof E), put(out, se, sizeof se);
    }
    if (rc) fprintf(stderr, "config %zu: %s\n", i, err.msg);
    pn_integrator_free(&it);
    pn_world_free(w);
    pn_scene_free(&s);
    return rc;
}

#ifdef PN_TP_DUMP
/* test_throughput_b24 FILE: writes every configuration's outputs, rendered with PN_BLOCK = 24. */
int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: test_throughput_b24 FILE\n");
        return 2;
    }
    buffer b = {0};
    for (size_t i = 0; i < NCONFIGS; ++i)
        if (render_config(i, &b)) return 1;
    FILE *f = fopen(argv[1], "wb");
    if (!f || fwrite(b.p, 1, b.n, f) != b.n || fclose(f) != 0) {
        fprintf(stderr, "test_throughput_b24: cannot write %s\n", argv[1]);
        return 1;
    }
    free(b.p);
    return 0;
}
#else

_Static_assert(PN_BLOCK == 64, "the reference build uses the library's block size");

/* The same bytes with blocks of 24 and 64 samples, for every configuration. */
static void test_block_size_independent(void **st) {
    (void)st;
    const char *path = PN_BINARY_DIR "/tests/test_throughput_b24.out";
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' '%s'", PN_B24_BIN, path);
    assert_int_equal(system(cmd), 0);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    buffer theirs = {0};
    unsigned char chunk[65536];
    size_t got;
    while ((got = fread(chunk, 1, sizeof chunk, f)) > 0) put(&theirs, chunk, got);
    fclose(f);
    remove(path);
    size_t off = 0;
    for (size_t i = 0; i < NCONFIGS; ++i) {
        buffer mine = {0};
        assert_int_equal(render_config(i, &mine), 0);
        if (off + mine.n > theirs.n || memcmp(mine.p, theirs.p + off, mine.n) != 0)
            fail_msg("config %zu (rays %d, spp %d): outputs differ between PN_BLOCK 64 and 24", i,
                     configs[i].rays, configs[i].spp);
        off += mine.n;
        free(mine.p);
    }
    assert_int_equal(off, theirs.n);
    free(theirs.p);
}

/* pn_occlude_fan against the exact segment test (pn_world_occluded) on random fans: shading
 * points above, below and beside every occluder kind, random planar lights. The check has power
 * only if both answers occur often: at least 10 % of the segments must be blocked and 10 % not. */
static void test_fan_matches_exact(void **st) {
    (void)st;
    config c = configs[4];
    pn_scene s;
    pn_error err = {0};
    assert_int_equal(load(&c, &s, &err), 0);
    pn_world *w;
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_BRUTE_FORCE, &w, &err), 0);
    pn_rng r = pn_rng_make(pn_rng_key(99, 1, 2));
    long blocked = 0, total = 0, differ = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        /* A shading point in a box around the occluders; a light parallelogram above them with a
         * random tilt (two-sided emitters make any orientation meaningful here). */
        pn_vec3 x = pn_v3(-1.2 + 2.4 * pn_rng_next(&r), -1.2 + 2.4 * pn_rng_next(&r), 0.05 + 0.4 * pn_rng_next(&r));
        pn_fan fan;
        fan.o = pn_v3(-1.0 + pn_rng_next(&r), -1.0 + pn_rng_next(&r), 1.6 + pn_rng_next(&r));
        fan.e1 = pn_v3(0.5 + pn_rng_next(&r), 0.3 * pn_rng_next(&r) - 0.15, 0.4 * pn_rng_next(&r) - 0.2);
        fan.e2 = pn_v3(0.3 * pn_rng_next(&r) - 0.15, 0.5 + pn_rng_next(&r), 0.4 * pn_rng_next(&r) - 0.2);
        fan.target = -1;
        fan.s0 = fan.t0 = 0.0, fan.s1 = fan.t1 = 1.0;
        int n = 1 + trial % PN_BLOCK;
        double u[PN_BLOCK], v[PN_BLOCK], g[PN_BLOCK];
        for (int j = 0; j < n; ++j) u[j] = pn_rng_next(&r), v[j] = pn_rng_next(&r), g[j] = 1.0;
        pn_occlude_fan(w, x, 0, &fan, n, u, v, g);
        for (int j = 0; j < n; ++j) {
            pn_vec3 y = pn_add(fan.o, pn_add(pn_scale(fan.e1, u[j]), pn_scale(fan.e2, v[j])));
            bool exact = pn_world_occluded(w, x, y, 0, -1);
            differ += exact != (g[j] == 0.0);
            blocked += exact;
            ++total;
        }
    }
    if (differ) fail_msg("fan and exact test disagree on %ld of %ld segments", differ, total);
    assert_true(blocked > total / 10 && blocked < total - total / 10);
    pn_world_free(w);
    pn_scene_free(&s);
}

/* pn_eye_row_intersect (eye_rows.h) against pn_world_intersect, ray by ray, bit for bit: rows
 * of rays from random origins aimed at random points of random primitives (all four kinds,
 * one of them not visible to the camera), a quarter of them exactly at an edge, a corner or a
 * disk's rim, where the inclusive edge tests decide; origins on a primitive's plane, and hits
 * on the line where a standing parallelogram meets the ground, make the two eps rules decide. The check has power only if both answers
 * occur: at least 10 % of the rays must hit and 10 % miss, and every primitive must be hit. */
static void test_eye_rows_match(void **st) {
    (void)st;
    char json[8192];
    snprintf(json, sizeof json, head,
             ",{\"type\":\"triangle\",\"vertices\":[[-0.6,-0.4,1.2],[0.1,-0.5,1.1],[-0.2,0.3,1.3]],\"material\":\"g\"}"
             ",{\"type\":\"disk\",\"center\":[0.4,0.3,0.9],\"normal\":[0.2,0.1,1],\"radius\":0.3,\"material\":\"g\"}"
             ",{\"type\":\"sphere\",\"center\":[-0.5,0.6,0.7],\"radius\":0.25,\"material\":\"g\"}"
             ",{\"type\":\"parallelogram\",\"origin\":[0.5,-0.9,0.5],\"edge1\":[0.3,0.1,0.2],\"edge2\":[-0.1,0.4,0.3],"
             "\"material\":\"g\",\"visible_to_camera\":false}"
             ",{\"type\":\"parallelogram\",\"origin\":[1,-1.5,0],\"edge1\":[0.6,0,0],\"edge2\":[0,0,0.6],\"material\":\"g\"}",
             square_light);
    pn_scene s;
    pn_error err = {0};
    assert_int_equal(pn_scene_load_string(json, "test_eye_rows", &s, &err), 0);
    pn_world *w;
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_BRUTE_FORCE, &w, &err), 0);
    const pn_prim *prims = pn_world_prims(w);
    int np = (int)pn_world_prim_count(w);
    pn_rng r = pn_rng_make(pn_rng_key(41, 2, 3));
    long hits = 0, total = 0, differ = 0, hit_by[16] = {0};
    for (int row = 0; row < 4000; ++row) {
        int n = 1 + row % PN_EYE_ROW_MAX;
        double o[3][PN_EYE_ROW_MAX], d[3][PN_EYE_ROW_MAX], t[PN_EYE_ROW_MAX];
        int32_t prim[PN_EYE_ROW_MAX];
        for (int k = 0; k < n; ++k) {
            const pn_prim *p = &prims[(int)(pn_rng_next(&r) * np)];
            double a = pn_rng_next(&r), b = pn_rng_next(&r);
            int edge = (int)(pn_rng_next(&r) * 8); /* 0-1: a at 0 or 1; 2: b at 1 - a (triangle hypotenuse) */
            if (edge < 2) a = edge;
            else if (edge == 2) b = 1.0 - a;
            pn_vec3 target;
            if (edge == 3) {
                /* On the line where the standing parallelogram meets the ground (primitive 0, tested
                 * first): the standing one's plane passes through the ground's hit, which its
                 * far-end eps rule (tmax = the best so far) must reject. */
                target = pn_v3(1.0 + 0.6 * b, -1.5, 0.0);
            } else if (p->type == PN_PRIM_DISK || p->type == PN_PRIM_SPHERE) {
                double phi = 2.0 * PN_PI * a, rad = edge < 3 ? p->r : p->r * b;
                pn_vec3 e1 = pn_normalize(pn_cross(p->n.x != 0.0 || p->n.y != 0.0 ? pn_v3(0, 0, 1) : pn_v3(1, 0, 0), p->n));
                if (p->type == PN_PRIM_SPHERE) e1 = pn_v3(1, 0, 0);
                pn_vec3 e2 = p->type == PN_PRIM_SPHERE ? pn_v3(0, 1, 0) : pn_cross(p->n, e1);
                target = pn_add(p->p, pn_add(pn_scale(e1, rad * cos(phi)), pn_scale(e2, rad * sin(phi))));
            } else {
                target = pn_add(p->p, pn_add(pn_scale(p->a, a), pn_scale(p->b, b)));
            }
            pn_vec3 org = pn_v3(-3.0 + 6.0 * pn_rng_next(&r), -3.0 + 6.0 * pn_rng_next(&r), 0.2 + 4.0 * pn_rng_next(&r));
            if (row % 17 == 0) org = target; /* starting on a primitive: the eps rule */
            pn_vec3 dir = pn_sub(target, org);
            if (row % 17 == 0 || pn_length2(dir) == 0.0) dir = pn_v3(pn_rng_next(&r) - 0.5, pn_rng_next(&r) - 0.5, -0.01);
            dir = pn_normalize(dir);
            o[0][k] = org.x, o[1][k] = org.y, o[2][k] = org.z, d[0][k] = dir.x, d[1][k] = dir.y, d[2][k] = dir.z;
        }
        assert_true(pn_eye_row_intersect(w, n, o[0], o[1], o[2], d[0], d[1], d[2], t, prim));
        for (int k = 0; k < n; ++k) {
            pn_hit h;
            bool hit = pn_world_intersect(w, pn_v3(o[0][k], o[1][k], o[2][k]), pn_v3(d[0][k], d[1][k], d[2][k]), 0.0,
                                          INFINITY, -1, true, &h);
            bool same = hit ? prim[k] == h.prim && memcmp(&t[k], &h.t, sizeof h.t) == 0 : prim[k] == -1 && t[k] == INFINITY;
            differ += !same;
            hits += hit;
            if (hit) ++hit_by[h.prim];
            ++total;
        }
    }
    if (differ) fail_msg("row and ray-by-ray first hits differ on %ld of %ld rays", differ, total);
    assert_true(hits > total / 10 && hits < total - total / 10);
    for (int i = 0; i < np; ++i)
        if (prims[i].visible_to_camera && hit_by[i] == 0) fail_msg("primitive %d never hit", i);
    pn_world_free(w);
    pn_scene_free(&s);
}

/* pn_eye_row_rays (eye_rows.h) gives pn_camera_ray's origins and directions bit for bit, for
 * both camera types and rows of every length up to PN_EYE_ROW_MAX (film positions anywhere on a
 * non-square film, pixel centres and random jitter). */
static void test_eye_row_rays_match(void **st) {
    (void)st;
    pn_rng r = pn_rng_make(pn_rng_key(43, 2, 3));
    long differ = 0, total = 0;
    for (int type = 0; type < 2; ++type) {
        pn_camera cam = {0};
        cam.type = type ? PN_CAMERA_PERSPECTIVE : PN_CAMERA_ORTHOGRAPHIC;
        cam.eye = pn_v3(0.3, -2.0, 5.0), cam.look_at = pn_v3(0.1, 0.2, 0.0), cam.up = pn_v3(0.0, 0.0, 1.0);
        cam.width = 3.0, cam.height = 2.0, cam.fov_y = 40.0;
        pn_film film = {.width = 97, .height = 61};
        pn_camera_frame f;
        pn_camera_frame_init(&f, &cam, &film);
        for (int row = 0; row < 500; ++row) {
            int n = 1 + row % PN_EYE_ROW_MAX;
            double px[PN_EYE_ROW_MAX], py[PN_EYE_ROW_MAX], o[3][PN_EYE_ROW_MAX], d[3][PN_EYE_ROW_MAX];
            for (int k = 0; k < n; ++k) {
                px[k] = (row % 3 == 0) ? (int)(97 * pn_rng_next(&r)) + 0.5 : 97.0 * pn_rng_next(&r);
                py[k] = (row % 3 == 0) ? (int)(61 * pn_rng_next(&r)) + 0.5 : 61.0 * pn_rng_next(&r);
            }
            pn_eye_row_rays(&f, n, px, py, o[0], o[1], o[2], d[0], d[1], d[2]);
            for (int k = 0; k < n; ++k) {
                pn_vec3 org, dir;
                pn_camera_ray(&f, px[k], py[k], &org, &dir);
                const double mine[6] = {o[0][k], o[1][k], o[2][k], d[0][k], d[1][k], d[2][k]};
                const double ref[6] = {org.x, org.y, org.z, dir.x, dir.y, dir.z};
                differ += memcmp(mine, ref, sizeof mine) != 0;
                ++total;
            }
        }
    }
    if (differ) fail_msg("row and ray-by-ray camera rays differ on %ld of %ld rays", differ, total);
}

/* Lanes: the same bits however the samples are split into calls (multiples of the lane count),
 * and the right mean and variance (two-pass reference, relative 1e-12). */
static void test_lanes(void **st) {
    (void)st;
    enum { N = 203 };
    double y[N], mean = 0.0, var = 0.0;
    pn_rng r = pn_rng_make(5);
    for (int k = 0; k < N; ++k) y[k] = 3.0 + pn_rng_next(&r) * (k % 7 == 0 ? 10.0 : 1.0), mean += y[k];
    mean /= N;
    for (int k = 0; k < N; ++k) var += (y[k] - mean) * (y[k] - mean);
    var /= N - 1;
    const int splits[] = {8, 16, 24, 64, 200};
    pn_lanes ref;
    pn_lanes_reset(&ref);
    pn_lanes_add(&ref, y, N, y[0]);
    for (size_t s = 0; s < sizeof splits / sizeof splits[0]; ++s) {
        pn_lanes l;
        pn_lanes_reset(&l);
        for (int k0 = 0; k0 < N; k0 += splits[s]) pn_lanes_add(&l, y + k0, N - k0 < splits[s] ? N - k0 : splits[s], y[0]);
        if (memcmp(&l, &ref, sizeof l) != 0) fail_msg("lanes differ when split by %d", splits[s]);
    }
    double s1, s2;
    pn_lanes_total(&ref, &s1, &s2);
    double m = y[0] + s1 / N, v = (s2 - s1 * s1 / N) / (N - 1);
    assert_true(fabs(m - mean) <= 1e-12 * mean);
    assert_true(fabs(v - var) <= 1e-12 * var);
    /* Merging into a non-empty accumulator: the pooled mean and variance of both halves. */
    pn_accum3 a, b;
    pn_accum3_reset(&a);
    pn_accum3_reset(&b);
    for (int k = 0; k < 100; ++k) pn_accum3_add(&a, (const double[3]){y[k], 0.0, 2.0 * y[k]});
    for (int k = 100; k < N; ++k) pn_accum3_add(&b, (const double[3]){y[k], 0.0, 2.0 * y[k]});
    pn_accum3_merge(&a, &b);
    assert_int_equal(a.n, N);
    assert_true(fabs(pn_accum3_mean(&a, 0) - mean) <= 1e-12 * mean);
    assert_true(fabs(pn_accum3_variance(&a, 2) - 4.0 * var) <= 1e-12 * 4.0 * var);
    assert_true(pn_accum3_variance(&a, 1) == 0.0);
}

/* The accumulator shortcuts of the pixel path (accum.h): pn_lanes3_merge_into writes into an
 * empty accumulator directly instead of merging a copy, and the render's spp-1 pixels take
 * pn_accum3_moments_inv with reciprocals computed once. Both must give exactly what the general
 * path gives: the merge of the call's totals (into an empty and into a non-empty accumulator),
 * and the mean and variance of the mean from pn_accum3_mean / pn_accum3_variance / n (a few
 * ulps: reciprocals instead of divisions). */
static void test_accum_shortcuts(void **st) {
    (void)st;
    enum { N = 88 };
    double y[3][N];
    pn_rng r = pn_rng_make(pn_rng_key(3, 1, 4));
    for (int k = 0; k < N; ++k)
        for (int c = 0; c < 3; ++c) y[c][k] = (c + 1.0) * pn_rng_next(&r);
    pn_lanes3 l;
    pn_lanes3_reset(&l);
    const double scale[3] = {0.5, 1.0, 2.0};
    for (int k0 = 0; k0 < N; k0 += 40)
        pn_lanes3_add(&l, (double *const[3]){y[0] + k0, y[1] + k0, y[2] + k0}, N - k0 < 40 ? N - k0 : 40, scale);
    pn_accum3 totals = {.n = l.n}; /* the general path: the call's totals, then a merge */
    for (int c = 0; c < 3; ++c) totals.k[c] = l.k[c], pn_lanes_total(&l.lanes[c], &totals.s1[c], &totals.s2[c]);
    pn_accum3 empty, direct, base, merged, shortcut;
    pn_accum3_reset(&empty), pn_accum3_reset(&direct), pn_accum3_reset(&base);
    pn_accum3_merge(&empty, &totals);
    pn_lanes3_merge_into(&l, &direct);
    assert_memory_equal(&empty, &direct, sizeof empty);
    for (int k = 0; k < 5; ++k) pn_accum3_add(&base, (const double[3]){1.0 + k, 2.0, 3.0 - k});
    merged = shortcut = base;
    pn_accum3_merge(&merged, &totals);
    pn_lanes3_merge_into(&l, &shortcut);
    assert_memory_equal(&merged, &shortcut, sizeof merged);
    double n = (double)direct.n, mean[3], var[3];
    pn_accum3_moments_inv(&direct, 1.0 / n, 1.0 / (n - 1.0), mean, var);
    for (int c = 0; c < 3; ++c) {
        double m = pn_accum3_mean(&direct, c), v = pn_accum3_variance(&direct, c) / n;
        assert_true(fabs(mean[c] - m) <= 4e-16 * fabs(m) && fabs(var[c] - v) <= 1e-14 * v && v > 0.0);
    }
}

/* The 2D pattern points from one mixer output per point (rng.h pn_rng_hi32/lo32, pattern.c):
 * the halves map to (h + 1/2) 2^-32 exactly (checked against that formula at the end points and
 * on random words), pn_pattern_fill equals pn_pattern_point for every block cut, and the two
 * coordinates of independent points fill a 16 x 16 grid uniformly (chi-square, 65536 points,
 * fixed key; limit at p = 1e-6 by Wilson-Hilferty: a correct generator fails with probability
 * 1e-6, coordinates taken from overlapping bits fail by orders of magnitude). */
static void test_pattern_halves(void **st) {
    (void)st;
    const uint64_t words[] = {0, UINT64_MAX, 0xFFFFFFFF00000000ull, 0x00000000FFFFFFFFull, 0x123456789ABCDEF0ull};
    for (size_t w = 0; w < sizeof words / sizeof *words; ++w) {
        uint64_t b = words[w];
        assert_true(pn_rng_hi32(b) == (double)(b >> 32) * 0x1p-32 + 0x1p-33);
        assert_true(pn_rng_lo32(b) == (double)(b & 0xFFFFFFFFull) * 0x1p-32 + 0x1p-33);
    }
    pn_rng r = pn_rng_make(pn_rng_key(77, 0, 0));
    for (int i = 0; i < 10000; ++i) {
        uint64_t b = pn_rng_next_bits(&r);
        double x = pn_rng_hi32(b), y = pn_rng_lo32(b);
        assert_true(x == (double)(b >> 32) * 0x1p-32 + 0x1p-33 && x > 0.0 && x < 1.0);
        assert_true(y == (double)(b & 0xFFFFFFFFull) * 0x1p-32 + 0x1p-33 && y > 0.0 && y < 1.0);
    }
    const pn_pattern kinds[] = {PN_PATTERN_INDEPENDENT, PN_PATTERN_STRATIFIED};
    for (int kd = 0; kd < 2; ++kd) {
        pn_pattern_gen g;
        pn_pattern_init(&g, kinds[kd], 300, pn_rng_key(5, 6, 7), true);
        const int cuts[][2] = {{0, 300}, {7, 64}, {64, 24}, {299, 1}};
        for (int c = 0; c < 4; ++c) {
            double ux[300], uy[300];
            pn_pattern_fill(&g, cuts[c][0], cuts[c][1], ux, uy);
            for (int j = 0; j < cuts[c][1]; ++j) {
                pn_vec2 u = pn_pattern_point(&g, cuts[c][0] + j);
                assert_true(u.x == ux[j] && u.y == uy[j]);
            }
        }
    }
    enum { N = 65536, CELLS = 16 };
    static int count[CELLS * CELLS];
    memset(count, 0, sizeof count);
    pn_pattern_gen g;
    pn_pattern_init(&g, PN_PATTERN_INDEPENDENT, N, pn_rng_key(9, 10, 11), true);
    static double ux[N], uy[N];
    pn_pattern_fill(&g, 0, N, ux, uy);
    for (int k = 0; k < N; ++k) ++count[(int)(uy[k] * CELLS) * CELLS + (int)(ux[k] * CELLS)];
    double e = (double)N / (CELLS * CELLS), chi2 = 0.0;
    for (int i = 0; i < CELLS * CELLS; ++i) chi2 += (count[i] - e) * (count[i] - e) / e;
    double df = CELLS * CELLS - 1, h = 2.0 / (9.0 * df), z = 4.753; /* z for p = 1e-6 */
    double limit = df * pow(1.0 - h + z * sqrt(h), 3.0);
    if (chi2 > limit) fail_msg("independent pattern: chi2 %.1f over 16x16 cells > %.1f", chi2, limit);
}

/* The float forms of the pattern points (pattern.h): the odd integers 2h + 1 of each half's top
 * 23 bits, exact in float; stratified points in their cell and below 1; independent float
 * points uniform over a 16 x 16 grid (chi-square, 65536 points, p = 1e-6 as above). */
static void test_pattern_float_forms(void **st) {
    (void)st;
    pn_rng r = pn_rng_make(pn_rng_key(78, 0, 0));
    const double nx = 8.0, inv_nx = 1.0 / nx;
    const float step = (float)(inv_nx * 0x1p-24);
    for (int i = 0; i < 20000; ++i) {
        uint64_t b = i == 0 ? 0 : i == 1 ? UINT64_MAX : pn_rng_next_bits(&r);
        float hx = pn_rng_hi_odd24(b), hy = pn_rng_lo_odd24(b);
        assert_true(hx == (float)(2.0 * (double)(b >> 41) + 1.0) && hy == (float)(2.0 * (double)((b >> 9) & 0x7FFFFF) + 1.0));
        assert_true(hx * 0x1p-24f > 0.0f && hx * 0x1p-24f < 1.0f && hy * 0x1p-24f > 0.0f && hy * 0x1p-24f < 1.0f);
        double col = (double)(i % 8), row = (double)((i / 8) % 8);
        float x0 = (float)(col * inv_nx), y0 = (float)(row * inv_nx), ux, uy;
        pn_pattern_stratified_jitter_f(x0, y0, pn_rng_input(b, (uint64_t)i), step, step, &ux, &uy);
        assert_true(ux >= x0 && ux <= (float)((col + 1.0) * inv_nx) && ux < 1.0f);
        assert_true(uy >= y0 && uy <= (float)((row + 1.0) * inv_nx) && uy < 1.0f);
    }
    enum { N = 65536, CELLS = 16 };
    static int count[CELLS * CELLS];
    memset(count, 0, sizeof count);
    uint64_t z = pn_rng_input(pn_rng_key(9, 10, 12), 0);
    for (int k = 0; k < N; ++k, z += PN_RNG_GAMMA) {
        uint64_t b = pn_mix64(z);
        float ux = pn_rng_hi_odd24(b) * 0x1p-24f, uy = pn_rng_lo_odd24(b) * 0x1p-24f;
        ++count[(int)(uy * CELLS) * CELLS + (int)(ux * CELLS)];
    }
    double e = (double)N / (CELLS * CELLS), chi2 = 0.0;
    for (int i = 0; i < CELLS * CELLS; ++i) chi2 += (count[i] - e) * (count[i] - e) / e;
    double df = CELLS * CELLS - 1, h = 2.0 / (9.0 * df), zc = 4.753;
    double limit = df * pow(1.0 - h + zc * sqrt(h), 3.0);
    if (chi2 > limit) fail_msg("independent float pattern: chi2 %.1f over 16x16 cells > %.1f", chi2, limit);
}

/* The canonical soft-shadow scene at scale s (every length times s): irradiance is scale
 * invariant, so with the same keys every scale must give the same estimates. */
static int load_scaled(double sc, double tilt, pn_pattern pattern, pn_scene *s, pn_error *err) {
    char json[4096];
    snprintf(json, sizeof json,
             "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,%.17g],"
             "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":%.17g,\"height\":%.17g},\"film\":{\"width\":8,\"height\":8},"
             "\"materials\":{\"g\":{\"albedo\":[0.5,0.5,0.5]}},"
             "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[%.17g,%.17g,0],\"edge1\":[%.17g,0,0],\"edge2\":[0,%.17g,0],\"material\":\"g\"},"
             "{\"type\":\"parallelogram\",\"origin\":[%.17g,%.17g,%.17g],\"edge1\":[%.17g,0,0],\"edge2\":[0,%.17g,0],\"material\":\"g\"}],"
             "\"lights\":[{\"type\":\"parallelogram\",\"origin\":[%.17g,%.17g,%.17g],\"edge1\":[0,%.17g,%.17g],\"edge2\":[%.17g,0,0],"
             "\"radiance\":[20,20,20]}]}",
             10 * sc, 4 * sc, 4 * sc, -2 * sc, -2 * sc, 4 * sc, 4 * sc, -0.0129 * sc, -0.2363 * sc, sc, 0.5 * sc, 0.5 * sc,
             -0.5 * sc, -0.5 * sc, 2 * sc, sc, tilt * sc, sc);
    if (pn_scene_load_string(json, "test_throughput", s, err)) return -1;
    s->render.light_sampling = PN_LS_AREA;
    s->render.pattern = pattern;
    s->render.shadow_rays = 64;
    return 0;
}

enum { FP_POINTS = 400 };

/* Estimates at FP_POINTS ground points (a grid over the shadow and beyond, at scale sc) with
 * the fast path's precision choice on or off; E (mean) and V (variance of the mean), channel 0. */
static void estimates(double sc, pn_pattern pattern, bool fast_float, bool grazing, double *E, double *V) {
    pn_scene s;
    pn_error err = {0};
    pn_world *w;
    pn_integrator it;
    const double tilt = grazing ? 0.7 : 0.0; /* grazing: a tilted light, so d's rounding shows */
    if (load_scaled(sc, tilt, pattern, &s, &err)) fail_msg("scale %g: %s", sc, err.msg);
    assert_int_equal(pn_world_build_ex(&s, PN_VIS_BRUTE_FORCE, &w, &err), 0);
    assert_int_equal(pn_integrator_init(&it, &s, w, &s.render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err), 0);
    it.fast_float = fast_float;
    pn_pattern_gen g;
    pn_pattern_init(&g, pattern, s.render.shadow_rays, 0, false);
    const double one[3] = {1.0, 1.0, 1.0};
    for (int i0 = 0; i0 < FP_POINTS; i0 += 16) {
        pn_shade_point pts[16];
        pn_accum3 acc[16];
        int m = FP_POINTS - i0 < 16 ? FP_POINTS - i0 : 16;
        for (int k = 0; k < m; ++k) {
            int i = i0 + k;
            if (grazing) { /* free points under the light, just off its plane on the lit side */
                const pn_vec3 o = pn_v3(-0.5, -0.5, 2.0), e1 = pn_v3(0, 1, tilt), e2 = pn_v3(1, 0, 0);
                const pn_vec3 down = pn_normalize(pn_v3(0, tilt, -1)); /* the emitting side */
                pn_vec3 q = pn_add(o, pn_add(pn_scale(e1, 0.025 + 0.0475 * (i % 20)), pn_scale(e2, 0.02 + 0.048 * (i / 20))));
                q = pn_add(q, pn_scale(down, 1e-3 * (1 + i % 20))); /* h = 1e-3 .. 2e-2 < R / 100 */
                pts[k] = (pn_shade_point){pn_scale(q, sc), pn_scale(down, -1.0), -1,
                                          pn_rng_key(4, (uint64_t)i, 2), pn_rng_key(4, (uint64_t)i, 3), one};
            } else
                pts[k] = (pn_shade_point){pn_v3(sc * (-1.9 + 3.8 * (i % 20) / 19.0), sc * (-1.9 + 3.8 * (i / 20) / 19.0), 0.0),
                                          pn_v3(0, 0, 1), 0, pn_rng_key(3, (uint64_t)i, 2), pn_rng_key(3, (uint64_t)i, 3), one};
            pn_accum3_reset(&acc[k]);
        }
        pn_sample_counts cnt = {0};
        pn_integrator_sample_points(&it, m, pts, &g, true, acc, &cnt);
        for (int k = 0; k < m; ++k) {
            double mean[3], var[3];
            pn_accum3_moments(&acc[k], mean, var);
            E[i0 + k] = mean[0], V[i0 + k] = var[0];
        }
    }
    pn_integrator_free(&it);
    pn_world_free(w);
    pn_scene_free(&s);
}

/* The single-precision fast path against double precision, and across scales. The float points
 * are the double ones rounded to 2^-24 (the same mixer outputs), and a weight's float rounding
 * is ~1e-6 relative (fan_fp32), so each point's estimate must agree with the double path's to
 * 1e-5 relative (the bound for points whose samples all decide alike; a sample whose occlusion
 * decision flips between the two roundings lies within ~1e-7 of an occluder edge in the light's
 * coordinates: probability ~1e-7 a sample, ~3e-3 over this test's 25600, which would fail it:
 * the false-alarm rate). The variances of the mean agree to 1e-3 relative (differences of
 * nearly equal samples). Scaled by 1e-12 or 1e12 the float weights would underflow or overflow
 * (r^4 beyond float's range): the fast path must keep double there, and every scale gives the
 * unscaled estimates to 1e-5. */
static void test_fast_float(void **st) {
    (void)st;
    static double Ed[FP_POINTS], Vd[FP_POINTS], Ef[FP_POINTS], Vf[FP_POINTS];
    const pn_pattern kinds[] = {PN_PATTERN_STRATIFIED, PN_PATTERN_INDEPENDENT};
    for (int kd = 0; kd < 2; ++kd) {
        /* Points near the light's plane keep double precision (fan_fp32: a float d would be
         * off by ~6e-8 R relative to r >= h, too much where h << R). */
        estimates(1.0, kinds[kd], false, true, Ed, Vd);
        estimates(1.0, kinds[kd], true, true, Ef, Vf);
        for (int i = 0; i < FP_POINTS; ++i)
            if (!(fabs(Ef[i] - Ed[i]) <= 1e-5 * Ed[i] && Ed[i] > 0.0))
                fail_msg("grazing point %d: %.17g, double %.17g", i, Ef[i], Ed[i]);
        estimates(1.0, kinds[kd], false, false, Ed, Vd);
        estimates(1.0, kinds[kd], true, false, Ef, Vf);
        int lit = 0, differ = 0;
        for (int i = 0; i < FP_POINTS; ++i) {
            lit += Ed[i] > 0.0;
            assert_true(fabs(Ef[i] - Ed[i]) <= 1e-5 * Ed[i]);
            assert_true(fabs(Vf[i] - Vd[i]) <= 1e-3 * Vd[i] + 1e-12 * Ed[i] * Ed[i]);
            differ += Ef[i] != Ed[i];
        }
        assert_true(lit > FP_POINTS / 2);
        assert_true(differ > FP_POINTS / 2); /* the float path ran: its rounding shows */
        const double scales[] = {1e-6, 1e-3, 1e3, 1e10};
        for (int k = 0; k < 4; ++k) {
            estimates(scales[k], kinds[kd], true, false, Ef, Vf);
            for (int i = 0; i < FP_POINTS; ++i)
                if (!(fabs(Ef[i] - Ed[i]) <= 1e-5 * Ed[i] + 1e-300))
                    fail_msg("scale %g, point %d: %.17g, unscaled %.17g", scales[k], i, Ef[i], Ed[i]);
        }
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pattern_float_forms),
        cmocka_unit_test(test_fast_float),
        cmocka_unit_test(test_lanes),
        cmocka_unit_test(test_accum_shortcuts),
        cmocka_unit_test(test_pattern_halves),
        cmocka_unit_test(test_fan_matches_exact),
        cmocka_unit_test(test_eye_rows_match),
        cmocka_unit_test(test_eye_row_rays_match),
        cmocka_unit_test(test_block_size_independent),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
#endif
