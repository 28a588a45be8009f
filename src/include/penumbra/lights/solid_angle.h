/* solid_angle.h - sampling lights by the solid angle they subtend at a shading point.
 *
 * For a light L seen from x, each sampler returns a unit direction w from x, the point y where
 * the ray x + t w meets L, the distance |y - x| and the solid-angle density pdf(w) of what it
 * actually sampled; the matching pn_sa_*_pdf(x, ..., w) returns exactly that density for any
 * direction (0 where the ray misses L), including the fallback branch, so MIS weights and
 * chi-square tests see the true density. Lights are geometric here: both faces count (the caller
 * applies one-sided emission); the shading normal's horizon is not clipped.
 *
 *   triangle       spherical triangle, Arvo 1995 (spherical_triangle.h).          pdf 1/Omega
 *   parallelogram  rectangle (edges orthogonal to 1e-12): spherical rectangle, Urena et al. 2013
 *                  (spherical_rect.h). Otherwise the two triangles (o, o+e1, o+e1+e2),
 *                  (o, o+e1+e2, o+e2), one picked with probability Omega_i / Omega (u.x
 *                  re-used), then Arvo: pdf 1/Omega in both cases.
 *   disk           rejection from the elliptic cone's bounding spherical rectangle: the disk
 *                  seen from x is an elliptic cone (disk_solid_angle.h) whose section at unit
 *                  distance along its axis is an ellipse with semi-axes a1, a2; the rectangle
 *                  [-a1, a1] x [-a2, a2] in that plane is sampled by solid angle (Urena) and
 *                  directions that miss the disk are rejected. Accepted directions are uniform
 *                  over the disk's solid angle. Acceptance Omega_disk / Omega_rect is in
 *                  [pi/4, 1): pi/4 for a far disk (the area ratio of ellipse and box) rising to 1
 *                  close up (measured minimum over a grid of positions: 0.7854), so at most
 *                  PN_SA_DISK_MAX_TRIES = 32 attempts are made: if all are rejected (probability
 *                  (1 - acc)^32 < 4e-22) the disk is sampled by area. The pdf is therefore the
 *                  exact mixture (1 - q) / Omega_disk + q pdf_area(w), q = (1 - acc)^32.
 *                  The first attempt uses u (so stratified / QMC points keep most of their
 *                  structure); later attempts draw from rng.
 *   sphere         uniform cone about the direction to the centre, half-angle asin(R/d), pdf
 *                  1/(2 pi (1 - cos_max)) with 1 - cos_max = sin^2/(1 + cos) (exact for tiny
 *                  spheres: no tiny-angle fallback is needed); y = nearest hit on the sphere.
 *
 * Fallback to area sampling (result.used_fallback = true; count it to see how often it fires):
 *   polygons and disks: when Omega < PN_SA_MIN_SOLID_ANGLE (1e-6 sr), or x is nearly in the
 *   light's plane, |distance to plane| < PN_SA_MIN_REL_HEIGHT (1e-7) x the light's extent (longest
 *   edge or diagonal, diameter). Why: below 1e-6 sr the light spans < ~1e-3 rad, where the two
 *   distributions differ only by the ~1e-3 variation of cos/d^2 across the light (no variance
 *   to gain) and area sampling is cheaper; near the plane a direction pins its hit point only to ~1e-16 |x| / h relative, so at
 *   h = 1e-7 extents the point reconstructed from a sampled direction is good to ~1e-9, and
 *   below that the spherical construction buys nothing. The light is then sampled uniformly by
 *   area (triangle: Heitz 2019 map; parallelogram: o + u.x e1 + u.y e2; disk: concentric) and
 *   the returned pdf is the EXACT density of that, pdf_A |y - x|^2 / |cos theta_y|, never 1/Omega.
 *   spheres: x inside (or on) the sphere: uniform area over the whole sphere, pdf_A r^2/|cos|.
 * The switch depends only on (x, light), so sampler and pdf always take the same branch.
 * Points x exactly in a planar light's plane get no sample (return 0, pdf 0): no direction from
 * there meets the light in a set of positive solid angle.
 *
 * Accuracy (tests/unit/test_solid_angle.c, 36 configurations from overhead to 1e-9 above the
 * plane): pdf(x, w) of a sampled w matches the sampler's pdf to 1e-9 relative (to ~1e-7 at
 * 1e-9 above the plane, the conditioning of re-intersecting the ray); invert(sample(u)) = u to
 * 1e-15..1e-11 (3.5e-10 for a 1e-3-wide sliver); solid angles to 1e-13 or better against
 * closed forms (Van Oosterom-Strackee is conditioned as eps |A||B||C| / |det|: ~1e-12 for a
 * point 1e-4 above the middle of a triangle; rectangles use the exact corner form there). */
