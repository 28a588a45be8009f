/* test_render.c - the estimators and the render loop against closed forms.
 *
 * Every statistical check is |estimate - exact| <= 4.5 standard errors (the renderer's own
 * stderr / variance layer), two-sided false-alarm rate 2 Q(4.5) = 6.8e-6 per check. A run makes
 * N_Z_CHECKS = 43 of them (39 expect_close against closed forms, 4 pairwise z-scores in
 * test_light_selection; main() counts them and fails when the count differs), so the family-wise
 * false-alarm rate of a correct renderer is 1 - (1 - 6.8e-6)^43 = 2.9e-4 per run (treating the
 * checks as independent; Bonferroni bounds it by 43 x 6.8e-6 = 2.9e-4 whatever their
 * dependence). Seeds are fixed, so a run is reproducible; the rate says how unlucky a seed would
 * have to be for a correct renderer to fail. Mutation checks (a planted wrong warp)
 * demand |z| > 8, which a correct renderer reaches with probability ~1e-15. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "test_scene_util.h"

#include "penumbra/render/render.h"
#include "penumbra/util/simd.h"

#define Z_OK 4.5
#define N_Z_CHECKS 43 /* the 4.5-sigma checks of one run: the header's family-wise rate counts these */
static int n_z_checks;

static const char *head =
    "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
    "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":16,\"height\":16},"
    "\"materials\":{\"g\":{\"albedo\":[0.5,0.5,0.5]}},"
    "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-2,-2,0],\"edge1\":[4,0,0],\"edge2\":[0,4,0],\"material\":\"g\"}%s],"
    "\"lights\":[%s]}";

static pn_scene make_scene(const char *extra_shapes, const char *lights) {
    char json[8192];
    snprintf(json, sizeof json, head, extra_shapes, lights);
    return pn_test_scene(json);
}

typedef struct est { double E, se; } est;

/* E (red channel) at probe (x, n) with spp x shadow_rays samples of `ls`. */
static est probe(pn_scene *s, pn_light_sampling ls, pn_pattern pat, pn_disk_warp dw, pn_vec3 x, pn_vec3 n,
                 int spp, int rays, uint64_t seed) {
    s->render.light_sampling = ls;
    s->render.pattern = pat;
    s->render.spp = spp;
    s->render.shadow_rays = rays;
    s->render.seed = seed;
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(s, &w, &err), 0);
    pn_integrator it;
    if (pn_integrator_init(&it, s, w, &s->render, dw, PN_TRI_CONDITIONAL, &err)) {
        print_error("%s\n", err.msg);
        fail();
    }
    pn_probe p = {x, pn_normalize(n)};
    double E[1][3], se[1][3];
    pn_render_stats st;
    assert_int_equal(pn_render_probes(&it, &p, 1, 2, true, E, se, &st, &err), 0);
    pn_integrator_free(&it);
    pn_world_free(w);
    est r = {E[0][0], se[0][0]};
    return r;
}

/* |estimate - exact| <= 4.5 se, plus a rounding floor of 1e-12 relative: some estimators have
 * zero variance at symmetric points (isotropic solid-angle sampling below a parallel light). */
static void expect_close(const char *what, est e, double exact) {
    double z = (e.E - exact) / e.se;
    n_z_checks++;
    if (!(fabs(e.E - exact) <= Z_OK * e.se + 1e-12 * fabs(exact))) {
        print_error("%s: estimate %.9g +- %.3g, exact %.9g, z = %.2f\n", what, e.E, e.se, exact, z);
        fail();
    }
}

/* Howell B-3: element below the corner of a parallel a x b rectangle at distance c. */
static double howell_corner(double a, double b, double c) {
    double A = a / c, B = b / c;
    return (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B))) /
           (2 * PN_PI);
}

static const char *square_light = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],"
                                  "\"edge2\":[1,0,0],\"radiance\":[20,20,20]%s}";

/* E = pi L F with F = 4 F_corner(0.5, 0.5, 2) below the centre of the soft-shadow light. (A bare
 * "E = 4 L F" omits the pi of E/L = pi F: docs/reference.md.) */
