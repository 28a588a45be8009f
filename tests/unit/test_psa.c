/* test_psa.c - projected-solid-angle light sampling (src/lights/projected_solid_angle.h) and its
 * estimator (src/integrators/integrator_psa.c).
 *
 *  1. Omega_perp (Lambert's closed form after the horizon clip) against an independent adaptive
 *     Gauss-Legendre quadrature of max(0, cos_x) |cos_y| / r^2 over the light's surface (1e-7).
 *  2. Chi-square (tests/support/chi2.h, in the light's plane coordinates) of every sampler against the
 *     INDEPENDENT density max(0, cos_x) |cos_y| / (r^2 Omega_perp(quadrature)): overhead, offset, far,
 *     crossing the horizon, near the horizon, grazing, huge-near, tiny-far, tilted receivers,
 *     triangles and a skew parallelogram. Sidak family false-alarm 0.01 over this binary's runs.
 *     The module's solid-angle pdf equals [the ray meets the light] max(0, n . w) / Omega_perp at
 *     every sample and at random directions (1e-7).
 *  3. Per-sample density: a five-point central-difference Jacobian of u -> w (h = 2e-4) against
 *     the pdf, to 1e-7 plus the map's rounding floor (1e-16 / Omega_perp over h: 2e-5 for the
 *     1e-8 sr light), away from the pieces' seams.
 *  4. invert(sample(u)) = u to 1e-10 plus that floor (the root finder's tolerance shows here).
 *  5. Estimator: unoccluded probes return the closed form (Howell's rectangle form factor, or
 *     the quadrature) with relative stderr <= 1e-9 - rectangle, mesh of two triangles, two lights
 *     chosen by radiance x Omega_perp, a receiver whose horizon cuts the light; an occluded probe
 *     agrees with its exact value (|z| <= 4.5, false alarm 6.8e-6 per check). The cost-aware switch
 *     (psa_switch_ratio) hands a low-spread point to the solid-angle path and keeps a horizon-cut
 *     one.
 *  6. Spheres wholly above the horizon (exact cap branch): Omega_perp against a quadrature over the
 *     cone (1e-9), chi-square in directions against [the ray meets the sphere] max(0, cos) /
 *     Omega_perp, cos / pdf = Omega_perp per sample, inverse, numerical Jacobian (1e-7), an exact
 *     probe; a sphere the horizon cuts takes the solid-angle branch.
 * Built with PN_PSA_MUTANT (tests/cmake/psa.cmake) the module carries a planted defect (1: the
 * radial step ignores the cosine, 2: the horizon clip puts its vertex at the wrong place) and
 * main() instead demands that these checks reject it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "chi2.h"
#include "lights/projected_solid_angle.h"
#include "penumbra/render/render.h"
#include "penumbra/util/rng.h"
#include "test_scene_util.h"

typedef struct config {
    const char *name;
    int nv;         /* 3 triangle (a, b, c), 4 parallelogram (a origin, b = e1, c = e2) */
    pn_vec3 a, b, c;
    pn_vec3 x, n;   /* receiver (n normalised by the test) */
    int dirs;       /* chi-square in directions (1 - cos, phi) about the light's cone instead of plane
                       coordinates, where the plane density is a spike (a huge light close by) */
} config;

static const config configs[] = {
    {"overhead", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}, {0, 0, 1}, 0},
    {"offset", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {1.2, -1.5, 0}, {0, 0, 1}, 0},
    {"far corner", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {1.9, 1.9, 0}, {0, 0, 1}, 0},
    {"crossing horizon", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {0.2, 0, 1.9}, {1, 0, 0}, 0},
    {"crossing tilted", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {0.2, 0.3, 1.0}, {0.9, 0.1, 0.3}, 0},
    {"near horizon", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {-3, 0.2, 0}, {0.56, 0, 0.83}, 0},
    {"just above horizon", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}, {-0.9, 0.1, 0.42}, 0},
    {"grazing", 4, {-0.5, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {2.5, 0.1, 1.97}, {0, 0, 1}, 0},
    {"huge near", 4, {-50, -50, 1e-3}, {0, 100, 0}, {100, 0, 0}, {0.3, -0.2, 0}, {0, 0, 1}, 1},
    {"huge near tilted", 4, {-50, -50, 1e-2}, {0, 100, 0}, {100, 0, 0}, {0.3, -0.2, 0}, {0.3, 0.2, 0.9}, 1},
    {"tiny far", 4, {-0.005, -0.005, 100}, {0, 0.01, 0}, {0.01, 0, 0}, {30, 20, 0}, {0, 0, 1}, 0},
    {"tiny far tilted", 4, {-0.005, -0.005, 100}, {0, 0.01, 0}, {0.01, 0, 0}, {30, 20, 0}, {-0.3, 0.1, 0.6}, 0},
    {"skew parallelogram", 4, {-0.5, -0.3, 1.5}, {1.0, 0.4, 0.1}, {0.2, 0.8, -0.3}, {0.4, 0.1, 0}, {0.2, -0.1, 1}, 0},
    {"skew crossing", 4, {-0.5, -0.3, 1.5}, {1.0, 0.4, 0.1}, {0.2, 0.8, -0.3}, {0.1, 0.2, 1.2}, {0.7, 0.2, 0.4}, 0},
    {"triangle overhead", 3, {-0.4, -0.3, 1}, {0.6, -0.2, 1.1}, {0.1, 0.7, 0.9}, {0, 0, 0}, {0, 0, 1}, 0},
    {"triangle off", 3, {-0.4, -0.3, 1}, {0.6, -0.2, 1.1}, {0.1, 0.7, 0.9}, {1.5, 0.5, 0}, {0, 0, 1}, 0},
    {"triangle crossing", 3, {-0.4, -0.3, 1}, {0.6, -0.2, 1.1}, {0.1, 0.7, 0.9}, {0.1, 0.1, 0.8}, {0.3, 0.9, 0.1}, 0},
    {"triangle back side", 3, {-0.4, -0.3, 1}, {0.1, 0.7, 0.9}, {0.6, -0.2, 1.1}, {0.1, 0.1, 1.5}, {0, 0.2, -1}, 0},
    {"zenith on an edge", 4, {0, -0.5, 2}, {0, 1, 0}, {1, 0, 0}, {0, 0, 0}, {0, 0, 1}, 0},
};
#define NCONF ((int)(sizeof configs / sizeof configs[0]))

