/* scene.c - the strict scene loader (format: docs/scene-format.md).
 *
 * Reading order: the document must parse (jansson reports line:column), declare the format, and
 * then every block is checked key by key. Nothing is accepted silently: an unknown key is a typo
 * that would otherwise change a validation run without anyone noticing. */
#define _POSIX_C_SOURCE 200809L
#include "penumbra/scene/scene.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "scene/scene_json.h"

#define PN_SCENE_FORMAT "penumbra-scene/1"

/* ---- names used in JSON and on the command line ------------------------------------------ */

static const char *const light_sampling_names[PN_LS_COUNT] = {"area", "solid-angle", "hemisphere",
                                                              "cosine", "mis", "projected-solid-angle"};
static const char *const pattern_names[PN_PATTERN_COUNT] = {"independent", "grid", "stratified",
                                                            "halton", "sobol"};
static const char *const pixel_sampling_names[PN_PIXEL_COUNT] = {"center", "jittered"};
static const char *const light_selection_names[PN_SELECT_COUNT] = {"power", "uniform", "all"};
static const char *const mis_heuristic_names[PN_MIS_COUNT] = {"balance", "power"};
static const char *const shape_type_names[] = {"parallelogram", "triangle", "disk", "sphere", "mesh"};
#define PN_SHAPE_TYPE_COUNT ((int)(sizeof shape_type_names / sizeof shape_type_names[0]))
static const char *const camera_type_names[] = {"orthographic", "perspective"};
static const char *const emission_names[] = {"lambertian", "isotropic"};

static const char *name_of(const char *const *names, int count, int v) {
    return v >= 0 && v < count ? names[v] : "(invalid)";
}

static int parse_name(const char *const *names, int count, const char *s, int *out) {
    for (int i = 0; s && i < count; ++i) {
        if (strcmp(s, names[i]) == 0) {
            *out = i;
            return 0;
        }
    }
    return -1;
}

/* One name/parse pair per enum, all over the same two table routines. */
#define PN_ENUM_NAMES(fn, type, table, count)                                        \
    const char *pn_##fn##_name(type v) { return name_of(table, count, (int)v); }      \
    int pn_##fn##_parse(const char *s, type *out) {                                   \
        int i;                                                                        \
        if (parse_name(table, count, s, &i)) return -1;                              \
        *out = (type)i;                                                               \
        return 0;                                                                     \
    }

PN_ENUM_NAMES(light_sampling, pn_light_sampling, light_sampling_names, PN_LS_COUNT)
PN_ENUM_NAMES(pattern, pn_pattern, pattern_names, PN_PATTERN_COUNT)
PN_ENUM_NAMES(pixel_sampling, pn_pixel_sampling, pixel_sampling_names, PN_PIXEL_COUNT)
PN_ENUM_NAMES(light_selection, pn_light_selection, light_selection_names, PN_SELECT_COUNT)
PN_ENUM_NAMES(mis_heuristic, pn_mis_heuristic, mis_heuristic_names, PN_MIS_COUNT)

const char *pn_shape_type_name(pn_shape_type t) {
    return name_of(shape_type_names, PN_SHAPE_TYPE_COUNT, (int)t);
}

/* ---- loader state ------------------------------------------------------------------------- */

typedef struct loader {
    pn_jctx c;
    pn_scene *s;
    json_t *material_index; /* name -> integer index into s->materials */
    size_t nprims;          /* shapes + lights + mesh triangles so far */
} loader;

/* Descends into key for the duration of one statement-like call. */
#define WITH_KEY(L, key, call)                         \
    do {                                               \
        size_t mark_ = pn_jpush_key(&(L)->c, key);     \
        int rc_ = (call);                              \
        pn_jpop(&(L)->c, mark_);                       \
        if (rc_) return -1;                            \
    } while (0)

static int count_prims(loader *L, size_t n) {
    if (n > PN_MAX_PRIMITIVES - L->nprims)
        return pn_jfail(&L->c, NULL,
                        "scene too large: more than %d primitives (shapes + lights + mesh triangles)",
                        PN_MAX_PRIMITIVES);
    L->nprims += n;
    return 0;
}

