/* test_pov_export.c - the POV-Ray exporter without POV-Ray: the .pov text carries the right
 * numbers (colour scale, axis scaling, coordinate swap, spotlight factor, camera, flags) for
 * known scenes, and the quadrature cells have the right areas, positions and accuracy.
 * Expected numbers are written out by hand from the model in docs/povray.md, e.g. a light of
 * radiance 20 and area 1/4 per point: 20 * 0.25 / (2 pi 1e-6) = 795774.71545947673. */
#define _GNU_SOURCE
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "pov_cells.h"
#include "pov_writer.h"
#include "penumbra/scene/scene.h"

/* A soft-shadow-like scene; LIGHT is spliced in. */
#define SCENE_HEAD                                                                                  \
    "{\"format\": \"penumbra-scene/1\","                                                            \
    " \"camera\": {\"type\": \"orthographic\", \"eye\": [0,0,10], \"look_at\": [0,0,0],"            \
    " \"up\": [0,1,0], \"width\": 4, \"height\": 4},"                                               \
    " \"film\": {\"width\": 64, \"height\": 64},"                                                   \
    " \"materials\": {\"ground\": {\"albedo\": [0.5,0.25,0.125]}},"                                 \
    " \"shapes\": [{\"type\": \"parallelogram\", \"origin\": [-2,-2,0], \"edge1\": [4,0,0],"       \
    " \"edge2\": [0,4,0], \"material\": \"ground\"},"                                               \
    " {\"type\": \"triangle\", \"vertices\": [[0,0,1],[0.5,0,1],[0,0.5,1]], \"material\": \"ground\"," \
    " \"visible_to_camera\": false}],"                                                              \
    " \"lights\": ["
#define SQUARE_LIGHT                                                                                \
    "{\"type\": \"parallelogram\", \"origin\": [-0.5,-0.5,2], \"edge1\": [0,1,0], \"edge2\": [1,0,0]," \
    " \"radiance\": [20,20,20], \"visible_to_camera\": false"

/* Exports json with the given form/grid/plant; returns the text (free it). */
static char *export_text(const char *json, pn_pov_form form, int grid, const char *plant) {
    pn_scene s;
    pn_error err = {0};
    if (pn_scene_load_string(json, "t.json", &s, &err)) fail_msg("%s", err.msg);
    pn_pov_opts o;
    pn_pov_opts_default(&o, form);
    if (grid) o.grid = grid;
    if (plant && pn_pov_plant_parse(plant, &o.plant, &err)) fail_msg("%s", err.msg);
    char *buf = NULL;
    size_t len = 0;
    FILE *fp = open_memstream(&buf, &len);
    pn_pov_summary sum;
    int rc = pn_pov_write(fp, &s, &o, &sum, &err);
    fclose(fp);
    pn_scene_free(&s);
    if (rc) fail_msg("%s", err.msg);
    return buf;
}

static int count(const char *text, const char *needle) {
    int n = 0;
    for (const char *p = text; (p = strstr(p, needle)); p += strlen(needle)) ++n;
    return n;
}

/* The first number after the first occurrence of key. */
static double number_after(const char *text, const char *key) {
    const char *p = strstr(text, key);
    if (!p) fail_msg("'%s' not in the output", key);
    return strtod(p + strlen(key), NULL);
}

static void assert_close(double got, double want, double rtol) {
    if (!(fabs(got - want) <= rtol * fabs(want))) fail_msg("got %.17g, want %.17g", got, want);
}

static void test_spotgrid_colour_positions_swap(void **state) {
    (void)state;
    char *t = export_text(SCENE_HEAD SQUARE_LIGHT "}]}", PN_POV_SPOTGRID, 2, NULL);
    assert_int_equal(count(t, "light_source {"), 4);
    /* Cell centre (X, Y, Z) = (-0.25, -0.25, 2) is POV <X, Z, Y>; normal (0, 0, -1) -> <0, -1, 0>. */
    assert_non_null(strstr(t, "light_source { <-0.25, 2, -0.25> color rgb <795774.71545947"));
    assert_non_null(strstr(t, "point_at <-0.25, 1, -0.25> radius 90 falloff 90 tightness 1"));
    assert_non_null(strstr(t, "light_source { <0.25, 2, 0.25>"));
    assert_close(number_after(t, "color rgb <"), 795774.71545947673, 1e-15);
    assert_int_equal(count(t, "fade_distance 0.001 fade_power 2"), 4);
    assert_int_equal(count(t, "area_light"), 0);
    free(t);
}

