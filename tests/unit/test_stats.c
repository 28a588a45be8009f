/* test_stats.c - the statistical kit (stats.h) against independently computed values.
 *
 * Reference values were computed once with SciPy 1.10 (Debian 12 python3-scipy: scipy.stats.norm,
 * scipy.stats.chi2, scipy.special.gammainc/gammaincc) and pasted here as literals; the Welford
 * checks compare with a two-pass computation in long double written out in this file. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

#include "penumbra/util/rng.h"
#include "penumbra/util/stats.h"

static void check_rel(const char *what, double got, double want, double tol) {
    double err = want == 0.0 ? fabs(got) : fabs(got - want) / fabs(want);
    if (!(err <= tol)) {
        print_error("%s: got %.17g, want %.17g (relative error %.3g > %.3g)\n", what, got, want,
                    err, tol);
        fail();
    }
}

/* ---- Welford ---- */

static void two_pass(const double *x, int n, double *mean, double *var) {
    long double s = 0.0L;
    for (int i = 0; i < n; ++i) s += x[i];
    long double m = s / n, ss = 0.0L;
    for (int i = 0; i < n; ++i) ss += (x[i] - m) * (x[i] - m);
    *mean = (double)m;
    *var = (double)(ss / (n - 1));
}

static void test_welford_known(void **state) {
    (void)state;
    const double x[8] = {2, 4, 4, 4, 5, 5, 7, 9}; /* mean 5, sum of squares 32 */
    pn_welford w;
    pn_welford_init(&w);
    assert_true(pn_welford_variance(&w) == 0.0);
    for (int i = 0; i < 8; ++i) pn_welford_add(&w, x[i]);
    assert_int_equal(w.n, 8);
    check_rel("mean", pn_welford_mean(&w), 5.0, 1e-15);
    check_rel("variance", pn_welford_variance(&w), 32.0 / 7.0, 1e-15);
    check_rel("var of mean", pn_welford_var_mean(&w), 32.0 / 7.0 / 8.0, 1e-15);
}

/* A large offset defeats the one-pass sum-of-squares formula; Welford must still match a
 * two-pass computation. */
static void test_welford_vs_two_pass(void **state) {
    (void)state;
    enum { N = 10000 };
    static double x[N];
    pn_rng r = pn_rng_make(pn_rng_key(7, 1, 0));
    for (int i = 0; i < N; ++i) x[i] = 1e9 + pn_rng_next(&r) * pn_rng_next(&r);
    double m, v;
    two_pass(x, N, &m, &v);
    pn_welford w;
    pn_welford_init(&w);
    for (int i = 0; i < N; ++i) pn_welford_add(&w, x[i]);
    check_rel("mean", w.mean, m, 1e-13); /* rounding of 1e4 updates: ~sqrt(n) eps */
    check_rel("variance", pn_welford_variance(&w), v, 1e-6); /* data carry ~1e-7 relative */
}

static void test_welford_merge(void **state) {
    (void)state;
    enum { N = 1000 };
    double x[N];
    pn_rng r = pn_rng_make(pn_rng_key(7, 2, 0));
    for (int i = 0; i < N; ++i) x[i] = -log(1.0 - pn_rng_next(&r)) * 3.0 + 10.0;
    pn_welford all;
    pn_welford_init(&all);
    for (int i = 0; i < N; ++i) pn_welford_add(&all, x[i]);
    const int splits[] = {0, 1, 2, 333, 500, 999, 1000};
    for (size_t s = 0; s < sizeof splits / sizeof splits[0]; ++s) {
        pn_welford a, b;
        pn_welford_init(&a);
        pn_welford_init(&b);
        for (int i = 0; i < splits[s]; ++i) pn_welford_add(&a, x[i]);
        for (int i = splits[s]; i < N; ++i) pn_welford_add(&b, x[i]);
        pn_welford_merge(&a, &b);
        assert_int_equal(a.n, N);
        check_rel("merged mean", a.mean, all.mean, 1e-14);
        check_rel("merged variance", pn_welford_variance(&a), pn_welford_variance(&all), 1e-12);
    }
    /* Many small pieces merged (the per-thread, per-tile pattern). */
    pn_welford acc;
    pn_welford_init(&acc);
    for (int i = 0; i < N; i += 7) {
        pn_welford p;
        pn_welford_init(&p);
        for (int j = i; j < i + 7 && j < N; ++j) pn_welford_add(&p, x[j]);
        pn_welford_merge(&acc, &p);
    }
    check_rel("piecewise mean", acc.mean, all.mean, 1e-14);
    check_rel("piecewise variance", pn_welford_variance(&acc), pn_welford_variance(&all), 1e-12);
}

