/* solid_angle.c - sampling, pdf and inverse of lights by the solid angle they subtend (see
 * solid_angle.h). */
#include "penumbra/lights/solid_angle.h"

#include <math.h>
#include <string.h>

/* Each light is first prepared from (x, light) alone: solid angle, branch (none / area fallback /
 * solid angle) and the spherical construction. Sampler, pdf and inverse all read the prepared
 * form, so they can never disagree about which density is in force. */

static int no_sample(pn_sa_sample *res) {
    memset(res, 0, sizeof *res);
    return 0;
}

static int fill(pn_vec3 w, pn_vec3 y, double dist, double pdf, bool fallback, int tries, pn_sa_sample *res) {
    if (!(dist > 0.0) || !(pdf > 0.0) || !isfinite(pdf)) return no_sample(res);
    res->w = w;
    res->y = y;
    res->dist = dist;
    res->pdf = pdf;
    res->used_fallback = fallback;
    res->tries = tries;
    return 1;
}

/* A sampled point y: direction and distance from x. */
static int fill_point(pn_vec3 x, pn_vec3 y, double pdf, bool fallback, int tries, pn_sa_sample *res) {
    pn_vec3 d = pn_sub(y, x);
    double l = pn_length(d);
    if (!(l > 0.0)) return no_sample(res);
    return fill(pn_scale(d, 1.0 / l), y, l, pdf, fallback, tries, res);
}

/* Solid-angle density of uniform area sampling (pdf_area per unit area) at distance `dist`,
 * where the light's normal makes |cos_y| with the direction: pdf_area dist^2 / |cos_y|. */
static inline double area_to_solid_angle(double pdf_area, double dist, double abs_cos_y) {
    return abs_cos_y > 0.0 ? pdf_area * dist * dist / abs_cos_y : 0.0;
}

/* Distance t > 0 along unit w from x to the plane through p with normal n; 0 if none. */
static inline double plane_hit(pn_vec3 x, pn_vec3 w, pn_vec3 p, pn_vec3 n) {
    double den = pn_dot(n, w);
    if (den == 0.0) return 0.0;
    double t = pn_dot(n, pn_sub(p, x)) / den;
    return (t > 0.0 && isfinite(t)) ? t : 0.0;
}

/* The switch to the area fallback for planar lights (see solid_angle.h). */
static inline bool tiny_or_flat(double omega, double h, double extent) {
    return omega < PN_SA_MIN_SOLID_ANGLE || fabs(h) < PN_SA_MIN_REL_HEIGHT * extent;
}

/* Signed distance of x from the plane through p with normal n (any length); NaN-safe 0 test by
 * the caller. */
static inline double plane_height(pn_vec3 x, pn_vec3 p, pn_vec3 n) {
    return pn_dot(n, pn_sub(x, p)) / pn_length(n);
}

/* |cos| between unit w and the normal n of length ln. */
static inline double abs_cos(pn_vec3 n, double ln, pn_vec3 w) { return fabs(pn_dot(n, w)) / ln; }

/* ---- Preparation ---- */

static void init_common(pn_sa_light *L, pn_sa_kind k, pn_vec3 x) {
    memset(L, 0, sizeof *L);
    L->kind = k;
    L->branch = PN_SA_NONE;
    L->x = x;
}

void pn_sa_prepare_triangle(pn_sa_light *L, pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2) {
    init_common(L, PN_SA_TRIANGLE, x);
    L->v[0] = v0;
    L->v[1] = v1;
    L->v[2] = v2;
    L->n = pn_cross(pn_sub(v1, v0), pn_sub(v2, v0));
    double ln = pn_length(L->n);
    L->area = 0.5 * ln;
    if (!(ln > 0.0)) return;
    double h = plane_height(x, v0, L->n);
    if (h == 0.0 || !isfinite(h)) return;
    pn_vec3 A = pn_sub(v0, x), B = pn_sub(v1, x), C = pn_sub(v2, x);
    /* det(A, B, C) = A . ((v1 - v0) x (v2 - v0)): from the exact edges, no cancellation. */
    double det = fabs(pn_dot(L->n, A));
    L->omega = pn_vos_solid_angle(A, B, C, det);
    L->branch = PN_SA_AREA;
    double extent = sqrt(fmax(fmax(pn_length2(pn_sub(v1, v0)), pn_length2(pn_sub(v2, v1))), pn_length2(pn_sub(v0, v2))));
    if (tiny_or_flat(L->omega, h, extent)) return;
    if (pn_sph_tri_init(&L->u.tri, A, B, C, det)) L->branch = PN_SA_SOLID;
}

