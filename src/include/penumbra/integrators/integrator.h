/* integrator.h - Monte Carlo estimators of irradiance at a diffuse point (docs/sampling.md).
 *
 * E(x) = sum over lights of integral L_e(y) V(x,y) cos(theta_x) cos(theta_y) / |x-y|^2 dA(y).
 * One sample of an estimator is an unbiased estimate of E(x) (RGB), whatever the strategy:
 *   area         y uniform on a light chosen by power: L V cos_x cos_y / r^2 / (pdf_A p_light)
 *   hemisphere   w uniform over the hemisphere of n, trace: L(hit) cos_x / (1 / 2 pi)
 *   cosine       w by projected solid angle (Malley), trace: L(hit) cos_x / (cos_x / pi)
 *   solid-angle  w uniform in the solid angle of a light chosen by power: L V cos_x / (pdf_w p_light)
 *   mis          one light sample and one cosine sample per shadow ray, combined by the balance
 *                or power heuristic (Veach 1997)
 * "Shadow ray" counts are reported honestly: a traced direction is one ray, a light sample one
 * shadow ray, an MIS sample two rays. */
#ifndef PN_INTEGRATOR_H
#define PN_INTEGRATOR_H

#include <stdint.h>

#include "penumbra/util/accum.h"
#include "penumbra/lights/light_sampler.h"
#include "penumbra/sampling/pattern.h"
#include "penumbra/scene/scene.h"
#include "penumbra/geometry/world.h"

/* Planted biases, for proving that validation catches real bugs. The render command sets one
 * only from the environment variable PENUMBRA_PLANT_BIAS (never from a scene or an option, so a
 * normal run cannot carry one by accident; the library itself reads no environment), records it
 * in the output metadata and announces it on stderr:
 *   scale=F          every irradiance estimate multiplied by F (a global bias, e.g. 1.005)
 *   region=F         estimates at shading points with x > 0 multiplied by F (a regional bias)
 *   drop-light-cos   area sampling forgets the emitter cosine (the classic bug)
 * Several may be combined with commas. */
typedef struct pn_planted_bias {
    double scale, region;
    bool drop_light_cos;
    const char *text; /* the variable's value, NULL when none */
} pn_planted_bias;

/* Parses PENUMBRA_PLANT_BIAS (NULL or empty: no bias). Returns -1 on a malformed value. */
int pn_planted_bias_parse(const char *text, pn_planted_bias *out, pn_error *err);

typedef struct pn_integrator {
    const pn_scene *scene;
    const pn_world *world;
    pn_lights lights;
    pn_render_settings s;
    pn_planted_bias bias; /* none after pn_integrator_init; the caller may set one */
    /* Test hook: the pixel index (y * width + x; probes: the probe index) whose first sample is
     * replaced by a NaN, or -1 (pn_integrator_init). The render command sets it from
     * PENUMBRA_PLANT_NONFINITE=X,Y (render.h). */
    int64_t plant_nonfinite;
    /* Solid-angle estimator (not MIS): a shading point where every light's area-to-solid-angle
     * Jacobian spread is at most this is sampled by area, and so is a single light within it
     * (integrator_sa.c, docs/sampling.md s.3); 1 = pure solid-angle sampling. Set to
     * PN_SA_SWITCH_DEFAULT by pn_integrator_init; `render --solid-angle-switch R` overrides it. */
    double sa_switch_ratio;
    /* Projected-solid-angle estimator: a shading point where the receiver's cosine varies by at
     * most this factor over the (clipped) vertices of every light is sampled as the solid-angle
     * estimator samples it (integrator_psa.c, docs/sampling.md s.6); 1 = pure projected-solid-angle
     * sampling. PN_PSA_SWITCH_DEFAULT; `render --psa-switch R` overrides it. */
    double psa_switch_ratio;
    /* Area sampling of one parallelogram light (integrator_area.c's fast case): stratified and
     * independent points and their weights in single precision where that is safe (true, set
     * by pn_integrator_init); false keeps double precision throughout (the tests compare the
     * two). */
    bool fast_float;
} pn_integrator;

/* The default of psa_switch_ratio (docs/sampling.md s.6). */
#define PN_PSA_SWITCH_DEFAULT 1.0
/* The default of sa_switch_ratio, chosen by measurement (docs/sampling.md s.3). */
#define PN_SA_SWITCH_DEFAULT 1000.0

int pn_integrator_init(pn_integrator *it, const pn_scene *scene, const pn_world *world,
                       const pn_render_settings *s, pn_disk_warp dw, pn_triangle_warp tw, pn_error *err);
void pn_integrator_free(pn_integrator *it);

/* Stream purposes: keys are pn_rng_key(seed, pixel or PN_FIXED_PIXEL, purpose). */
#define PN_FIXED_PIXEL UINT64_MAX
enum { PN_STREAM_EYE = 1, PN_STREAM_SHADOW = 2, PN_STREAM_SELECT = 3 };

typedef struct pn_sample_counts {
    uint64_t rays;      /* shadow rays and traced rays */
    uint64_t fallbacks; /* solid-angle samples that fell back to area sampling (solid_angle.h) */
    uint64_t switched_points; /* solid-angle shading points sampled by area (sa_switch_ratio) */
} pn_sample_counts;

/* Adds pattern->count samples of E at x (unit normal n facing the side being lit, lying on
 * primitive `self`, or -1 for a free probe point) to acc, each multiplied by scale[c] (rho/pi for
 * a pixel, 1 for irradiance). The 2D points come from `pattern`, light choices and other extra
 * uniforms from stream `select_key`. Adds the rays cast to *cnt. */
void pn_integrator_sample(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                          const pn_pattern_gen *pattern, uint64_t select_key, const double scale[3],
                          pn_accum3 *acc, pn_sample_counts *cnt);

/* A shading point of pn_integrator_sample_points: the arguments of one pn_integrator_sample
 * call (scale points to its 3 factors), its pattern key given separately. */
typedef struct pn_shade_point {
    pn_vec3 x, n;
    int32_t self;
    uint64_t shadow_key, select_key;
    const double *scale;
} pn_shade_point;

/* pn_integrator_sample for m shading points (e.g. the pixels of a tile row): point i takes
 * *pattern rekeyed to pts[i].shadow_key (pn_pattern_rekey with `randomise`) and adds into
 * acc[i]. The same bits as m calls; the estimator's fast case (area sampling of one Lambertian
 * parallelogram light, brute-force visibility) is evaluated stage by stage across the points,
 * so their setup and the pattern's cells are shared and the core overlaps the points' chains. */
void pn_integrator_sample_points(const pn_integrator *it, int m, const pn_shade_point *pts,
                                 const pn_pattern_gen *pattern, bool randomise, pn_accum3 *acc,
                                 pn_sample_counts *cnt);
#endif
