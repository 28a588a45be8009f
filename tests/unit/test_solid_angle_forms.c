/* test_solid_angle_forms.c - solid angles of the light shapes against closed forms (split from
 * test_solid_angle.c, whose sampler tests run in three builds; these need one): the square above
 * a point (4 asin(a^2 / (1 + a^2))), offset rectangles by superposition of corner rectangles, the
 * octant triangle (pi/2), the coaxial disk (2 pi (1 - h / sqrt(h^2 + r^2))), off-axis disks
 * against 40-digit mpmath quadrature, spheres; Carlson's R_J and R_C against mpmath. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "test_sa_corner.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "chi2.h"
#include "penumbra/lights/disk_solid_angle.h"
#include "penumbra/util/rng.h"
#include "lights/sa_block.h"
#include "penumbra/lights/solid_angle.h"
#include "penumbra/lights/spherical_triangle.h"
#include "penumbra/util/stats.h"


static void assert_rel(double got, double want, double tol, const char *what) {
    double e = fabs(got - want) / fabs(want);
    if (!(e <= tol)) fail_msg("%s: got %.17g, want %.17g (rel err %.3g > %.3g)", what, got, want, e, tol);
}
/* ---- 1. closed forms ---------------------------------------------------------------------- */


static void test_rectangle_closed_forms(void **state) {
    (void)state;
    const double as[] = {1e-3, 0.1, 1.0, 10.0, 1e3};
    for (int i = 0; i < 5; ++i) {
        double a = as[i];
        /* Centred square of half-side a at unit height: four corner rectangles a x a. */
        double want = 4.0 * asin(a * a / (1.0 + a * a));
        double got = pn_sa_parallelogram_solid_angle(pn_v3(0, 0, 1), pn_v3(-a, -a, 0), pn_v3(2 * a, 0, 0), pn_v3(0, 2 * a, 0));
        assert_rel(got, want, 1e-13, "square");
        /* Its two triangles add up to it. */
        double t = pn_sa_triangle_solid_angle(pn_v3(0, 0, 1), pn_v3(-a, -a, 0), pn_v3(a, -a, 0), pn_v3(a, a, 0)) +
                   pn_sa_triangle_solid_angle(pn_v3(0, 0, 1), pn_v3(-a, -a, 0), pn_v3(a, a, 0), pn_v3(-a, a, 0));
        assert_rel(t, want, 1e-13, "square as two triangles");
    }
    /* Offset rectangles [x0, x1] x [y0, y1] at height h: the signed superposition of the four
     * corner rectangles, evaluated with mpmath at 40 digits (in double the superposition itself
     * cancels: the last case is a difference of four values near pi/2). */
    const double r[][6] = {{0.2, 1.5, -0.3, 0.8, 1.0, 0.60881234009078763032},
                           {2.0, 3.0, 1.0, 4.0, 0.5, 0.037740531781669082107},
                           {-1, 1, -1, 1, 1e-4, 6.2826196217569942615},
                           {5, 6, 5, 6, 1e-3, 2.1383388033661381909e-6}};
    for (int i = 0; i < 4; ++i) {
        double x0 = r[i][0], x1 = r[i][1], y0 = r[i][2], y1 = r[i][3], h = r[i][4];
        double got = pn_sa_parallelogram_solid_angle(pn_v3(0, 0, h), pn_v3(x0, y0, 0), pn_v3(x1 - x0, 0, 0), pn_v3(0, y1 - y0, 0));
        assert_rel(got, r[i][5], 1e-14, "offset rectangle");
        /* The corner superposition in double agrees where it does not cancel. */
        double sup = corner_rect(x1 / h, y1 / h) - corner_rect(x0 / h, y1 / h) - corner_rect(x1 / h, y0 / h) +
                     corner_rect(x0 / h, y0 / h);
        assert_rel(sup, r[i][5], 1e-9, "corner superposition");
    }
}

static void test_triangle_and_sphere_closed_forms(void **state) {
    (void)state;
    /* The octant: vertices on the three axes seen from the origin, any scale: 4 pi / 8. */
    const double sc[] = {1e-6, 1.0, 1e6};
    for (int i = 0; i < 3; ++i) {
        double s = sc[i];
        double got = pn_sa_triangle_solid_angle(pn_v3(0, 0, 0), pn_v3(s, 0, 0), pn_v3(0, 2 * s, 0), pn_v3(0, 0, 3 * s));
        assert_rel(got, 0.5 * PN_PI, 1e-14, "octant");
    }
    /* Far away: Omega -> A cos / d^2 (relative difference O((size/d)^2)). */
    double got = pn_sa_triangle_solid_angle(pn_v3(0, 0, 1e4), pn_v3(0, 0, 0), pn_v3(1, 0, 0), pn_v3(0, 1, 0));
    assert_rel(got, 0.5 / 1e8, 1e-7, "far triangle");
    /* Sphere: 2 pi (1 - sqrt(1 - r^2/d^2)), written without cancellation. */
    const double ds[] = {1.000001, 1.5, 10.0, 1e5};
    for (int i = 0; i < 4; ++i) {
        double d = ds[i], s2 = 1.0 / (d * d);
        double want = 2.0 * PN_PI * s2 / (1.0 + sqrt(1.0 - s2));
        assert_rel(pn_sa_sphere_solid_angle(pn_v3(0, d, 0), pn_v3(0, 0, 0), 1.0), want, 1e-14, "sphere");
    }
    assert_rel(pn_sa_sphere_solid_angle(pn_v3(0.5, 0, 0), pn_v3(0, 0, 0), 1.0), 4.0 * PN_PI, 1e-15, "inside sphere");
    /* x in the plane: no solid angle. */
    assert_true(pn_sa_triangle_solid_angle(pn_v3(3, 3, 0), pn_v3(0, 0, 0), pn_v3(1, 0, 0), pn_v3(0, 1, 0)) == 0.0);
}