static void test_square_light_all_estimators(void **st) {
    (void)st;
    char l[512];
    snprintf(l, sizeof l, square_light, "");
    pn_scene s = make_scene("", l);
    double exact = PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    pn_vec3 x = pn_v3(0, 0, 0), n = pn_v3(0, 0, 1);
    expect_close("area/independent", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 1), exact);
    expect_close("area/stratified", probe(&s, PN_LS_AREA, PN_PATTERN_STRATIFIED, PN_DISK_POLAR, x, n, 16, 4096, 2), exact);
    expect_close("area/grid", probe(&s, PN_LS_AREA, PN_PATTERN_GRID, PN_DISK_POLAR, x, n, 16, 4096, 3), exact);
    expect_close("cosine", probe(&s, PN_LS_COSINE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 65536, 4), exact);
    expect_close("hemisphere", probe(&s, PN_LS_HEMISPHERE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 65536, 5), exact);
    expect_close("solid-angle", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 30), exact);
    expect_close("solid-angle/sobol", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_SOBOL, PN_DISK_POLAR, x, n, 16, 4096, 31), exact);
    expect_close("area/halton", probe(&s, PN_LS_AREA, PN_PATTERN_HALTON, PN_DISK_POLAR, x, n, 16, 4096, 32), exact);
    s.render.mis_heuristic = PN_MIS_BALANCE;
    expect_close("mis balance", probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 33), exact);
    s.render.mis_heuristic = PN_MIS_POWER;
    expect_close("mis power", probe(&s, PN_LS_MIS, PN_PATTERN_STRATIFIED, PN_DISK_POLAR, x, n, 16, 4096, 34), exact);
    /* An off-axis point by superposition of four corner rectangles: x = (0.3, -0.2). */
    pn_vec3 x2 = pn_v3(0.3, -0.2, 0);
    double F2 = howell_corner(0.8, 0.3, 2) + howell_corner(0.8, 0.7, 2) + howell_corner(0.2, 0.3, 2) + howell_corner(0.2, 0.7, 2);
    expect_close("area off-axis", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x2, n, 16, 4096, 6), PN_PI * 20 * F2);
    expect_close("solid-angle off-axis", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x2, n, 16, 4096, 35), PN_PI * 20 * F2);
    expect_close("mis off-axis", probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x2, n, 16, 4096, 36), PN_PI * 20 * F2);
    pn_scene_free(&s);
}

/* Stratified vs independent: the spread of 200 independent estimates of 64 samples each.
 * Below the light's centre the integrand is ~ f0 - c (x^2 + y^2) on the light; a jittered 8x8 grid
 * then cuts the variance of the mean by about 13 (within-cell variance of x^2 is ~x^2 h^2 / 3 with
 * h = 1/8, against Var[x^2] = 1/180 over the light). Requiring > 4: with 200 replicas each MSE has
 * relative spread ~0.1, so a correct stratifier fails with probability < 1e-9; an unstratified
 * one (ratio ~1) passes with similar odds. */
static void test_stratified_beats_independent(void **st) {
    (void)st;
    char l[512];
    snprintf(l, sizeof l, square_light, "");
    pn_scene s = make_scene("", l);
    double exact = PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    double ss[2] = {0, 0};
    pn_pattern pats[2] = {PN_PATTERN_INDEPENDENT, PN_PATTERN_STRATIFIED};
    for (int p = 0; p < 2; ++p)
        for (int k = 0; k < 200; ++k) {
            est e = probe(&s, PN_LS_AREA, pats[p], PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 1, 64, 100 + (uint64_t)k);
            ss[p] += (e.E - exact) * (e.E - exact);
        }
    if (!(ss[1] * 4 < ss[0])) {
        print_error("stratified MSE %.3g not < independent MSE %.3g / 4\n", ss[1] / 200, ss[0] / 200);
        fail();
    }
    pn_scene_free(&s);
}

/* Isotropic emission drops the emitter cosine: E = L * (solid angle of the light), and the solid
 * angle of a square of half-side a at height h seen from below its centre is 4 asin(a^2/(a^2+h^2)). */
static void test_isotropic_square(void **st) {
    (void)st;
    char l[512];
    snprintf(l, sizeof l, square_light, ",\"emission\":\"isotropic\"");
    pn_scene s = make_scene("", l);
    double exact = 20.0 * 4.0 * asin(0.25 / (0.25 + 4.0)) * 1.0; /* cos_x = h/r is in the integrand */
    /* E = L int cos_x / r^2 dA = L int h / r^3 dA = L * Omega. */
    expect_close("isotropic area", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 7), exact);
    expect_close("isotropic solid-angle", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 37), exact);
    expect_close("isotropic mis", probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 38), exact);
    expect_close("isotropic cosine", probe(&s, PN_LS_COSINE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 65536, 8), exact);
    pn_scene_free(&s);
}

