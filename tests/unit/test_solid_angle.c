/* test_solid_angle.c - solid-angle light samplers (src/include/penumbra/lights/solid_angle.h and the modules under it).
 *
 *  1. Solid angles against closed forms: in test_solid_angle_forms.c (one build suffices).
 *  2. Sample/pdf consistency: every sample hits its light at y, w = (y - x)/dist, and
 *     pdf(x, w) equals the sampler's pdf (including fallbacks); fallback flags as documented.
 *  3. MC integral of the pdf over directions is 1 (importance-sampled with the test's own area
 *     or cone sampler).
 *  4. Chi-square (tests/support/chi2.h) of every sampler from overhead, grazing, sliver, almost-tangent
 *     (outside and inside), huge (1e-3 above a big light), tiny (fallback) and near-plane
 *     (fallback) points, in the light's own coordinates or in directions; Sidak-corrected family
 *     false-alarm 0.01 over all chi-square runs of this binary. Plus a mutation: area samples
 *     claimed at pdf 1/Omega (the approximate fallback of other renderers) are rejected.
 *  5. Inverse: invert(sample(u)) = u for spherical triangles and rectangles.
 * All configurations are built in a canonical frame and moved by a rigid motion, so no axis is
 * special. Built with PN_SA_TEST_BLOCK (test_solid_angle_block), every sample of 2-5 comes from
 * the block sampler (sa_block.h) wherever it applies, and 2 also checks it against the scalar
 * sampler (same point to 1e-9 of the light's size, same pdf). The default build runs 1e5 samples on 24 x 24 cells per chi-square; the `full`
 * variant (PN_SA_FULL) 2e6 on 64 x 64 and both with and without the motion. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "chi2.h"
#include "penumbra/lights/disk_solid_angle.h"
#include "penumbra/util/rng.h"
#include "lights/sa_block.h"
#include "penumbra/lights/solid_angle.h"
#include "penumbra/lights/spherical_triangle.h"
#include "penumbra/util/stats.h"

#ifdef PN_SA_FULL
#define CHI2_SAMPLES 2000000
#define CHI2_RES 64
#define MOTIONS 2
#else
#define CHI2_SAMPLES 100000
#define CHI2_RES 24
#define MOTIONS 1
#endif

#include "test_sa_configs.h"
#include "test_sa_corner.h"

/* ---- 2. sample / pdf consistency --------------------------------------------------------- */

static double light_size(const light *L) {
    if (L->k == L_SPHERE || L->k == L_DISK) return 2.0 * L->r;
    if (L->k == L_TRI) return fmax(pn_length(pn_sub(L->b, L->a)), pn_length(pn_sub(L->c, L->a)));
    return pn_length(L->b) + pn_length(L->c);
}

/* Relative agreement to expect between two evaluations of a pdf that differ only in rounding.
 * pdf(w) of a planar light re-intersects the ray: its relative conditioning is that of x's
 * height h over the plane against the rounding of the coordinates (~1e-16 |x|): ~1e-7 at
 * h = 1e-9; elsewhere the 1e-9 floor applies. */
static double rounding_tol(const config *cf) {
    if (cf->L.k == L_SPHERE) return 1e-9;
    double h = fabs(pn_dot(light_normal(&cf->L), pn_sub(cf->x, cf->L.a)));
    return 1e-9 + 16.0 * 1.1e-16 * (pn_length(cf->x) + pn_length(cf->L.a) + light_size(&cf->L)) / h;
}

