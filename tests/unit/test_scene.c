/* test_scene.c - the scene loader: canonical scenes, values read back, defaults, the hash, parse
 * errors with line:column, files. The content errors (one test per rejected class) are in
 * test_scene_errors.c. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "penumbra/scene/scene.h"

#define SCENES PN_SOURCE_DIR "/scenes/"

/* Loads a scene that must be valid. */
static void load_ok(const char *path, pn_scene *s) {
    pn_error err = {0};
    int rc = pn_scene_load(path, s, &err);
    if (rc) fail_msg("%s", err.msg);
}

static void load_string_ok(const char *json, pn_scene *s) {
    pn_error err = {0};
    int rc = pn_scene_load_string(json, "t.json", s, &err);
    if (rc) fail_msg("%s", err.msg);
}

static void expect_vec(pn_vec3 v, double x, double y, double z) {
    assert_true(v.x == x && v.y == y && v.z == z);
}

static bool is_hex16(const char *h) {
    if (strlen(h) != 16) return false;
    for (const char *p = h; *p; ++p)
        if (!((*p >= '0' && *p <= '9') || (*p >= 'a' && *p <= 'f'))) return false;
    return true;
}

/* ---- canonical scenes ----------------------------------------------------------------------- */

static void canonical_scenes_load(void **state) {
    (void)state;
    static const char *const names[] = {"soft_shadow", "disk_triangle", "triangle_square",
                                        "sphere_horizon", "two_lights", "large_light_near",
                                        "cornell_box", "blinds", "bench_heavy"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i) {
        char path[512];
        snprintf(path, sizeof path, SCENES "%s.json", names[i]);
        pn_scene s;
        load_ok(path, &s);
        assert_non_null(s.purpose);
        assert_true(strlen(s.purpose) > 20);
        assert_null(strchr(s.purpose, '\n'));
        assert_true(s.nlights >= 1);
        assert_true(is_hex16(s.hash));
        assert_string_equal(s.path, path);
        /* small films keep the end-to-end tests fast */
        assert_true(s.film.width <= 128 && s.film.height <= 128);
        pn_scene_free(&s);
    }
}

static void soft_shadow_values(void **state) {
    (void)state;
    pn_scene s;
    load_ok(SCENES "soft_shadow.json", &s);
    assert_int_equal(s.camera.type, PN_CAMERA_ORTHOGRAPHIC);
    expect_vec(s.camera.eye, 0, 0, 10);
    expect_vec(s.camera.look_at, 0, 0, 0);
    expect_vec(s.camera.up, 0, 1, 0);
    assert_true(s.camera.width == 4 && s.camera.height == 4);
    assert_int_equal(s.film.width, 128);
    assert_int_equal(s.film.height, 128);
    assert_int_equal(s.nmaterials, 2);
    assert_int_equal(s.nshapes, 2);
    assert_int_equal(s.nlights, 1);

    /* ground: 4x4 at z = 0 facing +z, albedo 0.5, seen by the camera */
    const pn_shape *g = &s.shapes[0];
    assert_int_equal(g->geom.type, PN_SHAPE_PARALLELOGRAM);
    expect_vec(g->geom.u.parallelogram.origin, -2, -2, 0);
    pn_vec3 gn = pn_cross(g->geom.u.parallelogram.edge1, g->geom.u.parallelogram.edge2);
    expect_vec(gn, 0, 0, 16);
    assert_true(g->visible_to_camera);
    for (int c = 0; c < 3; ++c) assert_true(s.materials[g->material].albedo[c] == 0.5);

    /* occluder: side 0.5 at height 1, centred at the non-dyadic (0.2371, 0.0137), hidden */
    const pn_shape *o = &s.shapes[1];
    assert_int_equal(o->geom.type, PN_SHAPE_PARALLELOGRAM);
    pn_vec3 oc = pn_add(o->geom.u.parallelogram.origin,
                        pn_scale(pn_add(o->geom.u.parallelogram.edge1, o->geom.u.parallelogram.edge2), 0.5));
    assert_true(fabs(oc.x - 0.2371) < 1e-12 && fabs(oc.y - 0.0137) < 1e-12 && oc.z == 1);
    assert_true(pn_length(o->geom.u.parallelogram.edge1) == 0.5);
    assert_true(pn_length(o->geom.u.parallelogram.edge2) == 0.5);
    assert_false(o->visible_to_camera);

    /* light: side 1 centred at (0,0,2), facing down, radiance 20, hidden, one-sided Lambertian */
    const pn_light *l = &s.lights[0];
    assert_int_equal(l->geom.type, PN_SHAPE_PARALLELOGRAM);
    pn_vec3 ln = pn_cross(l->geom.u.parallelogram.edge1, l->geom.u.parallelogram.edge2);
    expect_vec(ln, 0, 0, -1);
    pn_vec3 lc = pn_add(l->geom.u.parallelogram.origin,
                        pn_scale(pn_add(l->geom.u.parallelogram.edge1, l->geom.u.parallelogram.edge2), 0.5));
    expect_vec(lc, 0, 0, 2);
    for (int c = 0; c < 3; ++c) assert_true(l->radiance[c] == 20);
    assert_false(l->visible_to_camera);
    assert_false(l->two_sided);
    assert_int_equal(l->emission, PN_EMISSION_LAMBERTIAN);

    /* render block as written, and the defaults for what it leaves out */
    assert_int_equal(s.render.spp, 4);
    assert_int_equal(s.render.shadow_rays, 16);
    assert_int_equal(s.render.light_sampling, PN_LS_AREA);
    assert_int_equal(s.render.pattern, PN_PATTERN_STRATIFIED);
    assert_int_equal(s.render.pixel_sampling, PN_PIXEL_CENTER);
    assert_int_equal(s.render.seed, 1);
    assert_false(s.render.fixed_pattern);
    assert_int_equal(s.render.light_selection, PN_SELECT_POWER);
    pn_scene_free(&s);
}