/* Howell B-12: coaxial parallel disk, F = r^2 / (h^2 + r^2). Every correct disk warp agrees; the
 * naive one (r = R U) is caught. */
static void test_disk_light_warps(void **st) {
    (void)st;
    pn_scene s = make_scene("", "{\"type\":\"disk\",\"center\":[0.1,0.2,1.5],\"normal\":[0,0,-1],\"radius\":0.7,\"radiance\":[3,3,3]}");
    double exact = PN_PI * 3.0 * 0.49 / (2.25 + 0.49);
    pn_vec3 x = pn_v3(0.1, 0.2, 0), n = pn_v3(0, 0, 1);
    expect_close("disk polar", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 9), exact);
    expect_close("disk concentric", probe(&s, PN_LS_AREA, PN_PATTERN_STRATIFIED, PN_DISK_CONCENTRIC, x, n, 16, 4096, 10), exact);
    expect_close("disk rejection", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_REJECTION, x, n, 16, 4096, 11), exact);
    expect_close("disk solid-angle", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 39), exact);
    expect_close("disk mis", probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 40), exact);
    est bad = probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_NAIVE, x, n, 16, 4096, 12);
    double z = (bad.E - exact) / bad.se;
    if (!(fabs(z) > 8)) {
        print_error("naive disk warp not detected: z = %.2f\n", z);
        fail();
    }
    /* Offset parallel disk (Howell B-13), a = 0.5 from the axis. */
    double h = 1.5, r = 0.7, a = 0.5;
    double F = 0.5 * (1 - (h * h + a * a - r * r) / sqrt(pow(h * h + a * a + r * r, 2) - 4 * a * a * r * r));
    expect_close("disk offset", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0.6, 0.2, 0), n, 16, 4096, 13), PN_PI * 3 * F);
    pn_scene_free(&s);
}

/* Sphere: E = pi L (R/d)^2 cos(theta) while the sphere is above the horizon (Snyder 1996). */
static void test_sphere_light(void **st) {
    (void)st;
    pn_scene s = make_scene("", "{\"type\":\"sphere\",\"center\":[0.3,0,2],\"radius\":0.4,\"radiance\":[2,2,2]}");
    pn_vec3 c = pn_v3(0.3, 0, 2);
    pn_vec3 x = pn_v3(-0.5, 0.4, 0), n = pn_v3(0, 0, 1);
    pn_vec3 d = pn_sub(c, x);
    double dist = pn_length(d), cos_t = d.z / dist;
    double exact = PN_PI * 2.0 * (0.16 / (dist * dist)) * cos_t;
    expect_close("sphere area", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 14), exact);
    expect_close("sphere solid-angle", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 41), exact);
    expect_close("sphere mis", probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 4096, 42), exact);
    expect_close("sphere cosine", probe(&s, PN_LS_COSINE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 65536, 15), exact);
    pn_scene_free(&s);
}

/* Triangles: the square split along its diagonal; below the centre each half gives half of E by
 * symmetry. A mesh of the two halves gives all of it. */
static void test_triangle_and_mesh_lights(void **st) {
    (void)st;
    double full = PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    /* (v1-v0) x (v2-v0) must point down: v0 (-0.5,-0.5), v1 (-0.5,0.5), v2 (0.5,-0.5). */
    pn_scene s = make_scene("", "{\"type\":\"triangle\",\"vertices\":[[-0.5,-0.5,2],[-0.5,0.5,2],[0.5,-0.5,2]],\"radiance\":[20,20,20]}");
    expect_close("triangle", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 16), 0.5 * full);
    pn_scene_free(&s);
    s = make_scene("", "{\"type\":\"mesh\",\"positions\":[[-0.5,-0.5,2],[-0.5,0.5,2],[0.5,-0.5,2],[0.5,0.5,2]],"
                       "\"indices\":[[0,1,2],[2,1,3]],\"radiance\":[20,20,20]}");
    expect_close("mesh", probe(&s, PN_LS_AREA, PN_PATTERN_STRATIFIED, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 17), full);
    expect_close("mesh solid-angle", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 43), full);
    expect_close("mesh mis", probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 44), full);
    expect_close("mesh cosine", probe(&s, PN_LS_COSINE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 65536, 18), full);
    pn_scene_free(&s);
}