static void verts_of(const config *cf, pn_vec3 *v) {
    if (cf->nv == 3) {
        v[0] = cf->a, v[1] = cf->b, v[2] = cf->c;
    } else {
        v[0] = cf->a, v[1] = pn_add(cf->a, cf->b), v[2] = pn_add(v[1], cf->c), v[3] = pn_add(cf->a, cf->c);
    }
}

static void prepare(const config *cf, pn_psa_light *L) {
    pn_vec3 n = pn_normalize(cf->n);
    if (cf->nv == 3) pn_psa_prepare_triangle(L, cf->x, n, cf->a, cf->b, cf->c);
    else pn_psa_prepare_parallelogram(L, cf->x, n, cf->a, cf->b, cf->c);
}

/* ---- the test's own geometry: surface points, ray hits, quadrature ------------------------ */

/* The quadrature's triangles: the light clipped by the receiver's tangent plane in world
 * coordinates (the test's own clip), fanned from its first vertex. On each, y = A + s (B - A) +
 * s t (C - B), dA = s |(B - A) x (C - B)|, the integrand cos_x |cos_y| / r^2 is smooth (its
 * horizon kink lies on the clip edge). */
typedef struct qtri {
    pn_vec3 A, B, C, x, n, nl;
} qtri;

static double integrand(const qtri *q, double s, double t) {
    pn_vec3 ab = pn_sub(q->B, q->A), bc = pn_sub(q->C, q->B);
    pn_vec3 y = pn_add(q->A, pn_add(pn_scale(ab, s), pn_scale(bc, s * t))), d = pn_sub(y, q->x);
    double dA = s * pn_length(pn_cross(ab, bc));
    double r2 = pn_length2(d), r = sqrt(r2);
    double cx = pn_dot(q->n, d) / r, cy = fabs(pn_dot(q->nl, d)) / r;
    return cx > 0.0 ? cx * cy / r2 * dA : 0.0;
}

static const double gl_x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
static const double gl_w[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891};

static double gl_cell(const qtri *q, double s0, double s1, double t0, double t1) {
    double sum = 0.0, hs = 0.5 * (s1 - s0), ht = 0.5 * (t1 - t0);
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j)
            sum += gl_w[i] * gl_w[j] * integrand(q, s0 + hs * (1 + gl_x[i]), t0 + ht * (1 + gl_x[j]));
    return sum * hs * ht;
}

static double adapt(const qtri *q, double s0, double s1, double t0, double t1, double whole, double tol, int depth) {
    double sm = 0.5 * (s0 + s1), tm = 0.5 * (t0 + t1);
    double c[4] = {gl_cell(q, s0, sm, t0, tm), gl_cell(q, sm, s1, t0, tm), gl_cell(q, s0, sm, tm, t1), gl_cell(q, sm, s1, tm, t1)};
    double sum = c[0] + c[1] + c[2] + c[3];
    if (depth >= 16 || (depth >= 2 && fabs(sum - whole) <= tol)) return sum;
    return adapt(q, s0, sm, t0, tm, c[0], 0.25 * tol, depth + 1) + adapt(q, sm, s1, t0, tm, c[1], 0.25 * tol, depth + 1) +
           adapt(q, s0, sm, tm, t1, c[2], 0.25 * tol, depth + 1) + adapt(q, sm, s1, tm, t1, c[3], 0.25 * tol, depth + 1);
}

/* Independent Omega_perp: clip, fan, adaptive quadrature to ~1e-12 relative per triangle. */
static double omega_perp_quad(const config *cf) {
    pn_vec3 v[4], c[6];
    verts_of(cf, v);
    pn_vec3 n = pn_normalize(cf->n);
    int m = 0;
    for (int k = 0; k < cf->nv; ++k) {
        pn_vec3 a = v[k], b = v[(k + 1) % cf->nv];
        double ha = pn_dot(n, pn_sub(a, cf->x)), hb = pn_dot(n, pn_sub(b, cf->x));
        if (ha >= 0) c[m++] = a;
        if ((ha > 0) != (hb > 0) && ha != 0 && hb != 0) c[m++] = pn_add(a, pn_scale(pn_sub(b, a), ha / (ha - hb)));
    }
    pn_vec3 nl = pn_normalize(pn_cross(pn_sub(v[1], v[0]), pn_sub(v[2], v[0])));
    double sum = 0.0;
    for (int i = 1; i + 1 < m; ++i) {
        qtri q = {c[0], c[i], c[i + 1], cf->x, n, nl};
        double whole = gl_cell(&q, 0, 1, 0, 1);
        sum += adapt(&q, 0, 1, 0, 1, whole, 1e-13 * fabs(whole), 0);
    }
    return sum;
}

