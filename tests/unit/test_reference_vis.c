/* test_reference_vis.c - exact visibility: shadows against closed forms, the hybrid path against
 * the fully exact one, continuity, degenerate inputs, refusals.
 *
 * Expected values are Howell's closed forms (B-3 by signed superposition of corner rectangles,
 * B-12 disks) for configurations whose visible part is known by construction (an occluder whose
 * shadow is exactly a half, a centred square, a strip), and independent quadrature. Deterministic
 * (fixed-seed LCG for sample points). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "ref_arc.h"
#include "ref_scene.h"
#include "penumbra/scene/scene.h"

static void check_rel(double got, double want, double tol, const char *what) {
    double err = fabs(got - want) / fmax(fabs(want), 1e-300);
    if (!(err <= tol)) {
        print_error("%s: got %.17g want %.17g (rel err %.3g > %.3g)\n", what, got, want, err, tol);
        fail();
    }
}

/* Howell B-3, and a rectangle [x0,x1] x [y0,y1] (relative to the receiver's foot point) at
 * height h by signed corners. */
static double b3(double a, double b, double c) {
    double A = a / c, B = b / c;
    return 1.0 / (2.0 * PN_PI) *
           (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B)));
}
static double corner(double a, double b, double h) {
    if (a == 0 || b == 0) return 0;
    return copysign(1.0, a) * copysign(1.0, b) * b3(fabs(a), fabs(b), h);
}
static double rect_E(double x0, double x1, double y0, double y1, double h) {
    return PN_PI * (corner(x1, y1, h) - corner(x0, y1, h) - corner(x1, y0, h) + corner(x0, y0, h));
}

/* ---- scenes from snippets ----------------------------------------------------------------- */

static char json_buf[16384];
static const char *make_scene(const char *shapes, const char *lights) {
    snprintf(json_buf, sizeof json_buf,
             "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
             "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":8,\"height\":8},"
             "\"materials\":{\"m\":{\"albedo\":[0.5,0.5,0.5]}},\"shapes\":[%s],\"lights\":[%s]}",
             shapes, lights);
    return json_buf;
}

#define GROUND "{\"type\":\"parallelogram\",\"origin\":[-9,-9,0],\"edge1\":[18,0,0],\"edge2\":[0,18,0],\"material\":\"m\"}"
#define SQUARE_LIGHT "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[1,1,1]}"
#define DISK_LIGHT "{\"type\":\"disk\",\"center\":[0,0,2],\"normal\":[0,0,-1],\"radius\":0.5,\"radiance\":[1,1,1]}"
#define SPHERE_LIGHT "{\"type\":\"sphere\",\"center\":[0,0,2],\"radius\":0.5,\"radiance\":[1,1,1]}"

typedef struct loaded {
    pn_scene scene;
    pn_ref_scene rs;
    pn_ref_work work;
    pn_error err;
    int init_rc;
} loaded;

static loaded *load(const char *json, int flags) {
    loaded *L = calloc(1, sizeof *L);
    assert_non_null(L);
    if (pn_scene_load_string(json, "test.json", &L->scene, &L->err)) {
        print_error("scene: %s\n", L->err.msg);
        fail();
    }
    L->init_rc = pn_ref_scene_init(&L->rs, &L->scene, &L->err);
    L->rs.vis_flags = flags;
    return L;
}

static void unload(loaded *L) {
    pn_ref_work_free(&L->work);
    pn_ref_scene_free(&L->rs);
    pn_scene_free(&L->scene);
    free(L);
}

/* Total E (red channel) at x for normal n; NAN with L->err set on failure. */
static double E_at(loaded *L, pn_vec3 x, pn_vec3 n) {
    double E[3 * 8];
    assert_true(L->scene.nlights <= 8);
    assert_int_equal(L->init_rc, 0);
    if (pn_ref_irradiance(&L->rs, x, n, -1, E, &L->work, &L->err)) return NAN;
    double s = 0;
    for (size_t l = 0; l < L->scene.nlights; l++) s += E[3 * l];
    return s;
}

static double E_scene(const char *shapes, const char *lights, pn_vec3 x, pn_vec3 n, int flags) {
    loaded *L = load(make_scene(shapes, lights), flags);
    double e = E_at(L, x, n);
    if (isnan(e)) print_error("irradiance: %s\n", L->err.msg);
    unload(L);
    return e;
}

