/* integrator_psa.c - the projected-solid-angle estimator: light samples drawn with density
 * proportional to cos_x over a light (projected_solid_angle.h), the light and a mesh's triangle
 * chosen in proportion to radiance x projected solid angle at the shading point, so that every
 * unoccluded sample of a Lambertian light carries the same value. */
#include "integrators/integrator_impl.h"

#include <stdlib.h>
#include <string.h>

#include "geometry/intersect.h"
#include "lights/projected_solid_angle.h"
#include "geometry/shadow_block.h"

/* Prepared samplers of single-primitive lights kept per shading point; mesh triangles are
 * prepared when a sample picks them. */
#define PSA_CACHE 8
#define PSA_STACK_PRIMS 64

static void psa_prepare_prim(pn_psa_light *L, const pn_prim *p, pn_vec3 x, pn_vec3 n) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: pn_psa_prepare_parallelogram(L, x, n, p->p, p->a, p->b); break;
    case PN_PRIM_TRIANGLE: pn_psa_prepare_triangle(L, x, n, p->p, pn_add(p->p, p->a), pn_add(p->p, p->b)); break;
    case PN_PRIM_DISK: pn_psa_prepare_disk(L, x, n, p->p, p->n, p->r); break;
    case PN_PRIM_SPHERE: pn_psa_prepare_sphere(L, x, n, p->p, p->r); break;
    }
}

/* A planar primitive is dark from x when x sees its non-emitting side or lies in its plane. */
static bool prim_dark(const pn_prim *p, bool two_sided, pn_vec3 x) {
    if (p->type == PN_PRIM_SPHERE) return false;
    double h = pn_dot(p->n, pn_sub(x, p->p));
    return h == 0.0 || (h < 0.0 && !two_sided);
}

/* The spread max / min of the receiver's cosine over a polygon's vertices (infinity when one is
 * on or below the horizon: the horizon cuts the light). */
static double poly_cos_spread(const pn_vec3 *v, int nv, pn_vec3 x, pn_vec3 n) {
    double lo = INFINITY, hi = 0.0;
    for (int i = 0; i < nv; ++i) {
        pn_vec3 d = pn_sub(v[i], x);
        double c = pn_dot(n, d) / pn_length(d);
        lo = c < lo ? c : lo, hi = c > hi ? c : hi;
    }
    return lo > 0.0 ? hi / lo : INFINITY;
}

/* The same bounded over a ball (c, rho) holding a mesh light's vertices. */
static double ball_cos_spread(pn_vec3 c, double rho, pn_vec3 x, pn_vec3 n) {
    pn_vec3 d = pn_sub(c, x);
    double h = pn_dot(n, d), l = pn_length(d);
    if (!(h - rho > 0.0) || !(l - rho > 0.0)) return INFINITY;
    double hi = (h + rho) / (l - rho);
    return (hi < 1.0 ? hi : 1.0) / ((h - rho) / (l + rho));
}

/* Whether projected-solid-angle sampling is kept at (x, n): some light that is not dark from x
 * and is sampled by it (parallelograms, triangles, meshes, spheres) has a cosine spread > R (docs/sampling.md
 * s.6). Reads only (x, n, lights): deterministic per shading point. */
static bool psa_pays(const pn_integrator *it, pn_vec3 x, pn_vec3 n) {
    double R = it->psa_switch_ratio;
    if (!(R > 1.0)) return true;
    const pn_prim *prims = pn_world_prims(it->world);
    for (int l = 0; l < it->lights.n; ++l) {
        const pn_light_info *li = &it->lights.info[l];
        if (li->sa_flat) {
            if (ball_cos_spread(li->sa_bound.c, li->sa_bound.rho, x, n) > R) return true;
            continue;
        }
        for (int32_t q = 0; q < li->nprims; ++q) {
            const pn_prim *p = &prims[li->first_prim + q];
            if (prim_dark(p, li->light->two_sided, x)) continue;
            pn_vec3 v[4] = {p->p, pn_add(p->p, p->a), pn_add(p->p, p->b), pn_add(pn_add(p->p, p->a), p->b)};
            if (p->type == PN_PRIM_TRIANGLE && poly_cos_spread(v, 3, x, n) > R) return true;
            if (p->type == PN_PRIM_PARALLELOGRAM && poly_cos_spread(v, 4, x, n) > R) return true;
            if (p->type == PN_PRIM_SPHERE && ball_cos_spread(p->p, p->r, x, n) > R) return true;
        }
    }
    return false;
}

