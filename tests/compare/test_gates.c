/* test_gates.c - unit tests of the comparison statistics on small synthetic arrays.
 *
 * Expected values are either computed by hand in the comments (from the formulas in
 * docs/compare.md, not from the code) or taken from scipy 1.10 (scipy.stats.t,
 * norm), printed with repr() and pasted here. The core's normal / chi-square / Sidak
 * functions have their own test (tests/unit/test_stats.c). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <string.h>

#include "cmp_gates.h"
#include "cmp_pov.h"
#include "cmp_stats.h"


static void near(double got, double want, double rtol)
{
    double tol = rtol * fabs(want) + 1e-300;
    if (!(fabs(got - want) <= tol)) fail_msg("got %.17g, want %.17g (rtol %g)", got, want, rtol);
}

static void test_student(void **state)
{
    (void)state;
    near(pn_cmp_t_two_sided_p(2.0, 7), 0.08561932856297597, 1e-12);
    near(pn_cmp_t_two_sided_p(-0.1, 7), 0.9231480596047924, 1e-12);
    near(pn_cmp_t_two_sided_p(30.0, 3), 8.135280427163967e-05, 1e-11);
    near(pn_cmp_t_to_z(5.0, 7), 3.162300782745082, 1e-12);
    near(pn_cmp_t_to_z(-2.5, 7), -2.043608705405894, 1e-12);
    near(pn_cmp_t_to_z(1.0, INFINITY), 1.0, 0);
}

/* 4x2 image, one channel, blocks of 2x2: reference 1 everywhere, variance 0.01 everywhere.
 *   test  1.1 1.0 | 1.2 1.0        block 0: D = 0.1, V = 0.04 -> z = 0.5
 *         1.0 1.0 | 1.1 1.0        block 1: D = 0.3, V = 0.04 -> z = 1.5
 * global D = 0.4, V = 0.08 -> z = sqrt(2); chi2 = 0.25 + 2.25 = 2.5 on 2 dof.
 * Score form: V_b * R_b / X_b: block 0 0.04 * 4 / 4.1, block 1 0.04 * 4 / 4.3. */
static const float k_ref[8] = {1, 1, 1, 1, 1, 1, 1, 1};
static const float k_test[8] = {1.1f, 1.0f, 1.2f, 1.0f, 1.0f, 1.0f, 1.1f, 1.0f};
static const float k_var[8] = {0.01f, 0.01f, 0.01f, 0.01f, 0.01f, 0.01f, 0.01f, 0.01f};

static pn_cmp_images small_images(void)
{
    pn_cmp_images im = {0};
    im.width = 4;
    im.height = 2;
    im.nchan = 1;
    im.ref = k_ref;
    im.test = k_test;
    im.test_var = k_var;
    return im;
}

static void test_block_and_global_wald(void **state)
{
    (void)state;
    pn_cmp_images im = small_images();
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.block = 2;
    o.score_form = 0;
    pn_stat_result r;
    pn_gate_list g = {0};
    assert_int_equal(pn_stat_eval(&im, &o, &r, &g, NULL, 0), 0);
    assert_int_equal(r.nbx, 2);
    assert_int_equal(r.nby, 1);
    near(r.block_z[0], 0.5, 1e-5);
    near(r.block_z[1], 1.5, 1e-5);
    near(r.chan[0].z, sqrt(2.0), 1e-5);
    near(r.chan[0].rel_bias, 0.4 / 8, 1e-5);
    near(r.chan[0].rel_stderr, sqrt(0.08) / 8, 1e-5);
    near(r.chan[0].chi2, 2.5, 1e-5);
    near(r.chan[0].chi2_p, exp(-1.25), 1e-5);
    assert_int_equal(r.worst_bx, 1);
    near(r.worst_z, 1.5, 1e-5);
    near(r.worst_rel, 0.3 / 4, 1e-5);
    /* pixel z: d / 0.1 -> 1, 2, 1 and zeros; mean over 8 = 0.5 */
    near(r.mean_z, 0.5, 1e-5);
    near(r.max_abs_z, 2.0, 1e-5);
    assert_int_equal(r.max_x, 2);
    assert_int_equal(g.n, 4);
    assert_true(pn_gates_passed(&g));
    pn_stat_result_free(&r);
}

