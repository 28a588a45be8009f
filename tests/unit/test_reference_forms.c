/* test_reference_forms.c - the reference's closed forms against independent published ones.
 *
 * Expected values come from Howell's catalogue of configuration factors (cases B-3, B-4, B-12,
 * B-13, B-14, written out below exactly as published, E/L = pi F) and from brute-force area
 * quadrature written here, never from the code under test. Deterministic: no random draws
 * except from a fixed-seed LCG for the sweep over configurations. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "ref_arc.h"
#include "ref_polygon.h"
#include "ref_sphere.h"
#include "penumbra/util/vec.h"

static void check_rel(double got, double want, double tol, const char *what) {
    double err = fabs(got - want) / fmax(fabs(want), 1e-300);
    if (!(err <= tol)) {
        print_error("%s: got %.17g want %.17g (rel err %.3g > %.3g)\n", what, got, want, err, tol);
        fail();
    }
}

/* ---- Howell's formulas ------------------------------------------------------------------ */

/* B-3: element to a parallel rectangle a x b at distance c, one corner above the element. */
static double howell_b3(double a, double b, double c) {
    double A = a / c, B = b / c;
    return 1.0 / (2.0 * PN_PI) *
           (A / sqrt(1 + A * A) * atan(B / sqrt(1 + A * A)) + B / sqrt(1 + B * B) * atan(A / sqrt(1 + B * B)));
}

/* B-4: element to a perpendicular rectangle, edge a in the element's plane, height b, the
 * element at distance c opposite one end of that edge. */
static double howell_b4(double a, double b, double c) {
    double X = b / a, Y = c / a, r = sqrt(X * X + Y * Y);
    return 1.0 / (2.0 * PN_PI) * (atan(1.0 / Y) - Y / r * atan(1.0 / r));
}

/* B-12 / B-14: element to a parallel disk of radius r at distance h, offset a from its axis. */
static double howell_disk_offset(double r, double h, double a) {
    /* Published: F = 1/2 [1 - T / sqrt(S^2 - 4 a^2 r^2)], T = h^2 + a^2 - r^2, S = T + 2 r^2. The
     * subtraction cancels for small F; multiplying out by the conjugate gives the same value as
     * F = 2 r^2 h^2 / (Q (Q + T)), Q = sqrt(S^2 - 4 a^2 r^2), without cancellation. */
    double T = h * h + a * a - r * r, S = T + 2 * r * r;
    double Q = sqrt(S * S - 4.0 * a * a * r * r);
    return 2 * r * r * h * h / (Q * (Q + T));
}

/* B-13: element on the axis of a disk (radius r, distance h), normal tilted by theta. */
static double howell_b13(double r, double h, double theta) {
    double H = h / r;
    if (theta <= atan(H)) return cos(theta) / (1 + H * H);
    if (theta >= PN_PI / 2 + atan(1 / H)) return 0.0;
    double cot = cos(theta) / sin(theta);
    double X = sqrt(1 - H * H * cot * cot);
    return -H * X * sin(theta) / (PN_PI * (1 + H * H)) +
           cos(theta) * (PN_PI - acos(H * cot)) / (PN_PI * (1 + H * H)) + atan(X * sin(theta) / H) / PN_PI;
}

/* The quadrature rule used by the area integrals below and by the arc cross-check: exact for
 * polynomials up to degree 2n - 1, and the two-point rule is +-1/sqrt(3). */
static void test_gauss_legendre_exactness(void **state) {
    (void)state;
    double g[48], w[48];
    pn_ref_gauss_legendre(2, g, w);
    check_rel(g[1], 1 / sqrt(3.0), 1e-15, "2-point node");
    check_rel(w[0], 1.0, 1e-15, "2-point weight");
    int ns[] = {5, 16, 48};
    for (int t = 0; t < 3; t++) {
        int n = ns[t];
        pn_ref_gauss_legendre(n, g, w);
        for (int k = 0; k <= 2 * n - 1; k++) {
            double s = 0;
            for (int i = 0; i < n; i++) s += w[i] * pow(g[i], k);
            double want = (k % 2) ? 0.0 : 2.0 / (k + 1);
            if (!(fabs(s - want) <= 1e-14)) {
                print_error("n=%d k=%d: %.17g vs %.17g\n", n, k, s, want);
                fail();
            }
        }
    }
}

/* ---- polygons --------------------------------------------------------------------------- */

