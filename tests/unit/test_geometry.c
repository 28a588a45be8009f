/* test_geometry.c - camera pixel mapping, ray/primitive intersection, the BVH against brute force,
 * and the shadow-ray robustness rules (no self-intersection acne, no light leak at contact). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "test_scene_util.h"

#include "penumbra/geometry/camera.h"
#include "geometry/intersect.h"
#include "penumbra/util/rng.h"
#include "penumbra/geometry/world.h"

#define NEAR(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

static pn_scene load(const char *json) { return pn_test_scene(json); }

static const char *ortho_scene =
    "{\"format\":\"penumbra-scene/1\","
    "\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},"
    "\"film\":{\"width\":8,\"height\":4},\"materials\":{\"m\":{\"albedo\":[0.5,0.5,0.5]}},"
    "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-2,-2,0],\"edge1\":[4,0,0],\"edge2\":[0,4,0],\"material\":\"m\"}],"
    "\"lights\":[{\"type\":\"disk\",\"center\":[0,0,2],\"normal\":[0,0,-1],\"radius\":0.5,\"radiance\":[1,1,1]}]}";

/* docs/scene-format.md: pixel (i, j) sees x = -2 + 4(i+0.5)/W, y = 2 - 4(j+0.5)/H. */
static void test_ortho_pixel_mapping(void **st) {
    (void)st;
    pn_scene s = load(ortho_scene);
    pn_camera_frame f;
    pn_camera_frame_init(&f, &s.camera, &s.film);
    for (int j = 0; j < s.film.height; ++j)
        for (int i = 0; i < s.film.width; ++i) {
            pn_vec3 o, d;
            pn_camera_ray(&f, i + 0.5, j + 0.5, &o, &d);
            NEAR(o.x, -2.0 + 4.0 * (i + 0.5) / 8, 1e-14);
            NEAR(o.y, 2.0 - 4.0 * (j + 0.5) / 4, 1e-14);
            NEAR(o.z, 10.0, 1e-14);
            NEAR(d.x, 0.0, 1e-15);
            NEAR(d.y, 0.0, 1e-15);
            NEAR(d.z, -1.0, 1e-15);
        }
    pn_scene_free(&s);
}

static void test_perspective_mapping(void **st) {
    (void)st;
    pn_camera cam = {PN_CAMERA_PERSPECTIVE, {0, -5, 1}, {0, 0, 1}, {0, 0, 1}, 0, 0, 60.0};
    pn_film film = {200, 100};
    pn_camera_frame f;
    pn_camera_frame_init(&f, &cam, &film);
    pn_vec3 o, d;
    /* The centre of the film looks along forward. */
    pn_camera_ray(&f, 100.0, 50.0, &o, &d);
    NEAR(d.x, 0.0, 1e-15);
    NEAR(d.y, 1.0, 1e-15);
    NEAR(d.z, 0.0, 1e-15);
    /* The top edge of the film is fov_y / 2 above forward; the right edge is at
     * atan(aspect tan(fov/2)) to the right; row 0 is the top. */
    pn_camera_ray(&f, 100.0, 0.0, &o, &d);
    NEAR(atan2(d.z, d.y), 30.0 * PN_PI / 180.0, 1e-14);
    pn_camera_ray(&f, 200.0, 50.0, &o, &d);
    NEAR(atan2(d.x, d.y), atan(2.0 * tan(30.0 * PN_PI / 180.0)), 1e-14);
    NEAR(o.y, -5.0, 0.0);
}

/* vec.h: the orthonormal basis around any unit normal (incl. near -z, where naive forms fail). */
static void test_vec_and_basis(void **st) {
    (void)st;
    pn_vec3 a = pn_v3(1, 2, 3), b = pn_v3(-2, 0.5, 4);
    NEAR(pn_dot(a, b), -2 + 1 + 12, 0);
    pn_vec3 c = pn_cross(a, b);
    NEAR(c.x, 2 * 4 - 3 * 0.5, 0);
    NEAR(c.y, 3 * -2 - 1 * 4, 0);
    NEAR(c.z, 1 * 0.5 - 2 * -2, 0);
    NEAR(pn_dot(c, a), 0, 1e-12);
    pn_rng rng = pn_rng_make(3);
    for (int i = 0; i < 10000; ++i) {
        pn_vec3 n;
        if (i < 4) n = pn_v3(0, 0, i % 2 ? 1 : -1);
        else if (i < 8) n = pn_normalize(pn_v3(1e-9 * (i - 5), 1e-9, -1));
        else n = pn_normalize(pn_v3(2 * pn_rng_next(&rng) - 1, 2 * pn_rng_next(&rng) - 1, 2 * pn_rng_next(&rng) - 1));
        pn_vec3 t, bb;
        pn_basis(n, &t, &bb);
        NEAR(pn_length(t), 1, 1e-14);
        NEAR(pn_length(bb), 1, 1e-14);
        NEAR(pn_dot(t, n), 0, 1e-14);
        NEAR(pn_dot(bb, n), 0, 1e-14);
        NEAR(pn_dot(t, bb), 0, 1e-14);
        /* Right-handed: t x b = n. */
        pn_vec3 tb = pn_cross(t, bb);
        NEAR(tb.x, n.x, 1e-14);
        NEAR(tb.y, n.y, 1e-14);
        NEAR(tb.z, n.z, 1e-14);
    }
}

