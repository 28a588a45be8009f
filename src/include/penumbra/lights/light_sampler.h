/* light_sampler.h - area sampling of the scene's lights, emission, and the choice of a light.
 *
 * Each light is sampled uniformly by area (pdf_A = 1 / its total area): parallelograms and
 * triangles through their warps, disks through a selectable disk warp (the lecture's polar map by
 * default; concentric and rejection as alternatives; the deliberately wrong naive map only as a
 * planted bias for validation tests), spheres over their whole surface, meshes by picking a
 * triangle in proportion to its area. One light per shadow ray is picked in proportion to its
 * power, uniformly, or every light is sampled (docs/scene-format.md, light_selection).
 *
 * Discrete choices keep the stratification of the pattern point: the light, and a mesh
 * light's triangle, are picked by inverting a CDF (pn_distrib1d, binary search) with u.x, and u.x
 * is then remapped to its position inside the chosen interval, (u.x - cdf[i]) / pmf[i], which is
 * again uniform on [0, 1) given the choice and monotone in u.x, so the pattern's strata stay
 * strata of the light's own 2D warp (pbrt-v4's SampleDiscrete with a sample remap). An alias table
 * would be O(1) but its remap is not monotone (an event's preimage is several pieces scattered
 * over [0, 1)), and a separate uniform for the choice (what this replaced) decorrelates the
 * choice from the point and so destroys the stratification altogether: on two_lights that left
 * stratified/QMC patterns no better than independent ones. Each remap stretches u.x by 1/pmf,
 * so a choice among N equal events costs log2(N) of u.x's 53 bits (a 10^6-triangle mesh keeps 33
 * bits: far finer than any pattern's strata). */
#ifndef PN_LIGHT_SAMPLER_H
#define PN_LIGHT_SAMPLER_H

#include "penumbra/testing/defect.h"
#include "penumbra/sampling/sampling.h"
#include "penumbra/scene/scene.h"
#include "penumbra/lights/solid_angle.h"
#include "penumbra/geometry/world.h"

typedef enum pn_disk_warp { PN_DISK_POLAR, PN_DISK_CONCENTRIC, PN_DISK_REJECTION, PN_DISK_NAIVE, PN_DISK_WARP_COUNT } pn_disk_warp;
typedef enum pn_triangle_warp { PN_TRI_CONDITIONAL, PN_TRI_HEITZ, PN_TRI_NAIVE, PN_TRI_WARP_COUNT } pn_triangle_warp;

const char *pn_disk_warp_name(pn_disk_warp w);
int pn_disk_warp_parse(const char *s, pn_disk_warp *out);
const char *pn_triangle_warp_name(pn_triangle_warp w);
int pn_triangle_warp_parse(const char *s, pn_triangle_warp *out);

typedef struct pn_light_info {
    const pn_light *light;
    int32_t first_prim;   /* its primitives are first_prim .. first_prim + nprims - 1 */
    int32_t nprims;
    double area;          /* total emitting area */
    double power;         /* mean over RGB of the radiant flux */
    bool is_sphere;
    pn_distrib1d triangles; /* mesh lights: triangle by area (n = 0 otherwise) */
    /* For the solid-angle estimator's per-shading-point switch (integrator_sa.c): a lone
     * rectangle's frame (sa_rect says it is set) and a mesh light's flat bound (sa_flat: its
     * vertices lie within 1e-9 of its extent of one plane). */
    bool sa_rect, sa_flat;
    pn_sa_rect_frame sa_frame;
    pn_sa_flat_bound sa_bound;
} pn_light_info;

typedef struct pn_lights {
    pn_light_info *info;
    int n;
    pn_light_selection selection;
    pn_distrib1d choose; /* by power or uniform (unused for "all") */
    pn_disk_warp disk_warp;
    pn_triangle_warp triangle_warp;
} pn_lights;

int pn_lights_init(pn_lights *ls, const pn_scene *scene, const pn_world *world, pn_light_selection sel,
                   pn_disk_warp dw, pn_triangle_warp tw, pn_error *err);
void pn_lights_free(pn_lights *ls);

/* A point on a light. */
typedef struct pn_light_point {
    pn_vec3 p, n;   /* position and unit front normal */
    int32_t prim;   /* the primitive it lies on */
    double pdf_area; /* with respect to area on this light: 1 / area */
} pn_light_point;


/* The light of one sample when no pass fixes it (selection power or uniform), chosen by u->x,
 * which is remapped inside the light's CDF interval (see the top of this file); *pick = its
 * probability. `extra` is no longer drawn from (kept for the callers' signature). */
static inline const pn_light_info *pn_lights_pick(const pn_lights *ls, pn_vec2 *u, pn_rng *extra, double *pick) {
    (void)extra;
    const pn_light_info *li = &ls->info[pn_distrib1d_sample(&ls->choose, u->x, pick, &u->x)];
    if (PN_DEFECT(LIGHT_PMF_UNIFORM)) *pick = 1.0 / ls->n;
    return li;
}

