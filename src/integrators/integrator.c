/* integrator.c - the estimator set-up, the planted-bias hook and the dispatch of each shading point
 * to its estimator (see integrator.h). */
#include "penumbra/integrators/integrator.h"

#include <stdlib.h>
#include <string.h>

#include "penumbra/testing/defect.h"
#include "geometry/intersect.h"
#include "integrators/integrator_impl.h"

int pn_planted_bias_parse(const char *text, pn_planted_bias *out, pn_error *err) {
    out->scale = out->region = 1.0;
    out->drop_light_cos = false;
    out->text = NULL;
    if (!text || !*text) return 0;
    out->text = text;
    const char *p = text;
    while (*p) {
        const char *end = strchr(p, ',');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        char item[64];
        if (len >= sizeof item) return pn_error_set(err, PN_EXIT_BAD_INPUT, "PENUMBRA_PLANT_BIAS: item too long in '%s'", text);
        memcpy(item, p, len);
        item[len] = '\0';
        char *num;
        if (strcmp(item, "drop-light-cos") == 0) {
            out->drop_light_cos = true;
        } else if (strncmp(item, "scale=", 6) == 0 || strncmp(item, "region=", 7) == 0) {
            const char *v = strchr(item, '=') + 1;
            double f = strtod(v, &num);
            if (num == v || *num || !(f > 0.0 && f < 100.0))
                return pn_error_set(err, PN_EXIT_BAD_INPUT, "PENUMBRA_PLANT_BIAS: bad factor in '%s'", item);
            if (item[0] == 's') out->scale = f;
            else out->region = f;
        } else {
            return pn_error_set(err, PN_EXIT_BAD_INPUT,
                                "PENUMBRA_PLANT_BIAS: unknown item '%s' (expected scale=F, region=F, drop-light-cos)", item);
        }
        p += len + (end ? 1 : 0);
    }
    return 0;
}

int pn_integrator_init(pn_integrator *it, const pn_scene *scene, const pn_world *world,
                       const pn_render_settings *s, pn_disk_warp dw, pn_triangle_warp tw, pn_error *err) {
    memset(it, 0, sizeof *it);
    it->scene = scene;
    it->world = world;
    it->s = *s;
    it->sa_switch_ratio = PN_SA_SWITCH_DEFAULT;
    it->psa_switch_ratio = PN_PSA_SWITCH_DEFAULT;
    it->fast_float = true;
    it->plant_nonfinite = -1;
    pn_planted_bias_parse(NULL, &it->bias, err); /* none; the CLI may set one */
    if (PN_DEFECT(LIGHT_COS_DROPPED)) it->bias.drop_light_cos = true;
    if (PN_DEFECT(DISK_WARP_NAIVE)) dw = PN_DISK_NAIVE;
    if (PN_DEFECT(TRIANGLE_WARP_NAIVE)) tw = PN_TRI_NAIVE;
    return pn_lights_init(&it->lights, scene, world, s->light_selection, dw, tw, err);
}

void pn_integrator_free(pn_integrator *it) { pn_lights_free(&it->lights); }

/* Radiance factor seen along a traced ray from x in direction w: adds L_e * weight of the light
 * hit (if any) to f. */
static inline void trace_emission(const pn_integrator *it, pn_vec3 x, pn_vec3 w, int32_t self,
                                  double weight, double f[3]) {
    pn_hit h;
    if (!pn_world_intersect(it->world, x, w, 0.0, INFINITY, self, false, &h)) return;
    const pn_prim *p = &pn_world_prims(it->world)[h.prim];
    if (p->light < 0) return;
    const pn_light *l = &it->scene->lights[p->light];
    double e = pn_light_emission_factor(l, p->type == PN_PRIM_SPHERE, -pn_dot(h.n, w));
    for (int c = 0; c < 3; ++c) f[c] += l->radiance[c] * e * weight;
}

/* One loop per strategy, so the per-sample path has no strategy switch. */
static uint64_t sample_directional(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                                  const pn_pattern_gen *pattern, const double scale[3], pn_accum3 *acc) {
    bool cosine = it->s.light_sampling == PN_LS_COSINE;
    pn_vec3 t, b;
    pn_basis(n, &t, &b);
    for (int k = 0; k < pattern->count; ++k) {
        pn_vec2 u = pn_pattern_point(pattern, k);
        double f[3] = {0.0, 0.0, 0.0};
        pn_vec3 wl = cosine ? pn_sample_cosine_hemisphere(u) : pn_sample_hemisphere(u);
        pn_vec3 w = pn_add(pn_add(pn_scale(t, wl.x), pn_scale(b, wl.y)), pn_scale(n, wl.z));
        double pdf = cosine ? pn_cosine_hemisphere_pdf(wl.z) : pn_hemisphere_pdf(wl.z);
        if (PN_DEFECT(COSINE_PDF_UNIFORM) && cosine) pdf = pn_hemisphere_pdf(wl.z);
        if (wl.z > 0.0 && pdf > 0.0) trace_emission(it, x, w, self, wl.z / pdf, f);
        double y[3] = {f[0] * scale[0], f[1] * scale[1], f[2] * scale[2]};
        pn_accum3_add(acc, y);
    }
    return (uint64_t)pattern->count;
}

void pn_integrator_sample(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                          const pn_pattern_gen *pattern, uint64_t select_key, const double scale[3],
                          pn_accum3 *acc, pn_sample_counts *cnt) {
    double biased[3];
    if (it->bias.text) {
        double f = it->bias.scale * (x.x > 0.0 ? it->bias.region : 1.0);
        for (int c = 0; c < 3; ++c) biased[c] = scale[c] * f;
        scale = biased;
    }
    double defect_scale[3];
    if (PN_DEFECT(MISSING_INV_N) && pattern->count > 1) {
        double f = (double)pattern->count / (double)(pattern->count - 1); /* sum / (N - 1) */
        for (int c = 0; c < 3; ++c) defect_scale[c] = scale[c] * f;
        scale = defect_scale;
    }
    switch (it->s.light_sampling) {
    case PN_LS_HEMISPHERE:
    case PN_LS_COSINE: cnt->rays += sample_directional(it, x, n, self, pattern, scale, acc); break;
    case PN_LS_SOLID_ANGLE:
    case PN_LS_MIS: pn_integrator_sample_sa_mis(it, x, n, self, pattern, select_key, scale, acc, cnt); break;
    case PN_LS_PROJECTED_SOLID_ANGLE: pn_integrator_sample_psa(it, x, n, self, pattern, select_key, scale, acc, cnt); break;
    default: cnt->rays += pn_integrator_sample_area(it, x, n, self, pattern, select_key, scale, acc); break;
    }
}

void pn_integrator_sample_points(const pn_integrator *it, int m, const pn_shade_point *pts,
                                 const pn_pattern_gen *pattern, bool randomise, pn_accum3 *acc,
                                 pn_sample_counts *cnt) {
    if (!it->bias.text && !PN_DEFECT_GENERAL() && pn_integrator_area_points_apply(it)) {
        cnt->rays += pn_integrator_sample_area_points(it, m, pts, pattern, randomise, acc);
        return;
    }
    for (int i = 0; i < m; ++i) {
        pn_pattern_gen g = *pattern;
        pn_pattern_rekey(&g, pts[i].shadow_key, randomise);
        pn_integrator_sample(it, pts[i].x, pts[i].n, pts[i].self, &g, pts[i].select_key, pts[i].scale, &acc[i], cnt);
    }
}
