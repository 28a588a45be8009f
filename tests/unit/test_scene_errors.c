/* test_scene_errors.c - one test per class of rejected scene input.
 *
 * Each case is a small scene that differs from a valid one in one place, and the exact one-line
 * message expected for it: file, JSON path, problem and the offending value. The expected
 * strings are written by hand from the format's rules (docs/scene-format.md), not captured from
 * the loader. To keep the table readable the JSON is written with single quotes, turned into
 * double quotes before loading; the expected messages get the same treatment. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "penumbra/scene/scene.h"

#define CAM "{'type':'orthographic','eye':[0,0,10],'look_at':[0,0,0],'up':[0,1,0],'width':4,'height':4}"
#define FILM "{'width':8,'height':8}"
#define MATS "{'ground':{'albedo':[0.5,0.5,0.5]}}"
#define SHAPES "[{'type':'parallelogram','origin':[-2,-2,0],'edge1':[4,0,0],'edge2':[0,4,0],'material':'ground'}]"
#define LIGHTS "[{'type':'parallelogram','origin':[-0.5,-0.5,2],'edge1':[0,1,0],'edge2':[1,0,0],'radiance':[1,1,1]}]"
#define SPHERE_LIGHT(extra) "[{'type':'sphere','center':[0,0,2],'radius':0.5,'radiance':[1,1,1]" extra "}]"
#define MESH(pos, idx) "[{'type':'mesh','positions':" pos ",'indices':" idx ",'material':'ground'}]"
#define TRI3 "[[0,0,1],[1,0,1],[0,1,1]]"

typedef struct bad_case {
    const char *name;
    const char *raw; /* whole document; else the parts below replace the valid scene's */
    const char *cam, *film, *mats, *shapes, *lights, *extra;
    const char *expected;
} bad_case;

