/* test_area_switch_point.c - the solid-angle estimator's cost-aware choice of kernel per shading
 * point (integrator_sa.c, pn_sa_point_to_area; docs/sampling.md s.3).
 *
 * - The dispatch fires exactly where every light's Jacobian-spread bound is <= R, the bound is
 *   never below the brute-force spread (201 x 201 grid over each light) and tight (5 %) for
 *   rectangles and disks, so where the true spread is below R / 1.05 it fires and where it is
 *   above R it does not; R = 1, MIS, sphere lights and lone triangles never switch (a mesh's
 *   triangles do: a flat mesh by one bound for all, checked against the brute force too).
 *   A light that is dark from x (the brute force finds cos_y <= 0 at every grid point: x behind
 *   a one-sided light) never holds a point, whatever its spread, lone triangles included; a
 *   two-sided light seen from behind is not dark. A dark point's estimate is exactly 0.
 * - The switched estimate agrees with pure solid-angle sampling: two-sample z-test on 2^20
 *   independent samples each, |z| <= 4.5 (two-sided false-alarm rate 6.8e-6 per check;
 *   15 checks: ~1e-4 per run; fixed seeds, so a run is reproducible).
 * - Mutants must be rejected with |z| > 8 (probability ~1e-15 for a correct estimator): an area
 *   sample kept with the solid-angle pdf (the switch done without its exact density), a
 *   two-light pass where one light is switched with its area density but without its pick
 *   probability, and the switched estimate with its pdf 3 % off (the test's power). */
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

#include "integrators/integrator_impl.h"
#include "penumbra/lights/solid_angle.h"

#define Z_OK 4.5
#define Z_MUTANT 8.0

static const char *head =
    "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
    "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":4,\"height\":4},"
    "\"materials\":{\"g\":{\"albedo\":[0.5,0.5,0.5]}},"
    "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-3,-3,0],\"edge1\":[6,0,0],\"edge2\":[0,6,0],\"material\":\"g\"}%s],"
    "\"lights\":[%s]%s}";

#define RECT "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.3,2],\"edge1\":[0,0.6,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]}"
/* Its front faces up: the floor sees its back (dark). TRI_FRONT: the same, facing the floor. */
#define TRI "{\"type\":\"triangle\",\"vertices\":[[-0.5,-0.5,1.5],[0.6,-0.4,1.7],[0,0.5,1.6]],\"radiance\":[20,20,20]}"
#define TRI_FRONT "{\"type\":\"triangle\",\"vertices\":[[-0.5,-0.5,1.5],[0,0.5,1.6],[0.6,-0.4,1.7]],\"radiance\":[20,20,20]}"
#define RECT_2S "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.3,2],\"edge1\":[0,0.6,0],\"edge2\":[1,0,0]," \
                "\"radiance\":[20,20,20],\"two_sided\":true}"
#define DISK "{\"type\":\"disk\",\"center\":[1,0.5,1.2],\"normal\":[-0.3,-0.2,-1],\"radius\":0.3,\"radiance\":[30,30,30]}"
#define MESH "{\"type\":\"mesh\",\"positions\":[[-0.5,-0.5,2],[-0.5,0.5,2.1],[0.5,-0.5,1.9],[0.5,0.5,2]]," \
             "\"indices\":[[0,1,2],[1,3,2]],\"radiance\":[10,10,10]}"
/* The same mesh bent along its diagonal: not flat, bounded triangle by triangle. */
#define MESH_BENT "{\"type\":\"mesh\",\"positions\":[[-0.5,-0.5,2],[-0.5,0.5,2.1],[0.5,-0.5,1.9],[0.5,0.5,2.3]]," \
                  "\"indices\":[[0,1,2],[1,3,2]],\"radiance\":[10,10,10]}"
