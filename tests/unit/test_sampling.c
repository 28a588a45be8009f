/* test_sampling.c - deterministic properties of every warp in sampling.h:
 * known values, samples inside the domain with pdf > 0, inverse(sample(u)) = u to 1e-12,
 * pdf integrating to 1 (by quadrature written here, independent of chi2.c), edge cases u = 0 and
 * u just below 1, and the discrete distributions (CDF and alias) against each other.
 * Distributional correctness (sample density == pdf) is test_warps_chi2's job. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "lights/sa_math.h"
#include "penumbra/sampling/sampling.h"

#define N_ROUNDTRIP 20000
#define ONE_M PN_ONE_MINUS_EPSILON

static void check_near(const char *what, double got, double want, double tol) {
    if (!(fabs(got - want) <= tol)) {
        print_error("%s: got %.17g, want %.17g (|diff| %.3g > %.3g)\n", what, got, want,
                    fabs(got - want), tol);
        fail();
    }
}

/* Distance on the circle [0,1): phi coordinates are periodic. */
static double circ_dist(double a, double b) {
    double d = fabs(a - b);
    return fmin(d, 1.0 - d);
}

/* u for round trips: random, plus the corners and u just below 1. */
static pn_vec2 test_u(int i, pn_rng *r) {
    static const double edge[] = {0.0, 0.5, 0.25, ONE_M, 1e-300, 0.999999};
    if (i < 36) return pn_v2(edge[i % 6], edge[i / 6]);
    double a = pn_rng_next(r), b = pn_rng_next(r);
    return pn_v2(a, b);
}

static int unit_length(pn_vec3 w) { return fabs(pn_length(w) - 1.0) <= 1e-14; }

/* ---- 1D: power function ---- */

static void test_power(void **state) {
    (void)state;
    check_near("sample n=2", pn_sample_power(0.125, 2.0), 0.5, 1e-15);
    check_near("pdf n=2", pn_power_pdf(0.5, 2.0), 0.75, 1e-15);
    check_near("pdf outside", pn_power_pdf(1.5, 2.0), 0.0, 0.0);
    check_near("sample u=0", pn_sample_power(0.0, 3.0), 0.0, 0.0);
    assert_true(pn_sample_power(ONE_M, 3.0) <= 1.0); /* may round to 1: the domain is [0,1] */
    const double ns[] = {0.0, 1.0, 2.5, 10.0, -0.5};
    pn_rng r = pn_rng_make(pn_rng_key(11, 0, 0));
    for (size_t k = 0; k < sizeof ns / sizeof ns[0]; ++k) {
        double n = ns[k];
        /* pdf integral by the midpoint rule (for n = -0.5 the integrable singularity at 0 costs
         * accuracy: substitute x = s^2, dx = 2 s ds, which makes the integrand smooth). */
        int m = 100000;
        double sum = 0.0;
        for (int i = 0; i < m; ++i) {
            double s = (i + 0.5) / m;
            sum += pn_power_pdf(s * s, n) * 2.0 * s / m;
        }
        check_near("power pdf integral", sum, 1.0, 1e-6);
        for (int i = 0; i < N_ROUNDTRIP; ++i) {
            double u = i < 3 ? (double[]){0.0, ONE_M, 0.5}[i] : pn_rng_next(&r);
            double x = pn_sample_power(u, n);
            assert_true(x >= 0.0 && x <= 1.0);
            check_near("power inverse", pn_invert_power(x, n), u, 1e-12);
        }
    }
    /* max-of-uniforms: in [0,1), equals the uniform itself for n = 0. */
    pn_rng a = pn_rng_make(pn_rng_key(12, 0, 0)), b = a;
    for (int i = 0; i < 1000; ++i) assert_true(pn_sample_power_max(&a, 0) == pn_rng_next(&b));
    for (int i = 0; i < 1000; ++i) {
        double y = pn_sample_power_max(&a, 4);
        assert_true(y >= 0.0 && y < 1.0);
    }
    /* and consumes exactly n + 1 numbers */
    pn_rng c = pn_rng_make(1);
    pn_sample_power_max(&c, 6);
    assert_int_equal(c.counter, 7);
}

/* ---- discrete ---- */