static pn_prim planar(pn_prim_type type, pn_vec3 p, pn_vec3 a, pn_vec3 b) {
    pn_prim pr = {0};
    pr.type = type;
    pr.p = p, pr.a = a, pr.b = b;
    pn_vec3 c = pn_cross(a, b);
    double len = pn_length(c);
    pr.n = pn_scale(c, 1.0 / len);
    pr.area = type == PN_PRIM_TRIANGLE ? 0.5 * len : len;
    pr.ua = pn_scale(pn_cross(b, pr.n), 1.0 / len);
    pr.va = pn_scale(pn_cross(pr.n, a), 1.0 / len);
    return pr;
}

static void test_intersect_parallelogram(void **st) {
    (void)st;
    pn_prim p = planar(PN_PRIM_PARALLELOGRAM, pn_v3(0, 0, 1), pn_v3(2, 0, 0), pn_v3(1, 1, 0));
    pn_vec3 down = pn_v3(0, 0, -1);
    NEAR(pn_intersect_parallelogram(&p, pn_v3(1.5, 0.5, 3), down, 0, INFINITY), 2.0, 1e-15);
    /* (0.2, 0.5) is left of the slanted edge x = y: outside. */
    assert_true(pn_intersect_parallelogram(&p, pn_v3(0.2, 0.5, 3), down, 0, INFINITY) == INFINITY);
    /* Corners and edges are inclusive. */
    NEAR(pn_intersect_parallelogram(&p, pn_v3(3, 1, 3), down, 0, INFINITY), 2.0, 1e-15);
    NEAR(pn_intersect_parallelogram(&p, pn_v3(0, 0, 3), down, 0, INFINITY), 2.0, 1e-15);
    /* tmax and tmin are exclusive bounds; parallel rays miss. */
    assert_true(pn_intersect_parallelogram(&p, pn_v3(1.5, 0.5, 3), down, 0, 2.0) == INFINITY);
    assert_true(pn_intersect_parallelogram(&p, pn_v3(1.5, 0.5, 3), down, 2.0, 5) == INFINITY);
    assert_true(pn_intersect_parallelogram(&p, pn_v3(1.5, 0.5, 1), pn_v3(1, 0, 0), 0, INFINITY) == INFINITY);
    /* From below (back side) it is hit too: intersection is two-sided. */
    NEAR(pn_intersect_parallelogram(&p, pn_v3(1.5, 0.5, -1), pn_v3(0, 0, 2), 0, INFINITY), 1.0, 1e-15);
}

static void test_intersect_triangle(void **st) {
    (void)st;
    pn_prim t = planar(PN_PRIM_TRIANGLE, pn_v3(0, 0, 0), pn_v3(1, 0, 0), pn_v3(0, 1, 0));
    pn_vec3 down = pn_v3(0, 0, -1);
    NEAR(pn_intersect_triangle(&t, pn_v3(0.25, 0.25, 1), down, 0, INFINITY), 1.0, 1e-15);
    NEAR(pn_intersect_triangle(&t, pn_v3(0.5, 0.5, 1), down, 0, INFINITY), 1.0, 1e-15); /* hypotenuse */
    assert_true(pn_intersect_triangle(&t, pn_v3(0.51, 0.5, 1), down, 0, INFINITY) == INFINITY);
    assert_true(pn_intersect_triangle(&t, pn_v3(-1e-12, 0.5, 1), down, 0, INFINITY) == INFINITY);
    /* Oblique ray: hits (0.2, 0.3, 0) from (1.2, 1.3, 2) along (-1, -1, -2): t = 1. */
    NEAR(pn_intersect_triangle(&t, pn_v3(1.2, 1.3, 2), pn_v3(-1, -1, -2), 0, INFINITY), 1.0, 1e-15);
}