/* A positive length (radius, view size): > 0, and not so small that its square underflows. */
static int positive_length(loader *L, const json_t *obj, const char *key, double *out) {
    if (pn_jnumber(&L->c, obj, key, true, out)) return -1;
    const json_t *v = json_object_get(obj, key);
    if (!(*out > 0)) return pn_jfail_at(&L->c, key, v, "must be > 0");
    if (*out < PN_MIN_LENGTH) return pn_jfail_at(&L->c, key, v, "must be >= 1e-12");
    return 0;
}

/* An RGB triple with each component in [lo, hi] (hi < 0: no upper bound). */
static int rgb(loader *L, const json_t *obj, const char *key, double lo, double hi, double out[3]) {
    pn_vec3 v;
    if (pn_jvec3(&L->c, obj, key, true, &v)) return -1;
    const json_t *arr = json_object_get(obj, key);
    double x[3] = {v.x, v.y, v.z};
    for (size_t i = 0; i < 3; ++i) {
        if (x[i] >= lo && (hi < 0 || x[i] <= hi)) continue;
        size_t mark = pn_jpush_key(&L->c, key);
        pn_jpush_index(&L->c, i);
        if (hi < 0) pn_jfail(&L->c, json_array_get(arr, i), "must be >= %g", lo);
        else pn_jfail(&L->c, json_array_get(arr, i), "must be in [%g, %g]", lo, hi);
        pn_jpop(&L->c, mark);
        return -1;
    }
    memcpy(out, x, sizeof x);
    return 0;
}

/* ---- camera and film ---------------------------------------------------------------------- */

static int parse_camera(loader *L, const json_t *cam) {
    static const char *const ortho_keys[] = {"type", "eye", "look_at", "up", "width", "height", NULL};
    static const char *const persp_keys[] = {"type", "eye", "look_at", "up", "fov_y", NULL};
    pn_camera *k = &L->s->camera;
    int type;
    if (pn_jobject(&L->c, cam) || pn_jenum(&L->c, cam, "type", true, camera_type_names, 2, &type))
        return -1;
    k->type = (pn_camera_type)type;
    bool ortho = k->type == PN_CAMERA_ORTHOGRAPHIC;
    if (pn_jkeys(&L->c, cam, ortho ? ortho_keys : persp_keys) ||
        pn_jvec3(&L->c, cam, "eye", true, &k->eye) ||
        pn_jvec3(&L->c, cam, "look_at", true, &k->look_at) ||
        pn_jvec3(&L->c, cam, "up", true, &k->up))
        return -1;
    if (ortho) {
        if (positive_length(L, cam, "width", &k->width) ||
            positive_length(L, cam, "height", &k->height))
            return -1;
    } else {
        if (pn_jnumber(&L->c, cam, "fov_y", true, &k->fov_y)) return -1;
        if (!(k->fov_y > 0 && k->fov_y < 180))
            return pn_jfail_at(&L->c, "fov_y", json_object_get(cam, "fov_y"),
                               "must be in (0, 180) degrees");
    }
    pn_vec3 d = pn_sub(k->look_at, k->eye), fwd, up;
    double scale = fmax(pn_length(k->eye), pn_length(k->look_at));
    double dist = pn_length(d);
    if (pn_safe_normalize(d, &fwd) || dist < PN_MIN_LENGTH || dist <= PN_DEGENERATE_REL * scale)
        return pn_jfail_at(&L->c, "look_at", json_object_get(cam, "look_at"),
                           "must differ from camera.eye");
    if (pn_safe_normalize(k->up, &up))
        return pn_jfail_at(&L->c, "up", json_object_get(cam, "up"), "must be non-zero");
    if (pn_length(pn_cross(fwd, up)) < 1e-9)
        return pn_jfail_at(&L->c, "up", json_object_get(cam, "up"),
                           "must not be parallel to the view direction (look_at - eye)");
    /* Stored unit length: a tiny up such as [0,1e-200,0] would underflow in forward x up. */
    k->up = up;
    return 0;
}

