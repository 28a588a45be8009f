/* spherical_rect.c - uniform solid-angle sampling of rectangles and its inverse (see
 * spherical_rect.h). */
#include "penumbra/lights/spherical_rect.h"

#include <math.h>

#include "penumbra/lights/spherical_triangle.h"

bool pn_sph_rect_init(pn_sph_rect *r, pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2) {
    double exl = pn_length(e1), eyl = pn_length(e2);
    if (!(exl > 0.0 && eyl > 0.0)) return false;
    r->x = x;
    r->o = o;
    r->e1 = e1;
    r->e2 = e2;
    r->ex = pn_scale(e1, 1.0 / exl);
    r->ey = pn_scale(e2, 1.0 / eyl);
    r->ez = pn_normalize(pn_cross(r->ex, r->ey));
    pn_vec3 d = pn_sub(o, x);
    r->z0 = pn_dot(d, r->ez);
    if (r->z0 > 0.0) {
        r->ez = pn_neg(r->ez);
        r->z0 = -r->z0;
    }
    if (!(r->z0 < 0.0)) return false;
    r->x0 = pn_dot(d, r->ex);
    r->y0 = pn_dot(d, r->ey);
    r->x1 = r->x0 + exl;
    r->y1 = r->y0 + eyl;
    double z0 = r->z0, az = fabs(z0);
    r->b0 = -r->y0 / sqrt(z0 * z0 + r->y0 * r->y0); /* n0 = (0, z0, -y0) / |.| */
    r->b1 = r->y1 / sqrt(z0 * z0 + r->y1 * r->y1);  /* n2 = (0, -z0, y1) / |.| */
    /* Interior angles at v01 and v00 (between -n2, n3 and between -n3, n0): |(-n2) x n3| =
     * |z0| |v01| and (-n2) . n3 = x0 y1 for the unnormalised normals, likewise for g3. */
    double l00 = sqrt(r->x0 * r->x0 + r->y0 * r->y0 + z0 * z0);
    double l01 = sqrt(r->x0 * r->x0 + r->y1 * r->y1 + z0 * z0);
    double g2 = atan2(az * l01, r->x0 * r->y1);
    double g3 = atan2(az * l00, -r->x0 * r->y0);
    r->k = 2.0 * PN_PI - g2 - g3;
    r->area = pn_sph_rect_strip_solid_angle(r, r->x1);
    return r->area > 0.0;
}

/* Solid angle of the rectangle [0, a] x [0, b] at distance h with a corner at the foot of the
 * viewpoint: atan2(a b, h sqrt(h^2 + a^2 + b^2)). */
static inline double corner(double a, double b, double h) {
    return atan2(a * b, h * sqrt(h * h + a * a + b * b));
}

double pn_sph_rect_strip_solid_angle(const pn_sph_rect *r, double xa) {
    double w = xa - r->x0, h = r->y1 - r->y0;
    if (!(w > 0.0)) return 0.0;
    if (r->x0 < 0.0 && xa > 0.0 && r->y0 < 0.0 && r->y1 > 0.0) {
        /* The foot of x lies inside: four corner rectangles, all positive. Van Oosterom-Strackee
         * would cancel here when x is near the plane (each half then nearly a hemisphere). */
        double z = fabs(r->z0);
        return corner(-r->x0, -r->y0, z) + corner(xa, -r->y0, z) + corner(-r->x0, r->y1, z) + corner(xa, r->y1, z);
    }
    double det = fabs(r->z0) * w * h; /* exact |det| of either half */
    pn_vec3 p00 = pn_v3(r->x0, r->y0, r->z0), pa0 = pn_v3(xa, r->y0, r->z0);
    pn_vec3 pa1 = pn_v3(xa, r->y1, r->z0), p01 = pn_v3(r->x0, r->y1, r->z0);
    return pn_vos_solid_angle(p00, pa0, pa1, det) + pn_vos_solid_angle(p00, pa1, p01, det);
}