/* Whether the ray x + t w (t > 0) meets the light (the test's own intersection). */
static bool hits(const config *cf, pn_vec3 w) {
    pn_vec3 e1 = cf->nv == 4 ? cf->b : pn_sub(cf->b, cf->a), e2 = cf->nv == 4 ? cf->c : pn_sub(cf->c, cf->a);
    pn_vec3 p = pn_cross(w, e2);
    double det = pn_dot(e1, p);
    if (det == 0.0) return false;
    pn_vec3 s = pn_sub(cf->x, cf->a);
    double u = pn_dot(s, p) / det;
    pn_vec3 q = pn_cross(s, e1);
    double v = pn_dot(w, q) / det, t = pn_dot(e2, q) / det;
    if (!(t > 0.0) || u < 0.0 || v < 0.0) return false;
    return cf->nv == 4 ? (u <= 1.0 && v <= 1.0) : (u + v <= 1.0);
}

/* The chi-square contexts start with the prepared light, so one direction sampler serves both. */
typedef struct chi_ctx {
    pn_psa_light L;
    const config *cf;
    double op_ref;
} chi_ctx;

static double ref_density(const chi_ctx *c, pn_vec3 w) {
    double cx = pn_dot(pn_normalize(c->cf->n), w);
    return cx > 0.0 && hits(c->cf, w) ? cx / c->op_ref : 0.0;
}

/* Chi-square in the light's own coordinates: y = a + s e1 + t e2 on [0,1]^2 (a triangle's
 * support is s + t <= 1), where the density is smooth (no indicator rim as in directions):
 * p(s, t) = [cos_x > 0] cos_x |cos_y| |e1 x e2| / (r^2 Omega_perp), Omega_perp by quadrature. */
static void edges_of(const config *cf, pn_vec3 *e1, pn_vec3 *e2) {
    *e1 = cf->nv == 4 ? cf->b : pn_sub(cf->b, cf->a);
    *e2 = cf->nv == 4 ? cf->c : pn_sub(cf->c, cf->a);
}

static pn_vec2 chi_sample(void *p, pn_rng *rng) {
    chi_ctx *c = p;
    double u0 = pn_rng_next(rng), u1 = pn_rng_next(rng);
    pn_sa_sample res;
    if (!pn_psa_light_sample(&c->L, pn_v2(u0, u1), NULL, &res)) return pn_v2(NAN, NAN);
    pn_vec3 e1, e2;
    edges_of(c->cf, &e1, &e2);
    double g11 = pn_dot(e1, e1), g12 = pn_dot(e1, e2), g22 = pn_dot(e2, e2), det = g11 * g22 - g12 * g12;
    pn_vec3 d = pn_sub(res.y, c->cf->a);
    double a = pn_dot(d, e1), b = pn_dot(d, e2);
    double sc = (g22 * a - g12 * b) / det, tc = (g11 * b - g12 * a) / det;
    return pn_v2(fmin(fmax(sc, 0.0), 1.0), fmin(fmax(tc, 0.0), 1.0));
}

static double chi_pdf(void *p, pn_vec2 st) {
    chi_ctx *c = p;
    if (c->cf->nv == 3 && st.x + st.y > 1.0) return 0.0;
    pn_vec3 e1, e2;
    edges_of(c->cf, &e1, &e2);
    pn_vec3 nl = pn_cross(e1, e2);
    pn_vec3 d = pn_sub(pn_add(c->cf->a, pn_add(pn_scale(e1, st.x), pn_scale(e2, st.y))), c->cf->x);
    double r2 = pn_length2(d), r = sqrt(r2);
    double cx = pn_dot(pn_normalize(c->cf->n), d) / r, cy = fabs(pn_dot(nl, d)) / r; /* |nl| = dA/(ds dt) */
    return cx > 0.0 ? cx * cy / r2 / c->op_ref : 0.0;
}

/* The axis and zoom that cover the light's directions from x (edges sampled: an arc can reach
 * farther from the axis than its ends). */
static void light_cone(const config *cf, pn_vec3 *axis, double *t_max) {
    pn_vec3 v[4];
    verts_of(cf, v);
    pn_vec3 c = pn_v3(0, 0, 0);
    for (int i = 0; i < cf->nv; ++i) c = pn_add(c, pn_normalize(pn_sub(v[i], cf->x)));
    *axis = pn_normalize(c);
    double t = 0.0;
    for (int i = 0; i < cf->nv; ++i)
        for (int k = 0; k <= 256; ++k) {
            pn_vec3 y = pn_add(v[i], pn_scale(pn_sub(v[(i + 1) % cf->nv], v[i]), k / 256.0));
            t = fmax(t, 1.0 - pn_dot(*axis, pn_normalize(pn_sub(y, cf->x))));
        }
    *t_max = fmin(2.0, 1.1 * t + 1e-12);
}

static int chi2_count(void) {
    int k = 0;
    for (int i = 0; i < NCONF; ++i) {
        pn_psa_light L;
        prepare(&configs[i], &L);
        k += L.branch == PN_PSA_POLYGON;
    }
    return k;
}

static pn_vec3 chi_sample_dir(void *p, pn_rng *rng) {
    const pn_psa_light *L = p; /* the context's first member */
    double u0 = pn_rng_next(rng), u1 = pn_rng_next(rng);
    pn_sa_sample res;
    if (!pn_psa_light_sample(L, pn_v2(u0, u1), NULL, &res)) return pn_v3(NAN, NAN, NAN);
    return res.w;
}

static double chi_pdf_dir(void *p, pn_vec3 w) { return ref_density(p, w); }

