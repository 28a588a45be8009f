/* cyc_writer.h - a penumbra scene as a Blender 3.4 Python script that builds it for Cycles.
 *
 * The script is one JSON document (PN_SCENE: camera, materials, meshes, area lamps, settings)
 * followed by the fixed driver text of cycles_driver.py, which builds the Blender scene, sets
 * every Cycles setting that decides whether Cycles estimates our quantity and renders one EXR
 * per seed (docs/cycles.md). What is mapped, exactly:
 *   - parallelogram light with orthogonal edges -> area lamp RECTANGLE (size |e1| x |e2|,
 *     local x along e1, local -z along e1 x e2), energy = 4 A L (Cycles' L = P / (4 A));
 *     a skewed parallelogram -> an emissive mesh of two triangles;
 *   - disk light -> area lamp DISK (size = diameter, A = pi R^2);
 *   - two-sided parallelogram or disk -> two lamps back to back;
 *   - triangle and mesh lights -> emissive meshes, one-sided by strength x (1 - Backfacing);
 *   - parallelogram, triangle and mesh shapes -> meshes with a Diffuse BSDF (roughness 0).
 * Refused (PN_EXIT_BAD_INPUT, one line why): sphere lights (Cycles 3.4 has no sphere lamp),
 * disk and sphere shapes (a mesh only approximates them), isotropic emission (Cycles emits
 * constant radiance), an orthographic view whose aspect differs from the film's. */
#ifndef PN_CYC_WRITER_H
#define PN_CYC_WRITER_H

#include <stdio.h>

#include "penumbra/util/error.h"
#include "penumbra/scene/scene.h"

#define PN_CYC_DEFAULT_SPP 64

typedef struct pn_cyc_opts {
    int width, height;   /* film; 0: the scene's */
    int spp;             /* default samples the script renders with (its --spp overrides) */
    unsigned long seed;  /* default seed of the script */
    const char *pattern; /* Cycles sampling_pattern: PROGRESSIVE_MULTI_JITTER (default) or SOBOL */
    const char *branch;  /* sampling branches: "mis" (default: light sampling and BSDF sampling with
                            MIS), "nee" (light sampling only; lamps only), "bsdf" (BSDF sampling only;
                            emissive meshes only) */
    bool sphere_as_point; /* NOT EXACT, for measuring: a sphere light as a POINT lamp of its radius
                             (Cycles 3.4's nearest light: a disc facing the shaded point), energy
                             4 pi^2 R^2 L (its far-field intensity L pi R^2 x 4 pi) */
    double plant_power_scale; /* TEST ONLY: every lamp energy and emission times this (1: none) */
} pn_cyc_opts;

void pn_cyc_opts_default(pn_cyc_opts *o);

/* Option values: --branch mis|nee|bsdf and --pattern pmj|sobol (0, or -1 when unknown). */
int pn_cyc_branch_parse(const char *s, const char **out);
int pn_cyc_pattern_parse(const char *s, const char **out);

/* What was written. */
typedef struct pn_cyc_summary {
    size_t lamps, emissive_meshes, meshes, triangles;
} pn_cyc_summary;

/* Checks that Cycles can express s exactly; on failure sets err (PN_EXIT_BAD_INPUT) with the
 * reason, naming the scene file and the JSON path. */
int pn_cyc_check(const pn_scene *s, const pn_cyc_opts *o, pn_error *err);

/* Writes the Blender script for s to fp (runs pn_cyc_check first). */
int pn_cyc_write(FILE *fp, const pn_scene *s, const pn_cyc_opts *o, pn_cyc_summary *sum, pn_error *err);

#endif