#ifndef PN_SOLID_ANGLE_H
#define PN_SOLID_ANGLE_H

#include <math.h>
#include <stdbool.h>

#include "penumbra/lights/disk_solid_angle.h"
#include "penumbra/util/rng.h"
#include "penumbra/sampling/sampling.h"
#include "penumbra/lights/spherical_rect.h"
#include "penumbra/lights/spherical_triangle.h"
#include "penumbra/util/vec.h"

#define PN_SA_MIN_SOLID_ANGLE 1e-6
#define PN_SA_MIN_REL_HEIGHT 1e-7
#define PN_SA_DISK_MAX_TRIES 32
/* Edges count as orthogonal (spherical rectangle) when |e1.e2| <= this x |e1||e2|. */
#define PN_SA_RECT_COS_TOL 1e-12

typedef struct pn_sa_sample {
    pn_vec3 w;          /* unit direction from x towards y */
    pn_vec3 y;          /* the point sampled on the light */
    double dist;        /* |y - x| */
    double pdf;         /* solid-angle density of w (1/sr); 0 = no sample */
    bool used_fallback; /* sampled by area (tiny / near-plane / inside sphere) */
    int tries;          /* disk: rejection attempts used (1..PN_SA_DISK_MAX_TRIES+1); else 1 */
} pn_sa_sample;

/* ---- Prepared form: one light seen from one shading point ----
 * Preparing does all the per-(x, light) work (solid angle, branch, spherical construction);
 * sampling and pdf evaluation from the prepared form are then cheap, so an integrator prepares
 * once per shading point and light and draws all its shadow rays (and MIS pdfs) from it. */
typedef enum pn_sa_kind { PN_SA_TRIANGLE, PN_SA_PARALLELOGRAM, PN_SA_DISK, PN_SA_SPHERE } pn_sa_kind;
typedef enum pn_sa_branch {
    PN_SA_NONE,  /* nothing to sample: x in a planar light's plane, degenerate light */
    PN_SA_AREA,  /* the area fallback */
    PN_SA_SOLID  /* solid-angle sampling */
} pn_sa_branch;

typedef struct pn_sa_light {
    pn_sa_kind kind;
    pn_sa_branch branch;
    bool switched; /* area branch chosen by pn_sa_switch_to_area, not by the fallback rule */
    pn_vec3 x;
    pn_vec3 v[3];  /* triangle: vertices; parallelogram: o, e1, e2; disk: centre, unit normal;
                      sphere: centre */
    pn_vec3 n;     /* triangle (v1-v0)x(v2-v0), parallelogram e1 x e2, disk unit normal */
    double area;   /* of the light's surface */
    double r;      /* disk, sphere */
    double omega;  /* solid angle at x (sphere, x inside: 4 pi) */
    union {
        pn_sph_tri tri;
        struct { bool rect; double p_first; pn_sph_rect sr; pn_sph_tri st[2]; } para;
        struct { double q; pn_disk_cone cone; pn_sph_rect box; } disk;
        struct { double d; pn_vec3 axis, t, b; pn_cone cone; } sphere;
    } u;
} pn_sa_light;

