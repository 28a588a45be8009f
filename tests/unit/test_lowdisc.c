/* test_lowdisc.c - Halton and Sobol sequences (src/include/penumbra/sampling/lowdisc.h).
 *
 * Known values: radical inverses worked by hand; the unscrambled Sobol sequence against the
 * points scipy.stats.qmc.Sobol computes (pn_sobol_expected.h, written at build time by
 * tools/dev/gen_sobol from scipy's own generator, an independent implementation), and the first
 * points of dimensions 0 and 1 typed in from the definition. Structure: Owen-scrambled Sobol
 * prefixes of 2^m points are (0,m,2)-nets; scrambled Halton prefixes of 2^a 3^b points hold one
 * point per 2^-a x 3^-b box; scrambles are nested (leading common digits preserved), uniform
 * (marginals over seeds) and bijective; padded pairs are decorrelated by the index shuffle.
 * Convergence: RMSE of a smooth 2D integral falls faster than n^-1/2 for both.
 *
 * Statistical checks (fixed seeds) each have a false-alarm rate of 1e-6 (stated where made);
 * with 20 such checks the whole file false-alarms with probability < 2e-5 - and being
 * deterministic, a pass stays a pass. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/sampling/lowdisc.h"
#include "pn_sobol_expected.h"
#include "penumbra/util/rng.h"
#include "penumbra/util/stats.h"

#define FALSE_ALARM 1e-6

static void test_radical_inverse_known(void **state) {
    (void)state;
    /* base 2: 1 -> .1, 2 -> .01, 3 -> .11, 4 -> .001, 5 -> .101, 6 -> .011, 11 = 1011 -> .1101 */
    const uint64_t a2[] = {0, 1, 2, 3, 4, 5, 6, 11};
    const double v2[] = {0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.8125};
    for (int i = 0; i < 8; ++i) assert_true(pn_radical_inverse(a2[i], 2) == v2[i]);
    /* base 3: 1 -> 1/3, 2 -> 2/3, 3 = 10 -> 1/9, 4 = 11 -> 4/9, 5 = 12 -> 7/9, 8 = 22 -> 8/9 */
    const uint64_t a3[] = {1, 2, 3, 4, 5, 8};
    const double v3[] = {1.0 / 3, 2.0 / 3, 1.0 / 9, 4.0 / 9, 7.0 / 9, 8.0 / 9};
    for (int i = 0; i < 6; ++i) assert_true(fabs(pn_radical_inverse(a3[i], 3) - v3[i]) < 1e-15);
    /* base 5: 7 = 12 -> 0.21 = 11/25; base 7: 50 = 101 -> 0.101 = 50/343 */
    assert_true(fabs(pn_radical_inverse(7, 5) - 11.0 / 25) < 1e-15);
    assert_true(fabs(pn_radical_inverse(50, 7) - 50.0 / 343) < 1e-15);
    /* Large index: 2^40 in base 2 is 2^-41. */
    assert_true(pn_radical_inverse(1ull << 40, 2) == ldexp(1.0, -41));
}

static void test_primes(void **state) {
    (void)state;
    unsigned n = 1;
    for (int d = 0; d < PN_HALTON_MAX_DIMS; ++d) {
        /* The next prime after n, by trial division. */
        for (++n;; ++n) {
            int prime = 1;
            for (unsigned q = 2; q * q <= n; ++q)
                if (n % q == 0) { prime = 0; break; }
            if (prime) break;
        }
        assert_int_equal(pn_prime(d), n);
    }
    assert_int_equal(pn_prime(PN_HALTON_MAX_DIMS), 0);
}

static void test_sobol_known(void **state) {
    (void)state;
    const double d0[] = {0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125};
    const double d1[] = {0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625};
    for (int i = 0; i < 8; ++i) {
        assert_true(pn_sobol(i, 0) == d0[i]);
        assert_true(pn_sobol(i, 1) == d1[i]);
    }
    assert_true(PN_SOBOL_EXPECTED_N >= 256); /* the oracle was generated (scipy present) */
    assert_true(pn_sobol_dims() >= PN_SOBOL_EXPECTED_DIMS);
    for (int i = 0; i < PN_SOBOL_EXPECTED_N; ++i)
        for (int d = 0; d < PN_SOBOL_EXPECTED_DIMS; ++d)
            if (pn_sobol(i, d) != pn_sobol_expected[i][d])
                fail_msg("sobol(%d, %d) = %.17g, scipy %.17g", i, d, pn_sobol(i, d), pn_sobol_expected[i][d]);
}

