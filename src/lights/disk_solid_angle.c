/* disk_solid_angle.c - the closed-form solid angle of a disk and its elliptic cone, via Carlson's
 * integrals (see disk_solid_angle.h). */
#include "penumbra/lights/disk_solid_angle.h"

#include <math.h>

/* R_C(1, y) with y = 1 + e > 0, both given (each computed where it is accurate): the Taylor
 * series 1 - e/3 + e^2/5 - ... near e = 0 where the closed forms cancel; atan(sqrt e)/sqrt e for
 * e > 0; for e < 0, atanh(s)/s with s = sqrt(-e) written as log((1 + s) / sqrt(y)) / s, which
 * stays exact as y -> 0 (1 - s = y / (1 + s) would cancel). */
static double rc1(double e, double y) {
    if (fabs(e) < 1e-3) {
        /* Terms to e^5: the next is below 1e-18 relative. */
        return 1.0 + e * (-1.0 / 3.0 + e * (1.0 / 5.0 + e * (-1.0 / 7.0 + e * (1.0 / 9.0 + e * (-1.0 / 11.0)))));
    }
    if (e > 0.0) {
        double s = sqrt(e);
        return atan(s) / s;
    }
    double s = sqrt(-e);
    return log((1.0 + s) / sqrt(y)) / s;
}

double pn_carlson_rc(double x, double y) {
    if (!(x >= 0.0 && y > 0.0)) return NAN;
    if (x == 0.0) return 0.5 * PN_PI / sqrt(y);
    /* Homogeneous of degree -1/2: R_C(x, y) = R_C(1, y/x) / sqrt(x). */
    return rc1((y - x) / x, y / x) / sqrt(x);
}

double pn_carlson_rj(double x, double y, double z, double p) {
    if (!(x >= 0.0 && y >= 0.0 && z >= 0.0 && p > 0.0)) return NAN;
    if ((x == 0.0) + (y == 0.0) + (z == 0.0) > 1) return NAN;
    if (!isfinite(x + y + z + p)) return NAN;
    /* Carlson 1995, algorithm for R_J (section 2): duplicate until the arguments agree to the
     * tolerance r = 1e-16, then a fifth-order Taylor expansion about their mean. */
    const double tol = 1e-16;
    double A0 = (x + y + z + 2.0 * p) / 5.0, A = A0;
    double delta = (p - x) * (p - y) * (p - z);
    double Q = pow(0.25 * tol, -1.0 / 6.0) *
               fmax(fmax(fabs(A0 - x), fabs(A0 - y)), fmax(fabs(A0 - z), fabs(A0 - p)));
    double xm = x, ym = y, zm = z, pm = p, f = 1.0, sum = 0.0;
    for (int m = 0; m < 100 && !(f * Q < fabs(A)); ++m) {
        double sx = sqrt(xm), sy = sqrt(ym), sz = sqrt(zm), sp = sqrt(pm);
        double lam = sx * sy + sx * sz + sy * sz;
        double d = (sp + sx) * (sp + sy) * (sp + sz);
        /* R_C(1, 1 + e), e = 4^-3m delta / d^2. As delta_m = prod (p_m - x_i,m) = prod (sp -
         * s_i)(sp + s_i), 1 + e = 2 sp (p_m + lam) / d exactly: no cancellation as e -> -1. */
        double e = f * f * f * delta / (d * d);
        sum += f * rc1(e, 2.0 * sp * (pm + lam) / d) / d;
        A = 0.25 * (A + lam);
        xm = 0.25 * (xm + lam);
        ym = 0.25 * (ym + lam);
        zm = 0.25 * (zm + lam);
        pm = 0.25 * (pm + lam);
        f *= 0.25;
    }
    double X = (A0 - x) * f / A, Y = (A0 - y) * f / A, Z = (A0 - z) * f / A;
    double P = -0.5 * (X + Y + Z);
    double E2 = X * Y + X * Z + Y * Z - 3.0 * P * P;
    double E3 = X * Y * Z + 2.0 * E2 * P + 4.0 * P * P * P;
    double E4 = (2.0 * X * Y * Z + E2 * P + 3.0 * P * P * P) * P;
    double E5 = X * Y * Z * P * P;
    double series = 1.0 - 3.0 * E2 / 14.0 + E3 / 6.0 + 9.0 * E2 * E2 / 88.0 - 3.0 * E4 / 22.0 -
                    9.0 * E2 * E3 / 52.0 + 3.0 * E5 / 26.0;
    return f * series / (A * sqrt(A)) + 6.0 * sum;
}

double pn_elliptic_cone_solid_angle(double a1, double a2) {
    if (!(a1 > 0.0 && a2 > 0.0)) return 0.0;
    double alpha = 1.0 + a1 * a1, beta = 1.0 + a2 * a2;
    return 4.0 * a1 * a2 / (3.0 * alpha * sqrt(alpha)) * pn_carlson_rj(0.0, 1.0, beta / alpha, 1.0 / alpha);
}

bool pn_disk_cone_init(pn_disk_cone *k, pn_vec3 x, pn_vec3 c, pn_vec3 n, double r) {
    if (!(r > 0.0)) return false;
    n = pn_normalize(n);
    pn_vec3 d = pn_sub(x, c);
    double h = pn_dot(d, n);
    if (h < 0.0) {
        n = pn_neg(n);
        h = -h;
    }
    if (!(h > 0.0)) return false;
    pn_vec3 dpar = pn_madd(d, n, -h);
    double x0 = pn_length(dpar);
    pn_vec3 ux, uy;
    if (x0 > 0.0) {
        ux = pn_scale(dpar, 1.0 / x0);
        uy = pn_cross(n, ux);
    } else {
        pn_basis(n, &ux, &uy);
    }
    /* Eigenvalues of [[h^2, -x0 h], [-x0 h, x0^2 - r^2]]: lp lm = -h^2 r^2, lp + lm = tr. */
    double tr = h * h + x0 * x0 - r * r, hr = h * r;
    double disc = hypot(0.5 * tr, hr);
    double lp, lm;
    if (tr > 0.0) {
        lp = 0.5 * tr + disc;
        lm = -(hr / lp) * hr;
    } else {
        lm = 0.5 * tr - disc;
        lp = -(hr / lm) * hr;
    }
    k->h = h;
    k->a1 = sqrt(-lm / lp);
    k->a2 = sqrt(-lm) / h;
    /* Eigenvector of lm in (ux, n): (x0 h, h^2 - lm); pointing at the disk, i.e. negated. */
    double vx = x0 * h, vz = h * h - lm, vl = hypot(vx, vz);
    k->axis = pn_scale(pn_add(pn_scale(ux, vx), pn_scale(n, vz)), -1.0 / vl);
    k->e1 = pn_scale(pn_sub(pn_scale(ux, vz), pn_scale(n, vx)), 1.0 / vl);
    k->e2 = uy;
    k->omega = pn_elliptic_cone_solid_angle(k->a1, k->a2);
    return k->omega > 0.0;
}

double pn_disk_solid_angle(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r) {
    pn_disk_cone k;
    return pn_disk_cone_init(&k, x, c, n, r) ? k.omega : 0.0;
}