static int parse_film(loader *L, const json_t *film) {
    static const char *const keys[] = {"width", "height", NULL};
    long long w, h;
    if (pn_jkeys(&L->c, film, keys) ||
        pn_jint(&L->c, film, "width", true, 1, PN_MAX_FILM_DIM, &w) ||
        pn_jint(&L->c, film, "height", true, 1, PN_MAX_FILM_DIM, &h))
        return -1;
    if ((unsigned long long)w * (unsigned long long)h > PN_MAX_FILM_PIXELS)
        return pn_jfail(&L->c, NULL, "width x height must be <= %u pixels, got %lld x %lld",
                        PN_MAX_FILM_PIXELS, w, h);
    L->s->film.width = (int)w;
    L->s->film.height = (int)h;
    return 0;
}

/* ---- materials ---------------------------------------------------------------------------- */

static int parse_material(loader *L, const json_t *m, pn_material *out) {
    static const char *const keys[] = {"albedo", NULL};
    return pn_jkeys(&L->c, m, keys) || rgb(L, m, "albedo", 0.0, 1.0, out->albedo) ? -1 : 0;
}

static int parse_materials(loader *L, const json_t *mats) {
    pn_scene *s = L->s;
    if (pn_jobject(&L->c, mats)) return -1;
    size_t n = json_object_size(mats);
    if (n && !(s->materials = calloc(n, sizeof *s->materials)))
        return pn_jfail_runtime(&L->c, "out of memory");
    const char *name;
    json_t *m;
    json_object_foreach((json_t *)mats, name, m) {
        pn_material *out = &s->materials[s->nmaterials];
        if (!(out->name = strdup(name))) return pn_jfail_runtime(&L->c, "out of memory");
        s->nmaterials++;
        WITH_KEY(L, name, parse_material(L, m, out));
        if (json_object_set_new(L->material_index, name, json_integer((json_int_t)(s->nmaterials - 1))))
            return pn_jfail_runtime(&L->c, "out of memory");
    }
    return 0;
}

/* ---- geometry shared by shapes and lights ------------------------------------------------- */

static int degenerate_triangle(pn_vec3 p0, pn_vec3 p1, pn_vec3 p2) {
    pn_vec3 a = pn_sub(p1, p0), b = pn_sub(p2, p0), e = pn_sub(p2, p1);
    double longest2 = fmax(pn_length2(a), fmax(pn_length2(b), pn_length2(e)));
    return pn_degenerate_span(a, b, longest2);
}

static int parse_mesh(loader *L, const json_t *obj, pn_geometry *g) {
    const json_t *pos = pn_jget(&L->c, obj, "positions", true);
    if (!pos) return -1;
    const json_t *idx = pn_jget(&L->c, obj, "indices", true);
    if (!idx) return -1;
    size_t np = json_array_size(pos), nt = json_array_size(idx);
    if (!json_is_array(pos) || np == 0)
        return pn_jfail_at(&L->c, "positions", pos, "must be a non-empty array of 3-vectors");
    if (np > UINT32_MAX)
        return pn_jfail_at(&L->c, "positions", NULL, "more than %u positions", UINT32_MAX);
    if (!json_is_array(idx) || nt == 0)
        return pn_jfail_at(&L->c, "indices", idx,
                           "must be a non-empty array of [i, j, k] triangles");
    WITH_KEY(L, "indices", count_prims(L, nt));

    /* Allocate first and record in g, so pn_scene_free releases a half-read mesh. */
    g->u.mesh.positions = malloc(np * sizeof *g->u.mesh.positions);
    g->u.mesh.indices = malloc(nt * sizeof *g->u.mesh.indices);
    if (!g->u.mesh.positions || !g->u.mesh.indices) return pn_jfail_runtime(&L->c, "out of memory");
    g->u.mesh.npositions = np;
    g->u.mesh.ntriangles = nt;

    size_t mark = pn_jpush_key(&L->c, "positions");
    for (size_t i = 0; i < np; ++i) {
        size_t m2 = pn_jpush_index(&L->c, i);
        int rc = pn_jvec3_value(&L->c, json_array_get(pos, i), &g->u.mesh.positions[i]);
        pn_jpop(&L->c, m2);
        if (rc) return -1;
    }
    pn_jpop(&L->c, mark);

    mark = pn_jpush_key(&L->c, "indices");
    for (size_t t = 0; t < nt; ++t) {
        size_t m2 = pn_jpush_index(&L->c, t);
        const json_t *tri = json_array_get(idx, t);
        if (!json_is_array(tri) || json_array_size(tri) != 3)
            return pn_jfail(&L->c, tri, "must be an array of 3 integer indices");
        for (size_t k = 0; k < 3; ++k) {
            long long v;
            size_t m3 = pn_jpush_index(&L->c, k);
            int rc = pn_jint_value(&L->c, json_array_get(tri, k), 0, (long long)np - 1, &v);
            pn_jpop(&L->c, m3);
            if (rc) return -1;
            g->u.mesh.indices[t][k] = (uint32_t)v;
        }
        const uint32_t *ix = g->u.mesh.indices[t];
        const pn_vec3 *p = g->u.mesh.positions;
        if (degenerate_triangle(p[ix[0]], p[ix[1]], p[ix[2]]))
            return pn_jfail(&L->c, tri, "degenerate triangle (collinear or repeated vertices)");
        pn_jpop(&L->c, m2);
    }
    pn_jpop(&L->c, mark);
    return 0;
}