/* Rectangle [x0,x1] x [y0,y1] at height h facing down (vertex order counter-clockwise seen from
 * below), receiver at the origin looking up. */
static double rect_lambert(double x0, double x1, double y0, double y1, double h) {
    pn_vec3 p[4] = {pn_v3(x0, y0, h), pn_v3(x0, y1, h), pn_v3(x1, y1, h), pn_v3(x1, y0, h)};
    return pn_ref_polygon_irradiance(pn_v3(0, 0, 0), pn_v3(0, 0, 1), p, 4);
}

static void test_rectangle_corner_b3(void **state) {
    (void)state;
    double cases[][3] = {{1, 1, 1}, {0.3, 2.5, 0.7}, {5, 0.01, 3}, {1e-3, 2e-3, 1e3}, {40, 60, 0.5}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double a = cases[i][0], b = cases[i][1], c = cases[i][2];
        check_rel(rect_lambert(0, a, 0, b, c), PN_PI * howell_b3(a, b, c), 1e-13, "B-3 corner");
    }
}

/* Offset rectangles by signed superposition of four corner rectangles (Howell's own rule). */
static void test_rectangle_offset_superposition(void **state) {
    (void)state;
    double h = 1.7;
    /* Rectangle [0.4,1.9] x [-0.6,0.8]: split at y = 0 into two corner differences. */
    double want = howell_b3(1.9, 0.8, h) - howell_b3(0.4, 0.8, h) + howell_b3(1.9, 0.6, h) - howell_b3(0.4, 0.6, h);
    check_rel(rect_lambert(0.4, 1.9, -0.6, 0.8, h), PN_PI * want, 1e-12, "offset rectangle");
    /* The soft-shadow light seen from below its centre: E = 4 L F(1/2, 1/2, 2). */
    check_rel(rect_lambert(-0.5, 0.5, -0.5, 0.5, 2.0), 4 * PN_PI * howell_b3(0.5, 0.5, 2.0), 1e-14, "centred");
}

static void test_rectangle_perpendicular_b4(void **state) {
    (void)state;
    double cases[][3] = {{1.3, 0.7, 0.9}, {1, 1, 1}, {0.2, 3, 0.05}, {10, 0.1, 2}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double a = cases[i][0], b = cases[i][1], c = cases[i][2];
        /* Plane y = c, x in [0,a], z in [0,b], facing -y (toward the element). */
        pn_vec3 p[4] = {pn_v3(0, c, 0), pn_v3(a, c, 0), pn_v3(a, c, b), pn_v3(0, c, b)};
        double got = pn_ref_polygon_irradiance(pn_v3(0, 0, 0), pn_v3(0, 0, 1), p, 4);
        check_rel(got, PN_PI * howell_b4(a, b, c), 1e-12, "B-4 perpendicular");
    }
}

/* Reversing the loop flips the sign; the same polygon described from another start vertex
 * gives the same value. */
static void test_loop_orientation(void **state) {
    (void)state;
    pn_vec3 x = pn_v3(0.1, -0.2, 0), n = pn_normalize(pn_v3(0.2, 0.1, 1));
    pn_vec3 p[4] = {pn_v3(-1, -1, 2), pn_v3(-1, 1, 2), pn_v3(1, 1, 2), pn_v3(1, -1, 2)};
    pn_vec3 r[4] = {p[3], p[2], p[1], p[0]}, s[4] = {p[2], p[3], p[0], p[1]};
    double e = pn_ref_loop_contour(x, n, p, 4);
    assert_true(e > 0);
    check_rel(pn_ref_loop_contour(x, n, r, 4), -e, 1e-15, "reversed");
    check_rel(pn_ref_loop_contour(x, n, s, 4), e, 1e-15, "rotated start");
}

/* A square with a square hole: outer loop counter-clockwise, hole clockwise, against Howell's
 * superposition (outer minus inner, each by four corners). */
static void test_square_with_hole(void **state) {
    (void)state;
    double h = 1.3, R = 0.9, q = 0.35;
    pn_vec3 x = pn_v3(0, 0, 0), n = pn_v3(0, 0, 1);
    pn_vec3 outer[4] = {pn_v3(-R, -R, h), pn_v3(-R, R, h), pn_v3(R, R, h), pn_v3(R, -R, h)};
    pn_vec3 hole[4] = {pn_v3(-q, -q, h), pn_v3(q, -q, h), pn_v3(q, q, h), pn_v3(-q, q, h)};
    double got = pn_ref_loop_contour(x, n, outer, 4) + pn_ref_loop_contour(x, n, hole, 4);
    double want = 4 * PN_PI * (howell_b3(R, R, h) - howell_b3(q, q, h));
    check_rel(got, want, 1e-13, "square with hole");
}