static void test_distrib1d_known(void **state) {
    (void)state;
    const double w[] = {1.0, 0.0, 3.0, 0.0};
    pn_distrib1d d;
    pn_error err = {0};
    assert_int_equal(pn_distrib1d_init(&d, w, 4, "lights", &err), 0);
    double pmf, ur;
    assert_int_equal(pn_distrib1d_sample(&d, 0.0, &pmf, &ur), 0);
    check_near("pmf0", pmf, 0.25, 1e-16);
    check_near("remap u=0", ur, 0.0, 0.0);
    assert_int_equal(pn_distrib1d_sample(&d, 0.125, NULL, &ur), 0);
    check_near("remap", ur, 0.5, 1e-15);
    assert_int_equal(pn_distrib1d_sample(&d, nextafter(0.25, 0.0), NULL, NULL), 0);
    assert_int_equal(pn_distrib1d_sample(&d, 0.25, &pmf, &ur), 2); /* never the zero weight */
    check_near("pmf2", pmf, 0.75, 1e-16);
    check_near("remap at start of 2", ur, 0.0, 1e-16);
    assert_int_equal(pn_distrib1d_sample(&d, ONE_M, NULL, &ur), 2);
    assert_true(ur < 1.0);
    check_near("pmf(1)", pn_distrib1d_pmf(&d, 1), 0.0, 0.0);
    check_near("pmf(-1)", pn_distrib1d_pmf(&d, -1), 0.0, 0.0);
    check_near("pmf(4)", pn_distrib1d_pmf(&d, 4), 0.0, 0.0);
    check_near("total", d.total, 4.0, 0.0);
    pn_distrib1d_free(&d);
    /* One event. */
    assert_int_equal(pn_distrib1d_init(&d, w + 2, 1, "one", &err), 0);
    assert_int_equal(pn_distrib1d_sample(&d, 0.7, &pmf, &ur), 0);
    check_near("single pmf", pmf, 1.0, 0.0);
    check_near("single remap", ur, 0.7, 1e-16);
    pn_distrib1d_free(&d);
}

/* The light and triangle choice (light_sampler.h) keeps stratification: with the N stratum
 * centres u_k = (k + 0.5) / N of a stratified pattern's x, the points that choose event i are
 * consecutive, and their remapped values are increasing with spacing 1 / (N pmf_i): again a
 * set of stratum centres (up to the interval's end strata), so each event's own warp sees a
 * stratified pattern. The remap is within 1e-12 of its definition (u - cdf_i) / pmf_i. */
static void test_distrib1d_remap_keeps_strata(void **state) {
    (void)state;
    const double w[] = {3.0, 0.0, 1.0, 4.0, 0.5};
    enum { NW = 5, N = 1024 };
    pn_distrib1d d;
    pn_error err = {0};
    assert_int_equal(pn_distrib1d_init(&d, w, NW, "w", &err), 0);
    int prev_i = -1;
    double prev_r = -1.0;
    for (int k = 0; k < N; ++k) {
        double u = (k + 0.5) / N, pmf, r;
        int i = pn_distrib1d_sample(&d, u, &pmf, &r);
        assert_true(i >= prev_i); /* monotone: each event's preimage is one interval */
        check_near("remap definition", r, (u - d.cdf[i]) / (d.cdf[i + 1] - d.cdf[i]), 1e-12);
        assert_true(r >= 0.0 && r < 1.0);
        if (i == prev_i) check_near("remap spacing", r - prev_r, 1.0 / (N * pmf), 1e-12);
        prev_i = i, prev_r = r;
    }
    pn_distrib1d_free(&d);
}

/* The vectorisable sincos of the block samplers (sa_math.h) against libm to the bound it states,
 * PN_SA_SINCOS_MAX_ERR absolute, over [-8, 8] (the samplers' range) on a fine grid, at the
 * reduction's boundaries (odd multiples of pi/4, where the kernels switch) and their
 * neighbours, and near 0 with relative accuracy for sin (tiny angles of tiny lights). */