/* Reads the geometry of one shape or light: "type", the type's keys, and `extra` keys the
 * caller reads itself. */
static int parse_geometry(loader *L, const json_t *obj, const char *const *extra, pn_geometry *g) {
    static const char *const geom_keys[][4] = {
        {"origin", "edge1", "edge2", NULL}, {"vertices", NULL},
        {"center", "normal", "radius", NULL}, {"center", "radius", NULL},
        {"positions", "indices", NULL}};
    int type;
    if (pn_jobject(&L->c, obj) ||
        pn_jenum(&L->c, obj, "type", true, shape_type_names, PN_SHAPE_TYPE_COUNT, &type))
        return -1;
    g->type = (pn_shape_type)type;

    const char *allowed[16];
    size_t n = 0;
    allowed[n++] = "type";
    for (const char *const *k = geom_keys[type]; *k; ++k) allowed[n++] = *k;
    for (const char *const *k = extra; *k; ++k) allowed[n++] = *k;
    allowed[n] = NULL;
    if (pn_jkeys(&L->c, obj, allowed)) return -1;

    switch (g->type) {
    case PN_SHAPE_PARALLELOGRAM: {
        pn_vec3 *o = &g->u.parallelogram.origin, *a = &g->u.parallelogram.edge1,
                *b = &g->u.parallelogram.edge2;
        if (pn_jvec3(&L->c, obj, "origin", true, o) || pn_jvec3(&L->c, obj, "edge1", true, a) ||
            pn_jvec3(&L->c, obj, "edge2", true, b))
            return -1;
        if (pn_degenerate_span(*a, *b, fmax(pn_length2(*a), pn_length2(*b))))
            return pn_jfail(&L->c, NULL,
                            "degenerate parallelogram: edge1 and edge2 are zero or parallel");
        break;
    }
    case PN_SHAPE_TRIANGLE: {
        const json_t *vs = pn_jget(&L->c, obj, "vertices", true);
        if (!vs) return -1;
        size_t mark = pn_jpush_key(&L->c, "vertices");
        if (!json_is_array(vs) || json_array_size(vs) != 3) {
            pn_jfail(&L->c, vs, "must be an array of 3 points");
            return -1;
        }
        for (size_t i = 0; i < 3; ++i) {
            size_t m2 = pn_jpush_index(&L->c, i);
            int rc = pn_jvec3_value(&L->c, json_array_get(vs, i), &g->u.triangle.v[i]);
            pn_jpop(&L->c, m2);
            if (rc) return -1;
        }
        if (degenerate_triangle(g->u.triangle.v[0], g->u.triangle.v[1], g->u.triangle.v[2]))
            return pn_jfail(&L->c, vs, "degenerate triangle (collinear or repeated vertices)");
        pn_jpop(&L->c, mark);
        break;
    }
    case PN_SHAPE_DISK:
        if (pn_jvec3(&L->c, obj, "center", true, &g->u.disk.center) ||
            pn_jvec3(&L->c, obj, "normal", true, &g->u.disk.normal) ||
            positive_length(L, obj, "radius", &g->u.disk.radius))
            return -1;
        if (pn_safe_normalize(g->u.disk.normal, &g->u.disk.normal))
            return pn_jfail_at(&L->c, "normal", json_object_get(obj, "normal"), "must be non-zero");
        break;
    case PN_SHAPE_SPHERE:
        if (pn_jvec3(&L->c, obj, "center", true, &g->u.sphere.center) ||
            positive_length(L, obj, "radius", &g->u.sphere.radius))
            return -1;
        break;
    case PN_SHAPE_MESH:
        return parse_mesh(L, obj, g);
    }
    return count_prims(L, 1);
}