static void test_native_axes_colour_spot(void **state) {
    (void)state;
    char *t = export_text(SCENE_HEAD SQUARE_LIGHT "}]}", PN_POV_NATIVE, 17, NULL);
    assert_int_equal(count(t, "light_source {"), 1);
    /* Centre (0, 0, 2); colour 20 * 1 / (2 pi 1e-6); axes edge1 (0,1,0) and edge2 (1,0,0) in POV
     * order, times 16/17. */
    assert_non_null(strstr(t, "light_source { <0, 2, 0> color rgb <3183098.86183790"));
    assert_close(number_after(t, "color rgb <"), 3183098.8618379068, 1e-15);
    assert_non_null(strstr(t, "area_light <0, 0, 0.94117647058823528>, <0.94117647058823528, 0, 0>, 17, 17"));
    assert_non_null(strstr(t, "area_illumination on"));
    assert_non_null(strstr(t, "spotlight point_at <0, 1, 0> radius 90 falloff 90 tightness 1"));
    assert_null(strstr(t, "circular"));
    free(t);
    t = export_text(SCENE_HEAD SQUARE_LIGHT "}]}", PN_POV_NATIVE, 5, NULL);
    assert_non_null(strstr(t, "area_light <0, 0, 0.80000000000000004>, <0.80000000000000004, 0, 0>, 5, 5"));
    free(t);
}

static void test_emission_profiles(void **state) {
    (void)state;
    /* One-sided isotropic: front side only, no cosine. */
    char *t = export_text(SCENE_HEAD SQUARE_LIGHT ", \"emission\": \"isotropic\"}]}", PN_POV_SPOTGRID, 2, NULL);
    assert_int_equal(count(t, "tightness 0"), 4);
    assert_int_equal(count(t, "tightness 1"), 0);
    free(t);
    /* Two-sided isotropic: plain point lights. */
    t = export_text(SCENE_HEAD SQUARE_LIGHT ", \"emission\": \"isotropic\", \"two_sided\": true}]}", PN_POV_SPOTGRID, 2,
                    NULL);
    assert_int_equal(count(t, "light_source {"), 4);
    assert_int_equal(count(t, "spotlight"), 0);
    free(t);
    /* Two-sided Lambertian: two spotlights per point, opposite directions. */
    t = export_text(SCENE_HEAD SQUARE_LIGHT ", \"two_sided\": true}]}", PN_POV_NATIVE, 17, NULL);
    assert_int_equal(count(t, "light_source {"), 2);
    assert_non_null(strstr(t, "point_at <0, 1, 0>"));
    assert_non_null(strstr(t, "point_at <0, 3, 0>"));
    free(t);
}

static void test_disk_sphere_triangle_native(void **state) {
    (void)state;
    char *t = export_text(SCENE_HEAD "{\"type\": \"disk\", \"center\": [0,0,2], \"normal\": [0,0,-1], \"radius\": 0.5,"
                                     " \"radiance\": [20,20,20], \"visible_to_camera\": false}]}",
                          PN_POV_NATIVE, 17, NULL);
    assert_non_null(strstr(t, "circular"));
    assert_null(strstr(t, "orient")); /* a flat disk keeps its orientation */
    /* Area pi/4: colour 20 (pi/4) / (2 pi 1e-6) = 2.5e6. */
    assert_close(number_after(t, "color rgb <"), 2.5e6, 1e-14);
    free(t);
    t = export_text(SCENE_HEAD "{\"type\": \"sphere\", \"center\": [0,0,2], \"radius\": 0.5,"
                               " \"radiance\": [4,4,4], \"visible_to_camera\": false}]}",
                    PN_POV_NATIVE, 9, NULL);
    assert_non_null(strstr(t, "circular orient"));
    assert_null(strstr(t, "spotlight"));
    /* Far-field intensity L pi R^2 = pi: colour pi / (2 pi 1e-6) = 5e5. */
    assert_close(number_after(t, "color rgb <"), 5e5, 1e-14);
    free(t);
    /* Triangle lights have no area_light form: n^2 point lights in the native file too. */
    t = export_text(SCENE_HEAD "{\"type\": \"triangle\", \"vertices\": [[0,0,2],[0,1,2],[1,0,2]],"
                               " \"radiance\": [25,25,25], \"visible_to_camera\": false}]}",
                    PN_POV_NATIVE, 3, NULL);
    assert_int_equal(count(t, "light_source {"), 9);
    assert_int_equal(count(t, "area_light"), 0);
    assert_non_null(strstr(t, "no native form in POV-Ray: spotgrid"));
    /* Area 1/2 over 9 cells: 25 / 18 / (2 pi 1e-6). */
    assert_close(number_after(t, "color rgb <"), 221048.53207207687, 1e-14);
    free(t);
}

