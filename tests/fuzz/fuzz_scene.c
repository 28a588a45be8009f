/* fuzz_scene.c - fuzz target: the scene loader, and a tiny render of every scene it accepts.
 *
 * Input: the bytes of a scene file. Checked properties:
 *   - rejected input: exit status PN_EXIT_BAD_INPUT, a one-line message starting with the file
 *     name, *out left zeroed;
 *   - accepted input: the documented invariants of pn_scene (limits, at least one light, valid
 *     material indices, unit disk normals, finite values, a 16-hex-digit hash), and then "a
 *     valid scene never yields NaN/Inf": the scene is rendered at <= 4x3 pixels,
 *     1 eye ray, <= 4 shadow rays, with the estimator the scene names, and every pixel value and
 *     variance must be finite and >= 0. */
#include <math.h>
#include <stdint.h>

#include "fuzz_common.h"
#include "penumbra/render/render.h"
#include "penumbra/scene/scene.h"
#include "penumbra/geometry/world.h"

#define NAME "fuzz.json"

static int finite3(pn_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

static void check_geometry(const pn_geometry *g) {
    switch (g->type) {
    case PN_SHAPE_PARALLELOGRAM:
        PN_FUZZ_REQUIRE(finite3(g->u.parallelogram.origin) && finite3(g->u.parallelogram.edge1) &&
                            finite3(g->u.parallelogram.edge2), "parallelogram");
        break;
    case PN_SHAPE_TRIANGLE:
        for (int i = 0; i < 3; ++i) PN_FUZZ_REQUIRE(finite3(g->u.triangle.v[i]), "triangle");
        break;
    case PN_SHAPE_DISK:
        PN_FUZZ_REQUIRE(g->u.disk.radius >= 1e-12 && isfinite(g->u.disk.radius), "disk radius");
        PN_FUZZ_REQUIRE(fabs(pn_length(g->u.disk.normal) - 1.0) < 1e-12, "disk normal not unit");
        break;
    case PN_SHAPE_SPHERE:
        PN_FUZZ_REQUIRE(g->u.sphere.radius >= 1e-12 && isfinite(g->u.sphere.radius), "sphere radius");
        PN_FUZZ_REQUIRE(finite3(g->u.sphere.center), "sphere centre");
        break;
    case PN_SHAPE_MESH:
        PN_FUZZ_REQUIRE(g->u.mesh.ntriangles > 0, "mesh without triangles");
        for (size_t t = 0; t < g->u.mesh.ntriangles; ++t)
            for (int k = 0; k < 3; ++k)
                PN_FUZZ_REQUIRE(g->u.mesh.indices[t][k] < g->u.mesh.npositions, "mesh index");
        break;
    default: pn_fuzz_fail("unknown shape type", NULL);
    }
}

static void check_scene(const pn_scene *s) {
    PN_FUZZ_REQUIRE(s->nlights >= 1, "no light accepted");
    PN_FUZZ_REQUIRE(s->film.width >= 1 && s->film.width <= PN_MAX_FILM_DIM, "film width");
    PN_FUZZ_REQUIRE(s->film.height >= 1 && s->film.height <= PN_MAX_FILM_DIM, "film height");
    PN_FUZZ_REQUIRE((uint64_t)s->film.width * (uint64_t)s->film.height <= PN_MAX_FILM_PIXELS, "film pixels");
    PN_FUZZ_REQUIRE(s->render.spp >= 1 && s->render.spp <= PN_MAX_SAMPLES, "spp");
    PN_FUZZ_REQUIRE(s->render.shadow_rays >= 1 && s->render.shadow_rays <= PN_MAX_SAMPLES, "shadow_rays");
    PN_FUZZ_REQUIRE(strlen(s->hash) == 16 && strspn(s->hash, "0123456789abcdef") == 16, s->hash);
    for (size_t i = 0; i < s->nshapes; ++i) {
        PN_FUZZ_REQUIRE(s->shapes[i].material < s->nmaterials, "dangling material index");
        check_geometry(&s->shapes[i].geom);
    }
    for (size_t i = 0; i < s->nlights; ++i) {
        const double *L = s->lights[i].radiance;
        PN_FUZZ_REQUIRE(L[0] >= 0 && L[1] >= 0 && L[2] >= 0 && isfinite(L[0] + L[1] + L[2]), "radiance");
        PN_FUZZ_REQUIRE(L[0] + L[1] + L[2] > 0, "black light accepted");
        check_geometry(&s->lights[i].geom);
    }
    for (size_t i = 0; i < s->nmaterials; ++i)
        for (int c = 0; c < 3; ++c)
            PN_FUZZ_REQUIRE(s->materials[i].albedo[c] >= 0 && s->materials[i].albedo[c] <= 1, "albedo");
}

/* Renders a few pixels of an accepted scene; every value must be finite and non-negative. */
static void render_tiny(pn_scene *s) {
    if (s->film.width > 4) s->film.width = 4;
    if (s->film.height > 3) s->film.height = 3;
    s->render.spp = 1;
    if (s->render.shadow_rays > 4) s->render.shadow_rays = 4;
    pn_error err = {0};
    pn_world *world = NULL;
    if (pn_world_build(s, &world, &err)) {
        /* Only running out of memory may fail here: the loader accepted the scene. */
        PN_FUZZ_REQUIRE(err.status == PN_EXIT_RUNTIME, err.msg);
        return;
    }
    pn_integrator it;
    if (pn_integrator_init(&it, s, world, &s->render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err)) {
        PN_FUZZ_REQUIRE(err.status == PN_EXIT_RUNTIME, err.msg);
        pn_world_free(world);
        return;
    }
    pn_image img = {0};
    pn_render_stats st;
    if (pn_render_image(&it, 1, true, &img, &st, &err) == 0) {
        size_t n = pn_image_plane_floats(&img);
        char where[96];
        for (size_t i = 0; i < n; ++i) {
            snprintf(where, sizeof where, "pixel %zu channel %zu: value %g variance %g", i / 3, i % 3,
                     (double)img.rgb[i], img.var ? (double)img.var[i] : 0.0);
            PN_FUZZ_REQUIRE(isfinite(img.rgb[i]) && img.rgb[i] >= 0, where);
            PN_FUZZ_REQUIRE(!img.var || (isfinite(img.var[i]) && img.var[i] >= 0), where);
        }
    } else {
        PN_FUZZ_REQUIRE(err.status == PN_EXIT_RUNTIME, err.msg);
    }
    pn_image_free(&img);
    pn_integrator_free(&it);
    pn_world_free(world);
}

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size) {
    /* An exact-size copy plus the terminator, so reading past the text is caught by ASan. */
    char *text = malloc(size + 1);
    if (!text) return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    pn_scene s;
    pn_error err = {0};
    if (pn_scene_load_string(text, NAME, &s, &err) != 0) {
        /* Bad input is status 2; only a failed allocation may be a runtime error. */
        PN_FUZZ_REQUIRE(err.status == PN_EXIT_BAD_INPUT ||
                            (err.status == PN_EXIT_RUNTIME && strstr(err.msg, "memory")), err.msg);
        pn_fuzz_check_message(err.msg, NAME);
        PN_FUZZ_REQUIRE(pn_fuzz_all_zero(&s, sizeof s), "scene not zeroed after an error");
    } else {
        PN_FUZZ_REQUIRE(err.status == 0, err.msg);
        check_scene(&s);
        render_tiny(&s);
        pn_scene_free(&s);
    }
    free(text);
    return 0;
}