#define SPHERE "{\"type\":\"sphere\",\"center\":[0.3,0,2],\"radius\":0.4,\"radiance\":[2,2,2]}"
#define BLOCKER ",{\"type\":\"parallelogram\",\"origin\":[-0.2,-0.2,0.8],\"edge1\":[0.3,0,0],\"edge2\":[0,0.4,0],\"material\":\"g\"}"

typedef struct fixture {
    pn_scene s;
    pn_world *w;
    pn_integrator it;
} fixture;

static void setup(fixture *f, const char *shapes, const char *lights, const char *selection) {
    char json[8192], render[128] = "";
    if (selection) snprintf(render, sizeof render, ",\"render\":{\"light_selection\":\"%s\"}", selection);
    snprintf(json, sizeof json, head, shapes, lights, render);
    f->s = pn_test_scene(json);
    f->s.render.light_sampling = PN_LS_SOLID_ANGLE;
    pn_error err = {0};
    assert_int_equal(pn_world_build(&f->s, &f->w, &err), 0);
    if (pn_integrator_init(&f->it, &f->s, f->w, &f->s.render, PN_DISK_CONCENTRIC, PN_TRI_CONDITIONAL, &err)) {
        print_error("%s\n", err.msg);
        fail();
    }
}

static void teardown(fixture *f) {
    pn_integrator_free(&f->it);
    pn_world_free(f->w);
    pn_scene_free(&f->s);
}

/* A point on primitive p at grid coordinates (u, v) (disk: in [-1,1]^2, false outside). */
static bool prim_point(const pn_prim *p, double u, double v, pn_vec3 *y) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: *y = pn_add(p->p, pn_add(pn_scale(p->a, u), pn_scale(p->b, v))); return true;
    case PN_PRIM_TRIANGLE:
        if (u + v > 1.0) return false;
        *y = pn_add(p->p, pn_add(pn_scale(p->a, u), pn_scale(p->b, v)));
        return true;
    case PN_PRIM_DISK: {
        if (u * u + v * v > 1.0) return false;
        pn_vec3 t, b;
        pn_basis(pn_normalize(p->n), &t, &b);
        *y = pn_add(p->p, pn_add(pn_scale(t, u * p->r), pn_scale(b, v * p->r)));
        return true;
    }
    default: return false;
    }
}

/* J_max / J_min (J = |cos_y| / r^2) over a 201 x 201 grid on the primitive; infinity: sphere.
 * *dark: no grid point emits towards x (cos_y <= 0 everywhere, or == 0 for a two-sided light). */
static double brute_ratio(const pn_prim *p, bool two_sided, pn_vec3 x, bool *dark) {
    *dark = false;
    if (p->type == PN_PRIM_SPHERE) return INFINITY;
    *dark = true;
    pn_vec3 nl = pn_normalize(p->type == PN_PRIM_DISK ? p->n : pn_cross(p->a, p->b));
    double jmin = INFINITY, jmax = 0.0, lo = p->type == PN_PRIM_DISK ? -1.0 : 0.0;
    enum { G = 200 };
    for (int a = 0; a <= G; ++a)
        for (int b = 0; b <= G; ++b) {
            pn_vec3 y;
            if (!prim_point(p, lo + (1.0 - lo) * a / G, lo + (1.0 - lo) * b / G, &y)) continue;
            pn_vec3 d = pn_sub(y, x);
            double cy = -pn_dot(nl, d); /* |d| cos_y */
            if (cy > 0.0 || (two_sided && cy != 0.0)) *dark = false;
            double r2 = pn_length2(d), j = fabs(pn_dot(nl, d)) / (r2 * sqrt(r2));
            jmin = fmin(jmin, j), jmax = fmax(jmax, j);
        }
    return jmax / jmin;
}