static const pn_vec3 UP = {0, 0, 1};

/* ---- shadows with known visible parts ----------------------------------------------------- */

static void test_full_umbra_is_zero(void **state) {
    (void)state;
    const char *occ = GROUND ",{\"type\":\"parallelogram\",\"origin\":[-3,-3,1],\"edge1\":[6,0,0],\"edge2\":[0,6,0],\"material\":\"m\"}";
    for (int f = 0; f < 2; f++) {
        assert_true(E_scene(occ, SQUARE_LIGHT, pn_v3(0.1, 0.2, 0), UP, f) == 0.0);
        assert_true(E_scene(occ, DISK_LIGHT, pn_v3(0.1, 0.2, 0), UP, f) == 0.0);
        assert_true(E_scene(occ, SPHERE_LIGHT, pn_v3(0.1, 0.2, 0), UP, f) == 0.0);
    }
}

/* An occluder whose shadow (scale 2 from x at the origin) covers exactly s >= 0. */
#define HALF_OCC GROUND ",{\"type\":\"parallelogram\",\"origin\":[0,-5,1],\"edge1\":[5,0,0],\"edge2\":[0,10,0],\"material\":\"m\"}"

static void test_occluder_hides_exactly_half(void **state) {
    (void)state;
    pn_vec3 x = pn_v3(0, 0, 0);
    for (int f = 0; f < 2; f++) {
        check_rel(E_scene(HALF_OCC, SQUARE_LIGHT, x, UP, f), rect_E(-0.5, 0, -0.5, 0.5, 2), 1e-14, "square half");
        check_rel(E_scene(HALF_OCC, DISK_LIGHT, x, UP, f), 0.5 * PN_PI * 0.25 / (4 + 0.25), 1e-14, "disk half");
        double s2 = 0.25 / 4.0; /* sin^2(sigma) */
        check_rel(E_scene(HALF_OCC, SPHERE_LIGHT, x, UP, f), 0.5 * PN_PI * s2, 1e-14, "sphere half");
    }
}

/* A centred square occluder: the light with a square hole of half-side 2q. */
static void test_square_with_square_hole(void **state) {
    (void)state;
    const char *occ = GROUND ",{\"type\":\"parallelogram\",\"origin\":[-0.15,-0.15,1],\"edge1\":[0.3,0,0],\"edge2\":[0,0.3,0],\"material\":\"m\"}";
    double want = 4 * PN_PI * (b3(0.5, 0.5, 2) - b3(0.3, 0.3, 2));
    for (int f = 0; f < 2; f++) check_rel(E_scene(occ, SQUARE_LIGHT, pn_v3(0, 0, 0), UP, f), want, 1e-13, "hole");
    /* A parallel disk occluder under the square light: a circular hole (B-12 coaxial). */
    const char *dk = GROUND ",{\"type\":\"disk\",\"center\":[0,0,1],\"normal\":[0,0,1],\"radius\":0.1,\"material\":\"m\"}";
    double hole = PN_PI * 0.04 / (4 + 0.04);
    for (int f = 0; f < 2; f++)
        check_rel(E_scene(dk, SQUARE_LIGHT, pn_v3(0, 0, 0), UP, f), 4 * PN_PI * b3(0.5, 0.5, 2) - hole, 1e-13, "disk hole");
    /* ... and under the disk light: an annulus. */
    for (int f = 0; f < 2; f++)
        check_rel(E_scene(dk, DISK_LIGHT, pn_v3(0, 0, 0), UP, f), PN_PI * 0.25 / 4.25 - hole, 1e-13, "annulus");
}

/* A vertical wall touching the light plane (z from 1 to 2 at x = 0): from (0.3, 0, 0) it hides
 * the strip [-0.3, 0] of the light (top edge in the light plane, bottom edge projected x2). */
static void test_occluder_touching_light(void **state) {
    (void)state;
    const char *wall = GROUND ",{\"type\":\"parallelogram\",\"origin\":[0,-5,1],\"edge1\":[0,10,0],\"edge2\":[0,0,1],\"material\":\"m\"}";
    double want = rect_E(-0.8, -0.6, -0.5, 0.5, 2) + rect_E(-0.3, 0.2, -0.5, 0.5, 2);
    for (int f = 0; f < 2; f++) check_rel(E_scene(wall, SQUARE_LIGHT, pn_v3(0.3, 0, 0), UP, f), want, 1e-13, "wall");
}

