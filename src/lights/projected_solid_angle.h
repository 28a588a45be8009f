/* projected_solid_angle.h - sampling a light by its projected solid angle at a receiver.
 *
 * For a receiver x with unit normal n, a direction w has projected-solid-angle measure
 * (n . w) dw. Sampling w with density p(w) = (n . w) / Omega_perp over the part of the light above
 * x's tangent plane makes the estimate of a Lambertian light's irradiance L cos / p = L Omega_perp
 * for every sample: exact, zero variance, when nothing occludes the light.
 *
 * Orthographic projection of the upper unit hemisphere onto the tangent plane (Nusselt's analog)
 * maps projected solid angle to plane area, so the sampler draws a point uniformly in the light's
 * projection D inside the unit disk and lifts it, w = (p, sqrt(1 - |p|^2)) in x's frame.
 *
 * Polygons (parallelogram, triangle). The light is clipped by x's tangent plane (the "horizon";
 * in x's frame the plane z = 0) into a convex polygon of at most 5 vertices, then each edge is a
 * great-circle arc with unit normal m (interior on m . w > 0); it projects to an arc of an ellipse
 * centred at the origin with semi-axes 1 and |m_z|. The signed area swept from the origin by the
 * edge up to arc length t along it is (m_z / 2) t, so
 *     Omega_perp = (1/2) sum_i m_z,i theta_i                               (Lambert's formula),
 * theta_i the edge's arc length. In polar coordinates (phi, r) of the disk about the origin (the
 * zenith n), D is {phi in a range, r_in(phi) <= r <= r_out(phi)}: r_out from the edge of the
 * polygon's far chain at phi, r_in from the near chain (0 when the zenith lies inside D). The
 * breakpoints are the vertices' polar angles; between two of them one outer and at most one inner
 * edge bound D. The sampler:
 *   u.x: the marginal CDF F(phi) = (1/2) int (r_out^2 - r_in^2) dphi, inverted. Within a piece
 *        F is (m_out,z / 2) t_out(phi) - (m_in,z / 2) t_in(phi) + const, with t the arc length
 *        along the edge to the meridian at phi (closed form: the meridian point of the great
 *        circle m is (|m_z| d, -sgn(m_z) m_xy . d) for the unit direction d = (cos, sin) phi).
 *        Without an inner edge (zenith inside) F is linear in t_out and the inversion is closed
 *        form; with one, safeguarded Newton iteration in phi (derivative (r_out^2 - r_in^2) / 2,
 *        exact) inside the piece's bracket, to |step| <= PN_PSA_NEWTON_TOL x the piece's angular
 *        width (at most PN_PSA_NEWTON_MAX_ITER iterations, bisection where Newton leaves the
 *        bracket);
 *   u.y: r^2 = (1 - u.y) r_in^2 + u.y r_out^2 (uniform area along the meridian's segment), and
 *        z^2 = 1 - r^2 formed as the same combination of the end points' z^2 (no cancellation at
 *        the horizon).
 * Density: the map is the exact inverse of the CDFs up to the root's tolerance, a perturbation of
 * phi by at most 1e-13 of the piece's width that is a smooth function of u between changes of the
 * iteration count, so the density produced is (n . w) / Omega_perp to ~1e-12 relative (checked
 * with a numerical Jacobian and chi-square in tests/unit/test_psa.c); the pdf returned is the
 * closed form, never an estimate. Inverse: closed form (phi, F(phi), r^2).
 *
 * Spheres wholly above the horizon (branch PN_PSA_CAP): the cap of half-angle alpha about the unit
 * direction c to the centre has a boundary circle that projects to an ellipse centred at
 * cos(alpha) c_xy with semi-axes sin(alpha) c_z (along c_xy) and sin(alpha) (across), so
 * Omega_perp = pi sin^2(alpha) c_z and a concentric-disk point mapped affinely into the ellipse
 * and lifted is exact and closed form (inverse: the affine map back, then the concentric inverse).
 * Spheres the horizon cuts (or that contain x) and disks are sampled by solid angle (solid_angle.h,
 * its exact pdf and its own fallbacks) through this interface (branch PN_PSA_SOLID): correct but
 * not zero-variance.
 * Polygons take that branch too when the construction would be ill-conditioned: a vertex
 * exactly at the zenith, or a winding that is neither 0 nor 2 pi after rounding.
 *
 * Lights are geometric here (both faces count); the caller applies one-sided emission. */
#ifndef PN_PROJECTED_SOLID_ANGLE_H
#define PN_PROJECTED_SOLID_ANGLE_H

#include <stdbool.h>

#include "penumbra/util/rng.h"
#include "penumbra/lights/solid_angle.h"
#include "penumbra/util/vec.h"