static void cornell_box_values(void **state) {
    (void)state;
    pn_scene s;
    load_ok(SCENES "cornell_box.json", &s);
    assert_int_equal(s.camera.type, PN_CAMERA_PERSPECTIVE);
    expect_vec(s.camera.eye, 278, -800, 273);
    /* 35 mm lens on 25 mm film */
    assert_true(fabs(s.camera.fov_y - 2 * atan(12.5 / 35) * 180 / PN_PI) < 1e-9);
    /* the light: 130 x 105 mm at z = 548.7, facing down, seen by the camera */
    const pn_light *l = &s.lights[0];
    assert_int_equal(l->geom.type, PN_SHAPE_PARALLELOGRAM);
    assert_true(l->geom.u.parallelogram.origin.z == 548.7);
    pn_vec3 ln = pn_cross(l->geom.u.parallelogram.edge1, l->geom.u.parallelogram.edge2);
    assert_true(ln.z < 0 && fabs(fabs(ln.z) - 130.0 * 105.0) < 1e-9);
    assert_true(l->visible_to_camera);
    /* the red wall is on the image's left: at small X (camera right = forward x up = +X) */
    size_t red = s.nmaterials;
    for (size_t i = 0; i < s.nmaterials; ++i)
        if (strcmp(s.materials[i].name, "red") == 0) red = i;
    assert_true(red < s.nmaterials);
    assert_true(s.materials[red].albedo[0] > s.materials[red].albedo[1]);
    int found = 0;
    for (size_t i = 0; i < s.nshapes; ++i) {
        if (s.shapes[i].material != red) continue;
        found = 1;
        assert_int_equal(s.shapes[i].geom.type, PN_SHAPE_MESH);
        for (size_t k = 0; k < s.shapes[i].geom.u.mesh.npositions; ++k)
            assert_true(s.shapes[i].geom.u.mesh.positions[k].x < 10);
    }
    assert_true(found);
    pn_scene_free(&s);
}

static void bench_heavy_is_heavy(void **state) {
    (void)state;
    pn_scene s;
    load_ok(SCENES "bench_heavy.json", &s);
    size_t tris = 0;
    for (size_t i = 0; i < s.nshapes; ++i)
        if (s.shapes[i].geom.type == PN_SHAPE_MESH) tris += s.shapes[i].geom.u.mesh.ntriangles;
    assert_true(tris >= 90000 && tris <= 110000);
    pn_scene_free(&s);
}

/* ---- every field read back, and the defaults ------------------------------------------------ */

#define MIN_CAM "\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],\"look_at\":[0,0,0],\"up\":[0,1,0],\"width\":4,\"height\":4}"
#define MIN_LIGHT "\"lights\":[{\"type\":\"sphere\",\"center\":[0,0,2],\"radius\":0.5,\"radiance\":[1,1,1]}]"
#define MIN_DOC "{\"format\":\"penumbra-scene/1\"," MIN_CAM ",\"film\":{\"width\":8,\"height\":8}," MIN_LIGHT "}"

