/* defect.c - the table of planted defects and their test-only helpers (compiled to nothing
 * without PN_TEST_DEFECTS; see defect.h). */
#include "penumbra/testing/defect.h"

#ifdef PN_TEST_DEFECTS

#include <math.h>
#include <string.h>

#include "geometry/intersect.h"

pn_defect pn_defect_active = PN_DEFECT_NONE;

typedef struct defect_info {
    const char *name, *what, *models, *where, *estimators;
    const char *scenes; /* the canonical scenes expected to expose it (killtable --scenes auto) */
    bool general; /* lives in a scalar kernel: the fast paths are off while it is active */
} defect_info;

static const defect_info table[PN_DEFECT_COUNT] = {
    [PN_DEFECT_NONE] = {"none", "no defect", "-", "-", "", "", false},
    [PN_DEFECT_LIGHT_COS_DROPPED] = {"light-cos-dropped",
        "area sampling forgets the emitter's cosine cos(theta_y)",
        "the classic area-light estimator bug (the lecture's; the same factor as PENUMBRA_PLANT_BIAS=drop-light-cos)",
        "integrator_area.c area_block_points", "area", "soft_shadow", true},
    [PN_DEFECT_DISK_WARP_NAIVE] = {"disk-warp-naive",
        "disk lights sampled by r = u (points bunch at the centre) with the uniform pdf 1/(pi r^2)",
        "the polar disk warp without the square root (the lecture's classic mistake)",
        "light_sampler.c pn_lights_init (the disk warp)", "area", "disk_triangle,two_lights", true},
    [PN_DEFECT_TRIANGLE_WARP_NAIVE] = {"triangle-warp-naive",
        "triangle lights sampled by barycentrics (u, (1-u) v), denser at one vertex, with the uniform pdf",
        "the naive square-to-triangle map without the square root (Shirley & Chiu; Arvo's warps)",
        "light_sampler.c pn_lights_init (the triangle warp)", "area", "triangle_square,blinds", true},
    [PN_DEFECT_FLIPPED_LIGHT_NORMAL] = {"flipped-light-normal",
        "the sampled light point carries the reversed normal: a one-sided light emits away from the scene",
        "a light whose winding order is reversed by an importer or an edge-order convention",
        "light_sampler.h pn_light_sample_area", "area", "soft_shadow", true},
    [PN_DEFECT_TWO_SIDED_EMITTER] = {"two-sided-emitter",
        "every planar light emits from its back side too",
        "a two-sided emitter where a one-sided one is meant (a default flipped by an exporter)",
        "integrator_area.c area_block_points (front test)", "area", "many_lights", true},
    [PN_DEFECT_DISTANCE_NOT_SQUARED] = {"distance-not-squared",
        "the area-to-solid-angle Jacobian divides by r, not r^2",
        "the textbook conversion cos cos / r^2 written with r (unit-dependent error)",
        "integrator_area.c area_block_points", "area", "soft_shadow", true},
    [PN_DEFECT_MISSING_INV_N] = {"missing-inv-n",
        "a shading point's N shadow samples are averaged by 1/(N-1), not 1/N",
        "a normalisation off by one (the variance's Bessel correction applied to the mean)",
        "integrator.c pn_integrator_sample", "area,solid-angle,mis,cosine,hemisphere", "soft_shadow", true},
    [PN_DEFECT_LIGHT_PMF_UNIFORM] = {"light-pmf-uniform",
        "lights are chosen by power but the estimate divides by the uniform pmf 1/n",
        "a light-selection pmf that does not match the sampler (e.g. a power CDF with a uniform pdf)",
        "light_sampler.h pn_lights_pick, pn_lights_pick_pmf", "area,solid-angle,mis", "two_lights,many_lights", true},
    [PN_DEFECT_MIS_PDF_7PCT] = {"mis-pdf-7pct",
        "the MIS weight of the cosine half evaluates the light pdf 7 % high: the two halves' weights do not sum to 1",
        "the two halves of MIS using pdfs 7 % apart (three-gpu-pathtracer bug report #847)",
        "integrator_sa.c sample_sa_mis (cosine half)", "mis", "large_light_near,many_lights", true},
    [PN_DEFECT_MIS_MISSING_PICK_PMF] = {"mis-missing-pick-pmf",
        "the cosine half's MIS weight uses the light's pdf without the probability of choosing that light",
        "light-selection probability missing from the MIS pdf of a BSDF-sampled hit",
        "integrator_sa.c light_pick_prob", "mis", "many_lights,two_lights", true},
    [PN_DEFECT_COSINE_PDF_UNIFORM] = {"cosine-pdf-uniform",
        "cosine-weighted directions divided by the uniform hemisphere pdf 1/(2 pi)",
        "sampler and pdf out of step after a sampling routine was swapped",
        "integrator.c sample_directional", "cosine", "soft_shadow", true},
    [PN_DEFECT_SPHERE_PDF_COSTHETA] = {"sphere-pdf-costheta",
        "the sphere's cone-sampling pdf 1/(2 pi (1 - cos theta_max)) evaluated with the sample's cos theta",
        "the cos(theta) / cos(theta_max) confusion of Sphere::Sample/Pdf (pbrt-v3 bug report #140)",
        "integrator_sa.c sample_light_solid_angle", "solid-angle,mis", "sphere_horizon", true},
    [PN_DEFECT_RECT_SA_PDF_PLANAR] = {"rect-sa-pdf-planar",
        "the spherical rectangle's pdf 1/Omega uses Omega ~ A cos / d^2 from the light's centre",
        "a planar (far-field) solid-angle approximation inside an exact spherical-rectangle sampler",
        "integrator_sa.c sample_light_solid_angle", "solid-angle,mis", "large_light_near,soft_shadow", true},
    [PN_DEFECT_DISK_SA_PDF_BOX] = {"disk-sa-pdf-box",
        "disk samples rejected from the bounding spherical rectangle keep the rectangle's pdf",
        "rejection sampling whose pdf is not renormalised by the acceptance rate",
        "integrator_sa.c sample_light_solid_angle", "solid-angle,mis", "disk_triangle", true},
    [PN_DEFECT_SA_HORIZON_RESAMPLE] = {"sa-horizon-resample",
        "solid-angle samples below the receiver's horizon are redrawn while the pdf stays 1/Omega",
        "a solid-angle pdf wrong for lights straddling the horizon (clipping by rejection, no renormalisation)",
        "integrator_sa.c sample_light_solid_angle", "solid-angle", "large_light_near,sphere_horizon", true},
    [PN_DEFECT_SA_FLOAT_FAR_LIGHT] = {"sa-float-far-light",
        "the solid angle of a planar light computed in single precision from world coordinates",
        "float precision lost for small far lights (cancellation in the spherical polygon's angles)",
        "integrator_sa.c sample_light_solid_angle", "solid-angle", "soft_shadow,two_lights", true},
    [PN_DEFECT_SHADOW_OFFSET_LEAK] = {"shadow-offset-leak",
        "shadow rays start 0.5 % of the scene diagonal along the ray: occluders closer than that are missed",
        "a fixed shadow-ray epsilon too large for the scene: light leaks at contacts",
        "defect.c pn_defect_segment_blocked (from shadow_block.c)", "area,solid-angle,mis", "contact_fin,cornell_box", true},
    [PN_DEFECT_SELF_SHADOW_NORMAL] = {"self-shadow-normal",
        "shadow rays are offset along the receiver's geometric normal, not the lit side's, and may hit their own surface",
        "shadow acne: the offset along the unflipped geometric normal (a receiver modelled facing away self-shadows)",
        "defect.c pn_defect_segment_blocked (from shadow_block.c)", "area,solid-angle,mis", "contact_fin", true},
    [PN_DEFECT_GRAZING_OCCLUDERS_IGNORED] = {"grazing-occluders-ignored",
        "planar occluders are skipped for shadow rays within 3 degrees of their plane",
        "a ray-triangle test whose determinant threshold is not scaled: grazing rays pass through occluders",
        "defect.c pn_defect_segment_blocked (from shadow_block.c)", "area,solid-angle,mis", "contact_fin,blinds", true},
    [PN_DEFECT_HALF_PIXEL_OFFSET] = {"half-pixel-offset",
        "pixel (i, j) is sampled at (i, j), not at its centre (i + 0.5, j + 0.5)",
        "the half-pixel camera offset (pixel corners taken for centres)",
        "render.c render_row_spp1, render_pixel", "area,solid-angle,mis,cosine,hemisphere", "soft_shadow,cornell_box", false},
    [PN_DEFECT_STRATUM_OFF_BY_ONE] = {"stratum-off-by-one",
        "stratified sample k goes to stratum k + 1: the first stratum is never sampled, the last row's edge twice",
        "an off-by-one stratum index in a jittered grid",
        "pattern.c pn_pattern_fill, pn_pattern_point", "area,solid-angle,mis,cosine", "soft_shadow,large_light_near", true},
    [PN_DEFECT_VARIANCE_X2] = {"variance-x2",
        "the variance layer holds twice the variance of the pixel estimate (the image is right)",
        "a variance estimate off by a factor (e.g. s^2/N written as 2 s^2/N): gates lose power silently",
        "render.c row_pixel", "area,solid-angle,mis,cosine,hemisphere", "soft_shadow", false},
    [PN_DEFECT_VARIANCE_HALF] = {"variance-half",
        "the variance layer holds half the variance of the pixel estimate (the image is right)",
        "a variance estimate off by a factor (e.g. divided by 2N): every gate's z inflated by sqrt(2)",
        "render.c row_pixel", "area,solid-angle,mis,cosine,hemisphere", "soft_shadow", false},
};