static int parse_shape(loader *L, const json_t *obj, pn_shape *sh) {
    static const char *const extra[] = {"material", "visible_to_camera", NULL};
    const char *mat;
    sh->visible_to_camera = true;
    if (parse_geometry(L, obj, extra, &sh->geom) ||
        pn_jstring(&L->c, obj, "material", true, &mat) ||
        pn_jbool(&L->c, obj, "visible_to_camera", false, &sh->visible_to_camera))
        return -1;
    json_t *index = json_object_get(L->material_index, mat);
    if (!index)
        return pn_jfail_at(&L->c, "material", json_object_get(obj, "material"),
                           "not defined in materials");
    sh->material = (size_t)json_integer_value(index);
    return 0;
}

static int parse_light(loader *L, const json_t *obj, pn_light *li) {
    static const char *const extra[] = {"radiance", "two_sided", "emission", "visible_to_camera",
                                        NULL};
    int emission = PN_EMISSION_LAMBERTIAN;
    li->visible_to_camera = true;
    li->two_sided = false;
    if (parse_geometry(L, obj, extra, &li->geom) || rgb(L, obj, "radiance", 0.0, -1.0, li->radiance) ||
        pn_jbool(&L->c, obj, "two_sided", false, &li->two_sided) ||
        pn_jenum(&L->c, obj, "emission", false, emission_names, 2, &emission) ||
        pn_jbool(&L->c, obj, "visible_to_camera", false, &li->visible_to_camera))
        return -1;
    li->emission = (pn_emission)emission;
    if (!(li->radiance[0] > 0 || li->radiance[1] > 0 || li->radiance[2] > 0))
        return pn_jfail_at(&L->c, "radiance", json_object_get(obj, "radiance"),
                           "must not be all zero (a light that emits nothing)");
    return 0;
}

/* Shapes and lights: arrays of objects read by `one` into consecutive elements of size `elem`. */
static int parse_list(loader *L, const json_t *arr, bool need_one, void **items, size_t *count,
                      size_t elem, int (*one)(loader *, const json_t *, void *)) {
    if (!json_is_array(arr)) return pn_jfail(&L->c, arr, "must be an array");
    size_t n = json_array_size(arr);
    if (need_one && n == 0) return pn_jfail(&L->c, arr, "must contain at least one light");
    if (n > PN_MAX_PRIMITIVES) return count_prims(L, n);
    if (n == 0) return 0;
    /* Zeroed: entries not yet read are plain parallelograms that own nothing, so freeing a
     * half-read scene is safe. */
    if (!(*items = calloc(n, elem))) return pn_jfail_runtime(&L->c, "out of memory");
    *count = n;
    for (size_t i = 0; i < n; ++i) {
        size_t mark = pn_jpush_index(&L->c, i);
        int rc = one(L, json_array_get(arr, i), (char *)*items + i * elem);
        pn_jpop(&L->c, mark);
        if (rc) return -1;
    }
    return 0;
}

static int one_shape(loader *L, const json_t *v, void *out) { return parse_shape(L, v, out); }
static int one_light(loader *L, const json_t *v, void *out) { return parse_light(L, v, out); }

/* ---- render settings ---------------------------------------------------------------------- */

static void render_defaults(pn_render_settings *r) {
    r->spp = 1;
    r->shadow_rays = 16;
    r->light_sampling = PN_LS_AREA;
    r->pattern = PN_PATTERN_STRATIFIED;
    r->fixed_pattern = false;
    r->pixel_sampling = PN_PIXEL_CENTER;
    r->light_selection = PN_SELECT_POWER;
    r->mis_heuristic = PN_MIS_POWER;
    r->seed = 1;
}

