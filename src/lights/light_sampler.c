/* light_sampler.c - area sampling of the scene's lights, warp names and light selection (see
 * light_sampler.h). */
#include "penumbra/lights/light_sampler.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const disk_warp_names[PN_DISK_WARP_COUNT] = {"polar", "concentric", "rejection", "naive"};
static const char *const tri_warp_names[PN_TRI_WARP_COUNT] = {"conditional", "heitz", "naive"};

const char *pn_disk_warp_name(pn_disk_warp w) { return (unsigned)w < PN_DISK_WARP_COUNT ? disk_warp_names[w] : "?"; }
const char *pn_triangle_warp_name(pn_triangle_warp w) { return (unsigned)w < PN_TRI_WARP_COUNT ? tri_warp_names[w] : "?"; }

int pn_disk_warp_parse(const char *s, pn_disk_warp *out) {
    for (int i = 0; i < PN_DISK_WARP_COUNT; ++i)
        if (strcmp(s, disk_warp_names[i]) == 0) return *out = (pn_disk_warp)i, 0;
    return -1;
}

int pn_triangle_warp_parse(const char *s, pn_triangle_warp *out) {
    for (int i = 0; i < PN_TRI_WARP_COUNT; ++i)
        if (strcmp(s, tri_warp_names[i]) == 0) return *out = (pn_triangle_warp)i, 0;
    return -1;
}

/* Radiant flux of a light divided by its radiance: the integral over the emitting side(s) of
 * L_e cos over the hemisphere: pi per unit area for a Lambertian emitter (L constant), 2 pi for an
 * isotropic one (L = L0 / cos). Spheres emit outward only. */
static double flux_per_radiance(const pn_light *l, double area) {
    double per_side = l->emission == PN_EMISSION_LAMBERTIAN ? PN_PI : 2.0 * PN_PI;
    int sides = (l->two_sided && l->geom.type != PN_SHAPE_SPHERE) ? 2 : 1;
    return per_side * sides * area;
}

/* The flat bound of a mesh light's triangles (solid_angle.h), or false when they do not lie in
 * one plane to 1e-9 of their extent (the integrator then bounds them one by one). */
static bool sa_flat_bound(const pn_prim *t, int32_t n, pn_sa_flat_bound *b) {
    pn_vec3 lo = t[0].p, hi = t[0].p, m = pn_v3(0, 0, 0);
    for (int32_t i = 0; i < n; ++i) {
        if (t[i].type != PN_PRIM_TRIANGLE) return false;
        pn_vec3 v[3] = {t[i].p, pn_add(t[i].p, t[i].a), pn_add(t[i].p, t[i].b)};
        for (int k = 0; k < 3; ++k)
            lo = pn_v3(fmin(lo.x, v[k].x), fmin(lo.y, v[k].y), fmin(lo.z, v[k].z)),
            hi = pn_v3(fmax(hi.x, v[k].x), fmax(hi.y, v[k].y), fmax(hi.z, v[k].z));
        pn_vec3 nt = pn_cross(t[i].a, t[i].b);
        m = pn_add(m, pn_dot(nt, m) < 0.0 ? pn_neg(nt) : nt); /* area-weighted, one orientation */
    }
    if (!(pn_length(m) > 0.0)) return false;
    b->m = pn_normalize(m), b->p = t[0].p;
    b->c = pn_scale(pn_add(lo, hi), 0.5);
    b->rho = 0.0, b->dev = 0.0;
    for (int32_t i = 0; i < n; ++i) {
        pn_vec3 v[3] = {t[i].p, pn_add(t[i].p, t[i].a), pn_add(t[i].p, t[i].b)};
        for (int k = 0; k < 3; ++k) {
            b->rho = fmax(b->rho, pn_length(pn_sub(v[k], b->c)));
            b->dev = fmax(b->dev, fabs(pn_dot(pn_sub(v[k], b->p), b->m)));
        }
    }
    return b->dev <= 1e-9 * pn_length(pn_sub(hi, lo));
}

int pn_lights_init(pn_lights *ls, const pn_scene *scene, const pn_world *world, pn_light_selection sel,
                   pn_disk_warp dw, pn_triangle_warp tw, pn_error *err) {
    memset(ls, 0, sizeof *ls);
    ls->selection = sel;
    ls->disk_warp = dw;
    ls->triangle_warp = tw;
    ls->n = (int)scene->nlights;
    ls->info = calloc(scene->nlights ? scene->nlights : 1, sizeof *ls->info);
    double *weights = malloc((scene->nlights ? scene->nlights : 1) * sizeof *weights);
    if (!ls->info || !weights) {
        free(weights);
        pn_lights_free(ls);
        return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu lights", scene->nlights);
    }
    const pn_prim *prims = pn_world_prims(world);
    size_t nprims = pn_world_prim_count(world);
    for (size_t i = 0; i < nprims; ++i) {
        int32_t l = prims[i].light;
        if (l < 0) continue;
        pn_light_info *li = &ls->info[l];
        if (li->nprims == 0) li->first_prim = (int32_t)i;
        li->nprims++;
        li->area += prims[i].area;
    }
    for (int l = 0; l < ls->n; ++l) {
        pn_light_info *li = &ls->info[l];
        li->light = &scene->lights[l];
        li->is_sphere = li->light->geom.type == PN_SHAPE_SPHERE;
        const pn_prim *p0 = li->nprims == 1 ? &prims[li->first_prim] : NULL;
        li->sa_rect = p0 && p0->type == PN_PRIM_PARALLELOGRAM && pn_sa_rect_frame_make(&li->sa_frame, p0->p, p0->a, p0->b);
        li->sa_flat = li->light->geom.type == PN_SHAPE_MESH && sa_flat_bound(&prims[li->first_prim], li->nprims, &li->sa_bound);
        const double *L = li->light->radiance;
        li->power = flux_per_radiance(li->light, li->area) * (L[0] + L[1] + L[2]) / 3.0;
        weights[l] = sel == PN_SELECT_UNIFORM ? 1.0 : li->power;
        if (li->light->geom.type == PN_SHAPE_MESH) {
            double *a = malloc((size_t)li->nprims * sizeof *a);
            if (!a) {
                free(weights);
                pn_lights_free(ls);
                return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for mesh light %d", l);
            }
            for (int32_t t = 0; t < li->nprims; ++t) a[t] = prims[li->first_prim + t].area;
            char what[64];
            snprintf(what, sizeof what, "lights[%d] triangle areas", l);
            int rc = pn_distrib1d_init(&li->triangles, a, li->nprims, what, err);
            free(a);
            if (rc) {
                free(weights);
                pn_lights_free(ls);
                return -1;
            }
        }
    }
    int rc = pn_distrib1d_init(&ls->choose, weights, ls->n, "light powers", err);
    free(weights);
    if (rc) {
        pn_lights_free(ls);
        return -1;
    }
    return 0;
}

void pn_lights_free(pn_lights *ls) {
    if (ls->info)
        for (int l = 0; l < ls->n; ++l)
            if (ls->info[l].triangles.n) pn_distrib1d_free(&ls->info[l].triangles);
    free(ls->info);
    if (ls->choose.n) pn_distrib1d_free(&ls->choose);
    memset(ls, 0, sizeof *ls);
}