static void check_consistency(const config *cf) {
    enum { N = 5000 };
    pn_rng rng = pn_rng_make(pn_rng_key(17, 0, 0));
    pn_rng rej = pn_rng_make(pn_rng_key(17, 1, 0));
    bool fb = light_fallback(cf);
    if (fb != (cf->fallback != 0)) fail_msg("%s: uses_fallback = %d, expected %d", cf->name, fb, cf->fallback);
    pn_sa_light P;
    prepare(cf, &P);
    assert_int_equal(pn_sa_uses_fallback(&P), fb);
    double size = light_size(&cf->L), ptol = rounding_tol(cf);
    for (int i = 0; i < N; ++i) {
        pn_vec2 u = pn_v2(pn_rng_next(&rng), pn_rng_next(&rng));
        pn_sa_sample s;
        pn_rng rej2_state = rej;
        if (!light_sample(cf, u, &rej, &s)) fail_msg("%s: no sample at u = (%.17g, %.17g)", cf->name, u.x, u.y);
        if (s.used_fallback != fb && !(cf->L.k == L_DISK && s.tries > PN_SA_DISK_MAX_TRIES))
            fail_msg("%s: sample %d used_fallback %d", cf->name, i, s.used_fallback);
        if (fabs(pn_length(s.w) - 1.0) > 1e-14) fail_msg("%s: |w| = %.17g", cf->name, pn_length(s.w));
        pn_vec3 d = pn_sub(s.y, cf->x);
        /* y and x carry rounding of their own magnitude: allow for it in |y - x|. */
        double ytol = 1e-12 * s.dist + 4e-16 * (pn_length(s.y) + pn_length(cf->x));
        if (fabs(pn_length(d) - s.dist) > ytol) fail_msg("%s: dist %.17g vs |y - x| %.17g", cf->name, s.dist, pn_length(d));
        if (pn_length(pn_sub(pn_scale(d, 1.0 / pn_length(d)), s.w)) > 1e-9)
            fail_msg("%s: w is not the direction to y", cf->name);
        /* y lies on the light. */
        const light *L = &cf->L;
        double tol = 1e-9 * (size + s.dist);
        if (L->k == L_SPHERE) {
            if (fabs(pn_length(pn_sub(s.y, L->a)) - L->r) > tol) fail_msg("%s: y off the sphere", cf->name);
        } else {
            pn_vec3 o = L->a;
            if (fabs(pn_dot(light_normal(L), pn_sub(s.y, o))) > tol) fail_msg("%s: y off the light's plane", cf->name);
            pn_vec2 st = light_coords(L, s.y);
            double e = 1e-9;
            bool in = L->k == L_DISK ? st.x * st.x + st.y * st.y <= 1.0 + e
                      : L->k == L_TRI ? (st.x >= -e && st.y >= -e && st.x + st.y <= 1.0 + e)
                                      : (st.x >= -e && st.y >= -e && st.x <= 1.0 + e && st.y <= 1.0 + e);
            if (!in) fail_msg("%s: y outside the light (%.17g, %.17g)", cf->name, st.x, st.y);
        }
        double p = light_pdf(cf, s.w);
        if (!(fabs(p - s.pdf) <= ptol * s.pdf))
            fail_msg("%s: sample %d: sampler pdf %.17g, pdf() %.17g", cf->name, i, s.pdf, p);
        /* The prepared form gives bit-identical results. */
        pn_sa_sample s2;
        pn_rng rej2 = rej2_state;
        assert_int_equal(pn_sa_light_sample(&P, u, &rej2, &s2), 1);
#ifdef PN_SA_TEST_BLOCK
        /* The block sampler computes the scalar map with other rounding: the same point, and the
         * same pdf to the conditioning of the area density near the plane (rounding_tol). */
        if (pn_length(pn_sub(s2.y, s.y)) > 1e-9 * (size + s.dist) || !(fabs(s2.pdf - s.pdf) <= ptol * s.pdf))
            fail_msg("%s: block sample (%.17g %.17g %.17g) pdf %.17g, scalar (%.17g %.17g %.17g) pdf %.17g", cf->name,
                     s.y.x, s.y.y, s.y.z, s.pdf, s2.y.x, s2.y.y, s2.y.z, s2.pdf);
#else
        if (memcmp(&s2.w, &s.w, sizeof s.w) || s2.pdf != s.pdf || pn_sa_light_pdf(&P, s.w) != p)
            fail_msg("%s: prepared form differs from the one-call helpers", cf->name);
#endif
    }
}

static void test_sample_pdf_consistency(void **state) {
    (void)state;
    config cfs[64];
    int n = build_configs(cfs);
    for (int m = 0; m < 2; ++m)
        for (int i = 0; i < n; ++i) {
            config cf = moved(cfs[i], m);
            check_consistency(&cf);
        }
}

/* ---- 3. MC integral of the pdf over directions ------------------------------------------- */

/* Direction proposals written here, independent of the library's samplers. */
static pn_vec3 cone_dir(pn_vec3 axis, double t_max, pn_vec2 u, double *q) {
    pn_vec3 t, b;
    pn_basis(axis, &t, &b);
    double tt = u.x * t_max, st = sqrt(fmax(0.0, tt * (2.0 - tt))), ph = 2.0 * PN_PI * u.y;
    *q = 1.0 / (2.0 * PN_PI * t_max);
    return pn_add(pn_add(pn_scale(t, st * cos(ph)), pn_scale(b, st * sin(ph))), pn_scale(axis, 1.0 - tt));
}