static void test_block_score_form(void **state)
{
    (void)state;
    pn_cmp_images im = small_images();
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.block = 2;
    pn_stat_result r;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    near(r.block_z[0], 0.1 / sqrt(0.04 * 4 / 4.1), 1e-5);
    near(r.block_z[1], 0.3 / sqrt(0.04 * 4 / 4.3), 1e-5);
    near(r.chan[0].var, 0.04 * 4 / 4.1 + 0.04 * 4 / 4.3, 1e-5);
    pn_stat_result_free(&r);
}

/* A block whose samples were all blocked (test 0, variance 0) next to one with a
 * variance-to-mean ratio of 0.04 / 4: it borrows that ratio, V = 0.01 * R. */
static void test_score_form_empty_block(void **state)
{
    (void)state;
    const float ref[8] = {1, 1, 0.25f, 0.25f, 1, 1, 0.25f, 0.25f};
    const float test[8] = {1, 1, 0, 0, 1, 1, 0, 0};
    const float var[8] = {0.01f, 0.01f, 0, 0, 0.01f, 0.01f, 0, 0};
    pn_cmp_images im = small_images();
    im.ref = ref;
    im.test = test;
    im.test_var = var;
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.block = 2;
    pn_stat_result r;
    pn_gate_list g = {0};
    assert_int_equal(pn_stat_eval(&im, &o, &r, &g, NULL, 0), 0);
    near(r.block_z[1], -1.0 / sqrt(0.01 * 1.0), 1e-5); /* -10: a real deficit */
    assert_false(pn_gates_passed(&g));
    /* the Wald form would call it infinite */
    o.score_form = 0;
    pn_stat_result_free(&r);
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    assert_true(isinf(r.block_z[1]) && r.block_z[1] < 0);
    pn_stat_result_free(&r);
}

static void test_zero_variance(void **state)
{
    (void)state;
    /* test == reference with no variance: exact, excluded from the chi-square, passes */
    pn_cmp_images im = small_images();
    const float zero[8] = {0};
    im.test = k_ref;
    im.test_var = zero;
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.block = 2;
    pn_stat_result r;
    pn_gate_list g = {0};
    assert_int_equal(pn_stat_eval(&im, &o, &r, &g, NULL, 0), 0);
    assert_int_equal(r.chan[0].blocks_used, 0);
    assert_true(pn_gates_passed(&g));
    pn_stat_result_free(&r);
    /* a difference without variance fails every sum-based gate */
    im.test = k_test;
    g.n = 0;
    assert_int_equal(pn_stat_eval(&im, &o, &r, &g, NULL, 0), 0);
    assert_true(isinf(r.chan[0].z));
    assert_int_equal(r.n_zero_var_mismatch, 3);
    for (int i = 0; i < 3; i++) assert_false(g.g[i].passed);
    pn_stat_result_free(&r);
}

/* Pixel floor: a pixel with s^2 = 0 but a difference uses its block's mean variance. */
static void test_pixel_pool(void **state)
{
    (void)state;
    const float var[8] = {0.0f, 0.04f, 0.01f, 0.01f, 0.04f, 0.04f, 0.01f, 0.01f};
    pn_cmp_images im = small_images();
    im.test_var = var;
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.block = 2;
    pn_stat_result r;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    /* pixel (0,0): d = 0.1, block mean variance 0.03 -> z = 0.1 / sqrt(0.03) */
    assert_int_equal(r.n_zero_var_mismatch, 0);
    near(r.max_abs_z, 0.2 / 0.1, 1e-5); /* (2,0): d 0.2, var 0.01 (block mean 0.01) */
    pn_stat_result_free(&r);
    o.pixel_pool = 0;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    assert_int_equal(r.n_zero_var_mismatch, 1);
    assert_true(isinf(r.max_abs_z));
    assert_int_equal(r.n_gross, 1);
    pn_stat_result_free(&r);
}