static double bound_ratio(const pn_prim *p, pn_vec3 x) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: return pn_sa_parallelogram_jacobian_ratio(x, p->p, p->a, p->b);
    case PN_PRIM_TRIANGLE: return pn_sa_triangle_jacobian_ratio(x, p->p, pn_add(p->p, p->a), pn_add(p->p, p->b));
    case PN_PRIM_DISK: return pn_sa_disk_jacobian_ratio(x, p->p, p->n, p->r);
    default: return INFINITY;
    }
}

/* The prepared solid-angle branch reports the same bound (one formula, solid_angle.c). */
static void check_prepared(const pn_prim *p, pn_vec3 x, double bound) {
    pn_sa_light L;
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: pn_sa_prepare_parallelogram(&L, x, p->p, p->a, p->b); break;
    case PN_PRIM_TRIANGLE: pn_sa_prepare_triangle(&L, x, p->p, pn_add(p->p, p->a), pn_add(p->p, p->b)); break;
    case PN_PRIM_DISK: pn_sa_prepare_disk(&L, x, p->p, p->n, p->r); break;
    default: return;
    }
    if (L.branch != PN_SA_SOLID) return;
    double r = pn_sa_jacobian_ratio(&L);
    if (!(fabs(r - bound) <= 1e-12 * bound)) fail_msg("prepared ratio %.17g, geometric %.17g", r, bound);
}

/* 300 random points x over the floor's square, 0 <= z <= zmax. */
static int dispatch_case(const char *name, const char *lights, bool tight_shapes, double zmax) {
    fixture f;
    setup(&f, "", lights, NULL);
    const pn_prim *prims = pn_world_prims(f.w);
    const double Rs[] = {1.0, 1.5, 3.0, 10.0};
    int fired[4] = {0}, kept[4] = {0}, ndark = 0;
    pn_rng rng = pn_rng_make(pn_rng_key(77, 0, 0));
    for (int i = 0; i < 300; ++i) {
        pn_vec3 x = pn_v3(-3.0 + 6.0 * pn_rng_next(&rng), -3.0 + 6.0 * pn_rng_next(&rng), zmax * pn_rng_next(&rng));
        double brute = 1.0, bound = 1.0;
        bool tight = tight_shapes;
        for (int l = 0; l < f.it.lights.n; ++l) {
            const pn_light_info *li = &f.it.lights.info[l];
            double brute_l = 1.0;
            for (int k = 0; k < li->nprims; ++k) {
                const pn_prim *p = &prims[li->first_prim + k];
                bool dark;
                double b = bound_ratio(p, x), t = brute_ratio(p, li->light->two_sided, x, &dark);
                /* Tight where the grid resolves the nearest point (not from just above the light). */
                pn_vec3 nl = pn_normalize(p->type == PN_PRIM_DISK ? p->n : pn_cross(p->a, p->b));
                double h = fabs(pn_dot(nl, pn_sub(x, p->p)));
                double size = p->type == PN_PRIM_DISK ? 2.0 * p->r : pn_length(pn_add(p->a, p->b));
                bool tight_p = tight_shapes && h > 0.05 * size;
                tight = tight && tight_p;
                if (!(b >= t * (1.0 - 1e-9))) fail_msg("%s: bound %.17g below the brute-force ratio %.17g", name, b, t);
                if (tight_p && !(b <= 1.05 * t)) fail_msg("%s: bound %.6g not tight (brute force %.6g)", name, b, t);
                check_prepared(p, x, b);
                /* A lone triangle never switches (the area kernel is not the cheaper there),
                 * unless it is dark from x; a dark primitive never holds the point (but a flat
                 * mesh is judged by its one bound). */
                bool eligible = !(p->type == PN_PRIM_TRIANGLE && li->nprims == 1);
                bool counts_dark = dark && !li->sa_flat;
                ndark += counts_dark;
                brute_l = fmax(brute_l, t);
                brute = fmax(brute, counts_dark ? 1.0 : eligible ? t : INFINITY);
                if (!li->sa_flat) bound = fmax(bound, counts_dark ? 1.0 : eligible ? b : INFINITY);
            }
            if (li->sa_flat) { /* a flat mesh: one bound for all its triangles */
                double b = pn_sa_flat_jacobian_ratio(&li->sa_bound, x);
                if (!(b >= brute_l * (1.0 - 1e-9))) fail_msg("%s: flat bound %.17g below the brute-force %.17g", name, b, brute_l);
                bound = fmax(bound, b);
            }
        }
        for (int r = 0; r < 4; ++r) {
            f.it.sa_switch_ratio = Rs[r];
            bool got = pn_sa_point_to_area(&f.it, x), want = Rs[r] > 1.0 && bound <= Rs[r];
            if (got != want) fail_msg("%s: x = (%g, %g, %g), R = %g: dispatch %d, bound %.6g", name, x.x, x.y, x.z, Rs[r], got, bound);
            if (brute > Rs[r] && got) fail_msg("%s: switched where the true ratio %.6g > R = %g", name, brute, Rs[r]);
            if (tight && Rs[r] > 1.0 && brute * 1.05 < Rs[r] && !got)
                fail_msg("%s: not switched where the true ratio %.6g < R / 1.05 = %g", name, brute, Rs[r] / 1.05);
            fired[r] += got, kept[r] += !got;
        }
        /* MIS never dispatches (docs/sampling.md s.3). */
        f.it.sa_switch_ratio = 1e9;
        f.it.s.light_sampling = PN_LS_MIS;
        assert_false(pn_sa_point_to_area(&f.it, x));
        f.it.s.light_sampling = PN_LS_SOLID_ANGLE;
    }
    printf("  %s: switched at R = 1 / 1.5 / 3 / 10: %d / %d / %d / %d of 300 (%d dark primitive-points)\n", name,
           fired[0], fired[1], fired[2], fired[3], ndark);
    assert_int_equal(fired[0], 0);
    assert_true(kept[3] < 300 || strcmp(name, "front triangle") == 0);
    teardown(&f);
    return ndark;
}