void pn_sa_prepare_parallelogram(pn_sa_light *L, pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2) {
    init_common(L, PN_SA_PARALLELOGRAM, x);
    L->v[0] = o;
    L->v[1] = e1;
    L->v[2] = e2;
    L->n = pn_cross(e1, e2);
    L->area = pn_length(L->n);
    if (!(L->area > 0.0)) return;
    double h = plane_height(x, o, L->n);
    if (h == 0.0 || !isfinite(h)) return;
    /* Two halves (o, o+e1, o+e1+e2), (o, o+e1+e2, o+e2); |det| = |n . (o - x)| for both. */
    pn_vec3 A = pn_sub(o, x), B = pn_add(A, e1), C = pn_add(B, e2), D = pn_add(A, e2);
    double det = fabs(pn_dot(L->n, A));
    double w0 = pn_vos_solid_angle(A, B, C, det), w1 = pn_vos_solid_angle(A, C, D, det);
    L->omega = w0 + w1;
    L->branch = PN_SA_AREA;
    double extent = sqrt(fmax(pn_length2(pn_add(e1, e2)), pn_length2(pn_sub(e1, e2))));
    if (tiny_or_flat(L->omega, h, extent)) return;
    L->u.para.rect = fabs(pn_dot(e1, e2)) <= PN_SA_RECT_COS_TOL * pn_length(e1) * pn_length(e2);
    if (L->u.para.rect) {
        if (pn_sph_rect_init(&L->u.para.sr, x, o, e1, e2)) {
            L->omega = L->u.para.sr.area; /* corner form when x's foot is inside: more exact */
            L->branch = PN_SA_SOLID;
        }
        return;
    }
    L->u.para.p_first = w0 / L->omega;
    if (pn_sph_tri_init(&L->u.para.st[0], A, B, C, det) && pn_sph_tri_init(&L->u.para.st[1], A, C, D, det))
        L->branch = PN_SA_SOLID;
}

void pn_sa_prepare_disk(pn_sa_light *L, pn_vec3 x, pn_vec3 c, pn_vec3 n, double r) {
    init_common(L, PN_SA_DISK, x);
    double ln = pn_length(n);
    L->v[0] = c;
    L->r = r;
    L->area = PN_PI * r * r;
    if (!(r > 0.0 && ln > 0.0)) return;
    L->v[1] = L->n = pn_scale(n, 1.0 / ln);
    double h = pn_dot(L->n, pn_sub(x, c));
    if (h == 0.0 || !isfinite(h) || !pn_disk_cone_init(&L->u.disk.cone, x, c, L->n, r)) return;
    L->omega = L->u.disk.cone.omega;
    L->branch = PN_SA_AREA;
    if (tiny_or_flat(L->omega, h, 2.0 * r)) return;
    /* The bounding rectangle of the cone's elliptic section at unit distance along its axis. */
    const pn_disk_cone *k = &L->u.disk.cone;
    pn_vec3 corner = pn_add(pn_add(x, k->axis), pn_add(pn_scale(k->e1, -k->a1), pn_scale(k->e2, -k->a2)));
    if (!pn_sph_rect_init(&L->u.disk.box, x, corner, pn_scale(k->e1, 2.0 * k->a1), pn_scale(k->e2, 2.0 * k->a2)))
        return;
    double acc = fmin(1.0, L->omega / L->u.disk.box.area);
    L->u.disk.q = pow(1.0 - acc, PN_SA_DISK_MAX_TRIES);
    L->branch = PN_SA_SOLID;
}