static pn_vec3 toward_plane(const config *cf) {
    pn_vec3 n = light_normal(&cf->L);
    return pn_dot(n, pn_sub(cf->x, cf->L.a)) > 0.0 ? pn_neg(n) : n;
}

/* Sphere: the cone about the centre direction, widened by 5 % in 1 - cos; inside: all. */
static double sphere_t_bound(const config *cf) {
    double d = pn_length(pn_sub(cf->L.a, cf->x)), r = cf->L.r;
    if (d <= r) return 2.0;
    double s2 = (r / d) * (r / d);
    return fmin(2.0, 1.05 * s2 / (1.0 + sqrt(1.0 - s2)));
}

/* The test's own uniform area sampler of a planar light, as a direction density. */
static double light_area(const light *L) {
    pn_vec3 o, ax, ay;
    light_frame(L, &o, &ax, &ay);
    double jac = pn_length(pn_cross(ax, ay));
    return L->k == L_TRI ? 0.5 * jac : L->k == L_DISK ? PN_PI * jac : jac;
}

static pn_vec3 area_dir(const config *cf, pn_vec2 u) {
    pn_vec3 o, ax, ay;
    light_frame(&cf->L, &o, &ax, &ay);
    double s = u.x, t = u.y;
    if (cf->L.k == L_TRI && s + t > 1.0) { s = 1.0 - s; t = 1.0 - t; }
    if (cf->L.k == L_DISK) { double rr = sqrt(u.x), ph = 2.0 * PN_PI * u.y; s = rr * cos(ph); t = rr * sin(ph); }
    return pn_normalize(pn_sub(pn_add(o, pn_add(pn_scale(ax, s), pn_scale(ay, t))), cf->x));
}

static double area_density(const config *cf, pn_vec3 w) {
    pn_vec3 n = light_normal(&cf->L);
    double c = pn_dot(n, w), t = pn_dot(n, pn_sub(cf->L.a, cf->x)) / c;
    if (!(t > 0.0)) return 0.0;
    pn_vec2 st = light_coords(&cf->L, pn_madd(cf->x, w, t));
    bool in = cf->L.k == L_DISK ? st.x * st.x + st.y * st.y <= 1.0
              : cf->L.k == L_TRI ? (st.x >= 0 && st.y >= 0 && st.x + st.y <= 1.0)
                                 : (st.x >= 0 && st.y >= 0 && st.x <= 1.0 && st.y <= 1.0);
    return in ? t * t / (light_area(&cf->L) * fabs(c)) : 0.0;
}

static void test_pdf_integrates_to_one(void **state) {
    (void)state;
    /* E[pdf(w) / q(w)] = integral of pdf = 1 for w ~ q. Proposals: planar lights, the test's own
     * area sampler; lights that fill the hemisphere (x just above them), an even mixture of
     * that and the uniform hemisphere (alone, the hemisphere would leave the rare misses near
     * the horizon unseen in the variance estimate); spheres, a slightly widened cone. */
    enum { N = 100000 };
    config cfs[64];
    int n = build_configs(cfs);
    for (int m = 0; m < 2; ++m)
        for (int i = 0; i < n; ++i) {
            config cf = moved(cfs[i], m);
            pn_rng rng = pn_rng_make(pn_rng_key(23, (uint64_t)i, (uint64_t)m));
            pn_welford acc;
            pn_welford_init(&acc);
            pn_sa_light P;
            prepare(&cf, &P);
            for (int k = 0; k < N; ++k) {
                pn_vec2 u = pn_v2(pn_rng_next(&rng), pn_rng_next(&rng));
                pn_vec3 w;
                double q;
                if (cf.L.k == L_SPHERE) {
                    w = cone_dir(pn_normalize(pn_sub(cf.L.a, cf.x)), sphere_t_bound(&cf), u, &q);
                } else if (cf.dom == DOM_LIGHT) {
                    w = area_dir(&cf, u);
                    q = area_density(&cf, w);
                } else {
                    pn_vec3 down = toward_plane(&cf);
                    double qh;
                    w = u.x < 0.5 ? cone_dir(down, 1.0, pn_v2(2.0 * u.x, u.y), &qh) : area_dir(&cf, pn_v2(2.0 * u.x - 1.0, u.y));
                    q = 0.5 * (pn_dot(w, down) >= 0.0 ? 0.5 / PN_PI : 0.0) + 0.5 * area_density(&cf, w);
                }
                pn_welford_add(&acc, q > 0.0 ? pn_sa_light_pdf(&P, w) / q : 0.0);
            }
            double mean = pn_welford_mean(&acc), se = sqrt(pn_welford_var_mean(&acc));
            /* |z| > 5: false alarm 5.7e-7 per configuration; plus the rounding allowance, which
             * is all that is left when the estimator is constant (fallback pdf = proposal). */
            if (fabs(mean - 1.0) > 5.0 * se + rounding_tol(&cf))
                fail_msg("%s (motion %d): MC integral of pdf = %.6f +- %.2g", cf.name, m, mean, se);
        }
}