static void test_sa_sincos(void **state) {
    (void)state;
    double worst = 0.0;
    for (int i = 0; i <= 2000000; ++i) {
        double x = -8.0 + 16.0 * i / 2000000.0, s, c;
        pn_sa_sincos(x, &s, &c);
        worst = fmax(worst, fmax(fabs(s - sin(x)), fabs(c - cos(x))));
    }
    for (int k = -11; k <= 11; ++k) {
        /* 8 doubles either side of k pi/4 */
        double lo = k * (PN_PI / 4.0), hi = lo, s, c;
        for (int d = 0; d < 8; ++d, lo = nextafter(lo, -INFINITY), hi = nextafter(hi, INFINITY)) {
            pn_sa_sincos(lo, &s, &c);
            worst = fmax(worst, fmax(fabs(s - sin(lo)), fabs(c - cos(lo))));
            pn_sa_sincos(hi, &s, &c);
            worst = fmax(worst, fmax(fabs(s - sin(hi)), fabs(c - cos(hi))));
        }
    }
    print_message("sincos: worst |error| vs libm %.3g (bound %.3g)\n", worst, PN_SA_SINCOS_MAX_ERR);
    assert_true(worst <= PN_SA_SINCOS_MAX_ERR);
    for (double x = 1e-300; x < 1e-2; x *= 3.7) {
        double s, c;
        pn_sa_sincos(x, &s, &c);
        check_near("sin tiny (relative)", s / sin(x), 1.0, 4e-16);
        pn_sa_sincos(-x, &s, &c);
        check_near("sin tiny negative (relative)", s / sin(-x), 1.0, 4e-16);
        check_near("cos tiny", c, cos(x), 2.3e-16);
    }
}