/* Occluders lying in the receiver's plane or in the light's plane hide nothing. */
static void test_occluder_in_receiver_or_light_plane(void **state) {
    (void)state;
    const char *flat = GROUND ",{\"type\":\"parallelogram\",\"origin\":[0.05,-1,0],\"edge1\":[1,0,0],\"edge2\":[0,2,0],\"material\":\"m\"},"
                              "{\"type\":\"triangle\",\"vertices\":[[0.5,-0.5,2],[3,-0.5,2],[0.5,2,2]],\"material\":\"m\"}";
    double want = 4 * PN_PI * b3(0.5, 0.5, 2);
    for (int f = 0; f < 2; f++) check_rel(E_scene(flat, SQUARE_LIGHT, pn_v3(0, 0, 0), UP, f), want, 1e-14, "flat");
}

/* Shading points exactly on shadow boundaries: the shadow edge on the light's edge (nothing
 * hidden), the shadow covering the light exactly from one edge (umbra), and exactly half. */
static void test_point_on_shadow_boundary(void **state) {
    (void)state;
    const char *occ = GROUND ",{\"type\":\"parallelogram\",\"origin\":[0.25,-3,1],\"edge1\":[3,0,0],\"edge2\":[0,6,0],\"material\":\"m\"}";
    for (int f = 0; f < 2; f++) {
        check_rel(E_scene(occ, SQUARE_LIGHT, pn_v3(0, 0, 0), UP, f), 4 * PN_PI * b3(0.5, 0.5, 2), 1e-14, "edge on edge");
        assert_true(E_scene(occ, SQUARE_LIGHT, pn_v3(1, 0, 0), UP, f) == 0.0);
        check_rel(E_scene(occ, SQUARE_LIGHT, pn_v3(0.5, 0, 0), UP, f), rect_E(-1, -0.5, -0.5, 0.5, 2), 1e-14, "half");
    }
}

/* A flat mesh light (two triangles) equals the parallelogram; its coplanar triangles do not
 * occlude each other. A two-sided light seen from behind equals the mirrored configuration. */
static void test_mesh_and_two_sided_lights(void **state) {
    (void)state;
    const char *mesh = "{\"type\":\"mesh\",\"positions\":[[-0.5,-0.5,2],[0.5,-0.5,2],[0.5,0.5,2],[-0.5,0.5,2]],"
                       "\"indices\":[[0,2,1],[0,3,2]],\"radiance\":[1,1,1]}";
    pn_vec3 x = pn_v3(0.3, -0.1, 0), n = pn_normalize(pn_v3(0.2, 0.3, 1));
    double want = E_scene(GROUND, SQUARE_LIGHT, x, n, 0);
    check_rel(E_scene(GROUND, mesh, x, n, 0), want, 1e-14, "mesh light");
    const char *up = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[1,0,0],\"edge2\":[0,1,0],\"radiance\":[1,1,1],\"two_sided\":true}";
    const char *up1 = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[1,0,0],\"edge2\":[0,1,0],\"radiance\":[1,1,1]}";
    check_rel(E_scene(GROUND, up, pn_v3(0, 0, 0), UP, 0), 4 * PN_PI * b3(0.5, 0.5, 2), 1e-14, "two-sided back");
    assert_true(E_scene(GROUND, up1, pn_v3(0, 0, 0), UP, 0) == 0.0); /* one-sided, from behind */
}

/* ---- exactness ---------------------------------------------------------------------------- */

static uint64_t lcg_state = 0x853c49e6748fea9bull;
static double lcg(void) {
    lcg_state = lcg_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(lcg_state >> 11) * 0x1.0p-53;
}

static loaded *load_file(const char *name, int flags) {
    char path[512];
    snprintf(path, sizeof path, "%s/scenes/%s", PN_SOURCE_DIR, name);
    loaded *L = calloc(1, sizeof *L);
    assert_non_null(L);
    if (pn_scene_load(path, &L->scene, &L->err)) {
        print_error("%s\n", L->err.msg);
        fail();
    }
    L->init_rc = pn_ref_scene_init(&L->rs, &L->scene, &L->err);
    L->rs.vis_flags = flags;
    return L;
}