/* Probability that the light pick (pn_lights_pick) chooses light l. */
static inline double pn_lights_pick_pmf(const pn_lights *ls, int l) {
    if (PN_DEFECT(LIGHT_PMF_UNIFORM)) return 1.0 / ls->n;
    return pn_distrib1d_pmf(&ls->choose, l);
}

/* A mesh light's triangle for the pattern point *u (u->x chooses by area and is remapped, as for
 * the light); returns its primitive index and sets *pmf (if not NULL). Other lights: their only
 * primitive, pmf 1, u unchanged. */
static inline int32_t pn_light_pick_prim(const pn_light_info *li, pn_vec2 *u, double *pmf) {
    if (li->triangles.n > 1) return li->first_prim + pn_distrib1d_sample(&li->triangles, u->x, pmf, &u->x);
    if (pmf) *pmf = 1.0;
    return li->first_prim;
}

/* Probability that pn_light_pick_prim chooses primitive `prim` of light li. */
static inline double pn_light_prim_pmf(const pn_light_info *li, int32_t prim) {
    return li->triangles.n > 1 ? pn_distrib1d_pmf(&li->triangles, prim - li->first_prim) : 1.0;
}

/* Radiance arriving at x from point y (normal ny, primitive type) of light l, as the factor that
 * multiplies the light's RGB radiance: lambertian 1, isotropic 1/|cos_y|; 0 from behind a
 * one-sided light (and for a sphere: from the far side, which the sphere itself hides).
 * cos_y = ny . (x - y) / |x - y| is passed in. */
static inline double pn_light_emission_factor(const pn_light *l, bool is_sphere, double cos_y) {
    if (cos_y <= 0.0 && (!l->two_sided || is_sphere || cos_y == 0.0)) return 0.0;
    return l->emission == PN_EMISSION_LAMBERTIAN ? 1.0 : 1.0 / fabs(cos_y);
}

/* The sampling routines below are inline: they sit in the shadow-ray loop. */
static inline pn_vec2 pn_warp_disk(pn_disk_warp w, pn_vec2 u, pn_rng *rng) {
    switch (w) {
    case PN_DISK_CONCENTRIC: return pn_sample_disk_concentric(u);
    case PN_DISK_REJECTION: return pn_sample_disk_rejection(rng, NULL);
    case PN_DISK_NAIVE: return pn_sample_disk_naive(u);
    default: return pn_sample_disk_polar(u);
    }
}

static inline pn_vec2 pn_warp_triangle(pn_triangle_warp w, pn_vec2 u) {
    switch (w) {
    case PN_TRI_HEITZ: return pn_sample_triangle_heitz(u);
    case PN_TRI_NAIVE: return pn_sample_triangle_naive(u);
    default: return pn_sample_triangle(u);
    }
}

/* Uniform area sample of light `li`. u: the 2D pattern point (a mesh's triangle is chosen by u.x,
 * remapped: pn_light_pick_prim); u_extra: unused since the triangle choice keeps stratification
 * (kept so that callers compile unchanged); rng: only for the rejection disk warp (may be NULL
 * otherwise). */
static inline void pn_light_sample_area(const pn_lights *ls, const pn_light_info *li, const pn_world *w, pn_vec2 u,
                          double u_extra, pn_rng *rng, pn_light_point *out) {
    (void)u_extra;
    int32_t idx = pn_light_pick_prim(li, &u, NULL);
    const pn_prim *p = &pn_world_prims(w)[idx];
    out->prim = idx;
    out->pdf_area = 1.0 / li->area;
    out->p = p->p;
    out->n = p->n;
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM:
        out->p = pn_add(p->p, pn_add(pn_scale(p->a, u.x), pn_scale(p->b, u.y)));
        out->n = p->n;
        break;
    case PN_PRIM_TRIANGLE: {
        /* b0 weights v0 = p, b1 weights v1 = p + a, b2 weights v2 = p + b. */
        pn_vec2 b = pn_warp_triangle(ls->triangle_warp, u);
        double b2 = 1.0 - b.x - b.y;
        out->p = pn_add(p->p, pn_add(pn_scale(p->a, b.y), pn_scale(p->b, b2)));
        out->n = p->n;
        break;
    }
    case PN_PRIM_DISK: {
        pn_vec2 d = pn_warp_disk(ls->disk_warp, u, rng);
        pn_vec3 t, b;
        pn_basis(p->n, &t, &b);
        out->p = pn_add(p->p, pn_add(pn_scale(t, d.x * p->r), pn_scale(b, d.y * p->r)));
        out->n = p->n;
        break;
    }
    case PN_PRIM_SPHERE: {
        pn_vec3 s = pn_sample_sphere(u);
        out->p = pn_madd(p->p, s, p->r);
        out->n = s;
        break;
    }
    }
    if (PN_DEFECT(FLIPPED_LIGHT_NORMAL) && p->type != PN_PRIM_SPHERE) out->n = pn_neg(out->n);
}

#endif