static pn_chi2_result run_chi2(const config *cf, int test_count, uint64_t seed) {
    static chi_ctx c;
    static pn_chi2_dirs d;
    c.cf = cf;
    prepare(cf, &c.L);
    c.op_ref = omega_perp_quad(cf);
    pn_chi2_config cfg;
    pn_chi2_defaults(&cfg);
    if (cf->dirs) {
        d = (pn_chi2_dirs){chi_sample_dir, chi_pdf_dir, &c, pn_v3(0, 0, 1), 2.0, {0, 0, 0}, {0, 0, 0}};
        light_cone(cf, &d.axis, &d.max_one_minus_cos);
        pn_chi2_use_directions(&cfg, &d);
        cfg.min_depth = 4; /* an indicator rim: resolve its slivers */
    } else {
        cfg.sample = chi_sample, cfg.pdf = chi_pdf, cfg.ctx = &c;
        cfg.x0 = 0, cfg.x1 = 1, cfg.y0 = 0, cfg.y1 = 1;
    }
    cfg.name = cf->name;
    cfg.samples = 200000;
    cfg.res_x = cfg.res_y = 32;
    cfg.seed = seed;
    cfg.test_count = test_count;
    pn_chi2_result res;
    pn_chi2_run(&cfg, &res);
    return res;
}

/* ---- 1. closed form vs quadrature ------------------------------------------------------- */

static int check_omega_perp(const config *cf, bool report) {
    pn_psa_light L;
    prepare(cf, &L);
    double q = omega_perp_quad(cf);
    pn_vec3 v[4];
    verts_of(cf, v);
    double cf_op = pn_psa_polygon_omega_perp(cf->x, pn_normalize(cf->n), v, cf->nv);
    double err = fabs(L.omega_perp - q) / q;
    bool ok = err <= 1e-7 && cf_op == L.omega_perp;
    if (!ok && report) print_error("%s: Omega_perp %.15g (one-call %.15g), quadrature %.15g, rel. err %.2e\n", cf->name, L.omega_perp, cf_op, q, err);
    return ok;
}

static void test_omega_perp(void **st) {
    (void)st;
    int bad = 0;
    for (int i = 0; i < NCONF; ++i) bad += !check_omega_perp(&configs[i], true);
    /* A known value: Howell's corner form factor times pi (4 corners below the square's centre). */
    double A = 0.5 / 2.0, F = (A / sqrt(1 + A * A) * atan(A / sqrt(1 + A * A))) * 2 / (2 * PN_PI);
    pn_psa_light L;
    prepare(&configs[0], &L);
    if (fabs(L.omega_perp - PN_PI * 4 * F) > 1e-14) print_error("overhead: %.17g vs Howell %.17g\n", L.omega_perp, PN_PI * 4 * F), ++bad;
    assert_int_equal(bad, 0);
}

/* ---- 2. chi-square, and the pdf against the independent density -------------------------- */

static void test_chi2(void **st) {
    (void)st;
    int count = chi2_count(), bad = 0;
    assert_true(count >= NCONF - 2); /* the polygon branch serves (nearly) every configuration */
    for (int i = 0; i < NCONF; ++i) {
        pn_psa_light L;
        prepare(&configs[i], &L);
        if (L.branch != PN_PSA_POLYGON) continue;
        pn_chi2_result r = run_chi2(&configs[i], count, 100 + (uint64_t)i);
        if (!r.pass) print_error("%s\n", r.message), ++bad;
    }
    assert_int_equal(bad, 0);
}

static void test_pdf_matches_density(void **st) {
    (void)st;
    for (int i = 0; i < NCONF; ++i) {
        chi_ctx c;
        c.cf = &configs[i];
        prepare(c.cf, &c.L);
        if (c.L.branch != PN_PSA_POLYGON) continue;
        c.op_ref = omega_perp_quad(c.cf);
        pn_rng rng = pn_rng_make(pn_rng_key(7, (uint64_t)i, 0));
        pn_vec3 axis;
        double tmax;
        light_cone(c.cf, &axis, &tmax);
        pn_vec3 t, b;
        pn_basis(axis, &t, &b);
        for (int k = 0; k < 4000; ++k) {
            pn_vec3 w;
            if (k % 2 == 0) {
                pn_sa_sample res;
                assert_true(pn_psa_light_sample(&c.L, pn_v2(pn_rng_next(&rng), pn_rng_next(&rng)), NULL, &res));
                w = res.w;
                /* every sample carries L Omega_perp: cos / pdf = Omega_perp */
                double cx = pn_dot(pn_normalize(c.cf->n), w);
                if (fabs(cx / res.pdf - c.L.omega_perp) > 1e-12 * c.L.omega_perp) fail_msg("%s: cos/pdf %.17g != %.17g", c.cf->name, cx / res.pdf, c.L.omega_perp);
                if (fabs(res.pdf - pn_psa_light_pdf(&c.L, w)) > 1e-12 * res.pdf && pn_psa_light_pdf(&c.L, w) != 0.0)
                    fail_msg("%s: sampler pdf %.17g, pdf() %.17g", c.cf->name, res.pdf, pn_psa_light_pdf(&c.L, w));
                if (!(fabs(pn_length(pn_sub(res.y, pn_madd(c.cf->x, w, res.dist)))) <= 1e-9 * (1 + res.dist))) fail_msg("%s: y off the ray", c.cf->name);
            } else {
                double tt = tmax * pn_rng_next(&rng), ph = 2 * PN_PI * pn_rng_next(&rng), s = sqrt(fmax(0.0, tt * (2 - tt)));
                w = pn_normalize(pn_add(pn_scale(axis, 1 - tt), pn_add(pn_scale(t, s * cos(ph)), pn_scale(b, s * sin(ph)))));
            }
            double p = pn_psa_light_pdf(&c.L, w), r = ref_density(&c, w);
            /* Directions within rounding of an edge may be judged either way: skip those. */
            if ((p == 0.0) != (r == 0.0)) continue;
            if (fabs(p - r) > 1e-7 * r) fail_msg("%s: pdf %.12g vs independent density %.12g", c.cf->name, p, r);
        }
    }
}