/* The hybrid path (clip and project in double, exact Booleans) against the fully exact path
 * (every construction in exact rationals) on penumbra points of canonical scenes: they must
 * agree to 1e-15 of the unoccluded value at the point. */
static void hybrid_vs_exact(const char *scene, double lo, double hi, int count) {
    loaded *H = load_file(scene, 0), *X = load_file(scene, PN_VIS_EXACT);
    assert_int_equal(H->init_rc, 0);
    double *eh = malloc(count * sizeof *eh), *ex = malloc(count * sizeof *ex), emax = 0;
    pn_vec3 *xs = malloc(count * sizeof *xs);
    int booleans = 0;
    for (int i = 0; i < count; i++) {
        pn_vec3 x = pn_v3(lo + (hi - lo) * lcg(), lo + (hi - lo) * lcg(), 0);
        pn_vec3 n = i % 3 ? UP : pn_normalize(pn_v3(lcg() - 0.5, lcg() - 0.5, 1));
        uint64_t before = H->work.stats.boolean;
        xs[i] = x;
        eh[i] = E_at(H, x, n);
        ex[i] = E_at(X, x, n);
        booleans += H->work.stats.boolean > before;
        emax = fmax(emax, eh[i]);
    }
    double worst = 0;
    for (int i = 0; i < count; i++) {
        double d = fabs(eh[i] - ex[i]) / emax; /* relative to the brightest point sampled */
        worst = fmax(worst, d);
        if (!(d <= 1e-15)) {
            print_error("%s at (%.17g, %.17g): hybrid %.17g exact %.17g\n", scene, xs[i].x, xs[i].y, eh[i], ex[i]);
            fail();
        }
    }
    print_message("%s: %d points (%d through the Boolean), worst |hybrid - exact| / E_max = %.3g\n", scene, count,
                  booleans, worst);
    assert_true(booleans > count / 4); /* the sample really exercised the penumbra */
    free(eh), free(ex), free(xs);
    unload(H);
    unload(X);
}

static void test_hybrid_equals_exact(void **state) {
    (void)state;
    hybrid_vs_exact("soft_shadow.json", -0.8, 1.2, 60);
    hybrid_vs_exact("triangle_square.json", -0.9, 0.9, 40);
    hybrid_vs_exact("disk_triangle.json", -0.9, 0.9, 30); /* circle-segment engine */
}

/* Perturbing the occluder by 1e-12 (and the receiver by 1e-12) moves E by O(1e-12): no jumps at
 * the rounding level, where a double-precision Boolean would create or lose slivers. */
static void test_continuity_under_perturbation(void **state) {
    (void)state;
    char occ[512];
    double base = 0;
    pn_vec3 x = pn_v3(0.4137, 0.1212, 0);
    for (int k = 0; k <= 4; k++) {
        double d = k * 1e-12;
        snprintf(occ, sizeof occ, GROUND ",{\"type\":\"parallelogram\",\"origin\":[%.17g,%.17g,1],\"edge1\":[0.5,0,0],"
                 "\"edge2\":[0,0.5,0],\"material\":\"m\"}", -0.0129 + d, -0.2363 - d);
        double e = E_scene(occ, SQUARE_LIGHT, x, UP, 0);
        if (k == 0) base = e;
        assert_true(e > 0.01 && e < 4 * PN_PI * b3(0.5, 0.5, 2));
        assert_true(fabs(e - base) <= 10 * d); /* |dE/dposition| < 10 here */
    }
    /* Receiver steps of 1e-12 across the point where the occluder's shadow edge meets the
     * light's edge (x = 0.0258 + ...): finite, monotone steps. */
    snprintf(occ, sizeof occ, GROUND ",{\"type\":\"parallelogram\",\"origin\":[0.25,-3,1],\"edge1\":[3,0,0],\"edge2\":[0,6,0],\"material\":\"m\"}");
    loaded *L = load(make_scene(occ, SQUARE_LIGHT), 0);
    double prev = E_at(L, pn_v3(-4e-12, 0, 0), UP);
    for (int k = -3; k <= 4; k++) {
        double e = E_at(L, pn_v3(k * 1e-12, 0, 0), UP);
        assert_true(isfinite(e) && e <= prev + 1e-15 && prev - e <= 1e-10);
        prev = e;
    }
    unload(L);
}