static void defaults(void **state) {
    (void)state;
    pn_scene s;
    load_string_ok(MIN_DOC, &s);
    assert_null(s.purpose);
    assert_int_equal(s.nshapes, 0);
    assert_int_equal(s.nmaterials, 0);
    assert_int_equal(s.render.spp, 1);
    assert_int_equal(s.render.shadow_rays, 16);
    assert_int_equal(s.render.light_sampling, PN_LS_AREA);
    assert_int_equal(s.render.pattern, PN_PATTERN_STRATIFIED);
    assert_false(s.render.fixed_pattern);
    assert_int_equal(s.render.pixel_sampling, PN_PIXEL_CENTER);
    assert_int_equal(s.render.light_selection, PN_SELECT_POWER);
    assert_int_equal(s.render.mis_heuristic, PN_MIS_POWER);
    assert_int_equal(s.render.seed, 1);
    const pn_light *l = &s.lights[0];
    assert_true(l->visible_to_camera);
    assert_false(l->two_sided);
    assert_int_equal(l->emission, PN_EMISSION_LAMBERTIAN);
    assert_string_equal(s.path, "t.json");
    pn_scene_free(&s);
}

static void all_fields(void **state) {
    (void)state;
    const char *doc =
        "{\"format\":\"penumbra-scene/1\",\"purpose\":\"p\",\"notes\":\"n\","
        "\"camera\":{\"type\":\"perspective\",\"eye\":[1,2,3],\"look_at\":[1,5,3],\"up\":[0,0,2],\"fov_y\":45.5},"
        "\"film\":{\"width\":640,\"height\":360},"
        "\"materials\":{\"a\":{\"albedo\":[0.25,0.5,1]},\"b\":{\"albedo\":[0,0,0]}},"
        "\"shapes\":["
        " {\"type\":\"triangle\",\"vertices\":[[0,0,1],[1,0,1],[0,1,1]],\"material\":\"b\",\"visible_to_camera\":false},"
        " {\"type\":\"disk\",\"center\":[0,0,1],\"normal\":[0,0,-2],\"radius\":0.3,\"material\":\"a\"},"
        " {\"type\":\"sphere\",\"center\":[0,0,1],\"radius\":0.25,\"material\":\"b\"},"
        " {\"type\":\"mesh\",\"positions\":[[0,0,0],[1,0,0],[0,1,0],[1,1,0]],\"indices\":[[0,1,2],[2,1,3]],\"material\":\"a\"}],"
        "\"lights\":[{\"type\":\"disk\",\"center\":[0,0,3],\"normal\":[3,0,4],\"radius\":0.5,\"radiance\":[1,2,0],"
        " \"two_sided\":true,\"emission\":\"isotropic\",\"visible_to_camera\":false}],"
        "\"render\":{\"spp\":7,\"shadow_rays\":9,\"light_sampling\":\"solid-angle\",\"pattern\":\"sobol\","
        " \"fixed_pattern\":true,\"pixel_sampling\":\"jittered\",\"light_selection\":\"all\","
        " \"mis_heuristic\":\"balance\",\"seed\":9007199254740993}}";
    pn_scene s;
    load_string_ok(doc, &s);
    assert_string_equal(s.purpose, "p");
    assert_int_equal(s.camera.type, PN_CAMERA_PERSPECTIVE);
    expect_vec(s.camera.eye, 1, 2, 3);
    expect_vec(s.camera.look_at, 1, 5, 3);
    expect_vec(s.camera.up, 0, 0, 1); /* normalised on loading */
    assert_true(s.camera.fov_y == 45.5);
    assert_int_equal(s.film.width, 640);
    assert_int_equal(s.film.height, 360);
    assert_int_equal(s.nmaterials, 2);
    assert_string_equal(s.materials[0].name, "a");
    assert_string_equal(s.materials[1].name, "b");
    assert_true(s.materials[0].albedo[0] == 0.25 && s.materials[0].albedo[2] == 1);

    assert_int_equal(s.nshapes, 4);
    assert_int_equal(s.shapes[0].geom.type, PN_SHAPE_TRIANGLE);
    expect_vec(s.shapes[0].geom.u.triangle.v[1], 1, 0, 1);
    assert_int_equal(s.shapes[0].material, 1);
    assert_false(s.shapes[0].visible_to_camera);
    assert_int_equal(s.shapes[1].geom.type, PN_SHAPE_DISK);
    expect_vec(s.shapes[1].geom.u.disk.normal, 0, 0, -1); /* normalised */
    assert_true(s.shapes[1].geom.u.disk.radius == 0.3);
    assert_int_equal(s.shapes[1].material, 0);
    assert_true(s.shapes[1].visible_to_camera);
    assert_int_equal(s.shapes[2].geom.type, PN_SHAPE_SPHERE);
    assert_true(s.shapes[2].geom.u.sphere.radius == 0.25);
    const pn_geometry *m = &s.shapes[3].geom;
    assert_int_equal(m->type, PN_SHAPE_MESH);
    assert_int_equal(m->u.mesh.npositions, 4);
    assert_int_equal(m->u.mesh.ntriangles, 2);
    expect_vec(m->u.mesh.positions[3], 1, 1, 0);
    assert_int_equal(m->u.mesh.indices[1][0], 2);
    assert_int_equal(m->u.mesh.indices[1][2], 3);

    const pn_light *l = &s.lights[0];
    assert_int_equal(l->geom.type, PN_SHAPE_DISK);
    assert_true(fabs(l->geom.u.disk.normal.x - 0.6) < 1e-15 && fabs(l->geom.u.disk.normal.z - 0.8) < 1e-15);
    assert_true(l->radiance[0] == 1 && l->radiance[1] == 2 && l->radiance[2] == 0);
    assert_true(l->two_sided);
    assert_int_equal(l->emission, PN_EMISSION_ISOTROPIC);
    assert_false(l->visible_to_camera);

    assert_int_equal(s.render.spp, 7);
    assert_int_equal(s.render.shadow_rays, 9);
    assert_int_equal(s.render.light_sampling, PN_LS_SOLID_ANGLE);
    assert_int_equal(s.render.pattern, PN_PATTERN_SOBOL);
    assert_true(s.render.fixed_pattern);
    assert_int_equal(s.render.pixel_sampling, PN_PIXEL_JITTERED);
    assert_int_equal(s.render.light_selection, PN_SELECT_ALL);
    assert_int_equal(s.render.mis_heuristic, PN_MIS_BALANCE);
    assert_true(s.render.seed == 9007199254740993ull); /* beyond 2^53: read as an integer */
    pn_scene_free(&s);
}