/* ---- 3. numerical Jacobian ------------------------------------------------------------------ */

static pn_vec3 warp(const pn_psa_light *L, double u0, double u1) {
    pn_sa_sample res;
    assert_true(pn_psa_light_sample(L, pn_v2(u0, u1), NULL, &res));
    return res.w;
}

/* Tolerance of the map's own rounding: its CDF is a difference of sector areas whose absolute
 * rounding is ~1e-16, a jitter of ~1e-16 / Omega_perp in u (projected_solid_angle.h). */
static double jitter(const pn_psa_light *L) { return 4e-16 / L->omega_perp; }

/* Worst |numerical density / pdf - 1| over n points u in [0.05, 0.95]^2 away from the seams:
 * five-point central differences with h = 2e-4 (truncation ~(h / u)^4 < 3e-10), whose rounding
 * floor is the jitter over h. */
static double worst_jacobian_error(const config *cf, int n, double *floor_out) {
    pn_psa_light L;
    prepare(cf, &L);
    *floor_out = 0.0;
    if (L.branch != PN_PSA_POLYGON) return 0.0;
    const double h = 2e-4;
    *floor_out = 1e-7 + 10.0 * jitter(&L) / h;
    pn_rng rng = pn_rng_make(pn_rng_key(9, 0, 0));
    double worst = 0.0;
    for (int k = 0; k < n; ++k) {
        double u0 = 0.05 + 0.9 * pn_rng_next(&rng), u1 = 0.05 + 0.9 * pn_rng_next(&rng);
        bool seam = false;
        for (int j = 1; j < L.np; ++j) seam |= fabs(u0 - L.cum[j] / L.cum[L.np]) < 0.01;
        if (seam) continue;
        pn_vec3 w = warp(&L, u0, u1), d[2];
        for (int a = 0; a < 2; ++a) {
            double e0 = a == 0 ? h : 0, e1 = a == 0 ? 0 : h;
            pn_vec3 p1 = warp(&L, u0 + e0, u1 + e1), m1 = warp(&L, u0 - e0, u1 - e1);
            pn_vec3 p2 = warp(&L, u0 + 2 * e0, u1 + 2 * e1), m2 = warp(&L, u0 - 2 * e0, u1 - 2 * e1);
            d[a] = pn_scale(pn_sub(pn_scale(pn_sub(p1, m1), 8.0), pn_sub(p2, m2)), 1.0 / (12.0 * h));
        }
        double dens = 1.0 / pn_length(pn_cross(d[0], d[1])), p = pn_psa_light_pdf(&L, w);
        if (p == 0.0) p = pn_dot(pn_normalize(cf->n), w) / L.omega_perp;
        worst = fmax(worst, fabs(dens / p - 1.0));
    }
    return worst;
}

static void test_jacobian(void **st) {
    (void)st;
    int bad = 0;
    for (int i = 0; i < NCONF; ++i) {
        double fl, e = worst_jacobian_error(&configs[i], 300, &fl);
        if (e > fl) print_error("%s: numerical Jacobian density off the pdf by %.2e (allowed %.2e)\n", configs[i].name, e, fl), ++bad;
    }
    assert_int_equal(bad, 0);
}

/* ---- 4. inverse ------------------------------------------------------------------------------ */

static void test_inverse(void **st) {
    (void)st;
    for (int i = 0; i < NCONF; ++i) {
        pn_psa_light L;
        prepare(&configs[i], &L);
        if (L.branch != PN_PSA_POLYGON) continue;
        pn_rng rng = pn_rng_make(pn_rng_key(11, (uint64_t)i, 0));
        double worst = 0.0;
        for (int k = 0; k < 5000; ++k) {
            pn_vec2 u = pn_v2(pn_rng_next(&rng), pn_rng_next(&rng)), v;
            pn_vec3 w = warp(&L, u.x, u.y);
            if (!pn_psa_light_invert(&L, w, &v)) continue; /* on an edge to rounding */
            worst = fmax(worst, fmax(fabs(v.x - u.x), fabs(v.y - u.y)));
        }
        if (worst > 1e-10 + 10.0 * jitter(&L)) fail_msg("%s: |invert(sample(u)) - u| = %.2e", configs[i].name, worst);
    }
}

/* ---- 5. the estimator ----------------------------------------------------------------------- */

static const char *head =
    "{\"format\":\"penumbra-scene/1\",\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],"
    "\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4},\"film\":{\"width\":16,\"height\":16},"
    "\"materials\":{\"g\":{\"albedo\":[0.5,0.5,0.5]}},"
    "\"shapes\":[{\"type\":\"parallelogram\",\"origin\":[-2,-2,0],\"edge1\":[4,0,0],\"edge2\":[0,4,0],\"material\":\"g\"}%s],"
    "\"lights\":[%s],\"render\":{\"light_sampling\":\"projected-solid-angle\",\"light_selection\":\"%s\"}}";

typedef struct est { double E, se; } est;

static double psa_switch = 1.0; /* the integrator's psa_switch_ratio for probe() */