/* Whether pts[0..2^m) is a (0,m,2)-net in base 2: every elementary interval of area 2^-m (all
 * 2^j x 2^(m-j) grids) holds exactly one point. */
static int is_02_net(const double (*pts)[2], int m) {
    int n = 1 << m;
    int *cnt = calloc((size_t)n, sizeof *cnt);
    int ok = 1;
    for (int j = 0; j <= m && ok; ++j) {
        memset(cnt, 0, (size_t)n * sizeof *cnt);
        for (int i = 0; i < n; ++i) {
            int a = (int)(pts[i][0] * (1 << j)), b = (int)(pts[i][1] * (1 << (m - j)));
            if (++cnt[(a << (m - j)) | b] > 1) { ok = 0; break; }
        }
    }
    free(cnt);
    return ok;
}

static void test_sobol_owen_nets(void **state) {
    (void)state;
    enum { M = 12 };
    double (*pts)[2] = malloc(sizeof(double[2]) << M);
    for (int m = 0; m <= M; ++m) {
        int n = 1 << m;
        for (int s = 0; s < 3; ++s) {
            uint64_t key = pn_rng_key(7, (uint64_t)s, 99);
            /* 1) pn_sobol_owen dims 0, 1 with one seed */
            for (int i = 0; i < n; ++i) { pts[i][0] = pn_sobol_owen(i, 0, key); pts[i][1] = pn_sobol_owen(i, 1, key); }
            if (!is_02_net((const double (*)[2])pts, m)) fail_msg("sobol_owen m=%d seed=%d: not a (0,m,2)-net", m, s);
            /* 2) padded pairs, without and with the index shuffle */
            for (int shuffle = 0; shuffle < 2; ++shuffle) {
                for (int i = 0; i < n; ++i) {
                    pn_vec2 p = pn_sobol_2d(i, shuffle ? (uint64_t)n : 0, key);
                    pts[i][0] = p.x;
                    pts[i][1] = p.y;
                    assert_true(p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0);
                }
                if (!is_02_net((const double (*)[2])pts, m))
                    fail_msg("sobol_2d m=%d seed=%d shuffle=%d: not a (0,m,2)-net", m, s, shuffle);
            }
        }
    }
    /* The check has power: a prefix of 2^m independent uniform points is not a net (m >= 2). */
    pn_rng r = pn_rng_make(5);
    for (int i = 0; i < 64; ++i) { pts[i][0] = pn_rng_next(&r); pts[i][1] = pn_rng_next(&r); }
    assert_false(is_02_net((const double (*)[2])pts, 6));
    free(pts);
}

/* n = 2^a 3^b scrambled Halton (2,3) points: one per box of 2^-a x 3^-b. */
static int halton_stratified(const double (*pts)[2], int a, int b) {
    int nx = 1 << a, ny = 1, n;
    for (int k = 0; k < b; ++k) ny *= 3;
    n = nx * ny;
    int *cnt = calloc((size_t)n, sizeof *cnt), ok = 1;
    for (int i = 0; i < n && ok; ++i) {
        int cx = (int)(pts[i][0] * nx), cy = (int)(pts[i][1] * ny);
        if (++cnt[cy * nx + cx] > 1) ok = 0;
    }
    free(cnt);
    return ok;
}

static void test_halton_stratification(void **state) {
    (void)state;
    const int ab[][2] = {{1, 1}, {2, 1}, {3, 2}, {4, 2}, {5, 3}, {6, 3}, {3, 5}, {8, 4}};
    double (*pts)[2] = malloc(sizeof(double[2]) * 256 * 81);
    for (size_t c = 0; c < sizeof ab / sizeof ab[0]; ++c) {
        int n = (1 << ab[c][0]);
        for (int k = 0; k < ab[c][1]; ++k) n *= 3;
        for (int s = 0; s < 3; ++s) {
            uint64_t key = pn_rng_key(11, (uint64_t)s, 3);
            for (int variant = 0; variant < 3; ++variant) {
                for (int i = 0; i < n; ++i) {
                    pn_vec2 p = variant == 0 ? pn_v2(pn_halton(i, 0, key), pn_halton(i, 1, key))
                                             : pn_halton_2d(i, variant == 2 ? (uint64_t)n : 0, key);
                    pts[i][0] = p.x;
                    pts[i][1] = p.y;
                    assert_true(p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0);
                }
                if (!halton_stratified((const double (*)[2])pts, ab[c][0], ab[c][1]))
                    fail_msg("halton 2^%d 3^%d seed %d variant %d: not stratified", ab[c][0], ab[c][1], s, variant);
            }
        }
    }
    /* 1D: the first 5^4 points of dimension 2 (base 5) fill the 5^4 intervals once each. */
    int cnt[625] = {0};
    for (int i = 0; i < 625; ++i) {
        double v = pn_halton(i, 2, 12345);
        assert_int_equal(++cnt[(int)(v * 625)], 1);
    }
    free(pts);
}

