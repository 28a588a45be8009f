/* sampling.h - warps from uniform numbers to the distributions the renderer samples.
 *
 * pbrt-v4 style (src/pbrt/util/sampling.h): each warp is a pure function
 *   pn_sample_X(u...)   u in [0,1)^d  ->  a point of X's domain,
 *   pn_X_pdf(...)       the density of that point with respect to the measure named in the comment,
 *   pn_invert_X(point)  the u that sample() maps to the point (where an inverse exists),
 * so that any warp can be tested as sample/pdf/inverse (tests/unit/test_sampling.c) and by a
 * chi-square test against its pdf (chi2.h, tests/unit/test_warps_chi2.c). Shapes are sampled in
 * canonical form (unit disk, reference triangle in barycentrics, unit square, unit sphere, frame
 * about +z); the caller scales and places them and divides the pdf by the Jacobian (e.g. 1/area).
 * Angles phi are periodic: an inverse returns its phi coordinate in [0,1) modulo 1.
 *
 * Functions named *_naive are deliberately WRONG (planted biases for mutation tests: they prove
 * the statistical tests can fail). Never use them to render. */
#ifndef PN_SAMPLING_H
#define PN_SAMPLING_H

#include <stddef.h>

#include "penumbra/util/error.h"
#include "penumbra/util/rng.h"
#include "penumbra/util/vec.h"

typedef struct pn_vec2 { double x, y; } pn_vec2;

static inline pn_vec2 pn_v2(double x, double y) { pn_vec2 r = {x, y}; return r; }

/* The largest double below 1: what u may be at most. */
#define PN_ONE_MINUS_EPSILON 0x1.fffffffffffffp-1

/* ---- 1D: the power function p(x) = (n+1) x^n on [0,1], n > -1 (the lecture's example) ---- */
/* X = U^(1/(n+1)) by inversion of the CDF x^(n+1); in [0,1] (u just below 1 may round to 1). */
double pn_sample_power(double u, double n);
double pn_power_pdf(double x, double n);       /* (n+1) x^n on [0,1], 0 outside */
double pn_invert_power(double x, double n);    /* x^(n+1) */
/* The same distribution for integer n >= 0 as the maximum of n+1 uniforms (draws n+1 from rng):
 * P(max <= x) = x^(n+1). No inverse (many-to-one). */
double pn_sample_power_max(pn_rng *rng, int n);

/* ---- Discrete distributions ---- */
/* Piecewise-constant CDF over n events, sampled by binary search: event i is picked when
 * cdf[i] <= u < cdf[i+1], so events of weight 0 are never picked. */
typedef struct pn_distrib1d {
    int n;
    double *cdf;   /* n+1 entries, cdf[0] = 0, cdf[n] = 1 exactly */
    double *pmf;   /* n entries, weight / total */
    double total;  /* sum of the weights */
} pn_distrib1d;

/* Builds from n >= 1 weights; every weight must be finite and >= 0 and their sum > 0. On bad
 * input sets err (PN_EXIT_BAD_INPUT) to "<what>[i]: ..." / "<what>: ..." and returns -1; on
 * allocation failure PN_EXIT_RUNTIME. The distribution owns its arrays: pn_distrib1d_free. */
int pn_distrib1d_init(pn_distrib1d *d, const double *weights, int n, const char *what, pn_error *err);
void pn_distrib1d_free(pn_distrib1d *d);
/* Index of the event u selects; *pmf (if not NULL) its probability; *u_remap (if not NULL) the
 * position of u inside the event's CDF interval, again uniform in [0,1) and usable for the next
 * dimension. */
int pn_distrib1d_sample(const pn_distrib1d *d, double u, double *pmf, double *u_remap);
double pn_distrib1d_pmf(const pn_distrib1d *d, int i); /* 0 for i out of range */

/* Walker / Vose alias table: O(1) sampling of the same pmf as pn_distrib1d built from the same
 * weights (Vose 1991, "A linear algorithm for generating random numbers with a given
 * distribution"; pbrt-v4 AliasTable). Same construction rules and errors as pn_distrib1d. */
typedef struct pn_alias {
    int n;
    double *q;     /* probability of keeping bucket i (else take alias[i]) */
    int *alias;
    double *pmf;
    double total;
} pn_alias;

int pn_alias_init(pn_alias *a, const double *weights, int n, const char *what, pn_error *err);
void pn_alias_free(pn_alias *a);
int pn_alias_sample(const pn_alias *a, double u, double *pmf, double *u_remap);
double pn_alias_pmf(const pn_alias *a, int i);

/* ---- Unit disk (pdf 1/pi with respect to area inside, 0 outside; radius R: scale, pdf/R^2) ----
 * "Inside" has a slack of 1e-12 in r^2 for rim points rounded outward by a warp. */
double pn_disk_pdf(pn_vec2 p);
pn_vec2 pn_sample_disk_polar(pn_vec2 u);        /* r = sqrt(u.x), phi = 2 pi u.y */
pn_vec2 pn_invert_disk_polar(pn_vec2 p);
pn_vec2 pn_sample_disk_concentric(pn_vec2 u);   /* Shirley & Chiu 1997, area-preserving */
pn_vec2 pn_invert_disk_concentric(pn_vec2 p);
/* X = 1 - 2U1, Y = 1 - 2U2 until X^2 + Y^2 <= 1 (acceptance pi/4). *tries (if not NULL) is set to
 * the number of pairs drawn. */
pn_vec2 pn_sample_disk_rejection(pn_rng *rng, int *tries);
/* WRONG on purpose: r = u.x, phi = 2 pi u.y. Its true density is 1/(2 pi r) (clusters at the
 * centre), not pn_disk_pdf: the lecture's classic mistake, planted for mutation tests. */