/* Batch means, one pixel: renders 1.0, 1.1, ..., 1.7 against 1.2: mean 1.35, s^2 = 0.06,
 * variance of the mean 0.0075, t = 0.15 / sqrt(0.0075) = 1.732 with 7 dof -> z 1.52656.
 * Score form: the block's variance is 0.0075 * 1.2 / 1.35, t = 1.8371 -> z 1.60359. */
static void test_batch(void **state)
{
    (void)state;
    float runs[8], mean;
    const float *ptr[8];
    for (int k = 0; k < 8; k++) {
        runs[k] = 1.0f + 0.1f * (float)k;
        ptr[k] = &runs[k];
    }
    pn_batch_mean(ptr, 8, 1, &mean);
    const float ref = 1.2f;
    pn_cmp_images im = {0};
    im.width = im.height = im.nchan = 1;
    im.ref = &ref;
    im.test = &mean;
    im.nbatch = 8;
    im.batch = ptr;
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.score_form = 0;
    pn_stat_result r;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    assert_int_equal(r.dof, 7);
    near(r.chan[0].z, 1.5265600085875368, 1e-5);
    near(r.block_z[0], 1.5265600085875368, 1e-5);
    near(r.max_abs_z, 1.5265600085875368, 1e-5);
    pn_stat_result_free(&r);
    o.score_form = 1;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    near(r.chan[0].z, 1.6035918830652225, 1e-5);
    near(r.block_z[0], 1.6035918830652225, 1e-5);
    near(r.max_abs_z, 1.5265600085875368, 1e-5); /* pixels keep their own variance */
    pn_stat_result_free(&r);
}


/* One-channel images of w x h pixels with a variance layer. */
static pn_cmp_images mono(int w, int h, const float *ref, const float *test, const float *var)
{
    pn_cmp_images im = {0};
    im.width = w;
    im.height = h;
    im.nchan = 1;
    im.ref = ref;
    im.test = test;
    im.test_var = var;
    return im;
}

/* The exact Poisson tail (cmp_gates.h), against scipy.stats.poisson/norm 1.10:
 * norm.isf(poisson.sf(n - 1, lam)) above the mean, -norm.isf(poisson.cdf(n, lam)) below. */
static void test_poisson_z(void **state)
{
    (void)state;
    near(pn_cmp_poisson_z(1.0, 0.0165), 2.135389088614087, 1e-9);
    near(pn_cmp_poisson_z(5.0, 1.0), 2.6819384005469966, 1e-9);
    near(pn_cmp_poisson_z(0.0, 3.0), -1.6469217205277145, 1e-9);
    /* a count on the median's far side: P(N <= 0 | 0.0165) = 0.98 > 1/2, so z = 0 */
    assert_true(pn_cmp_poisson_z(0.0, 0.0165) == 0.0);
    assert_true(pn_cmp_poisson_z(2.0, 0.0) == 0.0);
}

/* The near-dark cornell_box block (docs/compare.md): one hit of 0.004 in a 2x2 block whose
 * reference is 6.6e-5: the normal score form says 7.657 (by hand: (0.004 - 6.6e-5) /
 * sqrt(1.6e-5 * 6.6e-5 / 0.004)), the Poisson tail 2.135 (one hit where 0.0165 were expected). */
