/* pov_writer.h - a penumbra scene as POV-Ray 3.7 scene text, in two light models.
 *
 * The facts behind every number written here are measured and described in docs/povray.md.
 * In short, POV-Ray shades a diffuse point as
 *     pigment * diffuse * cos_x * colour * fade(d) * spot * visibility     (no 1/pi, no 1/d^2)
 * so each light becomes point lights with
 *   - fade_distance fd, fade_power 2, and the colour multiplied by 1/(2 fd^2): fade(d) =
 *     2/(1 + (d/fd)^2) then gives 1/(d^2 + fd^2) ~ 1/d^2 (relative error fd^2/d^2);
 *   - the 1/pi and the light's area folded into the colour: C = L * A / (2 pi fd^2) in all;
 *   - a spotlight "radius 90 falloff 90 tightness 1" along the emitter normal for the emitter
 *     cosine of a Lambertian light (tightness 0: front side only, no cosine: a one-sided
 *     isotropic light; no spotlight: a two-sided isotropic one).
 *
 * Forms:
 *   PN_POV_NATIVE    what a POV-Ray user writes: one `area_light` n x n per parallelogram, disk
 *                    (`circular`) or sphere (`circular orient`) light, `area_illumination on`,
 *                    axes scaled by (n-1)/n so the sub-lights sit at cell centres. POV-Ray's
 *                    shadows are then separable (visible fraction x unshadowed sum), so this
 *                    form matches our integral only outside penumbrae. Triangle and mesh
 *                    lights have no native form: they are written as in PN_POV_SPOTGRID.
 *   PN_POV_SPOTGRID  every light as point lights at the nodes of pov_cells.h, each with one
 *                    shadow ray: POV-Ray evaluates a midpoint rule of exactly our integral.
 *
 * Coordinates: ours (X, Y, Z), right-handed and z up, are written as POV's <X, Z, Y> (left-
 * handed, y up): a swap of two axes, no mirroring. The camera is written with explicit
 * location/direction/right/up vectors (never look_at), so POV-Ray's pixel (i, j) sees the same
 * point as ours (camera.h): pixel centres, row 0 at the top. */
#ifndef PN_POV_WRITER_H
#define PN_POV_WRITER_H

#include <stdbool.h>
#include <stdio.h>

#include "penumbra/util/error.h"
#include "penumbra/scene/scene.h"

typedef enum pn_pov_form { PN_POV_NATIVE, PN_POV_SPOTGRID } pn_pov_form;

#define PN_POV_DEFAULT_GRID_SPOTGRID 64 /* ~1e-3 relative in penumbrae (docs/povray.md) */
#define PN_POV_DEFAULT_GRID_NATIVE 17   /* 2^4 + 1: POV's recursive visibility uses all nodes */
#define PN_POV_FADE_DISTANCE 0.001

/* Deliberately wrong output, for tests that show a comparison gate catches the mistake. */
typedef struct pn_pov_plant {
    double scale;       /* multiplies every light colour ("scale=F"; 1 = none) */
    bool no_light_cos;  /* Lambertian lights lose the spotlight factor ("no-light-cos") */
    bool no_axis_scale; /* native area_light axes not scaled by (n-1)/n ("no-axis-scale") */
    double pixel_shift; /* camera moved right by this many pixels ("pixel-shift=F") */
} pn_pov_plant;

typedef struct pn_pov_opts {
    pn_pov_form form;
    int grid;             /* spotgrid: nodes per side; native: area_light n x n (>= 2) */
    int width, height;    /* film: sets the perspective camera's aspect ratio */
    pn_pov_plant plant;
} pn_pov_opts;

/* Defaults for form: its grid, the scene's film (width/height 0: take them from the scene). */
void pn_pov_opts_default(pn_pov_opts *o, pn_pov_form form);

const char *pn_pov_form_name(pn_pov_form f);
int pn_pov_form_parse(const char *s, pn_pov_form *out);

/* Parses "ITEM[,ITEM...]" (items above) into *p (reset to no plant first). */
int pn_pov_plant_parse(const char *spec, pn_pov_plant *p, pn_error *err);
bool pn_pov_plant_active(const pn_pov_plant *p);

/* What was written, for the caller's summary. */
typedef struct pn_pov_summary {
    size_t point_lights; /* light_source statements */
    size_t area_lights;  /* of which area_light ones */
    size_t shadow_rays;  /* shadow rays per shaded point: sum over lights of n^2 or 1 */
} pn_pov_summary;

/* Writes the POV-Ray scene for s to fp. Fails (PN_EXIT_BAD_INPUT) on options POV-Ray cannot
 * honour (grid out of range, too many point lights); write errors are PN_EXIT_RUNTIME. */
int pn_pov_write(FILE *fp, const pn_scene *s, const pn_pov_opts *o, pn_pov_summary *sum,
                 pn_error *err);

#endif