void pn_sa_prepare_sphere(pn_sa_light *L, pn_vec3 x, pn_vec3 c, double r) {
    init_common(L, PN_SA_SPHERE, x);
    L->v[0] = c;
    L->r = r;
    L->area = 4.0 * PN_PI * r * r;
    if (!(r > 0.0)) return;
    pn_vec3 dc = pn_sub(c, x);
    double d = pn_length(dc);
    if (!isfinite(d)) return;
    L->u.sphere.d = d;
    if (d <= r) { /* inside or on the surface: uniform area over the whole sphere */
        L->omega = 4.0 * PN_PI;
        L->branch = PN_SA_AREA;
        return;
    }
    L->u.sphere.axis = pn_scale(dc, 1.0 / d);
    pn_basis(L->u.sphere.axis, &L->u.sphere.t, &L->u.sphere.b);
    double s = r / d;
    L->u.sphere.cone = pn_cone_from_sin2(s * s);
    L->omega = 2.0 * PN_PI * L->u.sphere.cone.one_minus_cos_max;
    L->branch = PN_SA_SOLID;
}

/* ---- Hit tests: distance along w to the light (0 if it misses) ---- */

static double tri_hit(const pn_sa_light *L, pn_vec3 w) {
    /* Inside iff the signed volumes of w with the three edges seen from x share a sign. */
    pn_vec3 a = pn_sub(L->v[0], L->x), b = pn_sub(L->v[1], L->x), c = pn_sub(L->v[2], L->x);
    double s0 = pn_dot(w, pn_cross(a, b)), s1 = pn_dot(w, pn_cross(b, c)), s2 = pn_dot(w, pn_cross(c, a));
    if (!((s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0) || (s0 <= 0.0 && s1 <= 0.0 && s2 <= 0.0))) return 0.0;
    return plane_hit(L->x, w, L->v[0], L->n);
}

/* Also returns the parallelogram coordinates of the hit. */
static double para_hit(const pn_sa_light *L, pn_vec3 w, pn_vec2 *st) {
    double t = plane_hit(L->x, w, L->v[0], L->n);
    if (!(t > 0.0)) return 0.0;
    pn_vec3 q = pn_sub(pn_madd(L->x, w, t), L->v[0]);
    double nn = pn_dot(L->n, L->n);
    double s = pn_dot(pn_cross(q, L->v[2]), L->n) / nn, r = pn_dot(pn_cross(L->v[1], q), L->n) / nn;
    *st = pn_v2(s, r);
    return (s >= 0.0 && s <= 1.0 && r >= 0.0 && r <= 1.0) ? t : 0.0;
}

static double disk_hit(const pn_sa_light *L, pn_vec3 w) {
    double t = plane_hit(L->x, w, L->v[0], L->n);
    if (!(t > 0.0)) return 0.0;
    return pn_length2(pn_sub(pn_madd(L->x, w, t), L->v[0])) <= L->r * L->r ? t : 0.0;
}

/* ---- Densities ---- */

static double disk_area_density(const pn_sa_light *L, pn_vec3 w, double t) {
    return area_to_solid_angle(1.0 / L->area, t, fabs(pn_dot(L->n, w)));
}

/* The capped rejection sampler's exact density: (1 - q) / Omega + q pdf_area. */
static double disk_solid_density(const pn_sa_light *L, pn_vec3 w, double t) {
    double q = L->u.disk.q, d = (1.0 - q) / L->omega;
    return q > 0.0 ? d + q * disk_area_density(L, w, t) : d;
}

/* From inside a sphere: the exit point along w; uniform-area density in solid angle. */
static double sphere_inside_density(const pn_sa_light *L, pn_vec3 w) {
    pn_vec3 oc = pn_sub(L->x, L->v[0]);
    double lo = pn_length(oc), r = L->r;
    double b = pn_dot(oc, w), cc = (lo - r) * (lo + r); /* <= 0 */
    double t = -b + sqrt(fmax(0.0, b * b - cc));
    pn_vec3 y = pn_madd(L->x, w, t);
    return area_to_solid_angle(1.0 / L->area, t, fabs(pn_dot(pn_sub(y, L->v[0]), w)) / r);
}