static void test_poisson_block(void **state)
{
    (void)state;
    const float ref[4] = {6.6e-5f, 0, 0, 0}, test[4] = {0.004f, 0, 0, 0}, var[4] = {1.6e-5f, 0, 0, 0};
    pn_cmp_images im = mono(2, 2, ref, test, var);
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.block = 2;
    pn_stat_result r;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    near(r.block_z[0], 2.135389088614087, 1e-4);
    assert_int_equal(r.poisson_blocks, 1);
    pn_stat_result_free(&r);
    o.poisson_tail = 0;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    near(r.block_z[0], 7.656537115828578, 1e-4);
    assert_int_equal(r.poisson_blocks, 0);
    pn_stat_result_free(&r);
}

/* Gaussian noise of standard deviation sd on a constant 1 (Box-Muller on a fixed LCG). */
static void noisy(float *x, int n, double sd, unsigned long long seed)
{
    for (int i = 0; i < n; i += 2) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        double u1 = ((seed >> 11) + 0.5) * 0x1.0p-53;
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        double u2 = ((seed >> 11) + 0.5) * 0x1.0p-53;
        double r = sqrt(-2.0 * log(u1));
        x[i] = (float)(1.0 + sd * r * cos(6.283185307179586 * u2));
        if (i + 1 < n) x[i + 1] = (float)(1.0 + sd * r * sin(6.283185307179586 * u2));
    }
}

static const pn_gate *find_gate(const pn_gate_list *g, const char *name)
{
    for (int i = 0; i < g->n; i++)
        if (!strcmp(g->g[i].name, name)) return &g->g[i];
    return NULL;
}

/* The variance gate: a calibrated layer passes, x4 and x0.25 fail by name (64x64, 4x4 blocks:
 * 256 blocks, mean z_b^2 0.25 / 1 / 4; the band and the 1e-3 tails: a false alarm needs a
 * ~15-sigma excursion of the calibrated case, so the fixed seed is no luck). */
static void test_variance_gate(void **state)
{
    (void)state;
    enum { W = 64, N = W * W };
    static float ref[N], test[N], var[N];
    const double sd = 0.01;
    noisy(test, N, sd, 12345);
    const double scale[3] = {1.0, 4.0, 0.25};
    const int want_pass[3] = {1, 0, 0};
    for (int s = 0; s < 3; s++) {
        for (int i = 0; i < N; i++) ref[i] = 1.0f, var[i] = (float)(sd * sd * scale[s]);
        pn_cmp_images im = mono(W, W, ref, test, var);
        pn_stat_opts o;
        pn_stat_opts_default(&o);
        o.block = 4;
        pn_stat_result r;
        pn_gate_list g = {0};
        assert_int_equal(pn_stat_eval(&im, &o, &r, &g, NULL, 0), 0);
        const pn_gate *v = find_gate(&g, "variance");
        assert_non_null(v);
        assert_int_equal(r.var_blocks, 256);
        if (v->passed != want_pass[s]) fail_msg("variance x%g: mean z_b^2 %g, passed %d", scale[s], r.var_ratio, v->passed);
        near(r.var_ratio, 1.0 / scale[s], 0.25);
        if (s == 1) assert_non_null(strstr(v->rule, "over-stated"));
        if (s == 2) assert_non_null(strstr(v->rule, "under-stated"));
        /* correlated pixels: neither block_chi2 nor variance is a gate */
        o.correlated = 1;
        pn_gate_list g2 = {0};
        pn_stat_result_free(&r);
        assert_int_equal(pn_stat_eval(&im, &o, &r, &g2, NULL, 0), 0);
        assert_null(find_gate(&g2, "variance"));
        assert_null(find_gate(&g2, "block_chi2"));
        assert_non_null(find_gate(&g2, "global"));
        assert_non_null(find_gate(&g2, "block_max"));
        pn_stat_result_free(&r);
    }
}