static est probe(const char *shapes, const char *lights, const char *sel, pn_vec3 x, pn_vec3 n, int rays, uint64_t seed) {
    char json[8192];
    snprintf(json, sizeof json, head, shapes, lights, sel);
    pn_scene s = pn_test_scene(json);
    assert_int_equal(s.render.light_sampling, PN_LS_PROJECTED_SOLID_ANGLE);
    s.render.spp = 4, s.render.shadow_rays = rays, s.render.seed = seed;
    s.render.pattern = PN_PATTERN_INDEPENDENT;
    pn_world *w;
    pn_error err = {0};
    assert_int_equal(pn_world_build(&s, &w, &err), 0);
    pn_integrator it;
    assert_int_equal(pn_integrator_init(&it, &s, w, &s.render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err), 0);
    it.psa_switch_ratio = psa_switch;
    pn_probe p = {x, pn_normalize(n)};
    double E[1][3], se[1][3];
    pn_render_stats rs;
    assert_int_equal(pn_render_probes(&it, &p, 1, 2, true, E, se, &rs, &err), 0);
    pn_integrator_free(&it);
    pn_world_free(w);
    pn_scene_free(&s);
    est r = {E[0][0], se[0][0]};
    return r;
}

static void expect_exact(const char *what, est e, double exact) {
    if (!(fabs(e.E - exact) <= 1e-9 * exact && e.se <= 1e-9 * exact)) {
        print_error("%s: %.15g +- %.3g, exact %.15g (rel. err %.2e, rel. stderr %.2e)\n", what, e.E, e.se, exact,
                    fabs(e.E - exact) / exact, e.se / exact);
        fail();
    }
}

static double howell_corner(double a, double b, double c) {
    double A = a / c, B = b / c;
    return (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B))) / (2 * PN_PI);
}

static void test_probes_exact(void **st) {
    (void)st;
    const char *sq = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]}";
    double exact = PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    expect_exact("square", probe("", sq, "power", pn_v3(0, 0, 0), pn_v3(0, 0, 1), 64, 1), exact);
    /* The same square as a mesh of two triangles: chosen by Omega_perp. */
    const char *mesh = "{\"type\":\"mesh\",\"positions\":[[-0.5,-0.5,2],[0.5,-0.5,2],[0.5,0.5,2],[-0.5,0.5,2]],"
                       "\"indices\":[[0,2,1],[0,3,2]],\"radiance\":[20,20,20]}";
    expect_exact("mesh", probe("", mesh, "power", pn_v3(0, 0, 0), pn_v3(0, 0, 1), 64, 2), exact);
    /* Two squares, one at four times the radiance: selection by radiance x Omega_perp. */
    const char *two = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]},"
                      "{\"type\":\"parallelogram\",\"origin\":[1,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[80,80,80]}";
    double exact2 = exact + PN_PI * 80.0 * 2.0 * (howell_corner(2.0, 0.5, 2.0) - howell_corner(1.0, 0.5, 2.0));
    expect_exact("two lights, power", probe("", two, "power", pn_v3(0, 0, 0), pn_v3(0, 0, 1), 64, 3), exact2);
    expect_exact("two lights, all", probe("", two, "all", pn_v3(0, 0, 0), pn_v3(0, 0, 1), 64, 4), exact2);
    /* Uniform choice of the light (then its primitive by Omega_perp): unbiased, not exact. */
    est un = probe("", two, "uniform", pn_v3(0, 0, 0), pn_v3(0, 0, 1), 4096, 11);
    if (!(un.se > 1e-6 * exact2 && fabs(un.E - exact2) <= 4.5 * un.se)) fail_msg("two lights, uniform: %.9g +- %.3g, exact %.9g", un.E, un.se, exact2);
    /* A receiver whose horizon cuts the light (config "crossing horizon"): quadrature. */
    double op = omega_perp_quad(&configs[3]);
    expect_exact("horizon", probe("", sq, "power", configs[3].x, configs[3].n, 64, 5), 20.0 * op);
    /* A triangle light seen from off-axis. */
    const char *tri = "{\"type\":\"triangle\",\"vertices\":[[-0.4,-0.3,1],[0.1,0.7,0.9],[0.6,-0.2,1.1]],\"radiance\":[5,5,5]}";
    double opt = omega_perp_quad(&configs[15]);
    expect_exact("triangle", probe("", tri, "power", configs[15].x, configs[15].n, 64, 6), 5.0 * opt);
}

/* Half the light hidden (by symmetry, exactly half the closed form): |z| <= 4.5. */
static void test_probe_occluded(void **st) {
    (void)st;
    const char *sq = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]}";
    const char *occ = ",{\"type\":\"parallelogram\",\"origin\":[0,-0.4,1],\"edge1\":[0.4,0,0],\"edge2\":[0,0.8,0],\"material\":\"g\"}";
    double exact = 0.5 * PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    est e = probe(occ, sq, "power", pn_v3(0, 0, 0), pn_v3(0, 0, 1), 4096, 7);
    double z = (e.E - exact) / e.se;
    if (!(fabs(z) <= 4.5)) fail_msg("half occluded: %.9g +- %.3g, exact %.9g, z = %.2f", e.E, e.se, exact, z);
}

/* ---- 6. spheres wholly above the horizon ----------------------------------------------------- */

typedef struct sconfig {
    const char *name;
    pn_vec3 c;
    double r;
    pn_vec3 x, n;
} sconfig;

static const sconfig sconfigs[] = {
    {"sphere overhead", {0, 0, 3}, 0.5, {0, 0, 0}, {0, 0, 1}},
    {"sphere zenith off-centre", {0.1, 0, 2}, 0.5, {0, 0, 0}, {0, 0, 1}},
    {"sphere tilted", {2, 1, 2}, 0.7, {0, 0, 0}, {0.3, 0.2, 1}},
    {"sphere near horizon", {3, 0, 0.8}, 0.5, {0, 0, 0}, {0, 0, 1}},
    {"sphere tiny far", {50, 30, 100}, 0.01, {0, 0, 0}, {0.1, -0.2, 1}},
    {"sphere huge near", {0, 0, 1.001}, 1.0, {0, 0, 0}, {0, 0.01, 1}},
};
#define NSCONF ((int)(sizeof sconfigs / sizeof sconfigs[0]))