/* ---- normal ---- */

static void test_normal_cdf(void **state) {
    (void)state;
    static const double ref[][3] = { /* z, Phi(z), 1 - Phi(z): SciPy norm.cdf, norm.sf */
        {-8.0, 6.2209605742717405e-16, 0.99999999999999933},
        {-3.0, 0.0013498980316300933, 0.9986501019683699},
        {-1.0, 0.15865525393145707, 0.84134474606854293},
        {0.0, 0.5, 0.5},
        {0.5, 0.69146246127401312, 0.30853753872598688},
        {1.96, 0.97500210485177952, 0.024997895148220435},
        {2.5, 0.99379033467422384, 0.0062096653257761323},
        {6.0, 0.9999999990134123, 9.8658764503769458e-10},
    };
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; ++i) {
        check_rel("Phi", pn_normal_cdf(ref[i][0]), ref[i][1], 1e-14);
        check_rel("sf", pn_normal_sf(ref[i][0]), ref[i][2], 1e-14);
    }
    check_rel("pdf(0)", pn_normal_pdf(0.0), 0.3989422804014327, 1e-15);
}

static void test_normal_quantile(void **state) {
    (void)state;
    static const double ref[][2] = { /* p, Phi^-1(p): SciPy norm.ppf */
        {1e-300, -37.047096299361201}, {1e-12, -7.0344838253011313},
        {1e-05, -4.2648907939228247},  {0.025, -1.9599639845400545},
        {0.3, -0.52440051270804089},   {0.9, 1.2815515655446004},
        {0.975, 1.959963984540054},    {0.999999999, 5.9978070196016366},
    };
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; ++i)
        check_rel("quantile", pn_normal_quantile(ref[i][0]), ref[i][1], 1e-13);
    assert_true(pn_normal_quantile(0.5) == 0.0);
    check_rel("isf(1e-20)", pn_normal_isf(1e-20), 9.2623400897984087, 1e-13);
    assert_true(isinf(pn_normal_quantile(0.0)) && pn_normal_quantile(0.0) < 0.0);
    assert_true(isinf(pn_normal_quantile(1.0)) && pn_normal_quantile(1.0) > 0.0);
    assert_true(isnan(pn_normal_quantile(-0.1)) && isnan(pn_normal_quantile(NAN)));
    /* Round trips over a wide range, each through the tail where it is well conditioned
     * (quantile(cdf(z)) for z > 0 would only measure the rounding of cdf(z) near 1). */
    for (double z = -37.0; z <= 37.0; z += 0.37) {
        double back = z <= 0.0 ? pn_normal_quantile(pn_normal_cdf(z)) : pn_normal_isf(pn_normal_sf(z));
        if (fabs(z) > 1e-9) check_rel("round trip", back, z, 1e-13);
    }
}

/* ---- incomplete gamma, chi-square ---- */