#define PN_PSA_MAX_V 6 /* a parallelogram clipped by a plane has at most 5 vertices */
#define PN_PSA_NEWTON_TOL 1e-13  /* bracket width at which the root is taken (fraction of the piece) */
#define PN_PSA_NEWTON_STEP 1e-7  /* a Newton step this small ends the iteration (error ~ step^2) */
#define PN_PSA_NEWTON_MAX_ITER 60

typedef enum pn_psa_branch {
    PN_PSA_NONE,    /* nothing above the horizon (Omega_perp = 0), or x in the light's plane */
    PN_PSA_POLYGON, /* exact projected-solid-angle sampling of the clipped polygon */
    PN_PSA_CAP,     /* exact: a sphere wholly above the horizon (its cap projects to an ellipse) */
    PN_PSA_SOLID    /* solid-angle sampling (disks, spheres, degenerate polygons) */
} pn_psa_branch;

/* One light seen from one receiver (x, n), prepared once and sampled many times. */
typedef struct pn_psa_light {
    pn_psa_branch branch;
    pn_vec3 x, t, b, n;   /* receiver and its frame: local (w.t, w.b, w.n) */
    pn_vec3 lp, ln;       /* polygon: a point of the light's plane and its normal (world) */
    double omega_perp;    /* exact projected solid angle (POLYGON; 0 for NONE; unset for SOLID) */
    double weight;        /* for light choice: omega_perp (polygons), the solid angle (disks, spheres) */
    /* POLYGON: clipped vertices (unit, local), edge i from v[i] to v[i+1]: unit normal m[i],
     * ap[i] = m[i] x v[i] (the arc is cos t v[i] + sin t ap[i]), half_mz[i] = m[i].z / 2. */
    int nv;
    bool zenith_inside;
    pn_vec3 v[PN_PSA_MAX_V], m[PN_PSA_MAX_V], ap[PN_PSA_MAX_V];
    double half_mz[PN_PSA_MAX_V], theta[PN_PSA_MAX_V];
    /* Pieces j = 0..np-1 between polar angles beta[j] and beta[j+1] (unit directions d[j]):
     * outer edge out[j], inner edge in[j] (-1: none), F(beta[j]) = cum[j], g0[j] the piece's
     * G = A_out - A_in at beta[j] (A_e = half_mz t_e), cum[np] = the total. */
    int np;
    double beta[2 * PN_PSA_MAX_V + 1], cum[2 * PN_PSA_MAX_V + 1], g0[2 * PN_PSA_MAX_V], dg[2 * PN_PSA_MAX_V][2];
    pn_vec2 d[2 * PN_PSA_MAX_V + 1];
    int out[2 * PN_PSA_MAX_V], in[2 * PN_PSA_MAX_V];
    /* CAP: the sphere (world centre, radius), the cap's unit axis (local), cos and sin^2 of its
     * half-angle, and the ellipse: centre e0, unit axis ec (radial) with semi-axis a1, e_perp with a2. */
    pn_vec3 sc, caxis;
    double sr, cos_a, sin2_a, a1, a2;
    pn_vec2 e0, ec;
    pn_sa_light sa; /* SOLID */
} pn_psa_light;

/* n: the receiver's unit normal. */
void pn_psa_prepare_triangle(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 v0, pn_vec3 v1, pn_vec3 v2);
void pn_psa_prepare_parallelogram(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 o, pn_vec3 e1, pn_vec3 e2);
void pn_psa_prepare_disk(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 c, pn_vec3 nd, double r);
void pn_psa_prepare_sphere(pn_psa_light *L, pn_vec3 x, pn_vec3 n, pn_vec3 c, double r);

/* Projected solid angle of the convex planar polygon verts[0..nv-1] (nv <= 4) clipped by the
 * tangent plane of (x, n): Lambert's closed form (the prepare functions' omega_perp). */
double pn_psa_polygon_omega_perp(pn_vec3 x, pn_vec3 n, const pn_vec3 *verts, int nv);

/* u in [0,1)^2; rng: the SOLID branch's disk rejection (see pn_sa_light_sample). Returns 1 and
 * fills *res (w, y, dist, pdf: the solid-angle density of w), or 0 (res->pdf = 0). */
int pn_psa_light_sample(const pn_psa_light *L, pn_vec2 u, pn_rng *rng, pn_sa_sample *res);
/* Solid-angle density with which pn_psa_light_sample produces unit w (world); 0 off the light. */
double pn_psa_light_pdf(const pn_psa_light *L, pn_vec3 w);
/* The u that pn_psa_light_sample maps to w (POLYGON, and SOLID where pn_sa_light_invert is). */
bool pn_psa_light_invert(const pn_psa_light *L, pn_vec3 w, pn_vec2 *u);

#endif