/* Area quadrature of cos(theta_x) cos(theta_l) / (pi r^2) over a convex planar polygon lying in
 * the upper half-space: fan triangles, Duffy-free since nothing is singular there; 48 x 48
 * Gauss-Legendre in collapsed coordinates per triangle, split 4 x 4. Independent of Lambert. */
static double area_quadrature(pn_vec3 x, pn_vec3 n, const pn_vec3 *p, size_t count) {
    double g[48], w[48];
    pn_ref_gauss_legendre(48, g, w);
    pn_vec3 m = pn_normalize(pn_cross(pn_sub(p[1], p[0]), pn_sub(p[2], p[0])));
    double total = 0;
    for (size_t k = 1; k + 1 < count; k++) {
        pn_vec3 a = p[0], e1 = pn_sub(p[k], p[0]), e2 = pn_sub(p[k + 1], p[0]);
        double area2 = pn_length(pn_cross(e1, e2));
        for (int su = 0; su < 4; su++)
            for (int sv = 0; sv < 4; sv++)
                for (int i = 0; i < 48; i++)
                    for (int j = 0; j < 48; j++) {
                        double u = (su + 0.5 + 0.5 * g[i]) / 4, v = (sv + 0.5 + 0.5 * g[j]) / 4;
                        /* (u, v) in the unit square -> triangle via (u, (1-u) v), Jacobian (1-u) */
                        pn_vec3 q = pn_madd(pn_madd(a, e1, u), e2, (1 - u) * v);
                        pn_vec3 d = pn_sub(q, x);
                        double r2 = pn_dot(d, d);
                        double f = pn_dot(n, d) * fabs(pn_dot(m, d)) / (r2 * r2);
                        total += w[i] * w[j] / 64.0 * (1 - u) * area2 * f;
                    }
    }
    return total; /* = E/L */
}

/* A triangle crossing the receiver's horizon: clipping first is required; the unclipped formula
 * is wrong by several per cent. The reference value is the area integral over the part above
 * the horizon (a trapezoid worked out by hand: the plane z = 0 cuts the two lower edges at
 * their midpoints). */
static void test_triangle_crossing_horizon(void **state) {
    (void)state;
    pn_vec3 x = pn_v3(0, 0, 0), n = pn_v3(0, 0, 1);
    pn_vec3 tri[3] = {pn_v3(-1, 1, 1), pn_v3(1, 1, 1), pn_v3(0, 1, -1)}; /* plane y = 1 */
    pn_vec3 trap[4] = {pn_v3(-1, 1, 1), pn_v3(1, 1, 1), pn_v3(0.5, 1, 0), pn_v3(-0.5, 1, 0)};
    double want = area_quadrature(x, n, trap, 4);
    double got = pn_ref_polygon_irradiance(x, n, tri, 3);
    check_rel(fabs(got), want, 1e-12, "horizon triangle");
    double unclipped = pn_ref_loop_contour(x, n, tri, 3);
    assert_true(fabs(fabs(unclipped) - want) > 0.02 * want);
    /* The same for a tilted receiver and a general triangle, against quadrature of its clipped
     * part (clip points by hand: interpolation where n.(p - x) changes sign). */
    pn_vec3 n2 = pn_normalize(pn_v3(0.3, -0.2, 1.0));
    pn_vec3 t2[3] = {pn_v3(-0.7, 0.2, 1.4), pn_v3(1.1, 0.9, 0.8), pn_v3(0.2, 1.3, -1.2)};
    double d[3];
    for (int i = 0; i < 3; i++) d[i] = pn_dot(n2, t2[i]);
    assert_true(d[0] > 0 && d[1] > 0 && d[2] < 0);
    pn_vec3 c12 = pn_madd(t2[1], pn_sub(t2[2], t2[1]), d[1] / (d[1] - d[2]));
    pn_vec3 c20 = pn_madd(t2[2], pn_sub(t2[0], t2[2]), d[2] / (d[2] - d[0]));
    pn_vec3 q2[4] = {t2[0], t2[1], c12, c20};
    check_rel(fabs(pn_ref_polygon_irradiance(x, n2, t2, 3)), area_quadrature(x, n2, q2, 4), 1e-12,
              "tilted horizon triangle");
}