typedef struct sctx {
    pn_psa_light L; /* first: chi_sample_dir */
    const sconfig *cf;
    pn_vec3 axis, n;
    double one_minus_cos, op_ref;
} sctx;

static void sprepare(const sconfig *cf, sctx *c) {
    c->cf = cf;
    c->n = pn_normalize(cf->n);
    pn_psa_prepare_sphere(&c->L, cf->x, c->n, cf->c, cf->r);
    pn_vec3 d = pn_sub(cf->c, cf->x);
    double l = pn_length(d), s2 = cf->r * cf->r / (l * l);
    c->axis = pn_scale(d, 1.0 / l);
    c->one_minus_cos = s2 / (1.0 + sqrt(1.0 - s2));
    /* Independent Omega_perp: Gauss-Legendre over the cone (1 - cos theta, phi), 16 x 32 panels. */
    pn_vec3 t, b;
    pn_basis(c->axis, &t, &b);
    double sum = 0.0, T = c->one_minus_cos;
    for (int i = 0; i < 16; ++i)
        for (int j = 0; j < 32; ++j)
            for (int a = 0; a < 5; ++a)
                for (int k = 0; k < 5; ++k) {
                    double tt = T * (i + 0.5 * (1 + gl_x[a])) / 16, ph = 2 * PN_PI * (j + 0.5 * (1 + gl_x[k])) / 32;
                    double sn = sqrt(tt * (2 - tt));
                    pn_vec3 w = pn_add(pn_scale(c->axis, 1 - tt), pn_add(pn_scale(t, sn * cos(ph)), pn_scale(b, sn * sin(ph))));
                    sum += gl_w[a] * gl_w[k] * fmax(0.0, pn_dot(c->n, w)) * (T / 32) * (PN_PI / 32);
                }
    c->op_ref = sum;
}

/* [the ray meets the sphere] max(0, n . w) / Omega_perp (quadrature): the test's own hit test. */
static double sref_density(const sctx *c, pn_vec3 w) {
    pn_vec3 d = pn_sub(c->cf->c, c->cf->x);
    bool hit = pn_dot(d, w) > 0.0 && pn_length2(pn_cross(d, w)) <= c->cf->r * c->cf->r;
    double cx = pn_dot(c->n, w);
    return hit && cx > 0.0 ? cx / c->op_ref : 0.0;
}

static double schi_pdf(void *p, pn_vec3 w) { return sref_density(p, w); }

static void test_sphere_caps(void **st) {
    (void)st;
    int bad = 0;
    for (int i = 0; i < NSCONF; ++i) {
        static sctx c;
        sprepare(&sconfigs[i], &c);
        assert_int_equal(c.L.branch, PN_PSA_CAP);
        double err = fabs(c.L.omega_perp - c.op_ref) / c.op_ref;
        if (err > 1e-9) print_error("%s: Omega_perp %.15g, quadrature %.15g\n", c.cf->name, c.L.omega_perp, c.op_ref), ++bad;
        /* chi-square in directions about the cap's axis */
        pn_chi2_dirs d = {chi_sample_dir, schi_pdf, &c, c.axis, fmin(2.0, 1.2 * c.one_minus_cos), {0, 0, 0}, {0, 0, 0}};
        pn_chi2_config cfg;
        pn_chi2_defaults(&cfg);
        pn_chi2_use_directions(&cfg, &d);
        cfg.name = c.cf->name, cfg.samples = 200000, cfg.res_x = cfg.res_y = 32, cfg.seed = 300 + (uint64_t)i;
        cfg.test_count = NSCONF, cfg.min_depth = 4;
        pn_chi2_result r;
        if (!pn_chi2_run(&cfg, &r)) print_error("%s\n", r.message), ++bad;
        /* per sample: cos / pdf = Omega_perp, pdf() agrees, inverse, numerical Jacobian */
        pn_rng rng = pn_rng_make(pn_rng_key(13, (uint64_t)i, 0));
        double worst_inv = 0.0, worst_jac = 0.0;
        for (int k = 0; k < 2000; ++k) {
            double u0 = 0.05 + 0.9 * pn_rng_next(&rng), u1 = 0.05 + 0.9 * pn_rng_next(&rng);
            pn_sa_sample res;
            assert_true(pn_psa_light_sample(&c.L, pn_v2(u0, u1), NULL, &res));
            if (fabs(pn_dot(c.n, res.w) / res.pdf - c.L.omega_perp) > 1e-12 * c.L.omega_perp) ++bad;
            double pr = sref_density(&c, res.w), pm = pn_psa_light_pdf(&c.L, res.w);
            if (pr > 0.0 && pm > 0.0 && fabs(pm - pr) > 1e-8 * pr) ++bad;
            pn_vec2 v;
            if (pn_psa_light_invert(&c.L, res.w, &v)) worst_inv = fmax(worst_inv, fmax(fabs(v.x - u0), fabs(v.y - u1)));
            /* the concentric map has kinks on the square's diagonals: stay off them */
            if (fabs(fabs(u0 - 0.5) - fabs(u1 - 0.5)) < 0.01 || k % 4) continue;
            const double h = 2e-4;
            pn_vec3 dd[2];
            for (int a = 0; a < 2; ++a) {
                double e0 = a == 0 ? h : 0, e1 = a == 0 ? 0 : h;
                pn_sa_sample q[4];
                pn_psa_light_sample(&c.L, pn_v2(u0 + e0, u1 + e1), NULL, &q[0]);
                pn_psa_light_sample(&c.L, pn_v2(u0 - e0, u1 - e1), NULL, &q[1]);
                pn_psa_light_sample(&c.L, pn_v2(u0 + 2 * e0, u1 + 2 * e1), NULL, &q[2]);
                pn_psa_light_sample(&c.L, pn_v2(u0 - 2 * e0, u1 - 2 * e1), NULL, &q[3]);
                dd[a] = pn_scale(pn_sub(pn_scale(pn_sub(q[0].w, q[1].w), 8.0), pn_sub(q[2].w, q[3].w)), 1.0 / (12.0 * h));
            }
            worst_jac = fmax(worst_jac, fabs(1.0 / pn_length(pn_cross(dd[0], dd[1])) / res.pdf - 1.0));
        }
        double floor = 1e-7 + 1e-15 / c.L.omega_perp;
        if (worst_inv > 1e-10 + 1e-15 / c.L.omega_perp) print_error("%s: inverse off by %.2e\n", c.cf->name, worst_inv), ++bad;
        if (worst_jac > floor) print_error("%s: Jacobian density off by %.2e (allowed %.2e)\n", c.cf->name, worst_jac, floor), ++bad;
    }
    /* The horizon cuts this one: sampled by solid angle (not exact, still the exact SA pdf). */
    pn_psa_light L;
    pn_psa_prepare_sphere(&L, pn_v3(0, 0, 0), pn_v3(0, 0, 1), pn_v3(2, 0, 0.3), 0.5);
    assert_int_equal(L.branch, PN_PSA_SOLID);
    assert_int_equal(bad, 0);
    /* The estimator: an unoccluded receiver below a sphere light is exact. */
    const char *sph = "{\"type\":\"sphere\",\"center\":[0.3,0.2,3],\"radius\":0.6,\"radiance\":[7,7,7]}";
    sctx c;
    sconfig sc = {"probe", {0.3, 0.2, 3}, 0.6, {0, 0, 0.5}, {0.1, 0, 1}};
    sprepare(&sc, &c);
    expect_exact("sphere probe", probe("", sph, "power", sc.x, sc.n, 64, 10), 7.0 * c.op_ref);
}