/* One-sided lights are dark from behind; two-sided ones are not. */
static void test_sidedness(void **st) {
    (void)st;
    char l[512];
    snprintf(l, sizeof l, "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[1,0,0],\"edge2\":[0,1,0],\"radiance\":[20,20,20]%s}", "");
    pn_scene s = make_scene("", l); /* faces up: the ground is behind it */
    est e = probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 4, 256, 19);
    assert_true(e.E == 0.0);
    e = probe(&s, PN_LS_COSINE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 4, 4096, 20);
    assert_true(e.E == 0.0);
    pn_scene_free(&s);
    snprintf(l, sizeof l, "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[1,0,0],\"edge2\":[0,1,0],\"radiance\":[20,20,20]%s}", ",\"two_sided\":true");
    s = make_scene("", l);
    double exact = PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    expect_close("two-sided", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 21), exact);
    pn_scene_free(&s);
}

/* Occlusion: an occluder covering the light entirely gives exactly 0; one covering exactly the
 * half x > 0 of the light's projection gives half (by symmetry). */
static void test_occlusion(void **st) {
    (void)st;
    char l[512];
    snprintf(l, sizeof l, square_light, "");
    pn_scene s = make_scene(",{\"type\":\"parallelogram\",\"origin\":[-0.3,-0.3,1],\"edge1\":[0.6,0,0],\"edge2\":[0,0.6,0],\"material\":\"g\"}", l);
    est e = probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 4, 1024, 22);
    assert_true(e.E == 0.0);
    pn_scene_free(&s);
    /* Half: occluder x in [0, 0.4] at height 1 hides light x in [0, 0.8] >= the half x > 0. */
    s = make_scene(",{\"type\":\"parallelogram\",\"origin\":[0,-0.4,1],\"edge1\":[0.4,0,0],\"edge2\":[0,0.8,0],\"material\":\"g\"}", l);
    double exact = 0.5 * PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    expect_close("half occluded", probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 23), exact);
    expect_close("half occluded solid-angle", probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 45), exact);
    expect_close("half occluded mis", probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 4096, 46), exact);
    expect_close("half occluded cosine", probe(&s, PN_LS_COSINE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, pn_v3(0, 0, 0), pn_v3(0, 0, 1), 16, 65536, 24), exact);
    pn_scene_free(&s);
}

/* A far, tiny square light (solid angle ~1e-8 sr < PN_SA_MIN_SOLID_ANGLE): solid-angle sampling
 * falls back to area sampling with the exact pdf; every sample is counted as a fallback and the
 * estimate stays on the closed form E = pi L 4 F_corner. */
static void test_solid_angle_fallback(void **st) {
    (void)st;
    pn_scene s = make_scene("", "{\"type\":\"parallelogram\",\"origin\":[-0.005,-0.005,100],\"edge1\":[0,0.01,0],\"edge2\":[0.01,0,0],\"radiance\":[1e8,1e8,1e8]}");
    s.render.light_sampling = PN_LS_SOLID_ANGLE;
    s.render.spp = 4, s.render.shadow_rays = 256;
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    pn_integrator it;
    assert_int_equal(pn_integrator_init(&it, &s, w, &s.render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err), 0);
    it.sa_switch_ratio = 1.0; /* pure solid-angle sampling: the point would go to the area kernel */
    pn_probe p = {pn_v3(0, 0, 0), pn_v3(0, 0, 1)};
    double E[1][3], se[1][3];
    pn_render_stats rs;
    assert_int_equal(pn_render_probes(&it, &p, 1, 1, true, E, se, &rs, &err), 0);
    assert_int_equal(rs.fallbacks, 4 * 256);
    est e = {E[0][0], se[0][0]};
    expect_close("fallback", e, PN_PI * 1e8 * 4.0 * howell_corner(0.005, 0.005, 100.0));
    pn_integrator_free(&it);
    pn_world_free(w);
    pn_scene_free(&s);
}