/* ---- 4. chi-square ------------------------------------------------------------------------ */

typedef struct chi_ctx {
    const config *cf;
    pn_sa_light P;
    pn_vec3 o, ax, ay;
    double jac;
    bool mutant; /* area samples (claimed at the solid-angle pdf) */
} chi_ctx;

static pn_vec2 chi_sample_light(void *c, pn_rng *rng) {
    chi_ctx *x = c;
    pn_vec2 u = pn_v2(pn_rng_next(rng), pn_rng_next(rng));
    if (x->mutant) return u; /* uniform (s, t) on a parallelogram */
    pn_sa_sample s;
    if (!draw(&x->P, u, rng, &s)) return pn_v2(NAN, NAN);
    return light_coords(&x->cf->L, s.y);
}

static double chi_pdf_light(void *c, pn_vec2 p) {
    chi_ctx *x = c;
    pn_vec3 y = pn_add(x->o, pn_add(pn_scale(x->ax, p.x), pn_scale(x->ay, p.y)));
    pn_vec3 d = pn_sub(y, x->cf->x);
    double dist = pn_length(d);
    pn_vec3 w = pn_scale(d, 1.0 / dist);
    double pw = pn_sa_light_pdf(&x->P, w);
    return pw > 0.0 ? pw * fabs(pn_dot(light_normal(&x->cf->L), w)) / (dist * dist) * x->jac : 0.0;
}

static pn_vec3 chi_sample_dir(void *c, pn_rng *rng) {
    chi_ctx *x = c;
    pn_vec2 u = pn_v2(pn_rng_next(rng), pn_rng_next(rng));
    pn_sa_sample s;
    if (!draw(&x->P, u, rng, &s)) return pn_v3(NAN, NAN, NAN);
    return s.w;
}

static double chi_pdf_dir(void *c, pn_vec3 w) { return pn_sa_light_pdf(&((chi_ctx *)c)->P, w); }

static pn_chi2_result run_chi2(const config *cf, bool mutant, int test_count, uint64_t seed) {
    chi_ctx ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.cf = cf;
    ctx.mutant = mutant;
    prepare(cf, &ctx.P);
    pn_chi2_config cfg;
    pn_chi2_defaults(&cfg);
    /* Seen from 1e-9 above the plane, directions carry ~1e-7 relative rounding noise (x's own
     * coordinates are only known to 1e-16 absolute), so the adaptive quadrature of the (uniform)
     * fallback density would refine to the limit everywhere without gaining anything: cap it. */
    if (strstr(cf->name, "near-plane")) cfg.max_depth = 3;
    pn_chi2_dirs dirs;
    if (cf->dom == DOM_LIGHT) {
        light_frame(&cf->L, &ctx.o, &ctx.ax, &ctx.ay);
        ctx.jac = pn_length(pn_cross(ctx.ax, ctx.ay));
        cfg.sample = chi_sample_light;
        cfg.pdf = chi_pdf_light;
        cfg.ctx = &ctx;
        double lo = cf->L.k == L_DISK ? -1.0 : 0.0;
        cfg.x0 = lo; cfg.x1 = 1.0; cfg.y0 = lo; cfg.y1 = 1.0;
    } else {
        dirs.sample = chi_sample_dir;
        dirs.pdf = chi_pdf_dir;
        dirs.ctx = &ctx;
        if (cf->dom == DOM_DIR_NORMAL) {
            dirs.axis = toward_plane(cf);
            dirs.max_one_minus_cos = 1.0;
        } else {
            dirs.axis = pn_normalize(pn_sub(cf->L.a, cf->x));
            dirs.max_one_minus_cos = sphere_t_bound(cf);
        }
        pn_chi2_use_directions(&cfg, &dirs);
    }
    cfg.name = cf->name;
    cfg.res_x = cfg.res_y = CHI2_RES;
    cfg.samples = CHI2_SAMPLES;
    cfg.seed = seed;
    cfg.test_count = test_count;
    pn_chi2_result res;
    pn_chi2_run(&cfg, &res);
    return res;
}

