/* disk_solid_angle.h - the solid angle of a disk from any point, in closed form, and the
 * elliptic cone of directions that hit it (for sampling disks by solid angle, solid_angle.h).
 *
 * Seen from x, a disk of radius r is an oblique circular cone, i.e. an ELLIPTIC cone: in the
 * disk's frame (disk in z = 0 centred at the origin, x at (x0, 0, h), h > 0) direction d hits the
 * disk iff Q(d) = (x0 d_z - h d_x)^2 + h^2 d_y^2 - r^2 d_z^2 <= 0 (and d_z < 0). The matrix of Q
 * has eigenvalues h^2 (along y) and lp > 0 > lm (of [[h^2, -x0 h], [-x0 h, x0^2 - r^2]], from
 * lp lm = -h^2 r^2 without cancellation). Along the cone's axis (the lm eigenvector, towards the
 * disk) at unit distance the cone's section is the ellipse with semi-axes a1 = sqrt(-lm / lp)
 * and a2 = sqrt(-lm) / h.
 *
 * Solid angle of that elliptic cone: integrate dA / (1 + X^2 + Y^2)^(3/2) over the ellipse, first
 * in Y in closed form, then X = a1 sin(psi), t = tan(psi), s = t^2:
 *     Omega = 4 a1 a2 / (3 alpha^(3/2)) R_J(0, 1, beta / alpha, 1 / alpha),
 *     alpha = 1 + a1^2, beta = 1 + a2^2,
 * with Carlson's symmetric elliptic integral R_J (Carlson 1995, "Numerical computation of real
 * or complex elliptic integrals", Numer. Algorithms 10; DLMF 19.16.2, 19.36). Every term is
 * positive: no cancellation for tiny or for nearly 2 pi solid angles (unlike 2 pi - ... forms).
 * Checked against the coaxial closed form 2 pi (1 - h / sqrt(h^2 + r^2)), brute-force
 * quadrature and scipy.special.elliprj (tests/unit/test_solid_angle.c). */
#ifndef PN_DISK_SOLID_ANGLE_H
#define PN_DISK_SOLID_ANGLE_H

#include <stdbool.h>

#include "penumbra/util/vec.h"

/* Carlson's R_C(x, y) = 1/2 int_0^inf (t + x)^(-1/2) (t + y)^(-1) dt, x >= 0, y > 0. */
double pn_carlson_rc(double x, double y);
/* Carlson's R_J(x, y, z, p) = 3/2 int_0^inf ((t+x)(t+y)(t+z))^(-1/2) (t+p)^(-1) dt, x, y, z >= 0
 * with at most one zero, p > 0. Duplication to relative error ~1e-15. NaN for invalid input. */
double pn_carlson_rj(double x, double y, double z, double p);

/* Solid angle of the elliptic cone with semi-axes a1, a2 (tangents of its half-angles). */
double pn_elliptic_cone_solid_angle(double a1, double a2);

/* The cone from x over the disk (centre c, unit normal n, radius r). */
typedef struct pn_disk_cone {
    pn_vec3 axis;   /* unit, from x towards the disk */
    pn_vec3 e1, e2; /* unit, completing the frame: semi-axis a1 along e1, a2 along e2 */
    double a1, a2;  /* semi-axes of the section at unit distance along axis */
    double h;       /* distance of x from the disk's plane (> 0) */
    double omega;   /* solid angle of the disk, sr */
} pn_disk_cone;

/* Fails (false) when x lies in the disk's plane (h = 0) or r <= 0. */
bool pn_disk_cone_init(pn_disk_cone *k, pn_vec3 x, pn_vec3 c, pn_vec3 n, double r);
/* Solid angle of the disk seen from x (0 if x is in its plane). */
double pn_disk_solid_angle(pn_vec3 x, pn_vec3 c, pn_vec3 n, double r);

#endif