/* Rare events and estimated variances. A 64x64 image, reference 1, the test's noise sd 1e-3
 * with a matching variance layer; one row of 8 pixels (one block) has visible fraction q = 0.995
 * and every replicate there missed the occlusion: value 1 / q, variance layer 1e-6 (the smooth
 * part only). Unfloored, that block's z is 0.0402 / sqrt(8e-6) = 14 (block_max fails). With 16
 * samples a replicate and 8 replicates (m = 0.005 x 16 = 0.08) the floor E0^2 a (1 - m) / 128 =
 * 3.6e-5 a pixel gives z 0.0402 / sqrt(8 x 3.7e-5) = 2.3 (passes, the block limit being 4.3).
 * The floor leaves alone what it must not touch: with 256 samples a replicate (m = 1.3) or a
 * +2 % bias in a lit block (q = 1), block_max still fails. The t scores: a pixel's z of 3.5
 * against a variance of 7 dof maps to 2.58 (P(|t_7| > 3.5) = 0.0100). */
static void test_rare_event_floor(void **state)
{
    (void)state;
    enum { W = 64, N = W * W };
    static float ref[N], test[N], var[N], vis[N];
    noisy(test, N, 1e-3, 4242);
    for (int i = 0; i < N; i++) ref[i] = 1.0f, var[i] = 1e-6f, vis[i] = 1.0f;
    for (int x = 8; x < 16; x++) {
        int i = 15 * W + x; /* the last row of block (1, 1) */
        vis[i] = 0.995f;
        test[i] = (float)(1.0 / 0.995);
    }
    struct { double m; int lit_bias; int want_pass; } cases[] = {{0, 0, 0}, {16, 0, 1}, {256, 0, 0}, {16, 1, 0}};
    for (int c = 0; c < 4; c++) {
        static float t2[N];
        memcpy(t2, test, sizeof t2);
        if (cases[c].lit_bias)
            for (int y = 40; y < 48; y++)
                for (int x = 40; x < 48; x++) t2[y * W + x] *= 1.02f;
        pn_cmp_images im = mono(W, W, ref, t2, var);
        im.visible = vis;
        pn_stat_opts o;
        pn_stat_opts_default(&o);
        o.var_dof = 7;
        o.replicate_samples = cases[c].m;
        pn_stat_result r;
        pn_gate_list g = {0};
        assert_int_equal(pn_stat_eval(&im, &o, &r, &g, NULL, 0), 0);
        const pn_gate *b = find_gate(&g, "block_max");
        assert_non_null(b);
        if (b->passed != cases[c].want_pass)
            fail_msg("case %d (M %g, lit bias %d): block_max %g (limit %g), passed %d", c, cases[c].m,
                     cases[c].lit_bias, b->value, b->limit, b->passed);
        assert_int_equal(r.floored, cases[c].m == 16 ? 8 : 0);
        pn_stat_result_free(&r);
    }
    /* a pixel of t = 3.5 with 7 dof: normal score 2.58 (two-sided tail 0.0100) */
    near(pn_cmp_t_to_z(3.5, 7.0), 2.576, 0.02);
}

/* Attribution: a 3 % bias planted in the class-2 pixels only shows in class 2 (by hand: class
 * sums 0.03 x 2048 = 61.44 over a reference sum of 2048). */
static void test_classes(void **state)
{
    (void)state;
    enum { W = 64, N = W * W };
    static float ref[N], test[N], var[N];
    static unsigned char cls[N];
    noisy(test, N, 0.001, 99);
    for (int i = 0; i < N; i++) {
        ref[i] = 1.0f;
        var[i] = 1e-6f;
        cls[i] = (unsigned char)(i % W < W / 2 ? 1 : 2);
        if (cls[i] == 2) test[i] += 0.03f;
    }
    pn_cmp_images im = mono(W, W, ref, test, var);
    im.classes = cls;
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    pn_stat_result r;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    assert_true(r.have_classes);
    assert_int_equal(r.class_pixels[1], N / 2);
    assert_int_equal(r.class_pixels[2], N / 2);
    assert_int_equal(r.class_pixels[3], 0);
    near(r.cls[2][0].rel_bias, 0.03, 0.01);
    assert_true(fabs(r.cls[1][0].rel_bias) < 1e-4);
    assert_true(fabs(r.cls[1][0].z) < 5.0);
    assert_true(r.cls[2][0].z > 100.0);
    pn_stat_result_free(&r);
}