double pn_sa_light_pdf(const pn_sa_light *L, pn_vec3 w) {
    double t;
    pn_vec2 st;
    switch (L->branch == PN_SA_NONE ? -1 : (int)L->kind) {
    case PN_SA_TRIANGLE:
        if (!((t = tri_hit(L, w)) > 0.0)) return 0.0;
        if (L->branch == PN_SA_SOLID) return 1.0 / L->omega;
        return area_to_solid_angle(1.0 / L->area, t, abs_cos(L->n, 2.0 * L->area, w));
    case PN_SA_PARALLELOGRAM:
        if (!((t = para_hit(L, w, &st)) > 0.0)) return 0.0;
        if (L->branch == PN_SA_SOLID) return 1.0 / L->omega;
        return area_to_solid_angle(1.0 / L->area, t, abs_cos(L->n, L->area, w));
    case PN_SA_DISK:
        if (!((t = disk_hit(L, w)) > 0.0)) return 0.0;
        return L->branch == PN_SA_SOLID ? disk_solid_density(L, w, t) : disk_area_density(L, w, t);
    case PN_SA_SPHERE: {
        if (L->branch == PN_SA_AREA) return sphere_inside_density(L, w);
        pn_vec3 wl = pn_v3(pn_dot(w, L->u.sphere.t), pn_dot(w, L->u.sphere.b), pn_dot(w, L->u.sphere.axis));
        return pn_cone_pdf(&L->u.sphere.cone, wl);
    }
    default:
        return 0.0;
    }
}

/* ---- Sampling ---- */

/* The area fallback: a uniform point on the light, with its exact solid-angle density. */
static int sample_area(const pn_sa_light *L, pn_vec2 u, bool fallback, int tries, pn_sa_sample *res) {
    pn_vec3 y, n;
    switch (L->kind) {
    case PN_SA_TRIANGLE: {
        pn_vec2 b = pn_sample_triangle_heitz(u);
        y = pn_add(pn_add(pn_scale(L->v[0], b.x), pn_scale(L->v[1], b.y)), pn_scale(L->v[2], 1.0 - b.x - b.y));
        n = L->n;
        break;
    }
    case PN_SA_PARALLELOGRAM:
        y = pn_add(L->v[0], pn_add(pn_scale(L->v[1], u.x), pn_scale(L->v[2], u.y)));
        n = L->n;
        break;
    case PN_SA_DISK: {
        pn_vec3 t, b;
        pn_basis(L->n, &t, &b);
        pn_vec2 d = pn_sample_disk_concentric(u);
        y = pn_add(L->v[0], pn_add(pn_scale(t, L->r * d.x), pn_scale(b, L->r * d.y)));
        n = L->n;
        break;
    }
    default: { /* sphere */
        pn_vec3 s = pn_sample_sphere(u);
        y = pn_madd(L->v[0], s, L->r);
        n = s;
        break;
    }
    }
    pn_vec3 d = pn_sub(y, L->x);
    double l = pn_length(d);
    if (!(l > 0.0)) return no_sample(res);
    pn_vec3 w = pn_scale(d, 1.0 / l);
    double pdf = (L->kind == PN_SA_DISK && L->branch == PN_SA_SOLID)
                     ? disk_solid_density(L, w, l) /* the rejection cap's share of the mixture */
                     : area_to_solid_angle(1.0 / L->area, l, abs_cos(n, pn_length(n), w));
    return fill(w, y, l, pdf, fallback, tries, res);
}

static uint64_t double_bits(double v) {
    uint64_t b;
    memcpy(&b, &v, sizeof b);
    return b;
}

/* Rejection from the cone's bounding spherical rectangle; the first attempt uses u. */
static int sample_disk(const pn_sa_light *L, pn_vec2 u, pn_rng *rng, pn_sa_sample *res) {
    pn_rng local = pn_rng_make(pn_rng_key(double_bits(u.x), double_bits(u.y), 0xD15Cu));
    if (!rng) rng = &local;
    pn_vec2 uu = u;
    for (int k = 1; k <= PN_SA_DISK_MAX_TRIES; ++k) {
        if (k > 1) uu = pn_v2(pn_rng_next(rng), pn_rng_next(rng));
        pn_vec3 q = pn_sph_rect_point(&L->u.disk.box, pn_sph_rect_sample(&L->u.disk.box, uu));
        pn_vec3 w = pn_normalize(pn_sub(q, L->x));
        double t = disk_hit(L, w);
        if (t > 0.0) return fill(w, pn_madd(L->x, w, t), t, disk_solid_density(L, w, t), false, k, res);
    }
    /* Every attempt rejected (probability q): the mixture's area component. */
    pn_vec2 ua = pn_v2(pn_rng_next(rng), pn_rng_next(rng));
    return sample_area(L, ua, true, PN_SA_DISK_MAX_TRIES + 1, res);
}