static int parse_render(loader *L, const json_t *obj) {
    static const char *const keys[] = {"spp", "shadow_rays", "light_sampling", "pattern",
                                       "fixed_pattern", "pixel_sampling", "light_selection",
                                       "mis_heuristic", "seed", NULL};
    pn_render_settings *r = &L->s->render;
    long long spp = r->spp, rays = r->shadow_rays, seed = (long long)r->seed;
    int ls = (int)r->light_sampling, pat = (int)r->pattern, pix = (int)r->pixel_sampling;
    int sel = (int)r->light_selection, mis = (int)r->mis_heuristic;
    if (pn_jkeys(&L->c, obj, keys) ||
        pn_jint(&L->c, obj, "spp", false, 1, PN_MAX_SAMPLES, &spp) ||
        pn_jint(&L->c, obj, "shadow_rays", false, 1, PN_MAX_SAMPLES, &rays) ||
        pn_jenum(&L->c, obj, "light_sampling", false, light_sampling_names, PN_LS_COUNT, &ls) ||
        pn_jenum(&L->c, obj, "pattern", false, pattern_names, PN_PATTERN_COUNT, &pat) ||
        pn_jbool(&L->c, obj, "fixed_pattern", false, &r->fixed_pattern) ||
        pn_jenum(&L->c, obj, "pixel_sampling", false, pixel_sampling_names, PN_PIXEL_COUNT, &pix) ||
        pn_jenum(&L->c, obj, "light_selection", false, light_selection_names, PN_SELECT_COUNT,
                 &sel) ||
        pn_jenum(&L->c, obj, "mis_heuristic", false, mis_heuristic_names, PN_MIS_COUNT, &mis) ||
        pn_jint(&L->c, obj, "seed", false, 0, LLONG_MAX, &seed))
        return -1;
    r->spp = (int)spp;
    r->shadow_rays = (int)rays;
    r->seed = (uint64_t)seed;
    r->light_sampling = (pn_light_sampling)ls;
    r->pattern = (pn_pattern)pat;
    r->pixel_sampling = (pn_pixel_sampling)pix;
    r->light_selection = (pn_light_selection)sel;
    r->mis_heuristic = (pn_mis_heuristic)mis;
    return 0;
}

/* ---- the document --------------------------------------------------------------------------- */

/* Reads an optional block: absent is fine, present must parse. */
#define OPTIONAL_BLOCK(L, root, key, call)                           \
    do {                                                             \
        const json_t *b_ = json_object_get(root, key);               \
        if (b_) WITH_KEY(L, key, call(L, b_));                       \
    } while (0)

#define REQUIRED_BLOCK(L, root, key, call)                           \
    do {                                                             \
        const json_t *b_ = pn_jget(&(L)->c, root, key, true);        \
        if (!b_) return -1;                                          \
        WITH_KEY(L, key, call(L, b_));                               \
    } while (0)

static int parse_shapes(loader *L, const json_t *v) {
    return parse_list(L, v, false, (void **)&L->s->shapes, &L->s->nshapes, sizeof(pn_shape),
                      one_shape);
}

static int parse_lights(loader *L, const json_t *v) {
    return parse_list(L, v, true, (void **)&L->s->lights, &L->s->nlights, sizeof(pn_light),
                      one_light);
}

static int parse_root(loader *L, const json_t *root) {
    static const char *const keys[] = {"format", "purpose", "notes", "camera", "film", "materials",
                                       "shapes", "lights", "render", NULL};
    const char *format, *purpose = NULL, *notes = NULL;
    if (pn_jobject(&L->c, root) || pn_jstring(&L->c, root, "format", true, &format)) return -1;
    /* The format first: a file of another kind should be named as such, not as 20 unknown keys. */
    if (strcmp(format, PN_SCENE_FORMAT) != 0)
        return pn_jfail_at(&L->c, "format", json_object_get(root, "format"),
                           "must be \"" PN_SCENE_FORMAT "\"");
    if (pn_jkeys(&L->c, root, keys) || pn_jstring(&L->c, root, "purpose", false, &purpose) ||
        pn_jstring(&L->c, root, "notes", false, &notes))
        return -1;
    if (purpose && !(L->s->purpose = strdup(purpose))) return pn_jfail_runtime(&L->c, "out of memory");
    REQUIRED_BLOCK(L, root, "camera", parse_camera);
    REQUIRED_BLOCK(L, root, "film", parse_film);
    OPTIONAL_BLOCK(L, root, "materials", parse_materials);
    /* Lights before shapes would read more naturally, but shapes come first in the file. */
    OPTIONAL_BLOCK(L, root, "shapes", parse_shapes);
    REQUIRED_BLOCK(L, root, "lights", parse_lights);
    OPTIONAL_BLOCK(L, root, "render", parse_render);
    return 0;
}

