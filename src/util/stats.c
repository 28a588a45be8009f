/* stats.c - Welford accumulators and the statistical tests and quantiles the gates rest on (see
 * stats.h). */
#include "penumbra/util/stats.h"

#include <float.h>
#include <math.h>

#define PN_STATS_PI 3.14159265358979323846

void pn_welford_merge(pn_welford *a, const pn_welford *b) {
    if (b->n == 0) return;
    if (a->n == 0) {
        *a = *b;
        return;
    }
    double na = (double)a->n, nb = (double)b->n, n = na + nb;
    double d = b->mean - a->mean;
    a->mean += d * (nb / n);
    a->m2 += b->m2 + d * d * (na * nb / n);
    a->n += b->n;
}

double pn_welford_variance(const pn_welford *w) {
    return w->n < 2 ? 0.0 : w->m2 / (double)(w->n - 1);
}

double pn_welford_var_mean(const pn_welford *w) {
    return w->n < 2 ? 0.0 : pn_welford_variance(w) / (double)w->n;
}

/* ---- normal ---- */

#define PN_SQRT1_2 0.70710678118654752440
#define PN_INV_SQRT_2PI 0.39894228040143267794

double pn_normal_pdf(double z) { return PN_INV_SQRT_2PI * exp(-0.5 * z * z); }
double pn_normal_cdf(double z) { return 0.5 * erfc(-z * PN_SQRT1_2); }
double pn_normal_sf(double z) { return 0.5 * erfc(z * PN_SQRT1_2); }

/* Start from Abramowitz & Stegun 26.2.23 (|error| < 4.5e-4), then Newton steps on
 * log sf(z) = log q: log sf is smooth and concave, so Newton converges fast from either side,
 * and working with logs keeps the far tail (q ~ 1e-300) as well conditioned as the centre. */
double pn_normal_isf(double q) {
    if (!(q >= 0.0 && q <= 1.0)) return NAN;
    if (q == 0.0) return INFINITY;
    if (q == 1.0) return -INFINITY;
    if (q > 0.5) return -pn_normal_isf(1.0 - q);
    if (q == 0.5) return 0.0;
    double t = sqrt(-2.0 * log(q));
    double z = t - (2.515517 + t * (0.802853 + t * 0.010328)) /
                       (1.0 + t * (1.432788 + t * (0.189269 + t * 0.001308)));
    double lq = log(q);
    for (int i = 0; i < 50; ++i) {
        double sf = pn_normal_sf(z);
        double step = (log(sf) - lq) * sf / pn_normal_pdf(z);
        z += step;
        if (fabs(step) <= 4.0 * DBL_EPSILON * fmax(1.0, fabs(z))) break;
    }
    return z;
}

double pn_normal_quantile(double p) {
    if (!(p >= 0.0 && p <= 1.0)) return NAN;
    return -pn_normal_isf(p); /* Phi^-1(p) = -isf(p) by symmetry, exact in both tails */
}

/* ---- incomplete gamma ---- */

/* lgamma(a) minus its Stirling approximation (a - 1/2) log a - a + log(2 pi)/2. */
static double stirling_error(double a) {
    if (a < 15.0) return lgamma(a) - ((a - 0.5) * log(a) - a + 0.5 * log(2.0 * PN_STATS_PI));
    double r = 1.0 / a, r2 = r * r; /* asymptotic series; next term < 3e-16 at a = 15 */
    return r * (1.0 / 12 - r2 * (1.0 / 360 - r2 * (1.0 / 1260 - r2 * (1.0 / 1680 - r2 / 1188))));
}

/* log(1 + e) - e, accurate also for small e (where it is ~ -e^2/2). */
static double log1p_minus(double e) {
    if (fabs(e) > 0.1) return log1p(e) - e;
    double term = e, sum = 0.0;
    for (int k = 2; k < 40; ++k) {
        term *= -e;
        sum += term / k;
        if (fabs(term) < DBL_EPSILON * fabs(sum)) break;
    }
    return sum;
}

/* exp(-x) x^a / Gamma(a): the common prefactor of both expansions. Written for large a as
 * sqrt(a / 2 pi) exp(a (log(1+e) - e) - stirling_error(a)) with e = (x - a) / a, so that the
 * terms of size a log x that cancel in the plain formula are never formed: relative accuracy
 * stays ~1e-15 near the peak x ~ a even for a ~ 1e5 (the plain formula loses a x 1e-16). */
static double gamma_prefactor(double a, double x) {
    if (a < 15.0) return exp(a * log(x) - x - lgamma(a));
    double e = (x - a) / a;
    return sqrt(a / (2.0 * PN_STATS_PI)) * exp(a * log1p_minus(e) - stirling_error(a));
}

/* P(a, x) by the series sum x^n / (a (a+1) ... (a+n)), for x < a + 1. */
static double gamma_p_series(double a, double x) {
    double ap = a, del = 1.0 / a, sum = del;
    for (int n = 0; n < 1000000; ++n) {
        ap += 1.0;
        del *= x / ap;
        sum += del;
        if (fabs(del) < fabs(sum) * DBL_EPSILON) break;
    }
    return sum * gamma_prefactor(a, x);
}

/* Q(a, x) by the continued fraction (modified Lentz), for x >= a + 1. */
static double gamma_q_cfrac(double a, double x) {
    const double tiny = DBL_MIN / DBL_EPSILON;
    double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
    for (int i = 1; i < 1000000; ++i) {
        double an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if (fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1.0 / d;
        double del = d * c;
        h *= del;
        if (fabs(del - 1.0) < DBL_EPSILON) break;
    }
    return gamma_prefactor(a, x) * h;
}

double pn_gamma_p(double a, double x) {
    if (!(a > 0.0) || !(x >= 0.0)) return NAN;
    if (x == 0.0) return 0.0;
    if (isinf(x)) return 1.0;
    return x < a + 1.0 ? gamma_p_series(a, x) : 1.0 - gamma_q_cfrac(a, x);
}

double pn_gamma_q(double a, double x) {
    if (!(a > 0.0) || !(x >= 0.0)) return NAN;
    if (x == 0.0) return 1.0;
    if (isinf(x)) return 0.0;
    return x < a + 1.0 ? 1.0 - gamma_p_series(a, x) : gamma_q_cfrac(a, x);
}

double pn_chi2_sf(double x, double dof) {
    if (isnan(x)) return NAN;
    return x <= 0.0 ? 1.0 : pn_gamma_q(0.5 * dof, 0.5 * x);
}

double pn_chi2_cdf(double x, double dof) {
    if (isnan(x)) return NAN;
    return x <= 0.0 ? 0.0 : pn_gamma_p(0.5 * dof, 0.5 * x);
}

/* ---- Sidak ---- */

double pn_sidak_alpha(double family_alpha, int m) {
    if (m < 1) m = 1;
    return -expm1(log1p(-family_alpha) / m);
}

double pn_sidak_z(double family_alpha, int m) {
    return pn_normal_isf(0.5 * pn_sidak_alpha(family_alpha, m));
}