/* Light selection by power, uniformly or all lights: three unbiased estimators of one value. */
static void test_light_selection(void **st) {
    (void)st;
    pn_scene s = make_scene("", "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]},"
                                "{\"type\":\"disk\",\"center\":[1,1,1],\"normal\":[-1,-1,-1],\"radius\":0.2,\"radiance\":[50,50,50]}");
    pn_vec3 x = pn_v3(0.2, 0.1, 0), n = pn_v3(0, 0, 1);
    s.render.light_selection = PN_SELECT_ALL;
    est all = probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 16384, 25);
    s.render.light_selection = PN_SELECT_POWER;
    est pw = probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 16384, 26);
    s.render.light_selection = PN_SELECT_UNIFORM;
    est un = probe(&s, PN_LS_AREA, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 16384, 27);
    s.render.light_selection = PN_SELECT_POWER;
    est sa = probe(&s, PN_LS_SOLID_ANGLE, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 16384, 28);
    est mi = probe(&s, PN_LS_MIS, PN_PATTERN_INDEPENDENT, PN_DISK_POLAR, x, n, 16, 16384, 29);
    double z3 = (sa.E - all.E) / sqrt(sa.se * sa.se + all.se * all.se);
    double z4 = (mi.E - all.E) / sqrt(mi.se * mi.se + all.se * all.se);
    n_z_checks += 4; /* z1 .. z4 */
    if (!(fabs(z3) <= Z_OK && fabs(z4) <= Z_OK)) {
        print_error("two lights: solid-angle %.6g+-%.2g mis %.6g+-%.2g vs area %.6g+-%.2g\n", sa.E, sa.se, mi.E, mi.se, all.E, all.se);
        fail();
    }
    double z1 = (pw.E - all.E) / sqrt(pw.se * pw.se + all.se * all.se);
    double z2 = (un.E - all.E) / sqrt(un.se * un.se + all.se * all.se);
    if (!(fabs(z1) <= Z_OK && fabs(z2) <= Z_OK)) {
        print_error("selection disagrees: all %.6g+-%.2g power %.6g+-%.2g uniform %.6g+-%.2g\n", all.E, all.se, pw.E, pw.se, un.E, un.se);
        fail();
    }
    pn_scene_free(&s);
}

static void render(pn_scene *s, int threads, pn_image *img, pn_render_stats *st) {
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(s, &w, &err), 0);
    pn_integrator it;
    assert_int_equal(pn_integrator_init(&it, s, w, &s->render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err), 0);
    assert_int_equal(pn_render_image(&it, threads, true, img, st, &err), 0);
    pn_integrator_free(&it);
    pn_world_free(w);
}

/* The canonical soft-shadow scene without its occluder, 129 x 129 pixels so that pixel (64, 64)
 * looks exactly at the point below the light's centre: rho/pi * E within 4.5 standard errors of
 * the renderer's own variance layer. */
static void test_render_pixel_below_light(void **st) {
    (void)st;
    pn_scene s;
    pn_error err = {0};
    assert_int_equal(pn_scene_load(PN_SOURCE_DIR "/scenes/soft_shadow.json", &s, &err), 0);
    s.nshapes = 1; /* the ground only (shape 0); the occluder is shape 1 */
    s.film.width = s.film.height = 129;
    s.render.spp = 4;
    s.render.shadow_rays = 1024;
    s.render.pattern = PN_PATTERN_INDEPENDENT;
    pn_image img;
    pn_render_stats rs;
    render(&s, 2, &img, &rs);
    size_t o = 3 * (64 * 129 + 64);
    double L = s.lights[0].radiance[0];
    double exact = s.materials[0].albedo[0] / PN_PI * PN_PI * L * 4.0 * howell_corner(0.5, 0.5, 2.0);
    est e = {img.rgb[o], sqrt(img.var[o])};
    expect_close("pixel below light", e, exact);
    s.nshapes = 2;
    pn_image_free(&img);
    pn_scene_free(&s);
}

/* Same seed, any thread count: bit-identical image and variance. */
static void test_deterministic_across_threads(void **st) {
    (void)st;
    pn_scene s;
    pn_error err = {0};
    assert_int_equal(pn_scene_load(PN_SOURCE_DIR "/scenes/two_lights.json", &s, &err), 0);
    s.render.pixel_sampling = PN_PIXEL_JITTERED;
    pn_image ref;
    pn_render_stats rs;
    /* Tiles that do not divide the film; rows whose start is 16-byte aligned in the image
     * (width 48: the streaming stores, simd.h) or not (37: plain copies); the spp-1 row path
     * and the per-pixel one. */
    const int widths[2] = {37, 48}, spps[2] = {s.render.spp, 1};
    for (int v = 0; v < 4; ++v) {
        s.film.width = widths[v % 2], s.film.height = 29, s.render.spp = spps[v / 2];
        render(&s, 1, &ref, &rs);
        int counts[] = {2, 3, 8};
        for (int k = 0; k < 3; ++k) {
            pn_image img;
            render(&s, counts[k], &img, &rs);
            size_t bytes = pn_image_plane_floats(&img) * sizeof(float);
            assert_memory_equal(ref.rgb, img.rgb, bytes);
            assert_memory_equal(ref.var, img.var, bytes);
            pn_image_free(&img);
        }
        if (v < 3) pn_image_free(&ref);
    }
    /* A different seed gives a different image (the seed is used). */
    s.render.seed += 1;
    pn_image other;
    render(&s, 2, &other, &rs);
    assert_true(memcmp(ref.rgb, other.rgb, pn_image_plane_floats(&ref) * sizeof(float)) != 0);
    pn_image_free(&other);
    pn_image_free(&ref);
    pn_scene_free(&s);
}