int pn_defect_parse(const char *name, pn_defect *out) {
    for (int i = 0; i < PN_DEFECT_COUNT; ++i)
        if (table[i].name && strcmp(name, table[i].name) == 0) return *out = (pn_defect)i, 0;
    return -1;
}

void pn_defect_set(pn_defect d) { pn_defect_active = d; }

static const defect_info *info(pn_defect d) { return &table[(unsigned)d < PN_DEFECT_COUNT ? d : 0]; }
const char *pn_defect_name(pn_defect d) { return info(d)->name; }
const char *pn_defect_what(pn_defect d) { return info(d)->what; }
const char *pn_defect_models(pn_defect d) { return info(d)->models; }
const char *pn_defect_where(pn_defect d) { return info(d)->where; }
const char *pn_defect_estimators(pn_defect d) { return info(d)->estimators; }
const char *pn_defect_scenes(pn_defect d) { return info(d)->scenes; }

bool pn_defect_needs_general_path(void) { return info(pn_defect_active)->general; }

bool pn_defect_in_visibility(void) {
    return PN_DEFECT(SHADOW_OFFSET_LEAK) || PN_DEFECT(SELF_SHADOW_NORMAL) || PN_DEFECT(GRAZING_OCCLUDERS_IGNORED);
}

bool pn_defect_segment_blocked(const pn_world *w, pn_vec3 x, int32_t self, pn_vec3 y, int32_t target) {
    const pn_prim *prims = pn_world_prims(w);
    size_t np = pn_world_prim_count(w);
    double scale = pn_world_scale(w);
    pn_vec3 org = x;
    int32_t skip = self;
    double tmin = 0.0;
    if (PN_DEFECT(SHADOW_OFFSET_LEAK)) tmin = 5e-3 * scale / pn_length(pn_sub(y, x));
    if (PN_DEFECT(SELF_SHADOW_NORMAL) && self >= 0) {
        /* The geometric normal as the primitive stores it, not turned to the side being lit. */
        org = pn_madd(x, pn_prim_normal(&prims[self], x), 1e-6 * scale);
        skip = -1;
    }
    pn_vec3 d = pn_sub(y, org);
    double len = pn_length(d);
    for (size_t i = 0; i < np; ++i) {
        if ((int32_t)i == skip || (int32_t)i == target) continue;
        const pn_prim *p = &prims[i];
        if (PN_DEFECT(GRAZING_OCCLUDERS_IGNORED) && p->type != PN_PRIM_SPHERE && fabs(pn_dot(p->n, d)) < 0.0523 * len)
            continue; /* sin(3 degrees) */
        if (pn_intersect_prim(p, org, d, tmin, 1.0) < 1.0) return true;
    }
    return false;
}