static void test_intersect_disk_sphere(void **st) {
    (void)st;
    pn_prim d = {0};
    d.type = PN_PRIM_DISK, d.p = pn_v3(0, 0, 2), d.n = pn_v3(0, 0, -1), d.r = 0.5;
    NEAR(pn_intersect_disk(&d, pn_v3(0.3, 0.4, 0), pn_v3(0, 0, 1), 0, INFINITY), 2.0, 1e-15); /* rim */
    assert_true(pn_intersect_disk(&d, pn_v3(0.3, 0.41, 0), pn_v3(0, 0, 1), 0, INFINITY) == INFINITY);
    pn_prim s = {0};
    s.type = PN_PRIM_SPHERE, s.p = pn_v3(0, 0, 5), s.r = 1.0;
    NEAR(pn_intersect_sphere(&s, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 0, INFINITY), 4.0, 1e-14);
    NEAR(pn_intersect_sphere(&s, pn_v3(0, 0, 5), pn_v3(0, 0, 1), 0, INFINITY), 1.0, 1e-14); /* inside */
    assert_true(pn_intersect_sphere(&s, pn_v3(0, 1.0001, 0), pn_v3(0, 0, 1), 0, INFINITY) == INFINITY);
    /* Far, small sphere: the robust discriminant keeps full precision (naive b^2-4ac loses it). */
    pn_prim far = {0};
    far.type = PN_PRIM_SPHERE, far.p = pn_v3(0, 0, 1e6), far.r = 1e-3;
    NEAR(pn_intersect_sphere(&far, pn_v3(5e-4, 0, 0), pn_v3(0, 0, 1), 0, INFINITY),
         1e6 - sqrt(1e-6 - 2.5e-7), 1e-9);
    /* Unnormalised direction: t scales inversely. */
    NEAR(pn_intersect_sphere(&s, pn_v3(0, 0, 0), pn_v3(0, 0, 2), 0, INFINITY), 2.0, 1e-14);
}

/* A triangle soup: the BVH must return exactly what a brute-force loop returns. */
static void test_bvh_matches_brute_force(void **st) {
    (void)st;
    enum { NT = 600 };
    size_t cap = 1024 + NT * 200;
    char *json = malloc(cap);
    size_t len = (size_t)snprintf(json, cap,
        "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
        "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":4,\"height\":4},"
        "\"materials\":{\"m\":{\"albedo\":[0.5,0.5,0.5]}},\"lights\":[{\"type\":\"sphere\",\"center\":[0,0,9],"
        "\"radius\":0.5,\"radiance\":[1,1,1]}],\"shapes\":[");
    pn_rng rng = pn_rng_make(42);
    for (int i = 0; i < NT; ++i) {
        double cx = 4 * pn_rng_next(&rng) - 2, cy = 4 * pn_rng_next(&rng) - 2, cz = 4 * pn_rng_next(&rng) - 2;
        double v[9];
        for (int k = 0; k < 9; ++k) v[k] = 0.3 * (pn_rng_next(&rng) - 0.5);
        len += (size_t)snprintf(json + len, cap - len,
            "%s{\"type\":\"triangle\",\"vertices\":[[%.6f,%.6f,%.6f],[%.6f,%.6f,%.6f],[%.6f,%.6f,%.6f]],\"material\":\"m\"}",
            i ? "," : "", cx + v[0], cy + v[1], cz + v[2], cx + v[3], cy + v[4], cz + v[5], cx + v[6], cy + v[7], cz + v[8]);
    }
    snprintf(json + len, cap - len, "]}");
    pn_scene s = load(json);
    free(json);
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    const pn_prim *prims = pn_world_prims(w);
    size_t n = pn_world_prim_count(w);
    int hits = 0;
    for (int r = 0; r < 20000; ++r) {
        pn_vec3 o = pn_v3(6 * pn_rng_next(&rng) - 3, 6 * pn_rng_next(&rng) - 3, 6 * pn_rng_next(&rng) - 3);
        pn_vec3 to = pn_v3(6 * pn_rng_next(&rng) - 3, 6 * pn_rng_next(&rng) - 3, 6 * pn_rng_next(&rng) - 3);
        pn_vec3 d = pn_sub(to, o);
        double best = INFINITY;
        int32_t bp = -1;
        for (size_t i = 0; i < n; ++i) {
            double t = pn_intersect_prim(&prims[i], o, d, 0.0, best);
            if (t < best) best = t, bp = (int32_t)i;
        }
        pn_hit h;
        bool got = pn_world_intersect(w, o, d, 0.0, INFINITY, -1, false, &h);
        assert_int_equal(got, bp >= 0);
        if (got) {
            assert_int_equal(h.prim, bp);
            assert_true(h.t == best);
            ++hits;
        }
        bool blocked = false;
        for (size_t i = 0; i < n && !blocked; ++i) blocked = pn_intersect_prim(&prims[i], o, d, 0.0, 1.0) < INFINITY;
        assert_int_equal(pn_world_occluded(w, o, to, -1, -1), blocked);
    }
    assert_true(hits > 1000); /* the test exercised the BVH, not only misses */
    pn_world_free(w);
    pn_scene_free(&s);
}