static void tiny_vectors_normalise(void **state) {
    (void)state;
    /* tiny but non-zero directions are legal and come back unit length, without underflow */
    const char *doc =
        "{\"format\":\"penumbra-scene/1\","
        "\"camera\":{\"type\":\"orthographic\",\"eye\":[0,0,10],\"look_at\":[0,0,0],\"up\":[0,1e-200,0],"
        "\"width\":4,\"height\":4},\"film\":{\"width\":8,\"height\":8},"
        "\"lights\":[{\"type\":\"disk\",\"center\":[0,0,2],\"normal\":[0,0,-1e-300],\"radius\":0.5,"
        "\"radiance\":[1,1,1]}]}";
    pn_scene s;
    load_string_ok(doc, &s);
    expect_vec(s.camera.up, 0, 1, 0);
    expect_vec(s.lights[0].geom.u.disk.normal, 0, 0, -1);
    pn_scene_free(&s);
}

/* ---- the hash ------------------------------------------------------------------------------- */

static void hash_known_value(void **state) {
    (void)state;
    /* FNV-1a 64 of the sorted compact form
     * {"camera":{"eye":[0,0,10],"height":4,"look_at":[0,0,0],"type":"orthographic","up":[0,1,0],
     * "width":4},"film":{"height":8,"width":8},"format":"penumbra-scene/1","lights":[{"center":
     * [0,0,2],"radiance":[1,1,1],"radius":0.5,"type":"sphere"}]}, computed independently with
     * Python's json.dumps(sort_keys=True, separators=(",", ":")). */
    pn_scene s;
    load_string_ok(MIN_DOC, &s);
    assert_string_equal(s.hash, "a99f980a4ca8d20d");
    pn_scene_free(&s);
}

static void hash_ignores_layout(void **state) {
    (void)state;
    const char *reordered =
        "{\n  \"lights\" : [ { \"radiance\": [1, 1, 1], \"type\": \"sphere\", \"radius\": 0.5,\n"
        "  \"center\": [0, 0, 2] } ],\n\t\"film\": {\"height\": 8, \"width\": 8},\n"
        "  \"camera\": {\"up\": [0,1,0], \"width\": 4, \"height\": 4, \"type\": \"orthographic\","
        " \"eye\": [0,0,10], \"look_at\": [0,0,0]},\n  \"format\": \"penumbra-scene/1\"\n}\n";
    pn_scene a, b;
    load_string_ok(MIN_DOC, &a);
    load_string_ok(reordered, &b);
    assert_string_equal(a.hash, b.hash);
    pn_scene_free(&a);
    pn_scene_free(&b);
}