static void test_camera_materials_flags(void **state) {
    (void)state;
    char *t = export_text(SCENE_HEAD SQUARE_LIGHT "}]}", PN_POV_SPOTGRID, 1, NULL);
    assert_non_null(strstr(t, "orthographic\n  location <0, 10, 0>\n  direction <0, -1, 0>\n  right <4, 0, 0>\n  up <0, 0, 4>"));
    assert_non_null(strstr(t, "global_settings { assumed_gamma 1.0 ambient_light rgb <0, 0, 0> }"));
    assert_non_null(strstr(t, "pigment { rgb <0.5, 0.25, 0.125> } finish { ambient 0 diffuse 1 }"));
    /* The triangle occluder is hidden from the camera, the ground is not; the single invisible
     * light needs no object at all. */
    assert_int_equal(count(t, "no_image"), 1);
    assert_non_null(strstr(t, "triangle { <0, 1, 0>, <0.5, 1, 0>, <0, 1, 0.5>\n  texture { PN_M0 }\n  no_image"));
    assert_int_equal(count(t, "emission 1"), 0);
    free(t);
    /* A visible one-sided light: emitting object, black back side, no shadow (single light). */
    t = export_text(SCENE_HEAD "{\"type\": \"parallelogram\", \"origin\": [-0.5,-0.5,2], \"edge1\": [0,1,0],"
                               " \"edge2\": [1,0,0], \"radiance\": [3,2,1]}]}",
                    PN_POV_SPOTGRID, 1, NULL);
    assert_non_null(strstr(t, "texture { pigment { rgb <3, 2, 1> } finish { ambient 0 diffuse 0 emission 1 } }\n"
                              "  interior_texture { pigment { rgb 0 } finish { ambient 0 diffuse 0 } }\n  no_shadow\n}"));
    free(t);
}

static void test_perspective_camera(void **state) {
    (void)state;
    /* fov_y 90: |up| = 2 tan 45 = 2 (tan(pi/4) rounds to 1 - 2^-53); film 128x64: |right| = 4. */
    const char *json =
        "{\"format\": \"penumbra-scene/1\", \"camera\": {\"type\": \"perspective\", \"eye\": [0,-5,1],"
        " \"look_at\": [0,0,1], \"up\": [0,0,1], \"fov_y\": 90}, \"film\": {\"width\": 128, \"height\": 64},"
        " \"materials\": {\"m\": {\"albedo\": [0.5,0.5,0.5]}}, \"shapes\": [{\"type\": \"sphere\","
        " \"center\": [0,0,1], \"radius\": 0.5, \"material\": \"m\"}], \"lights\": [" SQUARE_LIGHT "}]}";
    char *t = export_text(json, PN_POV_SPOTGRID, 1, NULL);
    assert_non_null(strstr(t, "perspective\n  location <0, 1, -5>\n  direction <0, 0, 1>\n  right <3.9999999999999996, 0, 0>\n"
                              "  up <0, 1.9999999999999998, 0>"));
    free(t);
}