static void test_determinism(void **state) {
    (void)state;
    enum { N = 512 };
    static double fwd[4][N];
    uint64_t key = pn_rng_key(1, 77, 2);
    for (int i = 0; i < N; ++i) {
        fwd[0][i] = pn_sobol_owen(i, 3, key);
        fwd[1][i] = pn_halton(i, 4, key);
        fwd[2][i] = pn_sobol_2d(i, N, key).y;
        fwd[3][i] = pn_halton_2d(i, N, key).x;
    }
    for (int i = N - 1; i >= 0; --i) { /* any order: a pure function of (index, dim, key) */
        assert_true(pn_sobol_owen(i, 3, key) == fwd[0][i]);
        assert_true(pn_halton(i, 4, key) == fwd[1][i]);
        assert_true(pn_sobol_2d(i, N, key).y == fwd[2][i]);
        assert_true(pn_halton_2d(i, N, key).x == fwd[3][i]);
    }
    /* Another pixel's key gives another scramble. */
    uint64_t other = pn_rng_key(1, 78, 2);
    int same = 0;
    for (int i = 0; i < N; ++i) same += pn_sobol_owen(i, 3, other) == fwd[0][i];
    assert_true(same < 8);
}

static void test_permutation_bijective(void **state) {
    (void)state;
    const uint64_t big[] = {1000, 1024, 1025, 4097, 100000};
    static unsigned char seen[100000];
    for (int k = 0; k < 3; ++k) {
        uint64_t key = pn_rng_key(3, (uint64_t)k, 0);
        for (uint64_t n = 1; n <= 300 + 5; ++n) {
            uint64_t nn = n <= 300 ? n : big[n - 301];
            memset(seen, 0, nn);
            for (uint64_t i = 0; i < nn; ++i) {
                uint64_t j = pn_permute_index(i, nn, key);
                assert_true(j < nn);
                assert_false(seen[j]);
                seen[j] = 1;
            }
        }
    }
}

/* Index of the permutation (images of 0..n-1) in a table of all n! permutations (Lehmer code). */
static int lehmer(const int *p, int n) {
    int code = 0;
    for (int i = 0; i < n; ++i) {
        int smaller = 0;
        for (int j = i + 1; j < n; ++j) smaller += p[j] < p[i];
        code = code * (n - i) + smaller;
    }
    return code;
}

static void test_permutation_uniform(void **state) {
    (void)state;
    /* Over many keys every permutation of {0..n-1} must be equally likely (Pearson chi-square,
     * false alarm FALSE_ALARM each). A digit permutation family that missed some permutations
     * (e.g. only affine maps) fails this for n = 4, 5. */
    const int ns[] = {3, 4, 5, 7};
    for (int c = 0; c < 4; ++c) {
        int n = ns[c], nf = 1;
        for (int k = 2; k <= n; ++k) nf *= k;
        int keys = (n <= 5 ? 1000 : 100) * nf;
        int *cnt = calloc((size_t)nf, sizeof *cnt);
        for (int k = 0; k < keys; ++k) {
            uint64_t key = pn_rng_key(9, (uint64_t)k, (uint64_t)n);
            int p[7];
            for (int i = 0; i < n; ++i) p[i] = (int)pn_permute_index((uint64_t)i, (uint64_t)n, key);
            cnt[lehmer(p, n)]++;
        }
        double e = (double)keys / nf, x2 = 0.0;
        for (int i = 0; i < nf; ++i) x2 += (cnt[i] - e) * (cnt[i] - e) / e;
        double p = pn_chi2_sf(x2, nf - 1);
        if (p < FALSE_ALARM) fail_msg("permutations of %d: chi2 %.1f dof %d p %.3g", n, x2, nf - 1, p);
        free(cnt);
    }
}