static void test_chi2_all_samplers(void **state) {
    (void)state;
    config cfs[64];
    int n = build_configs(cfs);
    int count = n * MOTIONS + 1; /* + the control run of the mutation test */
    for (int m = 0; m < MOTIONS; ++m)
        for (int i = 0; i < n; ++i) {
            config cf = moved(cfs[i], m == 0 ? 1 : 0);
            clock_t t0 = clock();
            pn_chi2_result r = run_chi2(&cf, false, count, 1000 + (uint64_t)i);
            printf("  %-20s %5.2f s  %s\n", cf.name, (double)(clock() - t0) / CLOCKS_PER_SEC, r.message);
            if (!r.pass) fail_msg("%s: %s", cf.name, r.message);
        }
}

static void test_chi2_rejects_inconsistent_fallback(void **state) {
    (void)state;
    /* Area samples claimed at pdf 1/Omega (what an approximate fallback does) on a 1 x 1.5
     * rectangle 6 units away at 85 degrees (Omega ~ 2e-3 sr): the density over the light then
     * differs from the claim by cos/d^2 variations of +-25 %: rejected. The real sampler on the
     * same configuration is the control and passes. */
    config cfs[64];
    int n = build_configs(cfs);
    config cf = cfs[0];
    for (int i = 0; i < n; ++i)
        if (strcmp(cfs[i].name, "rect grazing") == 0) cf = moved(cfs[i], 1);
    assert_string_equal(cf.name, "rect grazing");
    int count = n * MOTIONS + 1;
    pn_chi2_result good = run_chi2(&cf, false, count, 77);
    if (!good.pass) fail_msg("control: %s", good.message);
    pn_chi2_result bad = run_chi2(&cf, true, count, 77);
    printf("  mutant: %s\n", bad.message);
    assert_int_equal(bad.verdict, PN_CHI2_REJECTED);
}

/* ---- 5. inverses, fallback switch, disk acceptance ----------------------------------------- */

static void test_inverse_round_trip(void **state) {
    (void)state;
    /* invert(sample(u)) = u and sample(invert(w)) = w. Measured worst cases (printed): 1e-15 to
     * 1e-11 in u and in w; 3.5e-10 in u for the 1e-3-wide sliver, whose map barely moves w with
     * u0 near the long edges (w itself round-trips to 2e-14). The bound 1e-8 covers these and
     * fails for any real mismatch of the two maps (a swapped or biased coordinate: ~1e-1). */
    config cfs[64];
    int n = build_configs(cfs);
    for (int i = 0; i < n; ++i) {
        bool is_tri = cfs[i].L.k == L_TRI, is_rect = strncmp(cfs[i].name, "rect", 4) == 0;
        if (!(is_tri || is_rect) || cfs[i].fallback) continue;
        double worst = 0.0, worst_dir = 0.0;
        for (int m = 0; m < 2; ++m) {
            config cf = moved(cfs[i], m);
            pn_sa_light P;
            prepare(&cf, &P);
            pn_rng rng = pn_rng_make(pn_rng_key(29, (uint64_t)i, (uint64_t)m));
            for (int k = 0; k < 2000; ++k) {
                pn_vec2 u = pn_v2(pn_rng_next(&rng), pn_rng_next(&rng)), v, v2;
                pn_sa_sample s, s2;
                assert_true(light_sample(&cf, u, NULL, &s));
                bool ok = is_tri ? pn_sa_invert_triangle(cf.x, cf.L.a, cf.L.b, cf.L.c, s.w, &v)
                                 : pn_sa_invert_rectangle(cf.x, cf.L.a, cf.L.b, cf.L.c, s.w, &v);
                if (!ok) fail_msg("%s: no inverse for a sampled direction", cf.name);
                assert_true(pn_sa_light_invert(&P, s.w, &v2) && v2.x == v.x && v2.y == v.y);
                worst = fmax(worst, fmax(fabs(v.x - u.x), fabs(v.y - u.y)));
                assert_true(light_sample(&cf, v, NULL, &s2));
                worst_dir = fmax(worst_dir, pn_length(pn_sub(s2.w, s.w)));
            }
        }
        printf("  %-20s |invert(sample(u)) - u| <= %.2g, |sample(invert(w)) - w| <= %.2g\n", cfs[i].name, worst,
               worst_dir);
        if (!(worst < 1e-8 && worst_dir < 1e-8)) fail_msg("%s: inverse round trip off", cfs[i].name);
    }
}