static void test_planted_biases(void **state) {
    (void)state;
    char *t = export_text(SCENE_HEAD SQUARE_LIGHT "}]}", PN_POV_SPOTGRID, 2, "scale=2,no-light-cos");
    assert_close(number_after(t, "color rgb <"), 2 * 795774.71545947673, 1e-15);
    assert_int_equal(count(t, "tightness 0"), 4);
    assert_non_null(strstr(t, "PLANTED-BIAS"));
    free(t);
    t = export_text(SCENE_HEAD SQUARE_LIGHT "}]}", PN_POV_NATIVE, 17, "no-axis-scale");
    assert_non_null(strstr(t, "area_light <0, 0, 1>, <1, 0, 0>, 17, 17"));
    free(t);
    /* Half a pixel of 64 across a view 4 wide: 1/32 to the right (POV x). */
    t = export_text(SCENE_HEAD SQUARE_LIGHT "}]}", PN_POV_SPOTGRID, 1, "pixel-shift=0.5");
    assert_non_null(strstr(t, "location <0.03125, 10, 0>"));
    free(t);
    pn_pov_plant p;
    pn_error err = {0};
    assert_int_equal(pn_pov_plant_parse("scale=0", &p, &err), -1);
    assert_non_null(strstr(err.msg, "scale=F needs F > 0"));
    pn_error_clear(&err);
    assert_int_equal(pn_pov_plant_parse("bogus", &p, &err), -1);
    assert_non_null(strstr(err.msg, "unknown item 'bogus'"));
}