void pn_sa_prepare_triangle(pn_sa_light *L, pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2);
void pn_sa_prepare_parallelogram(pn_sa_light *L, pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2);
/* n: the disk's normal (normalised here). */
void pn_sa_prepare_disk(pn_sa_light *L, pn_vec3 x, pn_vec3 c, pn_vec3 n, double r);
void pn_sa_prepare_sphere(pn_sa_light *L, pn_vec3 x, pn_vec3 c, double r);

/* u in [0,1)^2. rng: disks only, the source of the uniforms for rejected attempts (NULL: a
 * stream keyed by the bits of u, so the sample is a pure function of u). Returns 1 and fills
 * *res, or 0 (res->pdf = 0) for PN_SA_NONE. */
int pn_sa_light_sample(const pn_sa_light *L, pn_vec2 u, pn_rng *rng, pn_sa_sample *res);
/* Density (1/sr) with which pn_sa_light_sample produces the unit direction w; 0 if the ray from x
 * along w misses the light. */
double pn_sa_light_pdf(const pn_sa_light *L, pn_vec3 w);
/* Inverse of the solid-angle branch for triangles and rectangles: the u that pn_sa_light_sample maps
 * to w. False for other lights and branches, or when w misses the light. */
bool pn_sa_light_invert(const pn_sa_light *L, pn_vec3 w, pn_vec2 *u);
static inline bool pn_sa_uses_fallback(const pn_sa_light *L) { return L->branch == PN_SA_AREA && !L->switched; }

/* ---- Switching to area sampling where solid-angle sampling cannot pay (integrators only) ----
 * Area sampling's weight per unit radiance is cos_x J with J = |cos_y| / r^2, the solid-angle
 * sampler's is cos_x / pdf: they differ only by J's variation over the light. When
 * J_max / J_min <= max_ratio the two densities agree to that factor, solid-angle sampling can
 * remove little variance, and area sampling (several times cheaper) is the more efficient
 * (docs/sampling.md has the measured crossover). For a planar light J = h / r^3 (h the
 * distance of x from its plane), so the ratio is (r_max / r_min)^3 with r_max the farthest
 * vertex (disk: rim point) and r_min the nearest point: exact for rectangles and disks, the
 * lower bound h for other parallelograms and triangles (the ratio is then over-estimated: the
 * switch fires less often, never wrongly). Spheres never switch. Applies only to the solid-angle
 * branch; sets branch = PN_SA_AREA, switched = true, so pn_sa_light_sample and pn_sa_light_pdf
 * (MIS) both use the exact area density from then on. Returns whether it switched. The rule
 * reads only (x, light), so it is deterministic per shading point and light. */
bool pn_sa_switch_to_area(pn_sa_light *L, double max_ratio);
/* J_max / J_min over the light as bounded above (infinity for a sphere or no solid-angle branch). */
double pn_sa_jacobian_ratio(const pn_sa_light *L);
/* Inline min / max of finite values (libm's fmin / fmax are out-of-line calls). */
static inline double pn_sa_max(double a, double b) { return a > b ? a : b; }
static inline double pn_sa_min(double a, double b) { return a < b ? a : b; }
static inline double pn_sa_cube_ratio(double rmax2, double rmin2) { /* (r_max / r_min)^3 */
    if (!(rmin2 > 0.0)) return INFINITY;
    double q2 = rmax2 / rmin2;
    return q2 * sqrt(q2);
}
/* pn_sa_cube_ratio(rmax2, rmin2) <= R without the square root (the same up to rounding): the
 * per-shading-point test of integrator_sa.c sits on every point's critical path. */
static inline bool pn_sa_cube_within(double rmax2, double rmin2, double R) {
    if (!(rmin2 > 0.0)) return false;
    double q2 = rmax2 / rmin2;
    return q2 * q2 * q2 <= R * R;
}