static void hash_sees_values(void **state) {
    (void)state;
    char doc[1024];
    snprintf(doc, sizeof doc, "%s", MIN_DOC);
    char *r = strstr(doc, "\"radius\":0.5");
    assert_non_null(r);
    memcpy(r, "\"radius\":0.6", 12);
    pn_scene a, b;
    load_string_ok(MIN_DOC, &a);
    load_string_ok(doc, &b);
    assert_string_not_equal(a.hash, b.hash);
    pn_scene_free(&a);
    pn_scene_free(&b);
}

static void file_and_string_agree(void **state) {
    (void)state;
    const char *path = SCENES "two_lights.json";
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    pn_scene a, b;
    load_ok(path, &a);
    load_string_ok(buf, &b);
    assert_string_equal(a.hash, b.hash);
    assert_int_equal(a.nlights, 2);
    assert_true(a.lights[1].geom.u.disk.radius == b.lights[1].geom.u.disk.radius);
    pn_scene_free(&a);
    pn_scene_free(&b);
}

/* ---- parse errors and files ----------------------------------------------------------------- */

static void expect_parse_error(const char *json, const char *expected) {
    pn_scene s, zero;
    memset(&zero, 0, sizeof zero);
    pn_error err = {0};
    assert_int_equal(pn_scene_load_string(json, "t.json", &s, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_string_equal(err.msg, expected);
    assert_memory_equal(&s, &zero, sizeof s);
}

static void malformed_json_has_line_col(void **state) {
    (void)state;
    /* the value is missing at line 2, column 12 (the '}') */
    expect_parse_error("{\"format\": \"penumbra-scene/1\",\n \"camera\": }",
                       "t.json:2:12: unexpected token near '}'");
}

static void trailing_garbage(void **state) {
    (void)state;
    expect_parse_error("{\"format\": \"penumbra-scene/1\"}\n{", "t.json:2:1: end of file expected near '{'");
}

static void duplicate_key(void **state) {
    (void)state;
    expect_parse_error("{\"format\": \"penumbra-scene/1\",\n\"format\": \"penumbra-scene/1\"}",
                       "t.json:2:8: duplicate object key near '\"format\"'");
}

static void nan_literal(void **state) {
    (void)state;
    /* JSON has no NaN: the parser rejects it, naming the token's last column (jansson's way) */
    expect_parse_error("{\"format\": \"penumbra-scene/1\", \"x\": NaN}", "t.json:1:39: invalid token near 'NaN'");
}

static void overflowing_literal(void **state) {
    (void)state;
    expect_parse_error("{\"format\": \"penumbra-scene/1\", \"x\": 1e400}",
                       "t.json:1:41: real number overflow near '1e400'");
}

static void missing_file(void **state) {
    (void)state;
    pn_scene s;
    pn_error err = {0};
    assert_int_equal(pn_scene_load(PN_SOURCE_DIR "/scenes/no_such_scene.json", &s, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_string_equal(err.msg, PN_SOURCE_DIR "/scenes/no_such_scene.json: cannot open: No such file or directory");
    assert_null(s.lights);
}

static void directory_is_not_a_scene(void **state) {
    (void)state;
    pn_scene s;
    pn_error err = {0};
    assert_int_equal(pn_scene_load(PN_SOURCE_DIR "/scenes", &s, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_string_equal(err.msg, PN_SOURCE_DIR "/scenes: cannot open: Is a directory");
}

static void bad_fixture_files(void **state) {
    (void)state;
    /* the same checks through the file path: a file name, not "t.json", leads the message */
    pn_scene s;
    pn_error err = {0};
    const char *path = PN_SOURCE_DIR "/tests/data/scenes/bad_radius.json";
    assert_int_equal(pn_scene_load(path, &s, &err), -1);
    assert_string_equal(err.msg, PN_SOURCE_DIR "/tests/data/scenes/bad_radius.json: lights[0].radius: must be > 0, got -1");
    pn_error_clear(&err);
    path = PN_SOURCE_DIR "/tests/data/scenes/truncated.json";
    assert_int_equal(pn_scene_load(path, &s, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_non_null(strstr(err.msg, "/tests/data/scenes/truncated.json:4:"));
}

/* ---- enum names ----------------------------------------------------------------------------- */

static void enum_names_round_trip(void **state) {
    (void)state;
    static const char *const ls[] = {"area", "solid-angle", "hemisphere", "cosine", "mis", "projected-solid-angle"};
    static const char *const pat[] = {"independent", "grid", "stratified", "halton", "sobol"};
    static const char *const pix[] = {"center", "jittered"};
    static const char *const sel[] = {"power", "uniform", "all"};
    static const char *const mis[] = {"balance", "power"};
    for (int i = 0; i < PN_LS_COUNT; ++i) {
        pn_light_sampling v;
        assert_string_equal(pn_light_sampling_name((pn_light_sampling)i), ls[i]);
        assert_int_equal(pn_light_sampling_parse(ls[i], &v), 0);
        assert_int_equal(v, i);
    }
    for (int i = 0; i < PN_PATTERN_COUNT; ++i) {
        pn_pattern v;
        assert_string_equal(pn_pattern_name((pn_pattern)i), pat[i]);
        assert_int_equal(pn_pattern_parse(pat[i], &v), 0);
        assert_int_equal(v, i);
    }
    for (int i = 0; i < PN_PIXEL_COUNT; ++i) {
        pn_pixel_sampling v;
        assert_string_equal(pn_pixel_sampling_name((pn_pixel_sampling)i), pix[i]);
        assert_int_equal(pn_pixel_sampling_parse(pix[i], &v), 0);
        assert_int_equal(v, i);
    }
    for (int i = 0; i < PN_SELECT_COUNT; ++i) {
        pn_light_selection v;
        assert_string_equal(pn_light_selection_name((pn_light_selection)i), sel[i]);
        assert_int_equal(pn_light_selection_parse(sel[i], &v), 0);
        assert_int_equal(v, i);
    }
    for (int i = 0; i < PN_MIS_COUNT; ++i) {
        pn_mis_heuristic v;
        assert_string_equal(pn_mis_heuristic_name((pn_mis_heuristic)i), mis[i]);
        assert_int_equal(pn_mis_heuristic_parse(mis[i], &v), 0);
        assert_int_equal(v, i);
    }
    assert_string_equal(pn_shape_type_name(PN_SHAPE_PARALLELOGRAM), "parallelogram");
    assert_string_equal(pn_shape_type_name(PN_SHAPE_MESH), "mesh");
}

static void enum_parse_rejects(void **state) {
    (void)state;
    pn_light_sampling ls = PN_LS_MIS;
    pn_pattern pat = PN_PATTERN_GRID;
    assert_int_equal(pn_light_sampling_parse("solid_angle", &ls), -1);
    assert_int_equal(ls, PN_LS_MIS); /* untouched on failure */
    assert_int_equal(pn_pattern_parse("Stratified", &pat), -1);
    assert_int_equal(pn_pattern_parse("", &pat), -1);
    assert_int_equal(pn_pattern_parse(NULL, &pat), -1);
    assert_int_equal(pat, PN_PATTERN_GRID);
    assert_string_equal(pn_light_sampling_name(PN_LS_COUNT), "(invalid)");
    assert_string_equal(pn_pattern_name((pn_pattern)-1), "(invalid)");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(canonical_scenes_load),
        cmocka_unit_test(soft_shadow_values),
        cmocka_unit_test(cornell_box_values),
        cmocka_unit_test(bench_heavy_is_heavy),
        cmocka_unit_test(defaults),
        cmocka_unit_test(all_fields),
        cmocka_unit_test(tiny_vectors_normalise),
        cmocka_unit_test(hash_known_value),
        cmocka_unit_test(hash_ignores_layout),
        cmocka_unit_test(hash_sees_values),
        cmocka_unit_test(file_and_string_agree),
        cmocka_unit_test(malformed_json_has_line_col),
        cmocka_unit_test(trailing_garbage),
        cmocka_unit_test(duplicate_key),
        cmocka_unit_test(nan_literal),
        cmocka_unit_test(overflowing_literal),
        cmocka_unit_test(missing_file),
        cmocka_unit_test(directory_is_not_a_scene),
        cmocka_unit_test(bad_fixture_files),
        cmocka_unit_test(enum_names_round_trip),
        cmocka_unit_test(enum_parse_rejects),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