static const bad_case cases[] = {
    /* document level */
    {"root_not_object", .raw = "[1,2]", .expected = "t.json: top level: must be an object, got [1,2]"},
    {"missing_format", .raw = "{'camera':" CAM ",'film':" FILM ",'lights':" LIGHTS "}",
     .expected = "t.json: format: missing required key"},
    {"wrong_format", .raw = "{'format':'penumbra-scene/2','camera':" CAM ",'film':" FILM ",'lights':" LIGHTS "}",
     .expected = "t.json: format: must be 'penumbra-scene/1', got 'penumbra-scene/2'"},
    {"unknown_top_key", .extra = ",'colour':1",
     .expected = "t.json: colour: unknown key (allowed: format, purpose, notes, camera, film, "
                 "materials, shapes, lights, render)"},
    {"purpose_not_string", .extra = ",'purpose':42", .expected = "t.json: purpose: must be a string, got 42"},
    {"notes_not_string", .extra = ",'notes':['a']", .expected = "t.json: notes: must be a string, got ['a']"},
    {"missing_block", .raw = "{'format':'penumbra-scene/1','camera':" CAM ",'lights':" LIGHTS "}",
     .expected = "t.json: film: missing required key"},
    {"missing_lights", .raw = "{'format':'penumbra-scene/1','camera':" CAM ",'film':" FILM "}",
     .expected = "t.json: lights: missing required key"},
    {"no_lights", .lights = "[]", .expected = "t.json: lights: must contain at least one light, got []"},
    {"block_not_object", .film = "[8,8]", .expected = "t.json: film: must be an object, got [8,8]"},
    {"shapes_not_array", .shapes = "{}", .expected = "t.json: shapes: must be an array, got {}"},
    {"materials_not_object", .mats = "[]", .expected = "t.json: materials: must be an object, got []"},
    /* camera */
    {"unknown_camera_key",
     .cam = "{'type':'orthographic','eye':[0,0,10],'look_at':[0,0,0],'up':[0,1,0],'width':4,'height':4,'fov_y':40}",
     .expected = "t.json: camera.fov_y: unknown key (allowed: type, eye, look_at, up, width, height)"},
    {"unknown_camera_type", .cam = "{'type':'fisheye','eye':[0,0,10],'look_at':[0,0,0],'up':[0,1,0]}",
     .expected = "t.json: camera.type: must be one of orthographic|perspective, got 'fisheye'"},
    {"missing_required_key", .cam = "{'type':'orthographic','look_at':[0,0,0],'up':[0,1,0],'width':4,'height':4}",
     .expected = "t.json: camera.eye: missing required key"},
    {"missing_type_specific_key", .cam = "{'type':'perspective','eye':[0,0,10],'look_at':[0,0,0],'up':[0,1,0]}",
     .expected = "t.json: camera.fov_y: missing required key"},
    {"wrong_type_number",
     .cam = "{'type':'orthographic','eye':[0,0,10],'look_at':[0,0,0],'up':[0,1,0],'width':'4','height':4}",
     .expected = "t.json: camera.width: must be a number, got '4'"},
    {"view_size_zero",
     .cam = "{'type':'orthographic','eye':[0,0,10],'look_at':[0,0,0],'up':[0,1,0],'width':0,'height':4}",
     .expected = "t.json: camera.width: must be > 0, got 0"},
    {"fov_out_of_range",
     .cam = "{'type':'perspective','eye':[0,0,10],'look_at':[0,0,0],'up':[0,1,0],'fov_y':180}",
     .expected = "t.json: camera.fov_y: must be in (0, 180) degrees, got 180"},
    {"eye_equals_look_at",
     .cam = "{'type':'orthographic','eye':[0,0,10],'look_at':[0,0,10],'up':[0,1,0],'width':4,'height':4}",
     .expected = "t.json: camera.look_at: must differ from camera.eye, got [0,0,10]"},
    {"up_parallel",
     .cam = "{'type':'orthographic','eye':[0,0,10],'look_at':[0,0,0],'up':[0,0,2],'width':4,'height':4}",
     .expected = "t.json: camera.up: must not be parallel to the view direction (look_at - eye), got [0,0,2]"},
    {"eye_near_look_at",
     .cam = "{'type':'orthographic','eye':[0,0,0],'look_at':[0,0,1e-200],'up':[0,1,0],'width':4,'height':4}",
     .expected = "t.json: camera.look_at: must differ from camera.eye, got [0,0,1e-200]"},
    {"up_zero",
     .cam = "{'type':'orthographic','eye':[0,0,10],'look_at':[0,0,0],'up':[0,0,0],'width':4,'height':4}",
     .expected = "t.json: camera.up: must be non-zero, got [0,0,0]"},
    {"vector_not_3",
     .cam = "{'type':'orthographic','eye':[0,10],'look_at':[0,0,0],'up':[0,1,0],'width':4,'height':4}",
     .expected = "t.json: camera.eye: must be an array of 3 numbers, got [0,10]"},
    /* film */
    {"unknown_film_key", .film = "{'width':8,'height':8,'depth':1}",
     .expected = "t.json: film.depth: unknown key (allowed: width, height)"},
    {"film_zero", .film = "{'width':0,'height':8}", .expected = "t.json: film.width: must be in [1, 16384], got 0"},
    {"film_not_integer", .film = "{'width':8.5,'height':8}", .expected = "t.json: film.width: must be an integer, got 8.5"},
    {"film_side_too_large", .film = "{'width':8,'height':20000}",
     .expected = "t.json: film.height: must be in [1, 16384], got 20000"},
    {"film_too_large", .film = "{'width':16384,'height':16384}",
     .expected = "t.json: film: width x height must be <= 67108864 pixels, got 16384 x 16384"},
    /* materials */
    {"unknown_material_key", .mats = "{'ground':{'albedo':[0.5,0.5,0.5],'specular':1}}",
     .expected = "t.json: materials.ground.specular: unknown key (allowed: albedo)"},
    {"material_missing_albedo", .mats = "{'ground':{}}", .expected = "t.json: materials.ground.albedo: missing required key"},
    {"albedo_above_one", .mats = "{'ground':{'albedo':[0.5,1.5,0.5]}}",
     .expected = "t.json: materials.ground.albedo[1]: must be in [0, 1], got 1.5"},
    {"albedo_negative", .mats = "{'ground':{'albedo':[-0.1,0.5,0.5]}}",
     .expected = "t.json: materials.ground.albedo[0]: must be in [0, 1], got -0.1"},
    {"unknown_material",
     .shapes = "[{'type':'parallelogram','origin':[-2,-2,0],'edge1':[4,0,0],'edge2':[0,4,0],'material':'grnd'}]",
     .expected = "t.json: shapes[0].material: not defined in materials, got 'grnd'"},
    /* shapes */
    {"shape_not_object", .shapes = "[3]", .expected = "t.json: shapes[0]: must be an object, got 3"},
    {"shape_missing_type", .shapes = "[{'center':[0,0,1],'radius':0.3,'material':'ground'}]",
     .expected = "t.json: shapes[0].type: missing required key"},
    {"unknown_shape_type", .shapes = "[{'type':'cube','material':'ground'}]",
     .expected = "t.json: shapes[0].type: must be one of parallelogram|triangle|disk|sphere|mesh, got 'cube'"},
    {"unknown_shape_key", .shapes = "[{'type':'sphere','center':[0,0,1],'radiuss':0.3,'material':'ground'}]",
     .expected = "t.json: shapes[0].radiuss: unknown key (allowed: type, center, radius, material, visible_to_camera)"},
    {"key_of_other_type", .shapes = "[{'type':'sphere','center':[0,0,1],'radius':0.3,'normal':[0,0,1],'material':'ground'}]",
     .expected = "t.json: shapes[0].normal: unknown key (allowed: type, center, radius, material, visible_to_camera)"},
    {"missing_material", .shapes = "[{'type':'sphere','center':[0,0,1],'radius':0.3}]",
     .expected = "t.json: shapes[0].material: missing required key"},
    {"wrong_type_string", .shapes = "[{'type':'sphere','center':[0,0,1],'radius':0.3,'material':3}]",
     .expected = "t.json: shapes[0].material: must be a string, got 3"},
    {"wrong_type_bool",
     .shapes = "[{'type':'sphere','center':[0,0,1],'radius':0.3,'material':'ground','visible_to_camera':1}]",
     .expected = "t.json: shapes[0].visible_to_camera: must be true or false, got 1"},
    {"zero_radius", .shapes = "[{'type':'sphere','center':[0,0,1],'radius':0,'material':'ground'}]",
     .expected = "t.json: shapes[0].radius: must be > 0, got 0"},
    {"tiny_radius", .shapes = "[{'type':'sphere','center':[0,0,1],'radius':1e-13,'material':'ground'}]",
     .expected = "t.json: shapes[0].radius: must be >= 1e-12, got 1e-13"},
    {"degenerate_parallelogram",
     .shapes = "[{'type':'parallelogram','origin':[0,0,0],'edge1':[1,0,0],'edge2':[2,0,0],'material':'ground'}]",
     .expected = "t.json: shapes[0]: degenerate parallelogram: edge1 and edge2 are zero or parallel"},
    {"zero_edge",
     .shapes = "[{'type':'parallelogram','origin':[0,0,0],'edge1':[1,0,0],'edge2':[0,0,0],'material':'ground'}]",
     .expected = "t.json: shapes[0]: degenerate parallelogram: edge1 and edge2 are zero or parallel"},
    {"collinear_triangle", .shapes = "[{'type':'triangle','vertices':[[0,0,1],[1,1,1],[2,2,1]],'material':'ground'}]",
     .expected = "t.json: shapes[0].vertices: degenerate triangle (collinear or repeated vertices), got [[0,0,1],[1,1,1],[2,2,1]]"},
    {"triangle_two_vertices", .shapes = "[{'type':'triangle','vertices':[[0,0,1],[1,0,1]],'material':'ground'}]",
     .expected = "t.json: shapes[0].vertices: must be an array of 3 points, got [[0,0,1],[1,0,1]]"},
    {"vector_bad_element", .shapes = "[{'type':'triangle','vertices':[[0,0,1],[1,'x',1],[0,1,1]],'material':'ground'}]",
     .expected = "t.json: shapes[0].vertices[1][1]: must be a number, got 'x'"},
    {"zero_normal", .shapes = "[{'type':'disk','center':[0,0,1],'normal':[0,0,0],'radius':1,'material':'ground'}]",
     .expected = "t.json: shapes[0].normal: must be non-zero, got [0,0,0]"},
    {"huge_value",
     .shapes = "[{'type':'parallelogram','origin':[1e300,0,0],'edge1':[1,0,0],'edge2':[0,1,0],'material':'ground'}]",
     .expected = "t.json: shapes[0].origin[0]: must be a finite number of magnitude <= 1e12, got 1e+300"},
    {"mesh_index_out_of_range", .shapes = MESH(TRI3, "[[0,1,3]]"),
     .expected = "t.json: shapes[0].indices[0][2]: must be in [0, 2], got 3"},
    {"mesh_negative_index", .shapes = MESH(TRI3, "[[-1,1,2]]"),
     .expected = "t.json: shapes[0].indices[0][0]: must be in [0, 2], got -1"},
    {"mesh_index_not_integer", .shapes = MESH(TRI3, "[[0,1.0,2]]"),
     .expected = "t.json: shapes[0].indices[0][1]: must be an integer, got 1.0"},
    {"mesh_bad_triple", .shapes = MESH(TRI3, "[[0,1]]"),
     .expected = "t.json: shapes[0].indices[0]: must be an array of 3 integer indices, got [0,1]"},
    {"mesh_degenerate_triangle", .shapes = MESH(TRI3, "[[0,1,2],[0,1,1]]"),
     .expected = "t.json: shapes[0].indices[1]: degenerate triangle (collinear or repeated vertices), got [0,1,1]"},
    {"mesh_no_triangles", .shapes = MESH(TRI3, "[]"),
     .expected = "t.json: shapes[0].indices: must be a non-empty array of [i, j, k] triangles, got []"},
    {"mesh_no_positions", .shapes = MESH("[]", "[[0,1,2]]"),
     .expected = "t.json: shapes[0].positions: must be a non-empty array of 3-vectors, got []"},
    {"mesh_bad_position", .shapes = MESH("[[0,0,1],[1,0,1],[0,1]]", "[[0,1,2]]"),
     .expected = "t.json: shapes[0].positions[2]: must be an array of 3 numbers, got [0,1]"},
    /* lights */
    {"unknown_light_key", .lights = SPHERE_LIGHT(",'material':'ground'"),
     .expected = "t.json: lights[0].material: unknown key (allowed: type, center, radius, radiance, two_sided, "
                 "emission, visible_to_camera)"},
    {"negative_radius", .lights = "[{'type':'disk','center':[0,0,2],'normal':[0,0,-1],'radius':-1,'radiance':[1,1,1]}]",
     .expected = "t.json: lights[0].radius: must be > 0, got -1"},
    {"missing_radiance", .lights = "[{'type':'sphere','center':[0,0,2],'radius':0.5}]",
     .expected = "t.json: lights[0].radiance: missing required key"},
    {"negative_radiance", .lights = "[{'type':'sphere','center':[0,0,2],'radius':0.5,'radiance':[1,-1,1]}]",
     .expected = "t.json: lights[0].radiance[1]: must be >= 0, got -1"},
    {"zero_radiance", .lights = "[{'type':'sphere','center':[0,0,2],'radius':0.5,'radiance':[0,0,0.0]}]",
     .expected = "t.json: lights[0].radiance: must not be all zero (a light that emits nothing), got [0,0,0.0]"},
    {"unknown_emission", .lights = SPHERE_LIGHT(",'emission':'phong'"),
     .expected = "t.json: lights[0].emission: must be one of lambertian|isotropic, got 'phong'"},
    {"two_sided_not_bool", .lights = SPHERE_LIGHT(",'two_sided':'yes'"),
     .expected = "t.json: lights[0].two_sided: must be true or false, got 'yes'"},
    {"degenerate_light", .lights = "[{'type':'triangle','vertices':[[0,0,2],[1,0,2],[1,0,2]],'radiance':[1,1,1]}]",
     .expected = "t.json: lights[0].vertices: degenerate triangle (collinear or repeated vertices), got [[0,0,2],[1,0,2],[1,0,2]]"},
    /* render */
    {"unknown_render_key", .extra = ",'render':{'spp':4,'samples':3}",
     .expected = "t.json: render.samples: unknown key (allowed: spp, shadow_rays, light_sampling, pattern, "
                 "fixed_pattern, pixel_sampling, light_selection, mis_heuristic, seed)"},
    {"spp_zero", .extra = ",'render':{'spp':0}", .expected = "t.json: render.spp: must be in [1, 1048576], got 0"},
    {"spp_too_large", .extra = ",'render':{'spp':1048577}",
     .expected = "t.json: render.spp: must be in [1, 1048576], got 1048577"},
    {"shadow_rays_zero", .extra = ",'render':{'shadow_rays':0}",
     .expected = "t.json: render.shadow_rays: must be in [1, 1048576], got 0"},
    {"seed_negative", .extra = ",'render':{'seed':-1}", .expected = "t.json: render.seed: must be >= 0, got -1"},
    {"seed_not_integer", .extra = ",'render':{'seed':1.5}", .expected = "t.json: render.seed: must be an integer, got 1.5"},
    {"unknown_light_sampling", .extra = ",'render':{'light_sampling':'importance'}",
     .expected = "t.json: render.light_sampling: must be one of area|solid-angle|hemisphere|cosine|mis|projected-solid-angle, got 'importance'"},
    {"unknown_pattern", .extra = ",'render':{'pattern':'random'}",
     .expected = "t.json: render.pattern: must be one of independent|grid|stratified|halton|sobol, got 'random'"},
    {"unknown_pixel_sampling", .extra = ",'render':{'pixel_sampling':'centre'}",
     .expected = "t.json: render.pixel_sampling: must be one of center|jittered, got 'centre'"},
    {"unknown_light_selection", .extra = ",'render':{'light_selection':'one'}",
     .expected = "t.json: render.light_selection: must be one of power|uniform|all, got 'one'"},
    {"unknown_mis_heuristic", .extra = ",'render':{'mis_heuristic':'max'}",
     .expected = "t.json: render.mis_heuristic: must be one of balance|power, got 'max'"},
    {"fixed_pattern_not_bool", .extra = ",'render':{'fixed_pattern':0}",
     .expected = "t.json: render.fixed_pattern: must be true or false, got 0"},
    {"render_not_object", .extra = ",'render':4", .expected = "t.json: render: must be an object, got 4"},
};

