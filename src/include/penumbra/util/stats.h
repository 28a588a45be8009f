/* stats.h - the statistics the validator's tests and gates rest on.
 *
 * Welford accumulators (mean and variance in one pass, mergeable across threads), the normal
 * distribution (cdf, survival, quantile), the chi-square survival function through the
 * regularised incomplete gamma function, and Sidak corrections for families of tests.
 * Everything is implemented here (no GSL: it is GPL-3); the accuracy goals are stated per
 * function and checked in tests/unit/test_stats.c against values computed with SciPy. */
#ifndef PN_STATS_H
#define PN_STATS_H

#include <stdint.h>

/* ---- Welford (1962) running mean / variance; merge by Chan, Golub & LeVeque (1979) ---- */
typedef struct pn_welford {
    uint64_t n;
    double mean;
    double m2; /* sum of squared deviations from the mean */
} pn_welford;

static inline void pn_welford_init(pn_welford *w) { w->n = 0; w->mean = 0.0; w->m2 = 0.0; }

static inline void pn_welford_add(pn_welford *w, double x) {
    w->n += 1;
    double d = x - w->mean;
    w->mean += d / (double)w->n;
    w->m2 += d * (x - w->mean);
}

/* a := a and b together (b unchanged): the same result as one accumulator fed both streams, up
 * to rounding, whatever the split - so per-thread accumulators can be combined in any order. */
void pn_welford_merge(pn_welford *a, const pn_welford *b);
static inline double pn_welford_mean(const pn_welford *w) { return w->mean; }
/* Unbiased sample variance s^2 (denominator n - 1); 0 for n < 2. */
double pn_welford_variance(const pn_welford *w);
/* Variance of the mean, s^2 / n: the squared standard error; 0 for n < 2. */
double pn_welford_var_mean(const pn_welford *w);

/* ---- standard normal ---- */
double pn_normal_pdf(double z);
double pn_normal_cdf(double z); /* Phi(z), via erfc: full relative precision in both tails */
double pn_normal_sf(double z);  /* 1 - Phi(z) = Phi(-z), without cancellation */
/* Phi^-1(p) for p in (0,1); -inf / +inf at 0 / 1, NaN outside. Relative error ~1e-15. */
double pn_normal_quantile(double p);
/* The z with sf(z) = q, q in (0,1): use this rather than quantile(1 - q) for tiny q. */
double pn_normal_isf(double q);

/* ---- gamma and chi-square ---- */
/* Regularised lower / upper incomplete gamma P(a, x), Q(a, x) = 1 - P, a > 0, x >= 0: series
 * for x < a + 1, Lentz's continued fraction otherwise (Numerical Recipes 3rd ed. 6.2), each
 * used where it converges fast and where its own result (not 1 minus it) is the small one;
 * the prefactor x^a e^-x / Gamma(a) avoids cancellation for large a (see stats.c). Relative
 * accuracy better than 1e-12 (measured ~1e-15 near the peak for a up to 5e4, ~1e-14 in far
 * tails, against SciPy). NaN for invalid arguments. */
double pn_gamma_p(double a, double x);
double pn_gamma_q(double a, double x);
/* P(X > x) for X ~ chi^2 with dof degrees of freedom: Q(dof/2, x/2); 1 for x <= 0. */
double pn_chi2_sf(double x, double dof);
double pn_chi2_cdf(double x, double dof);

/* ---- Sidak correction for m independent tests at family-wise false-alarm rate alpha ---- */
/* Per-test alpha 1 - (1 - alpha)^(1/m), computed without cancellation. */
double pn_sidak_alpha(double family_alpha, int m);
/* Threshold z* for a two-sided max-|z| test over m z-scores: P(max |Z_i| > z*) = alpha.
 * z*(0.01, 768) = 4.36, z*(0.01, 4096) = 4.71. */
double pn_sidak_z(double family_alpha, int m);

#endif