/* ---- refusals ----------------------------------------------------------------------------- */

static void expect_refusal(const char *shapes, const char *lights, const char *needle) {
    loaded *L = load(make_scene(shapes, lights), 0);
    int rc = L->init_rc;
    if (rc == 0) {
        double E[3 * 8];
        rc = pn_ref_irradiance(&L->rs, pn_v3(0.05, 0.02, 0), UP, -1, E, &L->work, &L->err);
    }
    assert_int_equal(rc, -1);
    assert_int_equal(L->err.status, PN_EXIT_BAD_INPUT);
    if (!strstr(L->err.msg, needle)) {
        print_error("message '%s' lacks '%s'\n", L->err.msg, needle);
        fail();
    }
    unload(L);
}

static void test_unsupported_inputs_refused(void **state) {
    (void)state;
    expect_refusal(GROUND ",{\"type\":\"sphere\",\"center\":[0,0,1],\"radius\":0.2,\"material\":\"m\"}", DISK_LIGHT,
                   "shapes[1] (sphere)");
    expect_refusal(GROUND ",{\"type\":\"sphere\",\"center\":[0,0,2],\"radius\":0.2,\"material\":\"m\"}", SQUARE_LIGHT,
                   "crosses the light's plane");
    expect_refusal(GROUND ",{\"type\":\"disk\",\"center\":[0,0,1],\"normal\":[0.3,0,1],\"radius\":0.2,\"material\":\"m\"}",
                   SQUARE_LIGHT, "ellipse");
    expect_refusal(GROUND ",{\"type\":\"parallelogram\",\"origin\":[-0.1,-0.1,1],\"edge1\":[0.2,0,0],\"edge2\":[0,0.2,0],\"material\":\"m\"}",
                   SPHERE_LIGHT "," "{\"type\":\"disk\",\"center\":[3,0,1],\"normal\":[0,0,-1],\"radius\":0.2,\"radiance\":[1,1,1],\"emission\":\"isotropic\"}",
                   "isotropic");
    /* A sphere that cannot reach the light's frustum is no problem. */
    double e = E_scene(GROUND ",{\"type\":\"sphere\",\"center\":[5,5,1],\"radius\":0.2,\"material\":\"m\"}", SQUARE_LIGHT,
                       pn_v3(0, 0, 0), UP, 0);
    check_rel(e, 4 * PN_PI * b3(0.5, 0.5, 2), 1e-14, "far sphere");
}

/* ---- sphere occluders (regions of directions) -------------------------------------------- */

/* A sphere seen from x covers a cap of directions: above the horizon it takes
 * pi sin^2(sigma) cos(theta) from E/L when the cap lies inside the light's cone. */
static double cap_E(pn_vec3 x, pn_vec3 n, pn_vec3 c, double r) {
    pn_vec3 w = pn_sub(c, x);
    double d = pn_length(w);
    return PN_PI * (r / d) * (r / d) * pn_dot(n, w) / d;
}