static void test_permutation_large_uniform(void **state) {
    (void)state;
    /* Sets too large to enumerate (the hash + cycle-walking path, n > 16): the image of each of
     * a few elements is uniform over keys, and two elements are ordered either way with
     * probability 1/2 (chi-square and a binomial z-test, false alarm FALSE_ALARM each). */
    const uint64_t ns[] = {17, 100, 1000};
    for (int c = 0; c < 3; ++c) {
        uint64_t n = ns[c];
        int keys = 200 * (int)n;
        const uint64_t elems[3] = {0, 1, n - 1};
        int *cnt = calloc((size_t)n * 3, sizeof *cnt);
        int less = 0;
        for (int k = 0; k < keys; ++k) {
            uint64_t key = pn_rng_key(13, (uint64_t)k, n);
            uint64_t im[3];
            for (int e = 0; e < 3; ++e) {
                im[e] = pn_permute_index(elems[e], n, key);
                cnt[e * n + im[e]]++;
            }
            less += im[0] < im[1];
        }
        for (int e = 0; e < 3; ++e) {
            double ex = (double)keys / (double)n, x2 = 0.0;
            for (uint64_t i = 0; i < n; ++i) x2 += (cnt[e * n + i] - ex) * (cnt[e * n + i] - ex) / ex;
            double p = pn_chi2_sf(x2, (double)n - 1);
            if (p < FALSE_ALARM) fail_msg("permute n=%d: image of %d: chi2 %.1f p %.3g", (int)n, (int)elems[e], x2, p);
        }
        double z = (less - 0.5 * keys) / sqrt(0.25 * keys);
        if (fabs(z) > pn_normal_isf(0.5 * FALSE_ALARM)) fail_msg("permute n=%d: order of 0, 1: z = %.2f", (int)n, z);
        free(cnt);
    }
}

typedef double (*seq_fn)(uint64_t index, int dim, uint64_t seed);

static void test_scramble_marginals_uniform(void **state) {
    (void)state;
    /* A scrambled point is uniform over seeds: 20 bins x 20000 seeds per (sequence, index, dim),
     * Pearson chi-square with false alarm FALSE_ALARM each (24 checks). */
    const seq_fn fn[2] = {pn_sobol_owen, pn_halton};
    const uint64_t idx[] = {0, 1, 5, 100};
    const int dims[3] = {0, 3, 10}; /* bases 2 / 7 / 31 (Sobol: dimensions 0, 3, 10) */
    enum { BINS = 20, SEEDS = 20000 };
    for (int f = 0; f < 2; ++f)
        for (int a = 0; a < 4; ++a)
            for (int d = 0; d < 3; ++d) {
                int cnt[BINS] = {0};
                for (int s = 0; s < SEEDS; ++s) {
                    double v = fn[f](idx[a], dims[d], pn_rng_key(21, (uint64_t)s, 0));
                    assert_true(v >= 0.0 && v < 1.0);
                    cnt[(int)(v * BINS)]++;
                }
                double e = (double)SEEDS / BINS, x2 = 0.0;
                for (int i = 0; i < BINS; ++i) x2 += (cnt[i] - e) * (cnt[i] - e) / e;
                double p = pn_chi2_sf(x2, BINS - 1);
                if (p < FALSE_ALARM)
                    fail_msg("%s index %d dim %d: chi2 %.1f p %.3g", f ? "halton" : "sobol", (int)idx[a], dims[d], x2, p);
            }
}

static int common_leading_bits(uint32_t a, uint32_t b) { return a == b ? 32 : __builtin_clz(a ^ b); }

static void test_owen_scramble_nested(void **state) {
    (void)state;
    /* Nested: two fractions whose first k binary digits agree map to fractions whose first k
     * digits agree, and a bijection on each subtree means the (k+1)-th digit still differs. */
    pn_rng r = pn_rng_make(pn_rng_key(4, 4, 4));
    for (int i = 0; i < 200000; ++i) {
        uint32_t a = (uint32_t)pn_rng_next_bits(&r);
        int k = (int)(pn_rng_next_bits(&r) % 32);
        uint32_t flip = 0x80000000u >> k; /* differ first at digit k */
        uint32_t low = k < 31 ? (uint32_t)pn_rng_next_bits(&r) & (flip - 1) : 0;
        uint32_t b = (a ^ flip) ^ low;
        uint32_t seed = (uint32_t)pn_rng_next_bits(&r);
        int ka = common_leading_bits(pn_owen_scramble_u32(a, seed), pn_owen_scramble_u32(b, seed));
        if (ka != k) fail_msg("scramble(%08x), scramble(%08x): %d common leading bits, expected %d", a, b, ka, k);
    }
}