/* atan2 keeps tiny and far lights accurate (acos would lose ~4e-4 here). */
static void test_small_far_light(void **state) {
    (void)state;
    double s = 0.01, h = 1e5; /* square of side 0.02 at distance 1e5 */
    check_rel(rect_lambert(-s, s, -s, s, h), 4 * PN_PI * howell_b3(s, s, h), 1e-12, "far light");
    check_rel(rect_lambert(0, 1e-6, 0, 2, 1), PN_PI * howell_b3(1e-6, 2, 1), 1e-12, "sliver");
}

/* ---- disks -------------------------------------------------------------------------------- */

static void test_disk_coaxial_and_offset(void **state) {
    (void)state;
    pn_vec3 x = pn_v3(0, 0, 0), n = pn_v3(0, 0, 1), m = pn_v3(0, 0, -1);
    double cases[][3] = {{1, 1, 0}, {0.3, 2, 0}, {2, 0.1, 0}, {1, 1, 0.5}, {0.4, 0.8, 1.7}, {1e-3, 50, 3}, {1, 1, 0.999}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double r = cases[i][0], h = cases[i][1], a = cases[i][2];
        pn_vec3 c = pn_v3(a * 0.6, a * 0.8, h);
        double got = pn_ref_disk_irradiance(x, n, c, m, r);
        double want = a == 0 ? PN_PI * r * r / (h * h + r * r) : PN_PI * howell_disk_offset(r, h, a);
        check_rel(got, want, 1e-12, "parallel disk");
    }
}

static void test_disk_tilted_element_b13(void **state) {
    (void)state;
    double r = 0.8, h = 1.1;
    for (int k = 0; k <= 24; k++) {
        double theta = k * (PN_PI / 24.0) * 0.999;
        pn_vec3 n = pn_v3(sin(theta), 0, cos(theta));
        /* Rotate the disk frame about z so the horizon cut is not axis-aligned in it. */
        double got = pn_ref_disk_irradiance(pn_v3(0, 0, 0), n, pn_v3(0, 0, h), pn_v3(0, 0, -1), r);
        double want = PN_PI * howell_b13(r, h, theta);
        if (want > 1e-3)
            check_rel(got, want, 1e-12, "B-13 tilted element");
        else
            assert_true(fabs(got - want) <= 1e-15);
    }
}

static uint64_t lcg_state = 88172645463325252ull;
static double lcg(void) {
    lcg_state = lcg_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(lcg_state >> 11) * 0x1.0p-53;
}

/* Closed-form arc against Gauss-Legendre over random arcs, receivers and normals, including
 * receivers close to the rim and on the axis. */
static void test_arc_closed_form_vs_gauss_legendre(void **state) {
    (void)state;
    double worst = 0;
    for (int it = 0; it < 400; it++) {
        pn_vec3 m = pn_normalize(pn_v3(lcg() - 0.5, lcg() - 0.5, lcg() - 0.5));
        pn_vec3 u, v;
        pn_ref_disk_frame(m, &u, &v);
        pn_vec3 c = pn_v3(lcg(), lcg(), lcg());
        double r = 0.2 + lcg();
        pn_vec3 x;
        int kind = it % 4;
        if (kind == 0) x = pn_madd(c, m, 0.5 + lcg());                           /* on axis */
        else if (kind == 1) x = pn_madd(pn_madd(c, u, r * (1 + 1e-3 * (lcg() - 0.5))), m, 1e-3 * lcg() + 1e-6); /* near rim */
        else x = pn_add(c, pn_v3(3 * (lcg() - 0.5), 3 * (lcg() - 0.5), 3 * (lcg() - 0.5)));
        pn_vec3 n = pn_normalize(pn_v3(lcg() - 0.5, lcg() - 0.5, lcg() - 0.5));
        double phi0 = 2 * PN_PI * lcg(), dphi = (lcg() - 0.3) * 2 * PN_PI;
        double cf = pn_ref_arc_contour(x, n, c, u, v, r, phi0, phi0 + dphi);
        double gl = pn_ref_arc_contour_gl(x, n, c, u, v, r, phi0, phi0 + dphi);
        /* Relative 1e-13, or 1e-15 absolute for small results (values of a few 1e-3 are sums of
         * O(1) parts, whose rounding is ~1e-16 absolute). */
        double err = fmin(fabs(cf - gl) / fabs(gl) / 1e-13, fabs(cf - gl) / 1e-15) * 1e-13;
        if (err > worst) worst = err;
        if (!(err <= 1e-13)) {
            print_error("arc %d (kind %d): closed %.17g gl %.17g err %.3g\n", it, kind, cf, gl, err);
            print_error("x %.17g %.17g %.17g n %.17g %.17g %.17g c %.17g %.17g %.17g\n", x.x, x.y, x.z, n.x, n.y, n.z, c.x, c.y, c.z);
            print_error("u %.17g %.17g %.17g v %.17g %.17g %.17g r %.17g phi %.17g %.17g\n", u.x, u.y, u.z, v.x, v.y, v.z, r, phi0, phi0 + dphi);
            fail();
        }
    }
    print_message("arc closed form vs Gauss-Legendre: worst %.3g\n", worst);
}