/* Acne: shadow rays from points on a plane, to a light above it, are never blocked by the plane
 * itself, even at grazing angles and far from the origin (where an epsilon offset would fail). */
static void test_no_self_intersection(void **st) {
    (void)st;
    const char *json =
        "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
        "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":4,\"height\":4},"
        "\"materials\":{\"m\":{\"albedo\":[0.5,0.5,0.5]}},"
        "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-1000,-1000,0.1],\"edge1\":[2000,0,1e-3],\"edge2\":[0,2000,0],\"material\":\"m\"}],"
        "\"lights\":[{\"type\":\"parallelogram\",\"origin\":[-1000,-1000,0.2],\"edge1\":[2000,0,0],\"edge2\":[0,2000,0],\"radiance\":[1,1,1],\"two_sided\":true}]}";
    pn_scene s = load(json);
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    const pn_prim *ground = &pn_world_prims(w)[0];
    pn_rng rng = pn_rng_make(7);
    for (int i = 0; i < 100000; ++i) {
        double a = pn_rng_next(&rng), b = pn_rng_next(&rng);
        pn_vec3 x = pn_add(ground->p, pn_add(pn_scale(ground->a, a), pn_scale(ground->b, b)));
        pn_vec3 y = pn_v3(2000 * pn_rng_next(&rng) - 1000, 2000 * pn_rng_next(&rng) - 1000, 0.2);
        if (pn_dot(ground->n, pn_sub(y, x)) <= 0) continue;
        assert_false(pn_world_occluded(w, x, y, 0, 1));
        /* A probe point names no primitive: the plane rule alone must keep it clean. */
        assert_false(pn_world_occluded(w, x, y, -1, 1));
    }
    pn_world_free(w);
    pn_scene_free(&s);
}

/* Leaks: a wall standing on the ground (touching it) blocks every shadow ray that passes below its
 * top edge, however close to its foot the shading point is. */
static void test_no_leak_at_contact(void **st) {
    (void)st;
    const char *json =
        "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
        "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":4,\"height\":4},"
        "\"materials\":{\"m\":{\"albedo\":[0.5,0.5,0.5]}},"
        "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-2,-2,0],\"edge1\":[4,0,0],\"edge2\":[0,4,0],\"material\":\"m\"},"
        "{\"type\":\"parallelogram\",\"origin\":[0,-2,0],\"edge1\":[0,4,0],\"edge2\":[0,0,1],\"material\":\"m\"}],"
        "\"lights\":[{\"type\":\"parallelogram\",\"origin\":[0.5,-0.5,0.5],\"edge1\":[0,1,0],\"edge2\":[0,0,0.4],\"radiance\":[1,1,1],\"two_sided\":true}]}";
    pn_scene s = load(json);
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    for (int k = 1; k <= 11; ++k) {
        double gap = pow(10.0, -k);
        pn_vec3 x = pn_v3(-gap, 0.0, 0.0); /* on the ground, just behind the wall */
        for (double yy = -0.5; yy <= 0.5; yy += 0.125)
            for (double zz = 0.5; zz <= 0.9; zz += 0.1)
                assert_true(pn_world_occluded(w, x, pn_v3(0.5, yy, zz), 0, 2));
    }
    pn_world_free(w);
    pn_scene_free(&s);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vec_and_basis),        cmocka_unit_test(test_ortho_pixel_mapping),  cmocka_unit_test(test_perspective_mapping),
        cmocka_unit_test(test_intersect_parallelogram), cmocka_unit_test(test_intersect_triangle),
        cmocka_unit_test(test_intersect_disk_sphere), cmocka_unit_test(test_bvh_matches_brute_force),
        cmocka_unit_test(test_no_self_intersection), cmocka_unit_test(test_no_leak_at_contact),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