static void expect_bad(const double *w, int n, const char *needle) {
    pn_error err = {0};
    pn_distrib1d d;
    pn_alias a;
    assert_int_equal(pn_distrib1d_init(&d, w, n, "lights", &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    if (!strstr(err.msg, needle)) {
        print_error("message '%s' lacks '%s'\n", err.msg, needle);
        fail();
    }
    pn_error_clear(&err);
    assert_int_equal(pn_alias_init(&a, w, n, "lights", &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_non_null(strstr(err.msg, needle));
}

static void test_discrete_bad_input(void **state) {
    (void)state;
    const double zeros[] = {0.0, 0.0, 0.0};
    const double neg[] = {1.0, -2.0, 3.0};
    const double nan_w[] = {1.0, 2.0, NAN};
    const double inf_w[] = {INFINITY, 1.0};
    const double huge[] = {1e308, 1e308};
    expect_bad(zeros, 3, "lights: weights must have a finite sum > 0");
    expect_bad(neg, 3, "lights[1]: weight must be finite and >= 0, got -2");
    expect_bad(nan_w, 3, "lights[2]: weight must be finite and >= 0, got nan");
    expect_bad(inf_w, 2, "lights[0]:");
    expect_bad(huge, 2, "finite sum");
    expect_bad(neg, 0, "need at least one weight");
}

/* Sweeping u over a fine regular grid measures how much of [0,1) each method sends to each
 * event: it must be the pmf (to the grid's resolution), for both methods, and 0 for weight 0. */
static void test_discrete_pmf_agree(void **state) {
    (void)state;
    enum { N = 37, K = 200000 };
    double w[N];
    pn_rng r = pn_rng_make(pn_rng_key(13, 0, 0));
    for (int i = 0; i < N; ++i) w[i] = (i % 5 == 3) ? 0.0 : pn_rng_next(&r) * (i + 1);
    w[7] = 1e-3; /* a light far dimmer than the rest */
    pn_distrib1d d;
    pn_alias a;
    pn_error err = {0};
    assert_int_equal(pn_distrib1d_init(&d, w, N, "w", &err), 0);
    assert_int_equal(pn_alias_init(&a, w, N, "w", &err), 0);
    double sum = 0.0;
    for (int i = 0; i < N; ++i) {
        check_near("pmf agree", pn_alias_pmf(&a, i), pn_distrib1d_pmf(&d, i), 0.0);
        sum += pn_distrib1d_pmf(&d, i);
    }
    check_near("pmf sum", sum, 1.0, 1e-15);
    static int cd[N], ca[N];
    memset(cd, 0, sizeof cd);
    memset(ca, 0, sizeof ca);
    for (int k = 0; k < K; ++k) {
        double u = (k + 0.5) / K, pd, pa, rd, ra;
        int id = pn_distrib1d_sample(&d, u, &pd, &rd), ia = pn_alias_sample(&a, u, &pa, &ra);
        assert_true(id >= 0 && id < N && ia >= 0 && ia < N);
        assert_true(pd == d.pmf[id] && pa == a.pmf[ia] && pd > 0.0 && pa > 0.0);
        assert_true(rd >= 0.0 && rd < 1.0 && ra >= 0.0 && ra < 1.0);
        cd[id]++, ca[ia]++;
    }
    for (int i = 0; i < N; ++i) {
        /* Each event's preimage is a union of at most 2 intervals (CDF: 1, alias: own bucket
         * and alias slots), so the sweep miscounts by at most a few grid points per piece;
         * the alias preimage can have one piece per bucket that aliases to i. */
        check_near("cdf frequency", (double)cd[i] / K, d.pmf[i], 2.0 / K);
        check_near("alias frequency", (double)ca[i] / K, a.pmf[i], 2.0 * N / K);
        if (w[i] == 0.0) assert_true(cd[i] == 0 && ca[i] == 0);
    }
    /* Edge u. */
    assert_true(pn_alias_pmf(&a, pn_alias_sample(&a, 0.0, NULL, NULL)) > 0.0);
    assert_true(pn_alias_pmf(&a, pn_alias_sample(&a, ONE_M, NULL, NULL)) > 0.0);
    assert_true(pn_distrib1d_pmf(&d, pn_distrib1d_sample(&d, ONE_M, NULL, NULL)) > 0.0);
    pn_distrib1d_free(&d);
    pn_alias_free(&a);
}

/* ---- disk ---- */

static void test_disk_known(void **state) {
    (void)state;
    pn_vec2 p = pn_sample_disk_polar(pn_v2(0.25, 0.25)); /* r = 0.5, phi = pi/2 */
    check_near("polar x", p.x, 0.0, 1e-16);
    check_near("polar y", p.y, 0.5, 1e-16);
    p = pn_sample_disk_concentric(pn_v2(0.75, 0.5)); /* square point (0.5, 0) */
    check_near("concentric x", p.x, 0.5, 1e-16);
    check_near("concentric y", p.y, 0.0, 1e-16);
    p = pn_sample_disk_concentric(pn_v2(0.5, 0.5));
    assert_true(p.x == 0.0 && p.y == 0.0);
    p = pn_sample_disk_concentric(pn_v2(1.0, 1.0)); /* corner of the square -> rim at 45 deg */
    check_near("corner x", p.x, sqrt(0.5), 1e-15);
    check_near("corner y", p.y, sqrt(0.5), 1e-15);
    p = pn_sample_disk_naive(pn_v2(0.25, 0.0));
    check_near("naive r", p.x, 0.25, 1e-16);
    check_near("pdf in", pn_disk_pdf(pn_v2(0.6, 0.8)), PN_INV_PI, 0.0);
    check_near("pdf out", pn_disk_pdf(pn_v2(0.7, 0.8)), 0.0, 0.0);
}

typedef pn_vec2 (*warp2)(pn_vec2);

static void roundtrip2(const char *name, warp2 sample, warp2 invert, double (*pdf)(pn_vec2),
                       int periodic_y, uint64_t seed) {
    pn_rng r = pn_rng_make(pn_rng_key(seed, 0, 0));
    for (int i = 0; i < N_ROUNDTRIP; ++i) {
        pn_vec2 u = test_u(i, &r);
        pn_vec2 p = sample(u);
        if (!(isfinite(p.x) && isfinite(p.y) && pdf(p) > 0.0)) {
            print_error("%s: sample(%.17g, %.17g) = (%.17g, %.17g) outside the domain\n", name,
                        u.x, u.y, p.x, p.y);
            fail();
        }
        if (!invert) continue;
        pn_vec2 b = invert(p);
        assert_true(b.x >= 0.0 && b.x < 1.0 && b.y >= 0.0 && b.y < 1.0);
        double dy = periodic_y ? circ_dist(b.y, u.y) : fabs(b.y - u.y);
        if (!(fabs(b.x - u.x) <= 1e-12 && dy <= 1e-12)) {
            print_error("%s: invert(sample(%.17g, %.17g)) = (%.17g, %.17g)\n", name, u.x, u.y,
                        b.x, b.y);
            fail();
        }
    }
}

static void test_disk_roundtrip(void **state) {
    (void)state;
    /* polar: the centre r = 0 (u.x = 0) loses u.y for any inverse, so it is skipped */
    pn_rng r = pn_rng_make(pn_rng_key(21, 0, 0));
    for (int i = 0; i < N_ROUNDTRIP; ++i) {
        pn_vec2 u = test_u(i, &r);
        if (u.x == 0.0 || u.x == 1e-300) continue;
        pn_vec2 p = pn_sample_disk_polar(u), b = pn_invert_disk_polar(p);
        assert_true(pn_disk_pdf(p) > 0.0);
        check_near("polar inverse x", b.x, u.x, 1e-12);
        check_near("polar inverse y", circ_dist(b.y, u.y), 0.0, 1e-12);
    }
    roundtrip2("concentric", pn_sample_disk_concentric, pn_invert_disk_concentric, pn_disk_pdf,
               0, 22);
    roundtrip2("naive", pn_sample_disk_naive, NULL, pn_disk_pdf, 0, 23);
    /* rejection: inside the disk, tries >= 1, mean tries 4/pi. Geometric with p = pi/4:
     * sd of a try count 0.590, of the mean of 1e5 0.00187; 5 sd: false alarm ~6e-7. */
    pn_rng g = pn_rng_make(pn_rng_key(24, 0, 0));
    double tries = 0;
    for (int i = 0; i < 100000; ++i) {
        int t = 0;
        pn_vec2 p = pn_sample_disk_rejection(&g, &t);
        assert_true(t >= 1 && pn_disk_pdf(p) > 0.0);
        tries += t;
    }
    check_near("disk rejection mean tries", tries / 1e5, 4.0 / PN_PI, 5 * 0.00187);
}

/* Midpoint rule on an n x n grid over a square: independent of chi2.c's quadrature. */
static double midpoint2(double (*f)(pn_vec2), double x0, double x1, double y0, double y1, int n) {
    double hx = (x1 - x0) / n, hy = (y1 - y0) / n, s = 0.0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) s += f(pn_v2(x0 + (i + 0.5) * hx, y0 + (j + 0.5) * hy));
    return s * hx * hy;
}

static void test_shape_pdf_integrals(void **state) {
    (void)state;
    /* Lattice points in a circle of 1500 grid units: the count's error is far below 1e-4. */
    check_near("disk pdf integral", midpoint2(pn_disk_pdf, -1, 1, -1, 1, 3000), 1.0, 1e-4);
    /* The diagonal of the triangle passes through grid corners: the midpoint count has the
     * exact excess 1/n (n(n+1)/2 points of weight 2/n^2). */
    int n = 3000;
    check_near("triangle pdf integral", midpoint2(pn_triangle_pdf, 0, 1, 0, 1, n), 1.0 + 1.0 / n,
               1e-12);
    check_near("parallelogram pdf integral", midpoint2(pn_parallelogram_pdf, -1, 2, -1, 2, 300),
               1.0, 1e-12);
}

/* ---- triangle ---- */

static double tri_pdf_wrap(pn_vec2 b) { return pn_triangle_pdf(b); }

static void test_triangle(void **state) {
    (void)state;
    pn_vec2 b = pn_sample_triangle(pn_v2(0.25, 0.5)); /* s = 0.5 */
    check_near("b0", b.x, 0.5, 1e-16);
    check_near("b1", b.y, 0.25, 1e-16);
    b = pn_sample_triangle_heitz(pn_v2(0.2, 0.6));
    check_near("heitz b0", b.x, 0.1, 1e-16);
    check_near("heitz b1", b.y, 0.5, 1e-16);
    b = pn_sample_triangle_heitz(pn_v2(0.6, 0.2));
    check_near("heitz b0'", b.x, 0.5, 1e-16);
    check_near("heitz b1'", b.y, 0.1, 1e-16);
    b = pn_sample_triangle_fold(pn_v2(0.7, 0.6));
    check_near("fold b0", b.x, 0.3, 1e-15);
    check_near("fold b1", b.y, 0.4, 1e-15);
    b = pn_sample_triangle_naive(pn_v2(0.25, 0.5));
    check_near("naive b0", b.x, 0.75, 1e-16);
    check_near("pdf in", pn_triangle_pdf(pn_v2(0.5, 0.5)), 2.0, 0.0);
    check_near("pdf out", pn_triangle_pdf(pn_v2(0.5, 0.51)), 0.0, 0.0);
    check_near("pdf out2", pn_triangle_pdf(pn_v2(-1e-17, 0.5)), 0.0, 0.0);
    /* the conditional map loses u.y at the vertex b0 = 1 (u.x = 0): skip those u */
    pn_rng r = pn_rng_make(pn_rng_key(31, 0, 0));
    for (int i = 0; i < N_ROUNDTRIP; ++i) {
        pn_vec2 u = test_u(i, &r);
        pn_vec2 p = pn_sample_triangle(u);
        assert_true(pn_triangle_pdf(p) > 0.0);
        if (u.x == 0.0 || u.x == 1e-300) continue;
        pn_vec2 back = pn_invert_triangle(p);
        check_near("triangle inverse x", back.x, u.x, 1e-12);
        check_near("triangle inverse y", back.y, u.y, 1e-12);
    }
    roundtrip2("heitz", pn_sample_triangle_heitz, pn_invert_triangle_heitz, tri_pdf_wrap, 0, 32);
    roundtrip2("fold", pn_sample_triangle_fold, NULL, tri_pdf_wrap, 0, 33);
    roundtrip2("triangle naive", pn_sample_triangle_naive, NULL, tri_pdf_wrap, 0, 34);
    roundtrip2("parallelogram", pn_sample_parallelogram, pn_invert_parallelogram,
               pn_parallelogram_pdf, 0, 35);
}

/* ---- directions ---- */

typedef struct dir_case {
    const char *name;
    pn_vec3 (*sample)(pn_vec2 u, const void *ctx);
    pn_vec2 (*invert)(pn_vec3 w, const void *ctx);
    double (*pdf)(pn_vec3 w, const void *ctx);
    const void *ctx;
} dir_case;

static pn_vec3 s_sphere(pn_vec2 u, const void *c) { (void)c; return pn_sample_sphere(u); }
static pn_vec2 i_sphere(pn_vec3 w, const void *c) { (void)c; return pn_invert_sphere(w); }
static double p_sphere(pn_vec3 w, const void *c) { (void)c, (void)w; return pn_sphere_pdf(); }
static pn_vec3 s_hemi(pn_vec2 u, const void *c) { (void)c; return pn_sample_hemisphere(u); }
static pn_vec2 i_hemi(pn_vec3 w, const void *c) { (void)c; return pn_invert_hemisphere(w); }
static double p_hemi(pn_vec3 w, const void *c) { (void)c; return pn_hemisphere_pdf(w.z); }
static pn_vec3 s_cos(pn_vec2 u, const void *c) { (void)c; return pn_sample_cosine_hemisphere(u); }
static pn_vec2 i_cos(pn_vec3 w, const void *c) { (void)c; return pn_invert_cosine_hemisphere(w); }
static double p_cos(pn_vec3 w, const void *c) { (void)c; return pn_cosine_hemisphere_pdf(w.z); }
static pn_vec3 s_cone(pn_vec2 u, const void *c) { return pn_sample_cone(u, c); }
static pn_vec2 i_cone(pn_vec3 w, const void *c) { return pn_invert_cone(w, c); }
static double p_cone(pn_vec3 w, const void *c) { return pn_cone_pdf(c, w); }

/* Integral of the pdf over the sphere in (t = 1 - cos theta, phi), where d omega = dt dphi;
 * t from 0 to t_max (>= the support), phi by the midpoint rule. A pdf jump at t_max / 2 falls
 * on a grid line. */
static double sphere_integral(const dir_case *c, double t_max) {
    int nt = 20000, np = 16;
    double ht = t_max / nt, hp = 2.0 * PN_PI / np, s = 0.0;
    for (int j = 0; j < np; ++j)
        for (int i = 0; i < nt; ++i) {
            double t = (i + 0.5) * ht, phi = (j + 0.5) * hp, st = sqrt(t * (2.0 - t));
            s += c->pdf(pn_v3(st * cos(phi), st * sin(phi), 1.0 - t), c->ctx);
        }
    return s * ht * hp;
}

static void dir_roundtrip(const dir_case *c, int skip_pole_u0, uint64_t seed) {
    pn_rng r = pn_rng_make(pn_rng_key(seed, 0, 0));
    for (int i = 0; i < N_ROUNDTRIP; ++i) {
        pn_vec2 u = test_u(i, &r);
        pn_vec3 w = c->sample(u, c->ctx);
        /* the cosine warp reaches the horizon (pdf 0) for u on the square's boundary */
        int horizon_ok = c->pdf == p_cos && w.z == 0.0 &&
                         (fabs(2.0 * u.x - 1.0) == 1.0 || fabs(2.0 * u.y - 1.0) == 1.0);
        if (!(unit_length(w) && (c->pdf(w, c->ctx) > 0.0 || horizon_ok))) {
            print_error("%s: sample(%.17g, %.17g) = (%.17g, %.17g, %.17g): not a unit vector "
                        "in the support\n", c->name, u.x, u.y, w.x, w.y, w.z);
            fail();
        }
        if (u.x == skip_pole_u0 || (skip_pole_u0 == 0 && u.x == 1e-300)) continue; /* phi lost at a pole */
        pn_vec2 b = c->invert(w, c->ctx);
        assert_true(b.x >= 0.0 && b.x < 1.0 && b.y >= 0.0 && b.y < 1.0);
        if (!(fabs(b.x - u.x) <= 1e-12 && circ_dist(b.y, u.y) <= 1e-12)) {
            print_error("%s: invert(sample(%.17g, %.17g)) = (%.17g, %.17g)\n", c->name, u.x,
                        u.y, b.x, b.y);
            fail();
        }
    }
}

static void test_directions_known(void **state) {
    (void)state;
    pn_vec3 w = pn_sample_sphere(pn_v2(0.5, 0.0));
    check_near("sphere x", w.x, 1.0, 1e-16);
    check_near("sphere z", w.z, 0.0, 1e-16);
    w = pn_sample_sphere(pn_v2(0.0, 0.3));
    check_near("sphere pole", w.z, 1.0, 0.0);
    w = pn_sample_hemisphere(pn_v2(0.6, 0.5));
    check_near("hemi x", w.x, -0.8, 1e-15);
    check_near("hemi y", w.y, 0.0, 1e-15);
    check_near("hemi z", w.z, 0.6, 0.0);
    w = pn_sample_cosine_hemisphere(pn_v2(0.75, 0.5));
    check_near("cos x", w.x, 0.5, 1e-16);
    check_near("cos z", w.z, sqrt(0.75), 1e-16);
    pn_cone c = pn_cone_from_cos(0.5);
    w = pn_sample_cone(pn_v2(0.5, 0.25), &c); /* 1 - cos = 0.25 */
    check_near("cone x", w.x, 0.0, 1e-16);
    check_near("cone y", w.y, sqrt(1.0 - 0.75 * 0.75), 1e-15);
    check_near("cone z", w.z, 0.75, 1e-16);
    check_near("cone pdf", pn_cone_pdf(&c, w), 1.0 / (2.0 * PN_PI * 0.5), 1e-16);
    check_near("cone pdf outside", pn_cone_pdf(&c, pn_v3(0.0, 0.9, sqrt(1 - 0.81))), 0.0, 0.0);
    check_near("hemi pdf", pn_hemisphere_pdf(0.1), 0.5 / PN_PI, 1e-17);
    check_near("hemi pdf below", pn_hemisphere_pdf(-0.1), 0.0, 0.0);
    check_near("cos pdf", pn_cosine_hemisphere_pdf(0.5), 0.5 / PN_PI, 1e-17);
    check_near("cos pdf below", pn_cosine_hemisphere_pdf(-0.5), 0.0, 0.0);
    check_near("sphere pdf", pn_sphere_pdf(), 0.25 / PN_PI, 1e-17);
    /* Tiny cone: a sphere of radius 1 at distance 1e10 (sin^2 = 1e-20). 1 - cos in double
     * would be 0; the stable form keeps it to rounding. */
    pn_cone t = pn_cone_from_sin2(1e-20);
    check_near("tiny 1-cos", t.one_minus_cos_max / 5e-21, 1.0, 1e-15);
    check_near("tiny pdf", pn_cone_pdf(&t, pn_v3(0, 0, 1)) * 2.0 * PN_PI * 5e-21, 1.0, 1e-15);
    pn_cone h = pn_cone_from_sin2(1.0);
    check_near("hemisphere cone", h.one_minus_cos_max, 1.0, 0.0);
    check_near("1-cos stable", pn_one_minus_cos(pn_v3(1e-9, 0, sqrt(1 - 1e-18))), 5e-19, 1e-33);
}

static void test_directions_roundtrip_and_integral(void **state) {
    (void)state;
    pn_cone wide = pn_cone_from_cos(-0.5), mid = pn_cone_from_cos(0.5);
    pn_cone tiny = pn_cone_from_sin2(1e-20), small = pn_cone_from_sin2(1e-6);
    struct { dir_case c; double t_max; } cases[] = {
        {{"sphere", s_sphere, i_sphere, p_sphere, NULL}, 2.0},
        {{"hemisphere", s_hemi, i_hemi, p_hemi, NULL}, 2.0},
        {{"cosine hemisphere", s_cos, i_cos, p_cos, NULL}, 2.0},
        {{"cone wide", s_cone, i_cone, p_cone, &wide}, 2.0},
        {{"cone mid", s_cone, i_cone, p_cone, &mid}, 1.0},
        {{"cone small", s_cone, i_cone, p_cone, &small}, 2.0 * small.one_minus_cos_max},
        {{"cone tiny", s_cone, i_cone, p_cone, &tiny}, 2.0 * tiny.one_minus_cos_max},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        const dir_case *c = &cases[k].c;
        double integral = sphere_integral(c, cases[k].t_max);
        if (!(fabs(integral - 1.0) <= 1e-6)) {
            print_error("%s: pdf integrates to %.12f\n", c->name, integral);
            fail();
        }
        /* Poles lose phi: the sphere and cone at u.x = 0 (+z); the cosine warp maps the
         * centre of the square to +z (u = (0.5, 0.5), in the edge set). */
        dir_roundtrip(c, 0, 40 + k);
    }
    /* cosine: its pole is u = (0.5, 0.5), where the inverse gives back (0.5, 0.5) exactly */
    pn_vec2 b = pn_invert_cosine_hemisphere(pn_sample_cosine_hemisphere(pn_v2(0.5, 0.5)));
    assert_true(b.x == 0.5 && b.y == 0.5);
    /* rejection directions: unit length, tries >= 1, mean tries 6/pi for the sphere (p = pi/6:
     * sd per count 1.318, of the mean of 1e5 0.00417) and 4/pi for the circle; 5 sd each. */
    pn_rng g = pn_rng_make(pn_rng_key(50, 0, 0));
    double ts = 0, tc = 0;
    for (int i = 0; i < 100000; ++i) {
        int t1 = 0, t2 = 0;
        pn_vec3 w = pn_sample_sphere_rejection(&g, &t1);
        pn_vec2 d = pn_sample_circle_rejection(&g, &t2);
        assert_true(unit_length(w) && fabs(hypot(d.x, d.y) - 1.0) <= 1e-14 && t1 >= 1 && t2 >= 1);
        ts += t1, tc += t2;
    }
    check_near("sphere rejection tries", ts / 1e5, 6.0 / PN_PI, 5 * 0.00417);
    check_near("circle rejection tries", tc / 1e5, 4.0 / PN_PI, 5 * 0.00187);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_power),
        cmocka_unit_test(test_distrib1d_known),
        cmocka_unit_test(test_distrib1d_remap_keeps_strata),
        cmocka_unit_test(test_sa_sincos),
        cmocka_unit_test(test_discrete_bad_input),
        cmocka_unit_test(test_discrete_pmf_agree),
        cmocka_unit_test(test_disk_known),
        cmocka_unit_test(test_disk_roundtrip),
        cmocka_unit_test(test_shape_pdf_integrals),
        cmocka_unit_test(test_triangle),
        cmocka_unit_test(test_directions_known),
        cmocka_unit_test(test_directions_roundtrip_and_integral),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
