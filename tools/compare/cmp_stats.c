/* cmp_stats.c - Student t tails through the regularised incomplete beta function.
 *
 * Tails are computed directly rather than as 1 - cdf: the gates live at per-test alphas of
 * 1e-6..1e-9, where 1 - cdf has no digits left. */
#include "cmp_stats.h"

#include "penumbra/util/stats.h"

#include <float.h>
#include <math.h>

/* Continued fraction of the incomplete beta function (modified Lentz). */
static double beta_cf(double a, double b, double x)
{
    const double tiny = DBL_MIN / DBL_EPSILON;
    double qab = a + b, qap = a + 1.0, qam = a - 1.0;
    double c = 1.0, d = 1.0 - qab * x / qap;
    if (fabs(d) < tiny) d = tiny;
    d = 1.0 / d;
    double h = d;
    for (int m = 1; m < 1000000; m++) {
        int m2 = 2 * m;
        double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if (fabs(d) < tiny) d = tiny;
        c = 1.0 + aa / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1.0 / d;
        h *= d * c;
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if (fabs(d) < tiny) d = tiny;
        c = 1.0 + aa / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1.0 / d;
        double delta = d * c;
        h *= delta;
        if (fabs(delta - 1.0) < 1e-16) break;
    }
    return h;
}

/* Regularised incomplete beta I_x(a,b). */
static double beta_inc(double a, double b, double x)
{
    if (x <= 0.0) return 0.0;
    if (x >= 1.0) return 1.0;
    double lfront = lgamma(a + b) - lgamma(a) - lgamma(b) + a * log(x) + b * log1p(-x);
    if (x < (a + 1.0) / (a + b + 2.0)) return exp(lfront) * beta_cf(a, b, x) / a;
    return 1.0 - exp(lfront) * beta_cf(b, a, 1.0 - x) / b;
}

double pn_cmp_t_two_sided_p(double t, double nu)
{
    if (!(nu > 0.0)) return NAN;
    if (isinf(t)) return 0.0;
    /* I_x(nu/2, 1/2) with x = nu / (nu + t^2); for small t use the complement form so the
     * p near 1 keeps its digits. */
    double t2 = t * t, x = nu / (nu + t2);
    if (x > 0.5) return 1.0 - beta_inc(0.5, 0.5 * nu, t2 / (nu + t2));
    return beta_inc(0.5 * nu, 0.5, x);
}

double pn_cmp_t_to_z(double t, double nu)
{
    if (t == 0.0) return 0.0;
    if (isinf(nu)) return t;
    double p = pn_cmp_t_two_sided_p(t, nu);
    double z = (p <= 0.0) ? INFINITY : pn_normal_isf(0.5 * p);
    return (t < 0.0) ? -z : z;
}
