/* spherical_triangle.c - the solid angle of a triangle and uniform solid-angle sampling of it (see
 * spherical_triangle.h). */
#include "penumbra/lights/spherical_triangle.h"

#include <math.h>

double pn_vos_solid_angle(pn_vec3 A, pn_vec3 B, pn_vec3 C, double abs_det) {
    double la = pn_length(A), lb = pn_length(B), lc = pn_length(C);
    if (abs_det < 0.0) abs_det = fabs(pn_dot(A, pn_cross(B, C)));
    double den = la * lb * lc + pn_dot(A, B) * lc + pn_dot(A, C) * lb + pn_dot(B, C) * la;
    /* atan2 in (0, pi]: Omega = 2 atan2 covers (0, 2 pi], also when den < 0 (Omega > pi). */
    return 2.0 * atan2(abs_det, den);
}

/* c with its component along unit a removed, normalised; computed from (c - a) so that a short
 * arc keeps its direction. */
static pn_vec3 perp_to(pn_vec3 c, pn_vec3 a) {
    pn_vec3 d = pn_sub(c, a);
    pn_vec3 p = pn_madd(d, a, -pn_dot(d, a));
    double l = pn_length(p);
    return l > 0.0 ? pn_scale(p, 1.0 / l) : pn_v3(0.0, 0.0, 0.0);
}

bool pn_sph_tri_init(pn_sph_tri *t, pn_vec3 A, pn_vec3 B, pn_vec3 C, double abs_det) {
    double la = pn_length(A), lb = pn_length(B), lc = pn_length(C);
    if (!(la > 0.0 && lb > 0.0 && lc > 0.0)) return false;
    if (abs_det < 0.0) abs_det = fabs(pn_dot(A, pn_cross(B, C)));
    t->area = pn_vos_solid_angle(A, B, C, abs_det);
    if (!(t->area > 0.0)) return false;
    t->a = pn_scale(A, 1.0 / la);
    t->b = pn_scale(B, 1.0 / lb);
    t->c = pn_scale(C, 1.0 / lc);
    t->c_perp = perp_to(t->c, t->a);
    double sin_ac = pn_length(pn_cross(t->a, t->c));
    if (!(pn_length2(t->c_perp) > 0.0 && sin_ac > 0.0)) return false;
    /* a . (b x c_perp) = det(a, b, c) / sin(arc ac), with det(a, b, c) = |det| / (la lb lc). */
    t->k = abs_det / (la * lb * lc) / sin_ac;
    t->one_plus_ab = 0.5 * pn_length2(pn_add(t->a, t->b));
    t->b_cperp = pn_dot(t->b, t->c_perp);
    t->half_arc_ac = atan2(pn_length(pn_sub(t->c, t->a)), pn_length(pn_add(t->c, t->a)));
    return t->k > 0.0;
}

pn_vec3 pn_sph_tri_sample(const pn_sph_tri *t, pn_vec2 u) {
    /* c' at arc length phi from a, where the sub-triangle (a, b, c') has area A' = u0 Omega
     * (the solution of the Van Oosterom-Strackee relation, see the header). */
    double h = 0.5 * u.x * t->area, sh = sin(h), ch = cos(h);
    double half_phi = atan2(sh * t->one_plus_ab, ch * t->k - sh * t->b_cperp);
    if (!(half_phi >= 0.0)) half_phi = 0.0;
    if (half_phi > t->half_arc_ac) half_phi = t->half_arc_ac;
    double sp = sin(half_phi), cp_ = cos(half_phi);
    pn_vec3 cp = pn_add(pn_scale(t->a, 1.0 - 2.0 * sp * sp), pn_scale(t->c_perp, 2.0 * sp * cp_));

    /* Uniform in 1 - cos along the arc from b towards c'. */
    pn_vec3 d = pn_sub(cp, t->b);
    double x = u.y * 0.5 * pn_length2(d); /* 1 - cos(theta) */
    pn_vec3 perp = pn_madd(d, t->b, -pn_dot(d, t->b));
    double lp = pn_length(perp);
    if (!(lp > 0.0)) return t->b;
    double sin_t = sqrt(fmax(0.0, x * (2.0 - x)));
    pn_vec3 w = pn_add(pn_scale(t->b, 1.0 - x), pn_scale(perp, sin_t / lp));
    return pn_normalize(w);
}

pn_vec2 pn_sph_tri_invert_at(const pn_sph_tri *t, pn_vec3 w, pn_vec3 cp, double sub_area) {
    double u0 = sub_area / t->area;
    double dc = pn_length2(pn_sub(cp, t->b));
    double u1 = dc > 0.0 ? pn_length2(pn_sub(w, t->b)) / dc : 0.0;
    return pn_v2(fmin(fmax(u0, 0.0), 1.0), fmin(fmax(u1, 0.0), 1.0));
}

pn_vec2 pn_sph_tri_invert(const pn_sph_tri *t, pn_vec3 w) {
    pn_vec3 bw = pn_cross(t->b, w);
    if (!(pn_length2(bw) > 0.0)) return pn_v2(0.0, 0.0); /* w = b: u1 = 0, any u0 */
    pn_vec3 cp = pn_cross(bw, pn_cross(t->a, t->c));
    double l = pn_length(cp);
    if (!(l > 0.0)) return pn_v2(0.0, 0.0);
    cp = pn_scale(cp, 1.0 / l);
    if (pn_dot(cp, pn_add(t->a, t->c)) < 0.0) cp = pn_neg(cp);
    return pn_sph_tri_invert_at(t, w, cp, pn_vos_solid_angle(t->a, t->b, cp, -1.0));
}