/* Replaces single quotes by double quotes (see the file comment). */
static char *requote(const char *s) {
    char *r = malloc(strlen(s) + 1);
    assert_non_null(r);
    for (size_t i = 0;; ++i) {
        r[i] = s[i] == '\'' ? '"' : s[i];
        if (!s[i]) break;
    }
    return r;
}

static void run_case(void **state) {
    const bad_case *k = *state;
    char doc[4096];
    if (k->raw) {
        snprintf(doc, sizeof doc, "%s", k->raw);
    } else {
        snprintf(doc, sizeof doc,
                 "{'format':'penumbra-scene/1','camera':%s,'film':%s,'materials':%s,'shapes':%s,"
                 "'lights':%s%s}",
                 k->cam ? k->cam : CAM, k->film ? k->film : FILM, k->mats ? k->mats : MATS,
                 k->shapes ? k->shapes : SHAPES, k->lights ? k->lights : LIGHTS,
                 k->extra ? k->extra : "");
    }
    char *json = requote(doc), *expected = requote(k->expected);
    pn_scene s, zero;
    memset(&s, 0x5a, sizeof s); /* must come back zeroed */
    memset(&zero, 0, sizeof zero);
    pn_error err = {0};
    assert_int_equal(pn_scene_load_string(json, "t.json", &s, &err), -1);
    assert_int_equal(err.status, PN_EXIT_BAD_INPUT);
    assert_string_equal(err.msg, expected);
    assert_memory_equal(&s, &zero, sizeof s);
    free(json);
    free(expected);
}

/* The base scene itself must load, or every case above would pass for the wrong reason. */
static void base_scene_is_valid(void **state) {
    (void)state;
    char doc[4096];
    snprintf(doc, sizeof doc,
             "{'format':'penumbra-scene/1','camera':%s,'film':%s,'materials':%s,'shapes':%s,'lights':%s}",
             CAM, FILM, MATS, SHAPES, LIGHTS);
    char *json = requote(doc);
    pn_scene s;
    pn_error err = {0};
    assert_int_equal(pn_scene_load_string(json, "t.json", &s, &err), 0);
    assert_int_equal(s.nshapes, 1);
    assert_int_equal(s.nlights, 1);
    pn_scene_free(&s);
    free(json);
}

int main(void) {
    enum { N = sizeof cases / sizeof cases[0] };
    struct CMUnitTest tests[N + 1];
    tests[0] = (struct CMUnitTest){"base_scene_is_valid", base_scene_is_valid, NULL, NULL, NULL};
    for (size_t i = 0; i < N; ++i)
        tests[i + 1] = (struct CMUnitTest){cases[i].name, run_case, NULL, NULL, (void *)&cases[i]};
    return _cmocka_run_group_tests("scene_errors", tests, N + 1, NULL, NULL);
}