static void test_sphere_occluders(void **state) {
    (void)state;
    pn_vec3 x = pn_v3(0, 0, 0), n = pn_normalize(pn_v3(0.1, -0.2, 1));
    const char *ball = GROUND ",{\"type\":\"sphere\",\"center\":[0.05,0.02,1],\"radius\":0.1,\"material\":\"m\"}";
    for (int f = 0; f < 2; f++) {
        /* inside the square light's cone: the light minus the cap */
        double want = E_scene(GROUND, SQUARE_LIGHT, x, n, 0) - cap_E(x, n, pn_v3(0.05, 0.02, 1), 0.1);
        check_rel(E_scene(ball, SQUARE_LIGHT, x, n, f), want, 1e-13, "sphere under square light");
        /* a sphere light with a coaxial sphere occluder: a ring of directions */
        const char *cax = GROUND ",{\"type\":\"sphere\",\"center\":[0,0,1],\"radius\":0.1,\"material\":\"m\"}";
        check_rel(E_scene(cax, SPHERE_LIGHT, x, UP, f), PN_PI * (0.25 * 0.25 - 0.1 * 0.1), 1e-13, "ring");
        /* together with the half occluder: a sphere in the hidden half changes nothing, one in
         * the visible half takes its cap */
        const char *hid = HALF_OCC ",{\"type\":\"sphere\",\"center\":[0.25,0,1.3],\"radius\":0.05,\"material\":\"m\"}";
        const char *vis = HALF_OCC ",{\"type\":\"sphere\",\"center\":[-0.25,0,1.3],\"radius\":0.05,\"material\":\"m\"}";
        double half = rect_E(-0.5, 0, -0.5, 0.5, 2);
        check_rel(E_scene(hid, SQUARE_LIGHT, x, UP, f), half, 1e-13, "sphere in the hidden half");
        check_rel(E_scene(vis, SQUARE_LIGHT, x, UP, f), half - cap_E(x, UP, pn_v3(-0.25, 0, 1.3), 0.05), 1e-13,
                  "sphere in the visible half");
    }
    /* A light crossing the receiver's horizon with a sphere in front, tilted receiver: the cap
     * lies above the horizon and inside the light's cone, so E = Lambert(clipped light) - cap. */
    pn_vec3 xt = pn_v3(0.1, 0, 0), nt = pn_normalize(pn_v3(1, 0, 0.2)); /* horizon cuts the light at s = -0.3 */
    double want = E_scene(GROUND, SQUARE_LIGHT, xt, nt, 0) - cap_E(xt, nt, pn_v3(0.05, 0.02, 1), 0.1);
    check_rel(E_scene(ball, SQUARE_LIGHT, xt, nt, 0), want, 1e-13, "horizon and cap");
}

/* ---- isotropic polygons ------------------------------------------------------------------- */

/* int n.(p-x)/|p-x|^3 over the rectangle [x0,x1] x [y0,y1] at height h (receiver at origin), by
 * 64 x 64 Gauss-Legendre on 8 x 8 panels. */
static double iso_quadrature(pn_vec3 n, double x0, double x1, double y0, double y1, double h) {
    double g[64], w[64];
    pn_ref_gauss_legendre(64, g, w);
    double s = 0;
    for (int a = 0; a < 8; a++)
        for (int b = 0; b < 8; b++)
            for (int i = 0; i < 64; i++)
                for (int j = 0; j < 64; j++) {
                    double px = x0 + (x1 - x0) * (a + 0.5 + 0.5 * g[i]) / 8, py = y0 + (y1 - y0) * (b + 0.5 + 0.5 * g[j]) / 8;
                    double r2 = px * px + py * py + h * h;
                    double f = (n.x * px + n.y * py + n.z * h) / (r2 * sqrt(r2));
                    s += w[i] * w[j] * f;
                }
    return s * (x1 - x0) * (y1 - y0) / 256.0;
}

static void test_isotropic_polygon(void **state) {
    (void)state;
    const char *iso = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[1,1,1],\"emission\":\"isotropic\"}";
    pn_vec3 n = pn_normalize(pn_v3(0.3, -0.2, 1));
    check_rel(E_scene(GROUND, iso, pn_v3(0, 0, 0), n, 0), iso_quadrature(n, -0.5, 0.5, -0.5, 0.5, 2), 1e-12, "iso");
    check_rel(E_scene(GROUND, iso, pn_v3(0.7, 0.2, 0), UP, 0), iso_quadrature(UP, -1.2, -0.2, -0.7, 0.3, 2), 1e-12, "iso offset");
    /* Half hidden: the visible half [-0.5, 0] x [-0.5, 0.5]. */
    for (int f = 0; f < 2; f++)
        check_rel(E_scene(HALF_OCC, iso, pn_v3(0, 0, 0), n, f), iso_quadrature(n, -0.5, 0, -0.5, 0.5, 2), 1e-12, "iso half");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_full_umbra_is_zero),
        cmocka_unit_test(test_occluder_hides_exactly_half),
        cmocka_unit_test(test_square_with_square_hole),
        cmocka_unit_test(test_occluder_touching_light),
        cmocka_unit_test(test_occluder_in_receiver_or_light_plane),
        cmocka_unit_test(test_point_on_shadow_boundary),
        cmocka_unit_test(test_mesh_and_two_sided_lights),
        cmocka_unit_test(test_hybrid_equals_exact),
        cmocka_unit_test(test_continuity_under_perturbation),
        cmocka_unit_test(test_unsupported_inputs_refused),
        cmocka_unit_test(test_sphere_occluders),
        cmocka_unit_test(test_isotropic_polygon),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