static void test_padded_pairs_decorrelated(void **state) {
    (void)state;
    /* Two 2D pairs of one pixel: with independent scrambles only, the first digits of their x
     * coordinates would be tied together (both are the first index bit flipped by a constant),
     * so the 2x2 table of (x1 < 1/2, x2 < 1/2) would read 512/0/0/512. With the index shuffle the
     * pairing is random: each cell ~ 256 +- 8 (hypergeometric); the bound 6 sd has false alarm
     * ~2e-9 per table. */
    enum { N = 1024 };
    for (int kind = 0; kind < 2; ++kind)
        for (int px = 0; px < 4; ++px) {
            uint64_t k1 = pn_rng_key(5, (uint64_t)px, 1), k2 = pn_rng_key(5, (uint64_t)px, 2);
            int cnt[2][2] = {{0, 0}, {0, 0}};
            for (int i = 0; i < N; ++i) {
                pn_vec2 a = kind ? pn_halton_2d(i, N, k1) : pn_sobol_2d(i, N, k1);
                pn_vec2 b = kind ? pn_halton_2d(i, N, k2) : pn_sobol_2d(i, N, k2);
                cnt[a.x < 0.5][b.x < 0.5]++;
            }
            for (int i = 0; i < 2; ++i)
                for (int j = 0; j < 2; ++j)
                    if (abs(cnt[i][j] - N / 4) > 48)
                        fail_msg("%s pixel %d: cell (%d,%d) holds %d of %d", kind ? "halton" : "sobol", px, i, j, cnt[i][j], N);
        }
    /* Power: the same check without the shuffle (count = 0) fails for Sobol. */
    uint64_t k1 = pn_rng_key(5, 0, 1), k2 = pn_rng_key(5, 0, 2);
    int agree = 0;
    for (int i = 0; i < N; ++i) agree += (pn_sobol_2d(i, 0, k1).x < 0.5) == (pn_sobol_2d(i, 0, k2).x < 0.5);
    assert_true(agree == 0 || agree == N);
}

/* f(x, y) = x exp(x y), integral over the unit square = e - 2. */
static double smooth_f(double x, double y) { return x * exp(x * y); }

static double rmse(int kind, int n, int reps) {
    const double exact = exp(1.0) - 2.0;
    double s2 = 0.0;
    for (int r = 0; r < reps; ++r) {
        uint64_t key = pn_rng_key(31, (uint64_t)r, (uint64_t)kind);
        pn_rng g = pn_rng_make(key);
        double sum = 0.0;
        for (int i = 0; i < n; ++i) {
            pn_vec2 p = kind == 0 ? pn_v2(pn_rng_next(&g), pn_rng_next(&g))
                      : kind == 1 ? pn_halton_2d(i, n, key) : pn_sobol_2d(i, n, key);
            sum += smooth_f(p.x, p.y);
        }
        double e = sum / n - exact;
        s2 += e * e;
    }
    return sqrt(s2 / reps);
}

static void test_convergence_faster_than_random(void **state) {
    (void)state;
    /* RMSE over 64 independent scrambles at n = 16 and 1024: independent points fall as n^-0.5
     * (slope estimate +-0.05 from 64 replicates); scrambled Sobol (Owen: variance O(n^-3), RMSE
     * slope -1.5 for smooth f) and scrambled Halton (about -1) must fall markedly faster.
     * Measured slopes: random -0.51, Halton -0.98, Sobol -1.38 (printed). */
    const int reps = 64, n0 = 16, n1 = 1024;
    double sl[3], e1[3];
    for (int k = 0; k < 3; ++k) {
        double e0 = rmse(k, n0, reps);
        e1[k] = rmse(k, n1, reps);
        sl[k] = log(e1[k] / e0) / log((double)n1 / n0);
    }
    printf("RMSE slopes: independent %.3f, halton %.3f, sobol %.3f; RMSE at %d: %.3g %.3g %.3g\n", sl[0], sl[1],
           sl[2], n1, e1[0], e1[1], e1[2]);
    assert_true(sl[0] > -0.65 && sl[0] < -0.35);
    assert_true(sl[1] < -0.8);
    assert_true(sl[2] < -1.2);
    assert_true(e1[1] < e1[0] / 5.0);
    assert_true(e1[2] < e1[0] / 10.0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_radical_inverse_known),
        cmocka_unit_test(test_primes),
        cmocka_unit_test(test_sobol_known),
        cmocka_unit_test(test_sobol_owen_nets),
        cmocka_unit_test(test_halton_stratification),
        cmocka_unit_test(test_determinism),
        cmocka_unit_test(test_permutation_bijective),
        cmocka_unit_test(test_permutation_uniform),
        cmocka_unit_test(test_permutation_large_uniform),
        cmocka_unit_test(test_scramble_marginals_uniform),
        cmocka_unit_test(test_owen_scramble_nested),
        cmocka_unit_test(test_padded_pairs_decorrelated),
        cmocka_unit_test(test_convergence_faster_than_random),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