static void test_dispatch_matches_ratio(void **state) {
    (void)state;
    /* Below every light (z <= 1.1): the back-facing triangle TRI is dark everywhere, the tilted
     * disk from some points; the flat mesh is judged by its one bound (never dark). */
    assert_int_equal(dispatch_case("rectangle", RECT, true, 1.1), 0);
    assert_int_equal(dispatch_case("triangle", TRI, false, 1.1), 300); /* dark: switches at any R > 1 */
    assert_int_equal(dispatch_case("front triangle", TRI_FRONT, false, 1.1), 0); /* never switches */
    dispatch_case("disk", DISK, true, 1.1);
    dispatch_case("rectangle + disk", RECT "," DISK, true, 1.1);
    assert_int_equal(dispatch_case("mesh", MESH, false, 1.1), 0);
    dispatch_case("bent mesh", MESH_BENT, false, 1.1); /* its steeper triangle: dark from some */
    /* From both sides (z <= 4): points above the lights see their backs. */
    assert_true(dispatch_case("rectangle, both sides", RECT, true, 4.0) > 50);
    assert_true(dispatch_case("rectangle + disk, both sides", RECT "," DISK, true, 4.0) > 50);
    assert_true(dispatch_case("bent mesh, both sides", MESH_BENT, false, 4.0) > 50);
    assert_int_equal(dispatch_case("two-sided rectangle, both sides", RECT_2S, true, 4.0), 0);
    fixture f;
    setup(&f, "", MESH "," MESH_BENT, NULL);
    assert_true(f.it.lights.info[0].sa_flat);  /* coplanar triangles: one bound */
    assert_false(f.it.lights.info[1].sa_flat); /* bent: triangle by triangle */
    teardown(&f);
    /* A sphere light never switches, alone or beside a planar light. */
    setup(&f, "", SPHERE "," RECT, NULL);
    f.it.sa_switch_ratio = 1e12;
    assert_false(pn_sa_point_to_area(&f.it, pn_v3(0.1, 0.2, 0.0)));
    teardown(&f);
}