/* Arvo on triangle st, then the hit point on the light's plane. */
static int sample_sph_tri(const pn_sa_light *L, const pn_sph_tri *st, pn_vec2 u, pn_sa_sample *res) {
    pn_vec3 w = pn_sph_tri_sample(st, u);
    double t = plane_hit(L->x, w, L->v[0], L->n);
    if (!(t > 0.0)) return no_sample(res);
    return fill(w, pn_madd(L->x, w, t), t, 1.0 / L->omega, false, 1, res);
}

int pn_sa_light_sample(const pn_sa_light *L, pn_vec2 u, pn_rng *rng, pn_sa_sample *res) {
    if (L->branch == PN_SA_NONE) return no_sample(res);
    if (L->branch == PN_SA_AREA) return sample_area(L, u, !L->switched, 1, res);
    switch (L->kind) {
    case PN_SA_TRIANGLE:
        return sample_sph_tri(L, &L->u.tri, u, res);
    case PN_SA_PARALLELOGRAM: {
        if (L->u.para.rect) {
            pn_vec3 y = pn_sph_rect_point(&L->u.para.sr, pn_sph_rect_sample(&L->u.para.sr, u));
            return fill_point(L->x, y, 1.0 / L->omega, false, 1, res);
        }
        /* Pick a half by solid angle, reusing u.x inside its interval. */
        double p = L->u.para.p_first;
        int k = u.x < p ? 0 : 1;
        double ux = k == 0 ? u.x / p : (u.x - p) / (1.0 - p);
        return sample_sph_tri(L, &L->u.para.st[k], pn_v2(fmin(fmax(ux, 0.0), PN_ONE_MINUS_EPSILON), u.y), res);
    }
    case PN_SA_DISK:
        return sample_disk(L, u, rng, res);
    default: { /* sphere: the cone, and the nearest hit */
        const pn_vec3 *ax = &L->u.sphere.axis;
        pn_vec3 wl = pn_sample_cone(u, &L->u.sphere.cone);
        pn_vec3 w = pn_add(pn_add(pn_scale(L->u.sphere.t, wl.x), pn_scale(L->u.sphere.b, wl.y)), pn_scale(*ax, wl.z));
        /* Nearest root of |x + t w - c| = r as the product of the roots (d^2 - r^2) over the
         * larger one: no cancellation for far spheres nor for nearly touching ones. */
        double d = L->u.sphere.d, r = L->r;
        double disc = sqrt(fmax(0.0, r * r - d * d * (wl.x * wl.x + wl.y * wl.y)));
        double t = (d - r) * (d + r) / (d * wl.z + disc);
        return fill(w, pn_madd(L->x, w, t), t, pn_cone_pdf(&L->u.sphere.cone, wl), false, 1, res);
    }
    }
}

bool pn_sa_light_invert(const pn_sa_light *L, pn_vec3 w, pn_vec2 *u) {
    if (L->branch != PN_SA_SOLID) return false;
    pn_vec2 st;
    if (L->kind == PN_SA_TRIANGLE) {
        double t = tri_hit(L, w);
        if (!(t > 0.0)) return false;
        /* c' in the light's plane: the edge v0-v2 meets the line from v1 through the hit Y at
         * P = v0 + s (v2 - v0); the sub-triangle (v0, v1, P) has |det| = s |det| exactly. */
        const pn_vec3 *v = L->v;
        pn_vec3 yv1 = pn_sub(pn_madd(L->x, w, t), v[1]);
        double den = pn_dot(L->n, pn_cross(yv1, pn_sub(v[2], v[0])));
        double s = den != 0.0 ? -pn_dot(L->n, pn_cross(yv1, pn_sub(v[0], v[1]))) / den : 0.0;
        s = fmin(fmax(s, 0.0), 1.0);
        pn_vec3 P = pn_sub(pn_madd(v[0], pn_sub(v[2], v[0]), s), L->x), A = pn_sub(v[0], L->x);
        double sub = pn_vos_solid_angle(A, pn_sub(v[1], L->x), P, s * fabs(pn_dot(L->n, A)));
        *u = pn_sph_tri_invert_at(&L->u.tri, w, pn_normalize(P), sub);
        return true;
    }
    if (L->kind == PN_SA_PARALLELOGRAM && L->u.para.rect) {
        if (!(para_hit(L, w, &st) > 0.0)) return false;
        *u = pn_sph_rect_invert(&L->u.para.sr, st);
        return true;
    }
    return false;
}