/* ---- spheres ------------------------------------------------------------------------------ */

static void test_sphere_above_horizon(void **state) {
    (void)state;
    double R = 0.6, d = 2.3;
    double sin_s = R / d;
    for (int k = 0; k < 10; k++) {
        double theta = k * (PN_PI / 2 - asin(sin_s)) / 9.0;
        pn_vec3 n = pn_v3(sin(theta), 0, cos(theta));
        double got = pn_ref_sphere_irradiance(pn_v3(0, 0, 0), n, pn_v3(0, 0, d), R);
        check_rel(got, PN_PI * (R / d) * (R / d) * cos(theta), 1e-14, "sphere above horizon");
    }
}

/* Straddling the horizon: the sphere is its silhouette disk (on the axis, H = cot sigma), so
 * Howell's tilted-element formula B-13 is an independent closed form for Snyder's. */
static void test_sphere_straddling_horizon(void **state) {
    (void)state;
    double R = 0.6, d = 1.1;
    double sig = asin(R / d), H = cos(sig) / sin(sig);
    for (int k = 1; k < 30; k++) {
        double theta = PN_PI / 2 - sig + k * (2 * sig) / 30.0;
        pn_vec3 n = pn_v3(sin(theta), 0, cos(theta));
        pn_vec3 c = pn_v3(0, 0, d);
        double want = PN_PI * howell_b13(1.0, H, theta);
        double got = pn_ref_sphere_irradiance(pn_v3(0, 0, 0), n, c, R);
        check_rel(got, want, 1e-12, "sphere straddling (Snyder vs B-13)");
        /* The equivalent disk through the disk machinery gives the same. */
        pn_vec3 dc, dm;
        double dr;
        assert_int_equal(pn_ref_sphere_disk(pn_v3(0, 0, 0), c, R, &dc, &dm, &dr), 0);
        check_rel(pn_ref_disk_irradiance(pn_v3(0, 0, 0), n, dc, dm, dr), want, 1e-12, "sphere via disk");
    }
    pn_vec3 below = pn_v3(sin(PN_PI / 2 + sig + 1e-3), 0, cos(PN_PI / 2 + sig + 1e-3));
    assert_true(pn_ref_sphere_irradiance(pn_v3(0, 0, 0), below, pn_v3(0, 0, d), R) == 0.0);
    assert_true(isnan(pn_ref_sphere_irradiance(pn_v3(0, 0, 0), below, pn_v3(0, 0, 0.5), R)));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gauss_legendre_exactness),
        cmocka_unit_test(test_rectangle_corner_b3),
        cmocka_unit_test(test_rectangle_offset_superposition),
        cmocka_unit_test(test_rectangle_perpendicular_b4),
        cmocka_unit_test(test_loop_orientation),
        cmocka_unit_test(test_square_with_hole),
        cmocka_unit_test(test_triangle_crossing_horizon),
        cmocka_unit_test(test_small_far_light),
        cmocka_unit_test(test_disk_coaxial_and_offset),
        cmocka_unit_test(test_disk_tilted_element_b13),
        cmocka_unit_test(test_arc_closed_form_vs_gauss_legendre),
        cmocka_unit_test(test_sphere_above_horizon),
        cmocka_unit_test(test_sphere_straddling_horizon),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