/* pn_stream_floats (simd.h) copies exactly, aligned or not, any count, touching nothing else. */
static void test_stream_floats(void **st) {
    (void)st;
    _Alignas(64) float dst[80], src[80];
    for (int i = 0; i < 80; ++i) src[i] = (float)i + 0.25f;
    const int offsets[3] = {0, 1, 4}, counts[4] = {48, 47, 4, 1};
    for (int o = 0; o < 3; ++o)
        for (int c = 0; c < 4; ++c) {
            for (int i = 0; i < 80; ++i) dst[i] = -1.0f;
            pn_stream_floats(dst + offsets[o], src, counts[c]);
            pn_stream_fence();
            for (int i = 0; i < 80; ++i) {
                int k = i - offsets[o];
                assert_true(dst[i] == (k >= 0 && k < counts[c] ? src[k] : -1.0f));
            }
        }
}

/* Every canonical scene renders with every estimator: finite values, variance >= 0, some light. */
static void test_canonical_scenes_render(void **st) {
    (void)st;
    const char *names[] = {"soft_shadow", "disk_triangle", "triangle_square", "sphere_horizon",
                           "two_lights", "large_light_near", "cornell_box", "blinds"};
    pn_light_sampling ls[] = {PN_LS_AREA, PN_LS_HEMISPHERE, PN_LS_COSINE, PN_LS_SOLID_ANGLE, PN_LS_MIS};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i)
        for (int k = 0; k < 5; ++k) {
            char path[512];
            snprintf(path, sizeof path, PN_SOURCE_DIR "/scenes/%s.json", names[i]);
            pn_scene s;
            pn_error err = {0};
            if (pn_scene_load(path, &s, &err)) {
                print_error("%s\n", err.msg);
                fail();
            }
            s.film.width = s.film.height = 24;
            s.render.spp = 2, s.render.shadow_rays = 8, s.render.light_sampling = ls[k];
            pn_image img;
            pn_render_stats rs;
            render(&s, 2, &img, &rs);
            double sum = 0;
            for (size_t p = 0; p < pn_image_plane_floats(&img); ++p) {
                assert_true(isfinite(img.rgb[p]) && isfinite(img.var[p]));
                assert_true(img.rgb[p] >= 0 && img.var[p] >= 0);
                sum += img.rgb[p];
            }
            if (!(sum > 0)) {
                print_error("%s with %s: black image\n", names[i], pn_light_sampling_name(ls[k]));
                fail();
            }
            pn_image_free(&img);
            pn_scene_free(&s);
        }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_square_light_all_estimators), cmocka_unit_test(test_stratified_beats_independent),
        cmocka_unit_test(test_isotropic_square),            cmocka_unit_test(test_disk_light_warps),
        cmocka_unit_test(test_sphere_light),                cmocka_unit_test(test_triangle_and_mesh_lights),
        cmocka_unit_test(test_sidedness),                   cmocka_unit_test(test_occlusion),
        cmocka_unit_test(test_light_selection),             cmocka_unit_test(test_solid_angle_fallback),             cmocka_unit_test(test_render_pixel_below_light),
        cmocka_unit_test(test_deterministic_across_threads), cmocka_unit_test(test_stream_floats), cmocka_unit_test(test_canonical_scenes_render),
    };
    int failed = cmocka_run_group_tests(tests, NULL, NULL);
    if (!failed && n_z_checks != N_Z_CHECKS) {
        printf("test_render: %d 4.5-sigma checks ran, the header's false-alarm rate counts %d: update both\n", n_z_checks, N_Z_CHECKS);
        return 1;
    }
    return failed;
}