/* ---- The switch to area sampling (solid_angle.h) ---- */

double pn_sa_jacobian_ratio(const pn_sa_light *L) {
    if (L->branch != PN_SA_SOLID) return INFINITY;
    switch (L->kind) {
    case PN_SA_DISK: return pn_sa_disk_jacobian_ratio(L->x, L->v[0], L->n, L->r);
    case PN_SA_PARALLELOGRAM: return pn_sa_parallelogram_jacobian_ratio(L->x, L->v[0], L->v[1], L->v[2]);
    case PN_SA_TRIANGLE: return pn_sa_triangle_jacobian_ratio(L->x, L->v[0], L->v[1], L->v[2]);
    default: return INFINITY; /* spheres never switch */
    }
}

bool pn_sa_switch_to_area(pn_sa_light *L, double max_ratio) {
    if (!(pn_sa_jacobian_ratio(L) <= max_ratio)) return false;
    L->branch = PN_SA_AREA;
    L->switched = true;
    return true;
}

/* ---- One-call helpers ---- */

#define PREP_TRI pn_sa_light L; pn_sa_prepare_triangle(&L, x, v0, v1, v2)
#define PREP_PARA pn_sa_light L; pn_sa_prepare_parallelogram(&L, x, o, e1, e2)
#define PREP_DISK pn_sa_light L; pn_sa_prepare_disk(&L, x, c, n, r)
#define PREP_SPHERE pn_sa_light L; pn_sa_prepare_sphere(&L, x, c, r)

double pn_sa_triangle_solid_angle(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2) { PREP_TRI; return L.omega; }
double pn_sa_parallelogram_solid_angle(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2) { PREP_PARA; return L.omega; }
double pn_sa_disk_solid_angle(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r) { return pn_disk_solid_angle(x, c, n, r); }
double pn_sa_sphere_solid_angle(pn_vec3 x, pn_vec3 c, double r) { PREP_SPHERE; return L.omega; }

bool pn_sa_triangle_uses_fallback(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2) { PREP_TRI; return pn_sa_uses_fallback(&L); }
bool pn_sa_parallelogram_uses_fallback(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2) { PREP_PARA; return pn_sa_uses_fallback(&L); }
bool pn_sa_disk_uses_fallback(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r) { PREP_DISK; return pn_sa_uses_fallback(&L); }
bool pn_sa_sphere_uses_fallback(pn_vec3 x, pn_vec3 c, double r) { PREP_SPHERE; return pn_sa_uses_fallback(&L); }

int pn_sa_sample_triangle(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2, pn_vec2 u, pn_sa_sample *res) {
    PREP_TRI;
    return pn_sa_light_sample(&L, u, NULL, res);
}
int pn_sa_sample_parallelogram(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2, pn_vec2 u, pn_sa_sample *res) {
    PREP_PARA;
    return pn_sa_light_sample(&L, u, NULL, res);
}
int pn_sa_sample_disk(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r, pn_vec2 u, pn_rng *rng, pn_sa_sample *res) {
    PREP_DISK;
    return pn_sa_light_sample(&L, u, rng, res);
}
int pn_sa_sample_sphere(pn_vec3 x, pn_vec3 c, double r, pn_vec2 u, pn_sa_sample *res) {
    PREP_SPHERE;
    return pn_sa_light_sample(&L, u, NULL, res);
}

double pn_sa_triangle_pdf(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2, pn_vec3 w) { PREP_TRI; return pn_sa_light_pdf(&L, w); }
double pn_sa_parallelogram_pdf(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2, pn_vec3 w) { PREP_PARA; return pn_sa_light_pdf(&L, w); }
double pn_sa_disk_pdf(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r, pn_vec3 w) { PREP_DISK; return pn_sa_light_pdf(&L, w); }
double pn_sa_sphere_pdf(pn_vec3 x, pn_vec3 c, double r, pn_vec3 w) { PREP_SPHERE; return pn_sa_light_pdf(&L, w); }

bool pn_sa_invert_triangle(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2, pn_vec3 w, pn_vec2 *u) {
    PREP_TRI;
    return pn_sa_light_invert(&L, w, u);
}
bool pn_sa_invert_rectangle(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2, pn_vec3 w, pn_vec2 *u) {
    PREP_PARA;
    return pn_sa_light_invert(&L, w, u);
}