typedef struct estimate { double E, se; uint64_t switched; } estimate;

/* E (red) at x with normal +z from NB x 256 samples of the integrator (independent pattern). */
#define NB 4096
static estimate integrate_n(const pn_integrator *it, pn_vec3 x, pn_vec3 n, uint64_t seed) {
    pn_accum3 acc;
    pn_accum3_reset(&acc);
    pn_sample_counts cnt = {0, 0, 0};
    const double one[3] = {1.0, 1.0, 1.0};
    for (int b = 0; b < NB; ++b) {
        pn_pattern_gen g;
        pn_pattern_init(&g, PN_PATTERN_INDEPENDENT, 256, pn_rng_key(seed, (uint64_t)b, 2), true);
        pn_integrator_sample(it, x, n, -1, &g, pn_rng_key(seed, (uint64_t)b, 3), one, &acc, &cnt);
    }
    double m[3], v[3];
    pn_accum3_moments(&acc, m, v);
    estimate e = {m[0], sqrt(v[0]), cnt.switched_points};
    return e;
}

static estimate integrate(const pn_integrator *it, pn_vec3 x, uint64_t seed) { return integrate_n(it, x, pn_v3(0, 0, 1), seed); }

static double zscore(estimate a, estimate b) { return (a.E - b.E) / sqrt(a.se * a.se + b.se * b.se); }

static const pn_vec3 points[] = {{0.0, 0.0, 0.0}, {1.3, -0.8, 0.0}, {-2.0, 1.5, 0.0}, {0.4, 0.3, 0.3}};

static void agree_case(const char *name, const char *shapes, const char *lights, const char *sel) {
    fixture f;
    setup(&f, shapes, lights, sel);
    for (size_t i = 0; i < sizeof points / sizeof points[0]; ++i) {
        pn_vec3 x = points[i];
        f.it.sa_switch_ratio = 1.0;
        estimate pure = integrate(&f.it, x, 11 + i);
        f.it.sa_switch_ratio = 1e9; /* every point switches (no sphere, x off every plane) */
        assert_true(pn_sa_point_to_area(&f.it, x));
        estimate sw = integrate(&f.it, x, 1011 + i);
        assert_int_equal(pure.switched, 0);
        assert_int_equal(sw.switched, NB);
        double z = zscore(sw, pure);
        printf("  %s at (%g, %g, %g): pure %.6g +- %.2g, switched %.6g +- %.2g, z = %.2f\n", name, x.x, x.y, x.z,
               pure.E, pure.se, sw.E, sw.se, z);
        if (!(fabs(z) <= Z_OK)) fail_msg("%s: switched estimate differs from pure solid-angle sampling, z = %.2f", name, z);
        /* Power: the switched estimate with its pdf 3 % off is rejected. */
        estimate off = sw;
        off.E /= 0.97, off.se /= 0.97;
        double zm = zscore(off, pure);
        if (!(fabs(zm) > Z_MUTANT)) fail_msg("%s: a 3 %% pdf-scale mutant not rejected, z = %.2f", name, zm);
    }
    teardown(&f);
}

static void test_switched_agrees_with_pure(void **state) {
    (void)state;
    agree_case("rectangle + blocker", BLOCKER, RECT, NULL);
    agree_case("rectangle + disk, power", BLOCKER, RECT "," DISK, "power");
    agree_case("rectangle + disk, all", "", RECT "," DISK, "all");
    /* The mesh light (two coplanar triangles), at one point. */
    fixture f;
    setup(&f, "", MESH, NULL);
    f.it.sa_switch_ratio = 1.0;
    estimate pure = integrate(&f.it, points[1], 5);
    f.it.sa_switch_ratio = 1e9;
    estimate sw = integrate(&f.it, points[1], 6);
    double z = zscore(sw, pure);
    printf("  mesh: pure %.6g +- %.2g, switched %.6g +- %.2g, z = %.2f\n", pure.E, pure.se, sw.E, sw.se, z);
    if (!(fabs(z) <= Z_OK)) fail_msg("mesh: z = %.2f", z);
    teardown(&f);
}