static void test_gamma(void **state) {
    (void)state;
    static const double ref[][4] = { /* a, x, P(a,x), Q(a,x): SciPy gammainc, gammaincc */
        {0.5, 2.0, 0.95449973610364147, 0.04550026389635857},
        {10.0, 3.0, 0.0011024881301154815, 0.99889751186988451},
        {2.5, 100.0, 1, 2.8406228986415534e-41},
        {1.0, 1.0, 0.63212055882855767, 0.36787944117144245},
        {30.0, 29.0, 0.45082911471812392, 0.54917088528187608},
        {0.1, 0.01, 0.66262125995447962, 0.33737874004552038},
    };
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; ++i) {
        check_rel("P", pn_gamma_p(ref[i][0], ref[i][1]), ref[i][2], 1e-12);
        check_rel("Q", pn_gamma_q(ref[i][0], ref[i][1]), ref[i][3], 1e-12);
    }
    assert_true(pn_gamma_q(3.0, 0.0) == 1.0 && pn_gamma_p(3.0, 0.0) == 0.0);
    assert_true(isnan(pn_gamma_q(0.0, 1.0)) && isnan(pn_gamma_q(1.0, -1.0)));
}

static void test_chi2_sf(void **state) {
    (void)state;
    static const double ref[][4] = { /* x, dof, P(X > x), P(X <= x): SciPy chi2.sf, chi2.cdf */
        {3.84, 1.0, 0.050043521248705189, 0.94995647875129485},
        {0.1, 1.0, 0.75182963404584924, 0.24817036595415076},
        {100.0, 1.0, 1.5239706048320995e-23, 1},
        {2.0, 2.0, 0.36787944117144245, 0.63212055882855767},
        {10.0, 5.0, 0.075235246146512169, 0.92476475385348778},
        {0.5, 3.0, 0.9188914116546758, 0.081108588345324181},
        {1e-05, 3.0, 0.99999999158958353, 8.4104165087870165e-09},
        {25.0, 20.0, 0.2014311049455359, 0.79856889505446405},
        {8.0, 40.0, 0.99999998979947791, 1.0200522105968346e-08},
        {200.0, 40.0, 3.7648935760015319e-23, 1},
        {300.0, 100.0, 7.4121008573230175e-22, 1},
        {1000.0, 10.0, 1.870290720915977e-208, 1},
        {4200.0, 4000.0, 0.013647467683370367, 0.98635253231662967},
        {4000.0, 4000.0, 0.49702645155579744, 0.5029735484442025},
        {3800.0, 4000.0, 0.98830417961884987, 0.011695820381150121},
        {20500.0, 20000.0, 0.0065178634883425578, 0.9934821365116574},
    };
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; ++i) {
        check_rel("chi2 sf", pn_chi2_sf(ref[i][0], ref[i][1]), ref[i][2], 1e-12);
        check_rel("chi2 cdf", pn_chi2_cdf(ref[i][0], ref[i][1]), ref[i][3], 1e-12);
    }
    assert_true(pn_chi2_sf(0.0, 3.0) == 1.0 && pn_chi2_sf(-1.0, 3.0) == 1.0);
}

/* ---- Sidak ---- */

static void test_sidak(void **state) {
    (void)state;
    static const double ref[][3] = { /* m, alpha_m = -expm1(log1p(-0.01)/m), norm.isf(alpha_m/2) */
        {1, 0.01, 2.5758293035489008},
        {10, 0.0010045287082499491, 3.289255274396647},
        {768, 1.3086289183017359e-05, 4.3586572246106332},
        {4096, 2.4536922664259572e-06, 4.7119403358410361},
    };
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; ++i) {
        check_rel("sidak alpha", pn_sidak_alpha(0.01, (int)ref[i][0]), ref[i][1], 1e-13);
        check_rel("sidak z", pn_sidak_z(0.01, (int)ref[i][0]), ref[i][2], 1e-13);
    }
    /* The figures docs/validate.md quotes. */
    assert_true(fabs(pn_sidak_z(0.01, 768) - 4.36) < 0.005);
    assert_true(fabs(pn_sidak_z(0.01, 4096) - 4.71) < 0.005);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_welford_known),   cmocka_unit_test(test_welford_vs_two_pass),
        cmocka_unit_test(test_welford_merge),   cmocka_unit_test(test_normal_cdf),
        cmocka_unit_test(test_normal_quantile), cmocka_unit_test(test_gamma),
        cmocka_unit_test(test_chi2_sf),         cmocka_unit_test(test_sidak),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