pn_vec2 pn_sample_disk_naive(pn_vec2 u);

/* ---- Triangle, as barycentrics b = (b0, b1), b2 = 1 - b0 - b1; point = b0 A + b1 B + b2 C ----
 * pn_triangle_pdf is the density over the (b0, b1) plane: 2 inside the reference triangle
 * b0, b1 >= 0, b0 + b1 <= 1, 0 outside. The area density of the point is 1/area. */
double pn_triangle_pdf(pn_vec2 b);
/* Conditional density (the lecture): s = sqrt(u.x), b0 = 1 - s, b1 = u.y s. */
pn_vec2 pn_sample_triangle(pn_vec2 u);
pn_vec2 pn_invert_triangle(pn_vec2 b);
/* Heitz 2019, "A low-distortion map between triangle and square": shears the square's halves
 * on to the triangle; no square root, better stratification than the above. */
pn_vec2 pn_sample_triangle_heitz(pn_vec2 u);
pn_vec2 pn_invert_triangle_heitz(pn_vec2 b);
/* WRONG on purpose: treats u.x and u.y as independent uniform "fractions", b0 = 1 - u.x,
 * b1 = u.y u.x (the conditional formula without the square root). True density over (b0, b1) is
 * 1/(1 - b0): it clusters at vertex A. (Note: the other "independent u, v" recipe, b = u reflected
 * into the triangle when u.x + u.y > 1, is CORRECT - it is uniform on a folded parallelogram -
 * so it cannot serve as a planted bias; it is pn_sample_triangle_fold below.) */
pn_vec2 pn_sample_triangle_naive(pn_vec2 u);
/* b = (u.x, u.y), or (1 - u.x, 1 - u.y) when u.x + u.y > 1: uniform, 2-to-1, no inverse. */
pn_vec2 pn_sample_triangle_fold(pn_vec2 u);

/* ---- Parallelogram origin + s e1 + t e2: (s, t) = u; pdf 1 over the unit square (the caller's
 * area density is 1/|e1 x e2|). Trivial, present so every shape has the same three functions. */
static inline pn_vec2 pn_sample_parallelogram(pn_vec2 u) { return u; }
static inline pn_vec2 pn_invert_parallelogram(pn_vec2 st) { return st; }
double pn_parallelogram_pdf(pn_vec2 st);

/* ---- Directions. pdfs are with respect to solid angle. Frames are about +z. ---- */
/* 1 - w.z for a unit vector, without cancellation for w near +z: (x^2 + y^2) / (1 + z). */
double pn_one_minus_cos(pn_vec3 w);

/* Uniform on the unit sphere, pdf 1/(4 pi): z = 1 - 2 u.x, phi = 2 pi u.y. Also uniform area on
 * a sphere of radius R (area pdf 1/(4 pi R^2)). */
pn_vec3 pn_sample_sphere(pn_vec2 u);
pn_vec2 pn_invert_sphere(pn_vec3 w);
static inline double pn_sphere_pdf(void) { return 0.25 * PN_INV_PI; }
/* Sphere by rejection in the cube [-1,1]^3, then normalised (acceptance pi/6). */
pn_vec3 pn_sample_sphere_rejection(pn_rng *rng, int *tries);

/* Uniform cone of directions about +z with half-angle theta_max. 1 - cos(theta_max) is kept
 * explicitly, so a tiny cone (a far sphere light) keeps full relative precision. */
typedef struct pn_cone {
    double cos_max;
    double one_minus_cos_max; /* > 0 */
} pn_cone;
/* From cos(theta_max) in [-1, 1) (any cone, also wider than a hemisphere). Precision of tiny
 * cones is then limited by the cancellation in 1 - cos_max: prefer pn_cone_from_sin2. */
pn_cone pn_cone_from_cos(double cos_max);
/* From sin^2(theta_max) in (0, 1], theta_max <= pi/2 (a sphere of radius r seen from distance
 * d: sin^2 = r^2 / d^2): 1 - cos = sin^2 / (1 + cos), exact to rounding for any size. */
pn_cone pn_cone_from_sin2(double sin2_max);
/* 1 - cos(theta) = u.x (1 - cos_max), phi = 2 pi u.y. */
pn_vec3 pn_sample_cone(pn_vec2 u, const pn_cone *c);
pn_vec2 pn_invert_cone(pn_vec3 w, const pn_cone *c);
/* 1 / (2 pi (1 - cos_max)) for w inside the cone, 0 outside. */
double pn_cone_pdf(const pn_cone *c, pn_vec3 w);

/* Uniform hemisphere z >= 0: z = u.x, phi = 2 pi u.y; pdf 1/(2 pi) for cos_theta >= 0, else 0. */
pn_vec3 pn_sample_hemisphere(pn_vec2 u);
pn_vec2 pn_invert_hemisphere(pn_vec3 w);
double pn_hemisphere_pdf(double cos_theta);
/* Cosine-weighted hemisphere by Malley's method: a concentric disk sample lifted to z =
 * sqrt(1 - x^2 - y^2); pdf cos(theta)/pi (projected solid angle measure / pi), 0 for
 * cos_theta <= 0. u on the boundary of the square lands on the horizon z = 0, where the pdf is
 * 0: an estimator must skip a sample whose pdf is 0 rather than divide by it. */
pn_vec3 pn_sample_cosine_hemisphere(pn_vec2 u);
pn_vec2 pn_invert_cosine_hemisphere(pn_vec3 w);
double pn_cosine_hemisphere_pdf(double cos_theta);

/* Uniform 2D direction (unit circle) by rejection in [-1,1]^2, then normalised (the lecture's);
 * the angle is uniform, pdf 1/(2 pi) per radian. */
pn_vec2 pn_sample_circle_rejection(pn_rng *rng, int *tries);

#endif