/* Above the rectangle, facing it: x sees its back (cornell_box's ceiling). Both kernels give
 * exactly 0; the point switches at any R > 1 whatever its spread (here ~10^8). */
static void test_dark_point_is_zero(void **state) {
    (void)state;
    fixture f;
    setup(&f, "", RECT, NULL);
    const pn_prim *p = &pn_world_prims(f.w)[f.it.lights.info[0].first_prim];
    pn_vec3 x = pn_v3(0.1, 0.05, 2.001), down = pn_v3(0, 0, -1);
    double spread = pn_sa_parallelogram_jacobian_ratio(x, p->p, p->a, p->b);
    f.it.sa_switch_ratio = 1.0;
    estimate pure = integrate_n(&f.it, x, down, 31);
    f.it.sa_switch_ratio = PN_SA_SWITCH_DEFAULT;
    estimate sw = integrate_n(&f.it, x, down, 32);
    printf("  dark point: spread %.3g, pure %g (switched %llu), default R %g (switched %llu)\n", spread, pure.E,
           (unsigned long long)pure.switched, sw.E, (unsigned long long)sw.switched);
    assert_true(spread > 1e6);
    assert_true(pure.E == 0.0 && sw.E == 0.0);
    assert_int_equal(pure.switched, 0);
    assert_int_equal(sw.switched, NB);
    teardown(&f);
}

/* Mutant estimators written out here (no light is occluded: x on the floor, lights above it). */
typedef struct mutant_acc { double s1, s2; int n; } mutant_acc;
static void macc_add(mutant_acc *a, double v) { a->s1 += v, a->s2 += v * v, ++a->n; }
static estimate macc_estimate(const mutant_acc *a) {
    double m = a->s1 / a->n, var = (a->s2 - a->s1 * m) / (a->n - 1);
    estimate e = {m, sqrt(var / a->n), 0};
    return e;
}

/* Area sample of a parallelogram light with its exact solid-angle density (or, for the mutant,
 * the solid-angle sampler's 1/Omega): the value L cos_x / pdf. */
static double area_sample_value(const pn_prim *p, const pn_light *light, pn_vec3 x, pn_vec2 u, bool keep_sa_pdf,
                                double omega, double area) {
    pn_vec3 y = pn_add(p->p, pn_add(pn_scale(p->a, u.x), pn_scale(p->b, u.y)));
    pn_vec3 d = pn_sub(y, x);
    double r2 = pn_length2(d), r = sqrt(r2);
    pn_vec3 w = pn_scale(d, 1.0 / r);
    double cos_x = w.z, cos_y = fabs(pn_dot(pn_normalize(p->n), w));
    double pdf = keep_sa_pdf ? 1.0 / omega : r2 / (area * cos_y);
    return cos_x > 0.0 ? light->radiance[0] * cos_x / pdf : 0.0;
}