/* Van Oosterom & Strackee in float: tan(Omega / 2) = |a.(b x c)| / (|a||b||c| + (a.b)|c| +
 * (a.c)|b| + (b.c)|a|), with a, b, c = vertex - x rounded to float from world coordinates. */
double pn_defect_float_triangle_solid_angle(pn_vec3 x, pn_vec3 A, pn_vec3 B, pn_vec3 C) {
    float xf[3] = {(float)x.x, (float)x.y, (float)x.z};
    float a[3] = {(float)A.x - xf[0], (float)A.y - xf[1], (float)A.z - xf[2]};
    float b[3] = {(float)B.x - xf[0], (float)B.y - xf[1], (float)B.z - xf[2]};
    float c[3] = {(float)C.x - xf[0], (float)C.y - xf[1], (float)C.z - xf[2]};
    float bxc[3] = {b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]};
    float det = a[0] * bxc[0] + a[1] * bxc[1] + a[2] * bxc[2];
    float la = sqrtf(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    float lb = sqrtf(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    float lc = sqrtf(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    float ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    float ac = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
    float bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
    float den = la * lb * lc + ab * lc + ac * lb + bc * la;
    return 2.0 * (double)atan2f(fabsf(det), den);
}

#else
typedef int pn_defect_unused; /* a release build compiles no defect code */
#endif