/* Two-sample (mc) form: V = V_ref + V_test; Sidak limits over channels and blocks. */
static void test_two_sample(void **state)
{
    (void)state;
    pn_cmp_images im = small_images();
    im.ref_var = k_var;
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    o.block = 2;
    pn_stat_result r;
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, NULL, 0), 0);
    near(r.chan[0].z, 0.4 / sqrt(0.16), 1e-5);
    near(r.block_z[1], 0.3 / sqrt(0.08), 1e-5);
    near(r.z_block_limit, 2.8062253146879934, 1e-12); /* scipy norm.isf((1 - 0.99 ** 0.5) / 2) */
    near(r.z_global_limit, 2.575829303548901, 1e-12); /* scipy norm.isf(0.005) */
    pn_stat_result_free(&r);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    pn_cmp_images im = small_images();
    im.test_var = NULL;
    pn_stat_opts o;
    pn_stat_opts_default(&o);
    pn_stat_result r;
    char err[64];
    assert_int_equal(pn_stat_eval(&im, &o, &r, NULL, err, sizeof err), -1);
    assert_non_null(strstr(err, "variance"));
}

static void test_metrics(void **state)
{
    (void)state;
    const float r[2] = {1.0f, 0.0f}, t[2] = {1.5f, 0.1f};
    pn_metrics m;
    pn_metrics_eval(r, t, 2, 0.01, 0.01, &m);
    /* relMSE: (0.25 / 1.01 + 0.01 / 0.01) / 2; SMAPE: (2*0.5/2.51 + 2*0.1/0.11) / 2 */
    near(m.relmse, (0.25 / 1.01 + 0.01 / 0.01) / 2, 1e-6);
    near(m.smape, (1.0 / 2.51 + 0.2 / 0.11) / 2, 1e-6);
}

static void test_percentile(void **state)
{
    (void)state;
    double v[4] = {3, 1, 2, 4}, w[1] = {5};
    near(pn_percentile(v, 4, 0.5), 2.5, 1e-15); /* numpy.percentile([3,1,2,4], 50) */
    near(pn_percentile(v, 4, 0.99), 3.97, 1e-12);
    near(pn_percentile(w, 1, 0.99), 5.0, 0);
}

static void test_edge_mask(void **state)
{
    (void)state;
    /* 8x1 image with a step between x = 3 and x = 4 */
    float img[8];
    for (int i = 0; i < 8; i++) img[i] = i < 4 ? 1.0f : 0.2f;
    pn_pov_opts o;
    pn_pov_opts_default(&o);
    unsigned char m[8];
    o.edge_px = 1;
    pn_edge_mask(img, 8, 1, 1, &o, m);
    const unsigned char m1[8] = {0, 0, 0, 1, 1, 0, 0, 0};
    assert_memory_equal(m, m1, 8);
    o.edge_px = 2;
    pn_edge_mask(img, 8, 1, 1, &o, m);
    const unsigned char m2[8] = {0, 0, 1, 1, 1, 1, 0, 0};
    assert_memory_equal(m, m2, 8);
    o.edge_px = 0;
    pn_edge_mask(img, 8, 1, 1, &o, m);
    const unsigned char m0[8] = {0};
    assert_memory_equal(m, m0, 8);
}