pn_vec2 pn_sph_rect_sample(const pn_sph_rect *r, pn_vec2 u) {
    double z0 = r->z0;
    /* x: invert the solid angle of the strip [x0, xu] (Urena et al. eq. 8-10). */
    double au = u.x * r->area + r->k, cau = cos(au);
    double num = cau * r->b0 - r->b1;
    double fu = num / sin(au);
    double cu = copysign(1.0, fu) / sqrt(fu * fu + r->b0 * r->b0);
    cu = fmin(fmax(cu, -PN_ONE_MINUS_EPSILON), PN_ONE_MINUS_EPSILON);
    double xu = -(cu * z0) / sqrt(1.0 - cu * cu);
    if (!(xu >= r->x0)) xu = r->x0; /* also NaN */
    if (xu > r->x1) xu = r->x1;
    /* The closed form loses digits when x is near the plane beside the rectangle: au = u0 S + k
     * resolves u0 only to eps |au| / S, cos(au) b0 - b1 cancels (b0, b1 -> +-1) and so may
     * 1 - cu^2 (~1e-8 relative at 1e-4 above the plane). Where that condition estimate exceeds
     * 1e-13, one Newton step on Omega([x0, xu]) = u0 S (derivative: the strip's density
     * |z0| (h1 - h0) / d^2) restores full precision: the error squares. */
    double dd2 = xu * xu + z0 * z0;
    double h0 = r->y0 / sqrt(dd2 + r->y0 * r->y0);
    double h1 = r->y1 / sqrt(dd2 + r->y1 * r->y1);
    double cond = (fabs(au) / r->area + (fabs(cau * r->b0) + fabs(r->b1)) / fabs(num) + 1.0 / (1.0 - cu * cu)) * 0x1p-52;
    double fp = fabs(z0) * (h1 - h0) / dd2;
    if (!(cond <= 1e-13) && fp > 0.0) {
        double xn = xu - (pn_sph_rect_strip_solid_angle(r, xu) - u.x * r->area) / fp;
        if (xn >= r->x0 && xn <= r->x1) {
            xu = xn;
            dd2 = xu * xu + z0 * z0;
            h0 = r->y0 / sqrt(dd2 + r->y0 * r->y0);
            h1 = r->y1 / sqrt(dd2 + r->y1 * r->y1);
        }
    }
    /* y: uniform in h = y / sqrt(d^2 + y^2) along the strip at xu. */
    double dd = sqrt(dd2);
    double hv = h0 + u.y * (h1 - h0), hv2 = hv * hv;
    double yv = hv2 < 1.0 ? hv * dd / sqrt(1.0 - hv2) : (hv > 0.0 ? r->y1 : r->y0);
    if (!(yv >= r->y0)) yv = r->y0;
    if (yv > r->y1) yv = r->y1;
    double s = (xu - r->x0) / (r->x1 - r->x0), t = (yv - r->y0) / (r->y1 - r->y0);
    return pn_v2(fmin(fmax(s, 0.0), 1.0), fmin(fmax(t, 0.0), 1.0));
}

pn_vec2 pn_sph_rect_invert(const pn_sph_rect *r, pn_vec2 st) {
    double xu = r->x0 + st.x * (r->x1 - r->x0);
    double yv = r->y0 + st.y * (r->y1 - r->y0);
    double u0 = pn_sph_rect_strip_solid_angle(r, xu) / r->area;
    double dd2 = xu * xu + r->z0 * r->z0;
    double h0 = r->y0 / sqrt(dd2 + r->y0 * r->y0);
    double h1 = r->y1 / sqrt(dd2 + r->y1 * r->y1);
    double hv = yv / sqrt(dd2 + yv * yv);
    double u1 = (hv - h0) / (h1 - h0);
    return pn_v2(fmin(fmax(u0, 0.0), 1.0), fmin(fmax(u1, 0.0), 1.0));
}