static void test_fallback_switch(void **state) {
    (void)state;
    /* Unit square [0,1]^2 seen from (0.5, 0.5, h) and from (3, 0.5, h): the area fallback must
     * fire exactly when Omega (closed form here) < 1e-6 sr or h < 1e-7 x the diagonal. */
    const double xs[2] = {0.5, 3.0};
    int fired = 0, total = 0;
    for (int j = 0; j < 2; ++j)
        for (double lh = -12; lh <= 5; lh += 0.25) {
            double h = pow(10.0, lh), x0 = xs[j];
            double om = corner_rect((1 - x0) / h, 0.5 / h) * 2 - corner_rect(-x0 / h, 0.5 / h) * 2;
            bool want = om < PN_SA_MIN_SOLID_ANGLE || h < PN_SA_MIN_REL_HEIGHT * sqrt(2.0);
            /* Skip the knife edge where rounding could put Omega on either side. */
            if (fabs(om / PN_SA_MIN_SOLID_ANGLE - 1.0) < 1e-9) continue;
            pn_vec3 x = pn_v3(x0, 0.5, h);
            bool got = pn_sa_parallelogram_uses_fallback(x, pn_v3(0, 0, 0), pn_v3(1, 0, 0), pn_v3(0, 1, 0));
            if (got != want) fail_msg("x0 %.1f h %.3g: Omega %.3g, fallback %d, expected %d", x0, h, om, got, want);
            pn_sa_sample s;
            assert_true(pn_sa_sample_parallelogram(x, pn_v3(0, 0, 0), pn_v3(1, 0, 0), pn_v3(0, 1, 0), pn_v2(0.3, 0.6), &s));
            assert_int_equal(s.used_fallback, want);
            fired += got;
            ++total;
        }
    printf("  fallback fired at %d of %d heights\n", fired, total);
    assert_true(fired > 0 && fired < total);
    /* In the plane: nothing to sample. */
    pn_sa_sample s;
    assert_int_equal(pn_sa_sample_parallelogram(pn_v3(3, 0.5, 0), pn_v3(0, 0, 0), pn_v3(1, 0, 0), pn_v3(0, 1, 0), pn_v2(0.3, 0.6), &s), 0);
    assert_true(s.pdf == 0.0);
}

/* The switch to area sampling (pn_sa_switch_to_area): the Jacobian ratio it reads is an upper
 * bound of J_max / J_min (J = |cos_y| / r^2) found by brute force on a 201 x 201 grid over the
 * light, and a tight one (within 5 %) for rectangles and disks; the switch fires exactly when
 * the ratio is within the limit; a switched light samples and evaluates the exact area density
 * (pdf(w) = the sampler's pdf) and is not counted as a fallback. */