static void test_pov_bands(void **state)
{
    (void)state;
    /* 10 pixels: 8 with +1 % error, 2 with +20 %; one masked pixel with +100 % */
    float ref[11], test[11];
    unsigned char mask[11] = {0};
    for (int i = 0; i < 11; i++) ref[i] = 1.0f;
    for (int i = 0; i < 8; i++) test[i] = 1.01f;
    test[8] = test[9] = 1.2f;
    test[10] = 2.0f;
    mask[10] = 1;
    pn_pov_opts o;
    pn_pov_opts_default(&o);
    pn_pov_result r;
    pn_gate_list g = {0};
    assert_int_equal(pn_pov_eval(ref, test, 11, 1, 1, mask, &o, &r, &g), 0);
    assert_int_equal(r.n_used, 10);
    assert_int_equal(r.n_masked, 1);
    near(r.ratio, (8 * 1.01 + 2 * 1.2) / 10, 1e-6);
    near(r.median, 0.01, 1e-5);
    near(r.frac_above, 0.2, 1e-12);
    near(r.max_rel, 0.2, 1e-5);
    /* coverage 10/11 passes 0.25; brightness 1.048 fails 1 %; median 1 % vs 1 % (float
     * rounding: 0.0099999 or 0.0100002, so not asserted); p99 0.2 fails 5 %; fraction 0.2
     * fails 1 % */
    assert_int_equal(g.n, 5);
    assert_string_equal(g.g[0].name, "coverage");
    assert_true(g.g[0].passed);
    assert_false(g.g[1].passed);
    assert_false(g.g[3].passed);
    assert_false(g.g[4].passed);
    /* a mask hiding 9 of 11 pixels leaves 2/11 < 0.25: coverage fails */
    memset(mask, 1, 9);
    g.n = 0;
    assert_int_equal(pn_pov_eval(ref, test, 11, 1, 1, mask, &o, &r, &g), 0);
    assert_false(g.g[0].passed);
}

static void test_golden(void **state)
{
    (void)state;
    float r[3] = {1.0f, 2.0f, 0.0f}, t[3];
    memcpy(t, r, sizeof t);
    t[1] = nextafterf(2.0f, 3.0f);
    pn_golden_result g;
    pn_gate_list gl = {0};
    pn_golden_eval(r, t, 3, 1e-5, 1e-7, &g);
    assert_int_equal(g.n_bitdiff, 1);
    assert_int_equal(g.n_over, 0);
    assert_int_equal(g.worst, 1);
    pn_golden_gate(&g, "golden", 1, 1e-5, 1e-7, &gl);
    pn_golden_gate(&g, "golden", 0, 1e-5, 1e-7, &gl);
    assert_false(gl.g[0].passed);
    assert_true(gl.g[1].passed);
    t[2] = 2e-7f; /* over atol = 1e-7 at a zero reference */
    pn_golden_eval(r, t, 3, 1e-5, 1e-7, &g);
    assert_int_equal(g.n_over, 1);
    assert_int_equal(g.worst, 2);
    /* -0.0 and 0.0 differ in bits (a golden is about the pixel data exactly) */
    float z0 = 0.0f, z1 = -0.0f;
    pn_golden_eval(&z0, &z1, 1, 1e-5, 1e-7, &g);
    assert_int_equal(g.n_bitdiff, 1);
    assert_int_equal(g.n_over, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_student),
        cmocka_unit_test(test_block_and_global_wald),
        cmocka_unit_test(test_block_score_form),
        cmocka_unit_test(test_score_form_empty_block),
        cmocka_unit_test(test_zero_variance),
        cmocka_unit_test(test_pixel_pool),
        cmocka_unit_test(test_batch),
        cmocka_unit_test(test_two_sample),
        cmocka_unit_test(test_poisson_z),
        cmocka_unit_test(test_poisson_block),
        cmocka_unit_test(test_variance_gate),
        cmocka_unit_test(test_classes),
        cmocka_unit_test(test_rare_event_floor),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_metrics),
        cmocka_unit_test(test_percentile),
        cmocka_unit_test(test_edge_mask),
        cmocka_unit_test(test_pov_bands),
        cmocka_unit_test(test_golden),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
