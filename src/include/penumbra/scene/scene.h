/* scene.h - the scene data model and its loader (format: docs/scene-format.md).
 *
 * The loader is strict: unknown keys, wrong types, NaN/Inf, negative radii, degenerate shapes
 * and dangling material names are errors naming the file, line:column where jansson gives one,
 * and the JSON path. Everything the renderer, the reference and the exporters need is here in
 * plain values; nothing downstream re-reads JSON. */
#ifndef PN_SCENE_H
#define PN_SCENE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "penumbra/util/error.h"
#include "penumbra/util/vec.h"

/* Limits that keep absurd input from exhausting the machine. */
#define PN_MAX_FILM_DIM 16384          /* pixels per side */
#define PN_MAX_FILM_PIXELS (1u << 26)  /* 64 Mpixel */
#define PN_MAX_SAMPLES 1048576         /* spp and shadow_rays, each */
#define PN_MAX_PRIMITIVES 10000000     /* shapes + lights + mesh triangles */

typedef enum pn_shape_type {
    PN_SHAPE_PARALLELOGRAM,
    PN_SHAPE_TRIANGLE,
    PN_SHAPE_DISK,
    PN_SHAPE_SPHERE,
    PN_SHAPE_MESH
} pn_shape_type;

/* Geometry shared by shapes and lights. A parallelogram's (and a triangle's) front faces along
 * edge1 x edge2 ((v1-v0) x (v2-v0)); a disk's along its normal (unit length after loading);
 * a sphere's outward; a mesh triangle's along (p1-p0) x (p2-p0). */
typedef struct pn_geometry {
    pn_shape_type type;
    union {
        struct { pn_vec3 origin, edge1, edge2; } parallelogram;
        struct { pn_vec3 v[3]; } triangle;
        struct { pn_vec3 center, normal; double radius; } disk;
        struct { pn_vec3 center; double radius; } sphere;
        struct {
            pn_vec3 *positions;
            size_t npositions;
            uint32_t (*indices)[3];
            size_t ntriangles;
        } mesh;
    } u;
} pn_geometry;

typedef struct pn_material {
    char *name;
    double albedo[3]; /* Lambertian, each in [0,1] */
} pn_material;

typedef struct pn_shape {
    pn_geometry geom;
    size_t material;        /* index into scene.materials */
    bool visible_to_camera; /* default true */
} pn_shape;

typedef enum pn_emission { PN_EMISSION_LAMBERTIAN, PN_EMISSION_ISOTROPIC } pn_emission;

typedef struct pn_light {
    pn_geometry geom;
    double radiance[3]; /* each >= 0, not all 0 */
    bool two_sided;         /* default false */
    pn_emission emission;   /* default lambertian */
    bool visible_to_camera; /* default true */
} pn_light;

typedef enum pn_camera_type { PN_CAMERA_ORTHOGRAPHIC, PN_CAMERA_PERSPECTIVE } pn_camera_type;

typedef struct pn_camera {
    pn_camera_type type;
    pn_vec3 eye, look_at, up;
    double width, height; /* orthographic: size of the view rectangle in scene units */
    double fov_y;         /* perspective: vertical field of view in degrees, in (0, 180) */
} pn_camera;

typedef struct pn_film { int width, height; } pn_film;

typedef enum pn_light_sampling {
    PN_LS_AREA,
    PN_LS_SOLID_ANGLE,
    PN_LS_HEMISPHERE,
    PN_LS_COSINE,
    PN_LS_MIS,
    PN_LS_PROJECTED_SOLID_ANGLE,
    PN_LS_COUNT
} pn_light_sampling;

typedef enum pn_pattern {
    PN_PATTERN_INDEPENDENT,
    PN_PATTERN_GRID,
    PN_PATTERN_STRATIFIED,
    PN_PATTERN_HALTON,
    PN_PATTERN_SOBOL,
    PN_PATTERN_COUNT
} pn_pattern;

typedef enum pn_pixel_sampling { PN_PIXEL_CENTER, PN_PIXEL_JITTERED, PN_PIXEL_COUNT } pn_pixel_sampling;

typedef enum pn_light_selection {
    PN_SELECT_POWER,
    PN_SELECT_UNIFORM,
    PN_SELECT_ALL,
    PN_SELECT_COUNT
} pn_light_selection;

typedef enum pn_mis_heuristic { PN_MIS_BALANCE, PN_MIS_POWER, PN_MIS_COUNT } pn_mis_heuristic;

/* The scene's "render" block: defaults, every one overridable on the command line. */
typedef struct pn_render_settings {
    int spp;          /* eye rays per pixel, default 1 */
    int shadow_rays;  /* shadow rays per eye ray, default 16 */
    pn_light_sampling light_sampling; /* default area */
    pn_pattern pattern;               /* default stratified */
    bool fixed_pattern;               /* "fixed_pattern": same pattern in every pixel; default false */
    pn_pixel_sampling pixel_sampling; /* default center */
    pn_light_selection light_selection; /* default power */
    pn_mis_heuristic mis_heuristic;     /* "mis_heuristic": balance | power; default power */
    uint64_t seed;                    /* default 1 */
} pn_render_settings;

typedef struct pn_scene {
    char *path;            /* as given to pn_scene_load */
    char hash[17];         /* 16 hex digits: FNV-1a 64 of the canonical (sorted, compact) JSON */
    char *purpose;         /* optional top-level "purpose" string, NULL if absent */
    pn_camera camera;
    pn_film film;
    pn_material *materials;
    size_t nmaterials;
    pn_shape *shapes;
    size_t nshapes;
    pn_light *lights;
    size_t nlights;
    pn_render_settings render;
} pn_scene;

/* Loads and validates a scene. On failure returns -1, sets err (status PN_EXIT_BAD_INPUT for
 * bad content or a missing file) and leaves *out zeroed. */
int pn_scene_load(const char *path, pn_scene *out, pn_error *err);
/* Same, from a string in memory; `name` is used in messages in place of the path. */
int pn_scene_load_string(const char *json, const char *name, pn_scene *out, pn_error *err);
void pn_scene_free(pn_scene *scene);

/* Names used in JSON and on the command line. Parsers return 0 on success, -1 if unknown. */
const char *pn_light_sampling_name(pn_light_sampling v);
int pn_light_sampling_parse(const char *s, pn_light_sampling *out);
const char *pn_pattern_name(pn_pattern v);
int pn_pattern_parse(const char *s, pn_pattern *out);
const char *pn_pixel_sampling_name(pn_pixel_sampling v);
int pn_pixel_sampling_parse(const char *s, pn_pixel_sampling *out);
const char *pn_light_selection_name(pn_light_selection v);
int pn_light_selection_parse(const char *s, pn_light_selection *out);
const char *pn_mis_heuristic_name(pn_mis_heuristic v);
int pn_mis_heuristic_parse(const char *s, pn_mis_heuristic *out);
const char *pn_shape_type_name(pn_shape_type t);

#endif