/* The projected solid angle of a mesh triangle above x's horizon (the choice's weight). */
static double tri_weight(const pn_prim *p, pn_vec3 x, pn_vec3 n) {
    pn_vec3 v[3] = {p->p, pn_add(p->p, p->a), pn_add(p->p, p->b)};
    return pn_psa_polygon_omega_perp(x, n, v, 3);
}

typedef struct psa_entry {
    int light;
    int32_t prim;
} psa_entry;

/* Index k with cdf[k] <= t < cdf[k + 1] among n entries (cdf[n] = total > t). */
static int cdf_find(const double *cdf, int n, double t) {
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (cdf[mid] <= t) lo = mid;
        else hi = mid - 1;
    }
    return lo;
}

void pn_integrator_sample_psa(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self, const pn_pattern_gen *pattern,
                              uint64_t select_key, const double scale[3], pn_accum3 *acc, pn_sample_counts *cnt) {
    if (!psa_pays(it, x, n)) {
        /* Cost-aware switch: where the receiver's cosine varies by at most psa_switch_ratio over
         * every light, projected-solid-angle sampling removes little variance and costs several
         * times a solid-angle sample: the point is sampled as the solid-angle estimator samples
         * it (including its own switch to the area kernel). One exact density per point. */
        pn_integrator_sample_sa_mis(it, x, n, self, pattern, select_key, scale, acc, cnt);
        return;
    }
    const pn_lights *ls = &it->lights;
    const pn_prim *prims = pn_world_prims(it->world);
    bool per_light = ls->selection == PN_SELECT_ALL || ls->n == 1;
    int total = 0;
    for (int l = 0; l < ls->n; ++l) total += ls->info[l].nprims;
    psa_entry e_stack[PSA_STACK_PRIMS];
    double w_stack[PSA_STACK_PRIMS], c_stack[PSA_STACK_PRIMS + 1];
    psa_entry *ent = e_stack;
    double *wt = w_stack, *cdf = c_stack;
    if (total > PSA_STACK_PRIMS) {
        ent = malloc((size_t)total * sizeof *ent);
        wt = malloc((size_t)total * sizeof *wt);
        cdf = malloc((size_t)(total + 1) * sizeof *cdf);
        if (!ent || !wt || !cdf) abort(); /* a few bytes per light triangle: no recovery */
    }
    pn_psa_light cache[PSA_CACHE];
    /* Weights: radiance (mean over RGB) x projected solid angle; per light (selection "all" or
     * one light), uniform over lights, or over every light's primitives at once (power). */
    int k = 0;
    for (int l = 0; l < ls->n; ++l) {
        const pn_light_info *li = &ls->info[l];
        const double *L = li->light->radiance;
        double lbar = (L[0] + L[1] + L[2]) / 3.0, wl = 0.0;
        int k0 = k;
        for (int32_t q = 0; q < li->nprims; ++q, ++k) {
            const pn_prim *p = &prims[li->first_prim + q];
            ent[k].light = l, ent[k].prim = li->first_prim + q;
            double w = 0.0;
            if (!prim_dark(p, li->light->two_sided, x)) {
                if (li->nprims == 1 && l < PSA_CACHE) {
                    psa_prepare_prim(&cache[l], p, x, n);
                    w = cache[l].weight;
                } else if (p->type == PN_PRIM_TRIANGLE) {
                    w = tri_weight(p, x, n);
                } else {
                    pn_psa_light tmp;
                    psa_prepare_prim(&tmp, p, x, n);
                    w = tmp.weight;
                }
            } else if (li->nprims == 1 && l < PSA_CACHE) {
                cache[l].branch = PN_PSA_NONE;
            }
            wt[k] = w;
            wl += w;
        }
        double f = per_light ? 1.0 : ls->selection == PN_SELECT_UNIFORM ? (wl > 0.0 ? 1.0 / wl : 0.0) : lbar;
        for (int q = k0; q < k; ++q) wt[q] *= f;
    }
    double ux[PN_BLOCK], uy[PN_BLOCK], f[3][PN_BLOCK];
    int light_of[PN_BLOCK];
    unsigned char blocked[PN_BLOCK];
    pn_segment_block blk;
    pn_lanes3 lanes;
    pn_lanes3_reset(&lanes);
    int npass = per_light ? ls->n : 1;
    for (int k0 = 0; k0 < pattern->count; k0 += PN_BLOCK) {
        blk.n = pattern->count - k0 < PN_BLOCK ? pattern->count - k0 : PN_BLOCK;
        pn_pattern_fill(pattern, k0, blk.n, ux, uy);
        for (int j = 0; j < blk.n; ++j) f[0][j] = f[1][j] = f[2][j] = 0.0;
        for (int ps = 0; ps < npass; ++ps) {
            /* The entries of this pass and their CDF. */
            int e0 = 0, ne = total;
            if (per_light) {
                for (int l = 0; l < ps; ++l) e0 += ls->info[l].nprims;
                ne = ls->info[ps].nprims;
            }
            cdf[0] = 0.0;
            for (int q = 0; q < ne; ++q) cdf[q + 1] = cdf[q] + wt[e0 + q];
            double W = cdf[ne];
            blk.common_target = per_light && ne == 1 ? ent[e0].prim : -1;
            for (int j = 0; j < blk.n; ++j) {
                blk.g[j] = 0.0, blk.target[j] = -1, light_of[j] = 0;
                blk.yx[j] = x.x, blk.yy[j] = x.y, blk.yz[j] = x.z;
                if (!(W > 0.0)) continue;
                /* The choice by u.x, remapped inside its interval (stratification kept). */
                double t = ux[j] * W;
                int q = cdf_find(cdf, ne, t);
                double pmf = wt[e0 + q] / W;
                double rx = (t - cdf[q]) / wt[e0 + q];
                rx = rx < 0.0 ? 0.0 : rx > PN_ONE_MINUS_EPSILON ? PN_ONE_MINUS_EPSILON : rx;
                const psa_entry *en = &ent[e0 + q];
                const pn_light_info *li = &ls->info[en->light];
                const pn_prim *p = &prims[en->prim];
                pn_psa_light scratch;
                const pn_psa_light *L = &scratch;
                if (li->nprims == 1 && en->light < PSA_CACHE) L = &cache[en->light];
                else psa_prepare_prim(&scratch, p, x, n);
                pn_rng extra = {select_key, (uint64_t)(k0 + j) << 24};
                pn_sa_sample res;
                if (!pn_psa_light_sample(L, pn_v2(rx, uy[j]), &extra, &res) || !(res.pdf > 0.0)) continue;
                cnt->fallbacks += res.used_fallback;
                blk.yx[j] = res.y.x, blk.yy[j] = res.y.y, blk.yz[j] = res.y.z;
                blk.target[j] = en->prim;
                light_of[j] = en->light;
                double cos_x = pn_dot(n, res.w);
                if (!(cos_x > 0.0)) continue;
                double e = pn_light_emission_factor(li->light, li->is_sphere, -pn_dot(pn_prim_normal(p, res.y), res.w));
                if (e == 0.0) continue;
                blk.g[j] = e * cos_x / (pmf * res.pdf);
            }
            cnt->rays += (uint64_t)blk.n;
            pn_occluded_block(it->world, x, self, &blk, blocked);
            for (int j = 0; j < blk.n; ++j) {
                if (blocked[j] || blk.g[j] == 0.0) continue;
                const double *L = ls->info[light_of[j]].light->radiance;
                for (int c = 0; c < 3; ++c) f[c][j] += L[c] * blk.g[j];
            }
        }
        pn_lanes3_add(&lanes, (double *const[3]){f[0], f[1], f[2]}, blk.n, scale);
    }
    pn_lanes3_merge_into(&lanes, acc);
    if (ent != e_stack) free(ent), free(wt), free(cdf);
}