static void test_area_switch(void **state) {
    (void)state;
    config cfs[64];
    int n = build_configs(cfs);
    int tested = 0;
    for (int i = 0; i < n; ++i) {
        const config *cf = &cfs[i];
        if (cf->fallback || cf->L.k == L_SPHERE) continue;
        pn_sa_light P;
        prepare(cf, &P);
        double ratio = pn_sa_jacobian_ratio(&P);
        pn_vec3 o, ax, ay, nl = light_normal(&cf->L);
        light_frame(&cf->L, &o, &ax, &ay);
        double jmin = INFINITY, jmax = 0.0, lo = cf->L.k == L_DISK ? -1.0 : 0.0;
        enum { G = 200 };
        for (int a = 0; a <= G; ++a)
            for (int b = 0; b <= G; ++b) {
                double u = lo + (1.0 - lo) * a / G, v = lo + (1.0 - lo) * b / G;
                if ((cf->L.k == L_TRI && u + v > 1.0) || (cf->L.k == L_DISK && u * u + v * v > 1.0)) continue;
                pn_vec3 d = pn_sub(pn_add(o, pn_add(pn_scale(ax, u), pn_scale(ay, v))), cf->x);
                double r2 = pn_length2(d), j = fabs(pn_dot(nl, d)) / (r2 * sqrt(r2));
                jmin = fmin(jmin, j), jmax = fmax(jmax, j);
            }
        double brute = jmax / jmin;
        /* Tight where the grid resolves the nearest point (not from just above the light). */
        double h = fabs(pn_dot(nl, pn_sub(cf->x, cf->L.a)));
        bool tight = (cf->L.k == L_DISK || (cf->L.k == L_PARA && fabs(pn_dot(cf->L.b, cf->L.c)) < 1e-12)) &&
                     h > 0.05 * light_size(&cf->L);
        if (!(ratio >= brute * (1.0 - 1e-9))) fail_msg("%s: ratio %.17g below the brute-force %.17g", cf->name, ratio, brute);
        if (tight && !(ratio <= brute * 1.05)) fail_msg("%s: ratio %.6g not tight (brute force %.6g)", cf->name, ratio, brute);
        pn_sa_light Q = P;
        assert_false(pn_sa_switch_to_area(&Q, ratio * 0.99));
        assert_int_equal(Q.branch, PN_SA_SOLID);
        assert_true(pn_sa_switch_to_area(&Q, ratio * 1.01));
        assert_int_equal(Q.branch, PN_SA_AREA);
        assert_false(pn_sa_uses_fallback(&Q));
        pn_rng rng = pn_rng_make(pn_rng_key(41, (uint64_t)i, 0));
        for (int k = 0; k < 2000; ++k) {
            pn_sa_sample smp;
            pn_vec2 u = pn_v2(pn_rng_next(&rng), pn_rng_next(&rng));
            assert_true(draw(&Q, u, &rng, &smp));
            assert_false(smp.used_fallback);
            double p = pn_sa_light_pdf(&Q, smp.w);
            double area_p = smp.dist * smp.dist / (light_area(&cf->L) * fabs(pn_dot(nl, smp.w)));
            if (!(fabs(p - smp.pdf) <= rounding_tol(cf) * smp.pdf && fabs(area_p - smp.pdf) <= 1e-9 * smp.pdf))
                fail_msg("%s: switched sample pdf %.17g, pdf() %.17g, area density %.17g", cf->name, smp.pdf, p, area_p);
        }
        ++tested;
    }
    printf("  switch tested on %d configurations\n", tested);
    assert_true(tested >= 10);
}

static void test_disk_acceptance(void **state) {
    (void)state;
    /* Expected tries 1 / acceptance with acceptance in [pi/4, 1): mean <= 4/pi (+3 % for noise,
     * ~10 sd at 20000 samples); the cap is never reached in practice. */
    config cfs[64];
    int n = build_configs(cfs);
    for (int i = 0; i < n; ++i) {
        if (cfs[i].L.k != L_DISK || cfs[i].fallback) continue;
        pn_rng rng = pn_rng_make(pn_rng_key(31, (uint64_t)i, 0));
        long tries = 0;
        for (int k = 0; k < 20000; ++k) {
            pn_sa_sample s;
            assert_true(light_sample(&cfs[i], pn_v2(pn_rng_next(&rng), pn_rng_next(&rng)), &rng, &s));
            assert_true(s.tries >= 1 && s.tries <= PN_SA_DISK_MAX_TRIES);
            tries += s.tries;
        }
        double mean = tries / 20000.0;
        printf("  %-20s mean tries %.4f (acceptance %.4f)\n", cfs[i].name, mean, 1.0 / mean);
        assert_true(mean <= 4.0 / PN_PI * 1.03);
    }
}

int main(int argc, char **argv) {
    if (argc > 1) cmocka_set_test_filter(argv[1]); /* e.g. "test_chi2*" */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sample_pdf_consistency),
        cmocka_unit_test(test_pdf_integrates_to_one),
        cmocka_unit_test(test_chi2_all_samplers),
        cmocka_unit_test(test_chi2_rejects_inconsistent_fallback),
        cmocka_unit_test(test_inverse_round_trip),
        cmocka_unit_test(test_fallback_switch),
        cmocka_unit_test(test_area_switch),
        cmocka_unit_test(test_disk_acceptance),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