static void test_carlson(void **state) {
    (void)state;
    /* Reference values: mpmath.elliprj / elliprc at 40 digits. */
    const double rj[][5] = {
        {0, 1, 2, 3, 0.77688623778582332014},          {1, 2, 3, 4, 0.23984809974956776218},
        {0, 1, 1, 0.5, 3.9038708537057190257},         {0.5, 1e-3, 7, 2, 0.76371565671539563827},
        {0, 1, 1e8, 1e-12, 471.23859803868946481},     {2, 3, 4, 1e-10, 7.179193296087372323},
        {1e-5, 1, 1, 1e5, 0.000046880707394560286557}, {0, 1, 0.3, 0.999, 3.5757905653311245508},
        {3, 3, 3, 3, 0.19245008972987525484},          {0, 1, 1e-6, 1e6, 0.000024877444999523427802}};
    for (int i = 0; i < 10; ++i)
        assert_rel(pn_carlson_rj(rj[i][0], rj[i][1], rj[i][2], rj[i][3]), rj[i][4], 2e-15, "R_J");
    const double rc[][3] = {{0, 1, 1.5707963267948966192}, {1, 2, 0.78539816339744830962},
                            {2, 1, 0.88137358701954302523}, {1, 1, 1.0},
                            {1e-8, 1, 1.5706963346482116454}, {1, 1.0001, 0.9999666686665238243},
                            {4, 1e-6, 4.1470253071792067131}};
    for (int i = 0; i < 7; ++i) assert_rel(pn_carlson_rc(rc[i][0], rc[i][1]), rc[i][2], 2e-15, "R_C");
    assert_true(isnan(pn_carlson_rj(0, 0, 1, 1)));
    assert_true(isnan(pn_carlson_rj(1, 1, 1, 0)));
}

static void test_disk_solid_angle(void **state) {
    (void)state;
    /* Coaxial: 2 pi (1 - h / sqrt(h^2 + r^2)) = 2 pi r^2 / (s (s + h)), s = sqrt(h^2 + r^2). */
    const double hs[] = {1e-6, 1e-3, 1.0, 1e3, 1e6};
    for (int i = 0; i < 5; ++i) {
        double h = hs[i], s = sqrt(h * h + 1.0);
        assert_rel(pn_sa_disk_solid_angle(pn_v3(0, 0, h), pn_v3(0, 0, 0), pn_v3(0, 0, 1), 1.0),
                   2.0 * PN_PI / (s * (s + h)), 2e-15, "coaxial disk");
    }
    /* Off axis (radial offset x0, height h, r = 1): mpmath quadrature of
     * int dphi [h / sqrt(h^2 + s1^2) - h / sqrt(h^2 + s2^2)] over the chord [s1, s2] of the
     * disk along each direction phi from the foot of x, 40 digits. */
    const double ref[][3] = {{0.5, 1, 1.6371035493454263541},        {2, 0.3, 0.15336411603402960943},
                             {3, 0.01, 0.0013279540417695271435},    {0.9, 0.01, 6.0372289764975772646},
                             {0.99, 1e-3, 6.0771242094848795979},    {10, 10, 0.011117528018732314866},
                             {1.0, 0.5, 1.7687230945449164024},      {1.5, 1e-4, 0.00017891188757130486987},
                             {0.3, 1e-5, 6.2831178419723415521},     {1000, 1, 3.1415914754873939697e-9}};
    for (int i = 0; i < 10; ++i) {
        double x0 = ref[i][0], h = ref[i][1];
        /* Exact input: disk in z = 0 at the origin. */
        assert_rel(pn_sa_disk_solid_angle(pn_v3(x0, 0, h), pn_v3(0, 0, 0), pn_v3(0, 0, 1), 1.0), ref[i][2], 1e-13,
                   "off-axis disk");
        /* Scale invariance: the same configuration 1e3 times larger. */
        assert_rel(pn_sa_disk_solid_angle(pn_v3(1e3 * x0, 0, 1e3 * h), pn_v3(0, 0, 0), pn_v3(0, 0, 1), 1e3), ref[i][2],
                   1e-13, "scaled disk");
        /* A tilted frame (normal (1,2,2)/3, centre (1,-2,0.5)): rounding the input coordinates
         * (~|x| 1e-16) moves h by that much, and Omega ~ h near the plane: allow for it. */
        pn_vec3 n = pn_v3(1.0 / 3, 2.0 / 3, 2.0 / 3), t, b, c = pn_v3(1, -2, 0.5);
        pn_basis(n, &t, &b);
        pn_vec3 x = pn_add(c, pn_add(pn_scale(t, x0), pn_scale(n, h)));
        double cond = 1e-15 * (pn_length(x) + pn_length(c)) / h;
        assert_rel(pn_sa_disk_solid_angle(x, c, n, 1.0), ref[i][2], 1e-13 + cond, "tilted disk");
    }
}

int main(int argc, char **argv) {
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rectangle_closed_forms),
        cmocka_unit_test(test_triangle_and_sphere_closed_forms),
        cmocka_unit_test(test_carlson),
        cmocka_unit_test(test_disk_solid_angle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