/* The cost-aware switch: with R = 1e6 a light overhead (cosine spread ~1.1) is handed to the
 * solid-angle path (the estimate gets a variance, stays on the closed form: |z| <= 4.5), a light
 * the horizon cuts never is (still exact). */
static void test_switch(void **st) {
    (void)st;
    const char *sq = "{\"type\":\"parallelogram\",\"origin\":[-0.5,-0.5,2],\"edge1\":[0,1,0],\"edge2\":[1,0,0],\"radiance\":[20,20,20]}";
    double exact = PN_PI * 20.0 * 4.0 * howell_corner(0.5, 0.5, 2.0);
    psa_switch = 1e6;
    est e = probe("", sq, "power", pn_v3(0, 0, 0), pn_v3(0, 0, 1), 4096, 8);
    double op = omega_perp_quad(&configs[3]);
    est h = probe("", sq, "power", configs[3].x, configs[3].n, 64, 9);
    psa_switch = 1.0;
    if (!(e.se > 1e-6 * exact && fabs(e.E - exact) <= 4.5 * e.se)) fail_msg("switched: %.9g +- %.3g, exact %.9g", e.E, e.se, exact);
    expect_exact("horizon-cut, never switched", h, 20.0 * op);
}

#ifdef PN_PSA_MUTANT
/* The mutant builds: the checks above must reject the planted defect. */
int main(void) {
    (void)test_omega_perp, (void)test_chi2, (void)test_pdf_matches_density, (void)test_jacobian, (void)test_inverse;
    (void)test_probes_exact, (void)test_probe_occluded, (void)test_switch, (void)test_sphere_caps;
    int count = chi2_count(), rejected = 0, wrong_op = 0, wrong_jac = 0;
    for (int i = 0; i < NCONF; ++i) {
        pn_psa_light L;
        prepare(&configs[i], &L);
        if (L.branch != PN_PSA_POLYGON) continue;
        pn_chi2_result r = run_chi2(&configs[i], count, 100 + (uint64_t)i);
        rejected += !r.pass;
        wrong_op += !check_omega_perp(&configs[i], false);
        double fl, je = worst_jacobian_error(&configs[i], 100, &fl);
        wrong_jac += je > fl;
        printf("%-22s chi2 %s  Omega_perp %s  Jacobian err %.2e (allowed %.2e)\n", configs[i].name, r.pass ? "pass" : "REJECTED",
               check_omega_perp(&configs[i], false) ? "ok" : "WRONG", je, fl);
    }
    printf("mutant %d: %d of %d chi-square runs rejected, %d closed forms wrong, %d Jacobian checks failed\n", PN_PSA_MUTANT,
           rejected, count, wrong_op, wrong_jac);
#if PN_PSA_MUTANT == 1
    return rejected >= count / 2 && wrong_jac >= count / 2 ? 0 : 1; /* the cosine matters everywhere */
#else
    return rejected >= 3 && wrong_op >= 3 ? 0 : 1; /* the horizon-crossing configurations */
#endif
}
#else
int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_omega_perp),      cmocka_unit_test(test_chi2),       cmocka_unit_test(test_pdf_matches_density),
        cmocka_unit_test(test_jacobian),        cmocka_unit_test(test_inverse),    cmocka_unit_test(test_probes_exact),
        cmocka_unit_test(test_probe_occluded),  cmocka_unit_test(test_switch),     cmocka_unit_test(test_sphere_caps),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
#endif