/* The same bound straight from the light's geometry, without preparing it (infinity when x is in
 * the light's plane): the per-shading-point dispatch of integrator_sa.c reads it for every light
 * before it prepares any, so it is inline and has one square root (r^2 ratios throughout);
 * pn_sa_jacobian_ratio of a prepared solid-angle branch is this value. */
static inline double pn_sa_disk_jacobian_ratio(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r) {
    pn_vec3 d = pn_sub(x, c);
    double dn = pn_dot(d, n), h2 = dn * dn / pn_length2(n);
    double rho = pn_length(pn_madd(d, n, -dn / pn_length2(n))); /* the foot's offset from the centre */
    double far = rho + r, near = pn_sa_max(0.0, rho - r);
    return pn_sa_cube_ratio(h2 + far * far, h2 + near * near);
}

/* A rectangle light's frame (corner, unit edges, unit normal, edge lengths): the bound from it
 * is a few multiplications, so the integrator keeps one per rectangle light (light_sampler.h). */
typedef struct pn_sa_rect_frame {
    pn_vec3 o, ex, ey, m;
    double lx, ly;
} pn_sa_rect_frame;

/* False when e1, e2 are not orthogonal (within PN_SA_RECT_COS_TOL) or degenerate. */
static inline bool pn_sa_rect_frame_make(pn_sa_rect_frame *f, pn_vec3 o, pn_vec3 e1, pn_vec3 e2) {
    double l1 = pn_length(e1), l2 = pn_length(e2);
    if (!(l1 > 0.0 && l2 > 0.0) || !(fabs(pn_dot(e1, e2)) <= PN_SA_RECT_COS_TOL * l1 * l2)) return false;
    f->o = o, f->lx = l1, f->ly = l2;
    f->ex = pn_scale(e1, 1.0 / l1), f->ey = pn_scale(e2, 1.0 / l2);
    f->m = pn_normalize(pn_cross(e1, e2));
    return true;
}

/* x's coordinates in the frame give the nearest point (the clamped foot) and the farthest
 * corner exactly. Returns x's signed height above the plane (along m, the normal e1 x e2). */
static inline double pn_sa_rect_frame_r2(const pn_sa_rect_frame *f, pn_vec3 x, double *rmax2, double *rmin2) {
    pn_vec3 d = pn_sub(x, f->o);
    double s = pn_dot(d, f->ex), t = pn_dot(d, f->ey), h = pn_dot(d, f->m);
    double ds = s - pn_sa_min(pn_sa_max(s, 0.0), f->lx), dt = t - pn_sa_min(pn_sa_max(t, 0.0), f->ly);
    double as = pn_sa_max(fabs(s), fabs(s - f->lx)), at = pn_sa_max(fabs(t), fabs(t - f->ly));
    *rmax2 = as * as + at * at + h * h, *rmin2 = ds * ds + dt * dt + h * h;
    return h;
}

static inline double pn_sa_rect_frame_ratio(const pn_sa_rect_frame *f, pn_vec3 x) {
    double a, b;
    pn_sa_rect_frame_r2(f, x, &a, &b);
    return pn_sa_cube_ratio(a, b);
}

static inline double pn_sa_parallelogram_jacobian_ratio(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2) {
    pn_sa_rect_frame f;
    if (pn_sa_rect_frame_make(&f, o, e1, e2)) return pn_sa_rect_frame_ratio(&f, x);
    pn_vec3 nl = pn_cross(e1, e2), D = pn_sub(o, x), E = pn_add(D, e1);
    double dn = pn_dot(D, nl);
    double rmax2 = pn_sa_max(pn_sa_max(pn_length2(D), pn_length2(E)), pn_sa_max(pn_length2(pn_add(E, e2)), pn_length2(pn_add(D, e2))));
    return pn_sa_cube_ratio(rmax2 * pn_length2(nl), dn * dn); /* r_min >= h = |dn| / |n|: an upper bound */
}