static void test_grid_limits(void **state) {
    (void)state;
    pn_scene s;
    pn_error err = {0};
    if (pn_scene_load_string(SCENE_HEAD SQUARE_LIGHT "}]}", "t.json", &s, &err)) fail_msg("%s", err.msg);
    pn_pov_opts o;
    pn_pov_opts_default(&o, PN_POV_NATIVE);
    o.grid = 1;
    pn_pov_summary sum;
    FILE *fp = fopen("/dev/null", "w");
    assert_int_equal(pn_pov_write(fp, &s, &o, &sum, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_non_null(strstr(err.msg, "native area_light size must be in [2, 257], got 1"));
    pn_error_clear(&err);
    pn_pov_opts_default(&o, PN_POV_SPOTGRID);
    o.grid = 3000;
    assert_int_equal(pn_pov_write(fp, &s, &o, &sum, &err), -1);
    assert_non_null(strstr(err.msg, "spotgrid size must be in [1, 2048], got 3000"));
    fclose(fp);
    pn_scene_free(&s);
}

/* ---- cells ------------------------------------------------------------------------------- */

static pn_geometry geom_of(const char *light_json) {
    static char buf[4096];
    static pn_scene s;
    static int loaded;
    if (loaded) pn_scene_free(&s);
    snprintf(buf, sizeof buf, SCENE_HEAD "%s]}", light_json);
    pn_error err = {0};
    if (pn_scene_load_string(buf, "t.json", &s, &err)) fail_msg("%s", err.msg);
    loaded = 1;
    return s.lights[0].geom;
}

typedef struct cell_sums { double area, mx, my, mz, x2, x4; size_t n; double max_off; } cell_sums;

/* Sums over the cells; max_off = largest distance of a node from the surface (plane z = 2 or
 * the sphere |p - c| = R about c = (0, 0, 2)). */
static cell_sums sums(const pn_geometry *g, int n, bool sphere, double R) {
    pn_pov_cell *c;
    cell_sums s = {0};
    pn_error err = {0};
    if (pn_pov_cells(g, n, &c, &s.n, &err)) fail_msg("%s", err.msg);
    assert_int_equal(s.n, pn_pov_cell_count(g, n));
    for (size_t k = 0; k < s.n; ++k) {
        s.area += c[k].area;
        s.mx += c[k].area * c[k].p.x, s.my += c[k].area * c[k].p.y, s.mz += c[k].area * c[k].p.z;
        s.x2 += c[k].area * c[k].p.x * c[k].p.x;
        s.x4 += c[k].area * pow(c[k].p.x, 4);
        double off = sphere ? fabs(pn_length(pn_sub(c[k].p, pn_v3(0, 0, 2))) - R) : fabs(c[k].p.z - 2.0);
        if (off > s.max_off) s.max_off = off;
        assert_true(fabs(pn_length(c[k].n) - 1.0) < 1e-14);
    }
    free(c);
    return s;
}

static void test_cells_parallelogram_triangle(void **state) {
    (void)state;
    pn_geometry g = geom_of("{\"type\": \"parallelogram\", \"origin\": [-0.5,-0.5,2], \"edge1\": [1,0,0],"
                            " \"edge2\": [0.5,1,0], \"radiance\": [1,1,1]}");
    cell_sums s = sums(&g, 7, false, 0);
    assert_int_equal(s.n, 49);
    assert_close(s.area, 1.0, 1e-14);
    /* Centroid (-0.5 + 0.5 + 0.25, -0.5 + 0.5, 2): exact for a midpoint rule (linear). */
    assert_close(s.mx, 0.25, 1e-14);
    assert_true(fabs(s.my) < 1e-14 && s.max_off < 1e-15);
    /* Triangle (0,0), (1,0), (0,1): area 1/2, integral of x^2 = 1/12; the centroid rule errs by
     * O(h^2): |error| at n = 8 about 4x that at n = 16. */
    g = geom_of("{\"type\": \"triangle\", \"vertices\": [[0,0,2],[1,0,2],[0,1,2]], \"radiance\": [1,1,1]}");
    cell_sums a = sums(&g, 8, false, 0), b = sums(&g, 16, false, 0);
    assert_int_equal(a.n, 64);
    assert_close(a.area, 0.5, 1e-14);
    assert_close(a.mx, 1.0 / 6.0, 1e-14); /* centroid x = 1/3 times area 1/2 */
    double ea = fabs(a.x2 - 1.0 / 12.0), eb = fabs(b.x2 - 1.0 / 12.0);
    assert_true(ea > 0 && ea < 1e-3);
    assert_true(fabs(ea / eb - 4.0) < 0.05);
}

static void test_cells_disk_sphere_mesh(void **state) {
    (void)state;
    pn_geometry g = geom_of("{\"type\": \"disk\", \"center\": [0,0,2], \"normal\": [0,0,1], \"radius\": 0.5,"
                            " \"radiance\": [1,1,1]}");
    /* The rule is a midpoint rule in (r^2, phi): exact for x^2 = r^2 cos^2 phi (pi R^4 / 4), and
     * O(h^2) for x^4 (integral pi R^6 / 8 = pi / 512). */
    cell_sums a = sums(&g, 8, false, 0), b = sums(&g, 16, false, 0);
    assert_close(a.area, PN_PI / 4.0, 1e-14);
    assert_true(fabs(a.mx) < 1e-14 && fabs(a.my) < 1e-14 && a.max_off < 1e-15);
    assert_close(a.x2, PN_PI / 64.0, 1e-13);
    double ea = fabs(a.x4 - PN_PI / 512.0), eb = fabs(b.x4 - PN_PI / 512.0);
    assert_true(ea > 0 && ea < 1e-2 * PN_PI / 512.0 && fabs(ea / eb - 4.0) < 0.1);
    g = geom_of("{\"type\": \"sphere\", \"center\": [0,0,2], \"radius\": 0.5, \"radiance\": [1,1,1]}");
    /* Integral of x^2 over a sphere of radius R about the origin of x: 4 pi R^4 / 3 = pi / 12. */
    a = sums(&g, 8, true, 0.5), b = sums(&g, 16, true, 0.5);
    assert_close(a.area, PN_PI, 1e-14);
    assert_close(a.mz, 2.0 * PN_PI, 1e-14);
    assert_true(a.max_off < 1e-15);
    ea = fabs(a.x2 - PN_PI / 12.0), eb = fabs(b.x2 - PN_PI / 12.0);
    assert_true(ea < 2e-2 * PN_PI / 12.0 && ea / eb > 3.5);
    /* A 2-triangle mesh (unit square) at n = 8: k = round(8 / sqrt 2) = 6 per triangle side. */
    g = geom_of("{\"type\": \"mesh\", \"positions\": [[0,0,2],[1,0,2],[1,1,2],[0,1,2]],"
                " \"indices\": [[0,1,2],[0,2,3]], \"radiance\": [1,1,1]}");
    a = sums(&g, 8, false, 0);
    assert_int_equal(a.n, 72);
    assert_close(a.area, 1.0, 1e-14);
    assert_close(a.mx, 0.5, 1e-14);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spotgrid_colour_positions_swap),
        cmocka_unit_test(test_native_axes_colour_spot),
        cmocka_unit_test(test_emission_profiles),
        cmocka_unit_test(test_disk_sphere_triangle_native),
        cmocka_unit_test(test_camera_materials_flags),
        cmocka_unit_test(test_perspective_camera),
        cmocka_unit_test(test_planted_biases),
        cmocka_unit_test(test_grid_limits),
        cmocka_unit_test(test_cells_parallelogram_triangle),
        cmocka_unit_test(test_cells_disk_sphere_mesh),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