static void test_mutants_rejected(void **state) {
    (void)state;
    /* 1: one rectangle, the switch keeps the solid-angle pdf for area-distributed points. */
    fixture f;
    setup(&f, "", RECT, NULL);
    const pn_prim *p = &pn_world_prims(f.w)[f.it.lights.info[0].first_prim];
    const pn_light *light = f.it.lights.info[0].light;
    pn_vec3 x = points[1];
    f.it.sa_switch_ratio = 1.0;
    estimate pure = integrate(&f.it, x, 21);
    double omega = pn_sa_parallelogram_solid_angle(x, p->p, p->a, p->b), area = pn_length(pn_cross(p->a, p->b));
    printf("  rectangle at x: Jacobian spread %.3g (switched at the default R = %g: %d)\n",
           pn_sa_parallelogram_jacobian_ratio(x, p->p, p->a, p->b), PN_SA_SWITCH_DEFAULT,
           (f.it.sa_switch_ratio = PN_SA_SWITCH_DEFAULT, pn_sa_point_to_area(&f.it, x)));
    mutant_acc good = {0}, bad = {0};
    pn_rng rng = pn_rng_make(pn_rng_key(22, 0, 0));
    for (int k = 0; k < (1 << 18); ++k) {
        pn_vec2 u = pn_v2(pn_rng_next(&rng), pn_rng_next(&rng));
        macc_add(&good, area_sample_value(p, light, x, u, false, omega, area));
        macc_add(&bad, area_sample_value(p, light, x, u, true, omega, area));
    }
    double zg = zscore(macc_estimate(&good), pure), zb = zscore(macc_estimate(&bad), pure);
    printf("  exact area density: z = %.2f; solid-angle pdf kept: z = %.2f\n", zg, zb);
    if (!(fabs(zg) <= Z_OK)) fail_msg("the exact switched density disagrees: z = %.2f", zg);
    if (!(fabs(zb) > Z_MUTANT)) fail_msg("mutant (solid-angle pdf kept) not rejected: z = %.2f", zb);
    teardown(&f);

    /* 2: rectangle + disk chosen by power: the rectangle's samples switched to area with its area
     * density but without its pick probability; the disk by solid angle, exactly. */
    setup(&f, "", RECT "," DISK, "power");
    f.it.sa_switch_ratio = 1.0;
    pure = integrate(&f.it, x, 23);
    const pn_light_info *lr = &f.it.lights.info[0], *ld = &f.it.lights.info[1];
    p = &pn_world_prims(f.w)[lr->first_prim];
    const pn_prim *pd = &pn_world_prims(f.w)[ld->first_prim];
    double pick_r = pn_lights_pick_pmf(&f.it.lights, 0), pick_d = pn_lights_pick_pmf(&f.it.lights, 1);
    mutant_acc exact = {0}, forgot = {0};
    rng = pn_rng_make(pn_rng_key(24, 0, 0));
    pn_sa_light D;
    pn_sa_prepare_disk(&D, x, pd->p, pd->n, pd->r);
    for (int k = 0; k < (1 << 18); ++k) {
        pn_vec2 u = pn_v2(pn_rng_next(&rng), pn_rng_next(&rng));
        if (u.x < pick_r) {
            u.x /= pick_r;
            double v = area_sample_value(p, lr->light, x, u, false, 0.0, lr->area);
            macc_add(&exact, v / pick_r), macc_add(&forgot, v);
        } else {
            u.x = (u.x - pick_r) / pick_d;
            pn_sa_sample s;
            double v = 0.0;
            if (pn_sa_light_sample(&D, u, &rng, &s) && s.pdf > 0.0 && s.w.z > 0.0 &&
                pn_dot(pn_normalize(pd->n), s.w) < 0.0)
                v = ld->light->radiance[0] * s.w.z / (pick_d * s.pdf);
            macc_add(&exact, v), macc_add(&forgot, v);
        }
    }
    zg = zscore(macc_estimate(&exact), pure), zb = zscore(macc_estimate(&forgot), pure);
    printf("  two lights, one switched: exact z = %.2f; pick probability dropped: z = %.2f\n", zg, zb);
    if (!(fabs(zg) <= Z_OK)) fail_msg("the exact one-light switch disagrees: z = %.2f", zg);
    if (!(fabs(zb) > Z_MUTANT)) fail_msg("mutant (one light switched without its exact density) not rejected: z = %.2f", zb);
    teardown(&f);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dispatch_matches_ratio),
        cmocka_unit_test(test_switched_agrees_with_pure),
        cmocka_unit_test(test_dark_point_is_zero),
        cmocka_unit_test(test_mutants_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