/* A flat mesh light (every vertex within dev of the plane through p with unit normal m; all
 * vertices within rho of c): every triangle's points lie within dev of that plane, so from x at
 * height h its nearest point is at least |h| - dev away and its farthest at most |x - c| + rho,
 * and ((|x - c| + rho) / (|h| - dev))^3 bounds the spread of every triangle at once: O(1) per
 * point instead of a loop over the triangles (blinds: 256). Infinity when |h| <= dev. */
typedef struct pn_sa_flat_bound {
    pn_vec3 p, m, c;
    double dev, rho;
} pn_sa_flat_bound;

static inline void pn_sa_flat_r2(const pn_sa_flat_bound *b, pn_vec3 x, double *rmax2, double *rmin2) {
    double h = fabs(pn_dot(pn_sub(x, b->p), b->m)) - b->dev;
    double far = pn_length(pn_sub(x, b->c)) + b->rho;
    *rmax2 = far * far, *rmin2 = h > 0.0 ? h * h : 0.0;
}

static inline double pn_sa_flat_jacobian_ratio(const pn_sa_flat_bound *b, pn_vec3 x) {
    double a, c;
    pn_sa_flat_r2(b, x, &a, &c);
    return pn_sa_cube_ratio(a, c);
}

static inline double pn_sa_triangle_jacobian_ratio(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2) {
    double rmax2 = pn_sa_max(pn_sa_max(pn_length2(pn_sub(v0, x)), pn_length2(pn_sub(v1, x))), pn_length2(pn_sub(v2, x)));
    pn_vec3 nl = pn_cross(pn_sub(v1, v0), pn_sub(v2, v0));
    double dn = pn_dot(pn_sub(x, v0), nl);
    return pn_sa_cube_ratio(rmax2 * pn_length2(nl), dn * dn); /* r_min >= h = |dn| / |n|: an upper bound */
}

/* ---- One-call helpers (prepare + sample / pdf), for callers with one query per point ---- */

/* Solid angles subtended at x (sr); 0 when x is in the light's plane. Sphere: 4 pi inside. */
double pn_sa_triangle_solid_angle(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2);
double pn_sa_parallelogram_solid_angle(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2);
double pn_sa_disk_solid_angle(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r);
double pn_sa_sphere_solid_angle(pn_vec3 x, pn_vec3 c, double r);

/* Whether the sampler of this light from x takes the area fallback. */
bool pn_sa_triangle_uses_fallback(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2);
bool pn_sa_parallelogram_uses_fallback(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2);
bool pn_sa_disk_uses_fallback(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r);
bool pn_sa_sphere_uses_fallback(pn_vec3 x, pn_vec3 c, double r);

int pn_sa_sample_triangle(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2, pn_vec2 u, pn_sa_sample *res);
int pn_sa_sample_parallelogram(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2, pn_vec2 u, pn_sa_sample *res);
int pn_sa_sample_disk(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r, pn_vec2 u, pn_rng *rng, pn_sa_sample *res);
int pn_sa_sample_sphere(pn_vec3 x, pn_vec3 c, double r, pn_vec2 u, pn_sa_sample *res);

double pn_sa_triangle_pdf(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2, pn_vec3 w);
double pn_sa_parallelogram_pdf(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2, pn_vec3 w);
double pn_sa_disk_pdf(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r, pn_vec3 w);
double pn_sa_sphere_pdf(pn_vec3 x, pn_vec3 c, double r, pn_vec3 w);

bool pn_sa_invert_triangle(pn_vec3 x, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2, pn_vec3 w, pn_vec2 *u);
bool pn_sa_invert_rectangle(pn_vec3 x, pn_vec3 o, pn_vec3 e1, pn_vec3 e2, pn_vec3 w, pn_vec2 *u);

#endif