/* FNV-1a 64 over the canonical dump: key order and whitespace do not change it, values do. */
static int scene_hash(loader *L, const json_t *root, char out[17]) {
    char *dump = json_dumps(root, JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17));
    if (!dump) return pn_jfail_runtime(&L->c, "cannot serialise the scene for hashing");
    uint64_t h = 0xcbf29ce484222325ull;
    for (const unsigned char *p = (const unsigned char *)dump; *p; ++p) {
        h ^= *p;
        h *= 0x100000001b3ull;
    }
    free(dump);
    snprintf(out, 17, "%016llx", (unsigned long long)h);
    return 0;
}

static int scene_from_json(const json_t *root, const char *name, pn_scene *out, pn_error *err) {
    pn_scene s;
    memset(&s, 0, sizeof s);
    render_defaults(&s.render);
    loader L = {.s = &s, .material_index = json_object(), .nprims = 0};
    pn_jctx_init(&L.c, name, err);
    int rc = -1;
    if (!L.material_index) {
        pn_jfail_runtime(&L.c, "out of memory");
    } else if (parse_root(&L, root) == 0 && scene_hash(&L, root, s.hash) == 0) {
        if ((s.path = strdup(name))) rc = 0;
        else pn_jfail_runtime(&L.c, "out of memory");
    }
    json_decref(L.material_index);
    if (rc) {
        pn_scene_free(&s);
        return -1;
    }
    *out = s;
    return 0;
}

/* jansson's own message carries line:column; put them where editors look for them. */
static int parse_error(const char *name, const json_error_t *je, pn_error *err) {
    if (je->line > 0)
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s:%d:%d: %s", name, je->line, je->column,
                            je->text);
    return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: %s", name, je->text);
}

int pn_scene_load(const char *path, pn_scene *out, pn_error *err) {
    memset(out, 0, sizeof *out);
    FILE *f = fopen(path, "rb");
    if (!f) return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot open: %s", path, strerror(EISDIR));
    }
    json_error_t je;
    json_t *root = json_loadf(f, JSON_REJECT_DUPLICATES, &je);
    int read_failed = ferror(f);
    fclose(f);
    if (!root) {
        if (read_failed)
            return pn_error_set(err, PN_EXIT_BAD_INPUT, "%s: cannot read: %s", path, je.text);
        return parse_error(path, &je, err);
    }
    int rc = scene_from_json(root, path, out, err);
    json_decref(root);
    return rc;
}

int pn_scene_load_string(const char *json, const char *name, pn_scene *out, pn_error *err) {
    memset(out, 0, sizeof *out);
    json_error_t je;
    json_t *root = json_loads(json, JSON_REJECT_DUPLICATES, &je);
    if (!root) return parse_error(name, &je, err);
    int rc = scene_from_json(root, name, out, err);
    json_decref(root);
    return rc;
}

static void geometry_free(pn_geometry *g) {
    if (g->type != PN_SHAPE_MESH) return;
    free(g->u.mesh.positions);
    free(g->u.mesh.indices);
}

void pn_scene_free(pn_scene *scene) {
    if (!scene) return;
    for (size_t i = 0; i < scene->nmaterials; ++i) free(scene->materials[i].name);
    for (size_t i = 0; i < scene->nshapes; ++i) geometry_free(&scene->shapes[i].geom);
    for (size_t i = 0; i < scene->nlights; ++i) geometry_free(&scene->lights[i].geom);
    free(scene->materials);
    free(scene->shapes);
    free(scene->lights);
    free(scene->path);
    free(scene->purpose);
    memset(scene, 0, sizeof *scene);
}
