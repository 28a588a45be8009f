/* integrator_sa.c - solid-angle light sampling and its MIS with cosine sampling. */
#include "integrators/integrator_impl.h"

#include <string.h>

#include "penumbra/testing/defect.h"
#include "geometry/intersect.h"
#include "lights/sa_block.h"
#include "geometry/shadow_block.h"
#include "penumbra/util/simd.h"
#include "penumbra/lights/solid_angle.h"

/* The per-light switch to area sampling inside the solid-angle path (solid_angle.h,
 * pn_sa_switch_to_area): a light whose area-to-solid-angle Jacobian varies by at most this factor
 * over it, seen from x, is sampled by area. Off: it saves only the warp's ~5 ns of a ~20 ns
 * sample (docs/sampling.md s.3); the cost-aware choice of kernel per shading point below
 * (sa_switch_ratio) is what pays. */
#ifndef PN_SA_SWITCH_RATIO
#define PN_SA_SWITCH_RATIO 1.0
#endif

/* The solid-angle sampler of one primitive as seen from x (solid_angle.h): prepared once per
 * shading point and light, then sampled and evaluated many times. */
static inline void sa_prepare_prim(pn_sa_light *L, const pn_prim *p, pn_vec3 x) {
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: pn_sa_prepare_parallelogram(L, x, p->p, p->a, p->b); break;
    case PN_PRIM_TRIANGLE: pn_sa_prepare_triangle(L, x, p->p, pn_add(p->p, p->a), pn_add(p->p, p->b)); break;
    case PN_PRIM_DISK: pn_sa_prepare_disk(L, x, p->p, p->n, p->r); break;
    case PN_PRIM_SPHERE: pn_sa_prepare_sphere(L, x, p->p, p->r); break;
    }
    if (PN_SA_SWITCH_RATIO > 1.0) pn_sa_switch_to_area(L, PN_SA_SWITCH_RATIO);
}

/* Whether x sees a planar primitive's non-emitting side or lies in its plane (h = 0: every cos_y
 * is 0): the light is then exactly dark from x under either density, whatever its Jacobian
 * spread, so it must not hold the point in the solid-angle path. The area kernel scores it with
 * this same h (integrator_area.c, area_fan: every weight 0, no shadow ray). cornell_box: the
 * ceiling above its light, 0.1 mm behind the light's back, has the largest spreads of the scene
 * (10^4-10^10) and was the only part left in the solid-angle path (docs/sampling.md s.4). */
static inline bool dark_at_height(double h, bool two_sided) { return h == 0.0 || (h < 0.0 && !two_sided); }

static inline bool prim_dark_from(const pn_prim *p, bool two_sided, pn_vec3 x) {
    return p->type != PN_PRIM_SPHERE && dark_at_height(pn_dot(p->n, pn_sub(x, p->p)), two_sided);
}

/* The Jacobian spread bound of one primitive from x without preparing it (solid_angle.h); 1
 * where the primitive is dark from x; infinity where the area kernel is not the cheaper one:
 * spheres (the cone sampler is cheap) and a lone triangle (the block sampler serves it in ~20 ns
 * a sample, the area kernel's general path takes ~40: triangle_square, docs/sampling.md s.3). A
 * mesh's triangles are eligible: the solid-angle path prepares them per sample. */
static inline double prim_jacobian_ratio(const pn_prim *p, bool mesh, bool two_sided, pn_vec3 x) {
    if (prim_dark_from(p, two_sided, x)) return 1.0;
    switch (p->type) {
    case PN_PRIM_PARALLELOGRAM: return pn_sa_parallelogram_jacobian_ratio(x, p->p, p->a, p->b);
    case PN_PRIM_TRIANGLE:
        return mesh ? pn_sa_triangle_jacobian_ratio(x, p->p, pn_add(p->p, p->a), pn_add(p->p, p->b)) : INFINITY;
    case PN_PRIM_DISK: return pn_sa_disk_jacobian_ratio(x, p->p, p->n, p->r);
    default: return INFINITY;
    }
}

/* Inline: it runs at every shading point, before the kernel. */
static inline bool point_to_area(const pn_integrator *it, pn_vec3 x) {
    double R = it->sa_switch_ratio;
    /* Only the solid-angle estimator (also where the projected-solid-angle estimator hands a point
     * to it, integrator_psa.c); not with the planted "drop-light-cos" bias, which is a bug
     * of area sampling that a solid-angle render must not inherit. */
    if (!(R > 1.0) || it->s.light_sampling == PN_LS_MIS || it->bias.drop_light_cos || it->lights.n == 0)
        return false;
    const pn_prim *prims = NULL;
    for (int l = 0; l < it->lights.n; ++l) {
        const pn_light_info *li = &it->lights.info[l];
        bool two_sided = li->light->two_sided;
        if (li->sa_rect || li->sa_flat) { /* precomputed: a lone rectangle, a flat mesh */
            double a, b;
            if (li->sa_rect) {
                /* The frame's normal is the primitive's (e1 x e2): the same height. */
                if (dark_at_height(pn_sa_rect_frame_r2(&li->sa_frame, x, &a, &b), two_sided)) continue;
            } else {
                pn_sa_flat_r2(&li->sa_bound, x, &a, &b);
            }
            if (!pn_sa_cube_within(a, b, R)) return false;
            continue;
        }
        if (!prims) prims = pn_world_prims(it->world);
        for (int32_t k = 0; k < li->nprims; ++k)
            if (!(prim_jacobian_ratio(&prims[li->first_prim + k], li->nprims > 1, two_sided, x) <= R)) return false;
    }
    return true;
}

bool pn_sa_point_to_area(const pn_integrator *it, pn_vec3 x) { return point_to_area(it, x); }

/* Prepared samplers of the single-primitive lights at one shading point, made on first use;
 * mesh lights (a triangle per sample) are prepared per sample instead. */
#define SA_CACHE 8
typedef struct sa_cache {
    pn_sa_light light[SA_CACHE];
    bool ready[SA_CACHE];
} sa_cache;

static inline const pn_sa_light *sa_for(sa_cache *c, const pn_integrator *it, const pn_light_info *li, int32_t prim,
                                        pn_vec3 x, pn_sa_light *scratch) {
    int l = (int)(li - it->lights.info);
    const pn_prim *p = &pn_world_prims(it->world)[prim];
    if (li->nprims == 1 && l < SA_CACHE) {
        if (!c->ready[l]) sa_prepare_prim(&c->light[l], p, x), c->ready[l] = true;
        return &c->light[l];
    }
    sa_prepare_prim(scratch, p, x);
    return scratch;
}

/* Probability of choosing light l and, for a mesh, its triangle `prim`. */
static inline double light_pick_prob(const pn_lights *ls, const pn_light_info *li, int32_t prim) {
    double p = (ls->selection == PN_SELECT_ALL || ls->n == 1 || PN_DEFECT(MIS_MISSING_PICK_PMF))
                   ? 1.0 : pn_lights_pick_pmf(ls, (int)(li - ls->info));
    return p * pn_light_prim_pmf(li, prim);
}

/* A light sample by solid angle: the sample's unoccluded value per unit radiance (g), its full
 * solid-angle pdf including the choice of light and triangle (pdf_w, 0 if none), the direction,
 * the point and its primitive. The caller tests visibility (a block at a time). */
typedef struct sa_light_sample {
    pn_vec3 w, y;  /* direction and the point on the light */
    int32_t prim;  /* the primitive y lies on */
    double g;      /* L-independent factor, unoccluded: emission factor * cos_x (0: no light) */
    double pdf_w;  /* pick * p_tri * pdf of w */
    bool fallback;
} sa_light_sample;

#ifdef PN_TEST_DEFECTS
/* The planted solid-angle defects (defect.h) on one drawn sample; true: the sample is dropped. */
static bool defect_sample(const pn_sa_light *L, const pn_prim *p, pn_vec3 x, pn_vec3 n, pn_rng *extra,
                          pn_sa_sample *res) {
    bool solid = L->branch == PN_SA_SOLID && !res->used_fallback;
    if (PN_DEFECT(SA_HORIZON_RESAMPLE))
        for (int k = 0; k < 16 && solid && !(pn_dot(n, res->w) > 0.0); ++k) {
            pn_vec2 v = pn_v2(pn_rng_next(extra), pn_rng_next(extra));
            double pdf = res->pdf; /* kept: the pdf is not renormalised to the part above the horizon */
            if (!pn_sa_light_sample(L, v, extra, res) || !(res->pdf > 0.0)) return true;
            res->pdf = pdf;
        }
    if (PN_DEFECT(SPHERE_PDF_COSTHETA) && p->type == PN_PRIM_SPHERE && solid) {
        double cos_t = pn_dot(res->w, pn_normalize(pn_sub(p->p, x)));
        if (!(cos_t < 1.0)) return true;
        res->pdf = 1.0 / (2.0 * PN_PI * (1.0 - cos_t));
    }
    if (PN_DEFECT(RECT_SA_PDF_PLANAR) && p->type == PN_PRIM_PARALLELOGRAM && solid) {
        pn_vec3 d = pn_sub(pn_madd(pn_madd(p->p, p->a, 0.5), p->b, 0.5), x);
        double r = pn_length(d), omega = p->area * fabs(pn_dot(p->n, d)) / (r * r * r);
        if (!(omega > 0.0)) return true;
        res->pdf = 1.0 / omega;
    }
    if (PN_DEFECT(DISK_SA_PDF_BOX) && p->type == PN_PRIM_DISK && solid) res->pdf = 1.0 / L->u.disk.box.area;
    if (PN_DEFECT(SA_FLOAT_FAR_LIGHT) && solid && (p->type == PN_PRIM_PARALLELOGRAM || p->type == PN_PRIM_TRIANGLE)) {
        pn_vec3 v1 = pn_add(p->p, p->a), v2 = pn_add(p->p, p->b);
        double omega = pn_defect_float_triangle_solid_angle(x, p->p, v1, v2);
        if (p->type == PN_PRIM_PARALLELOGRAM)
            omega += pn_defect_float_triangle_solid_angle(x, v1, pn_add(v1, p->b), v2);
        if (!(omega > 0.0)) return true;
        res->pdf = 1.0 / omega;
    }
    return false;
}
#endif

static inline void sample_light_solid_angle(const pn_integrator *it, sa_cache *cache, const pn_light_info *li,
                                            double pick, pn_vec3 x, pn_vec3 n, pn_vec2 u, pn_rng *extra,
                                            sa_light_sample *out) {
    out->g = 0.0;
    out->pdf_w = 0.0;
    out->fallback = false;
    out->y = x;
    out->prim = -1;
    double p_tri;
    int32_t idx = pn_light_pick_prim(li, &u, &p_tri); /* remaps u.x for a mesh: stays stratified */
    const pn_prim *p = &pn_world_prims(it->world)[idx];
    pn_sa_light scratch;
    const pn_sa_light *L = sa_for(cache, it, li, idx, x, &scratch);
    pn_sa_sample res;
    if (!pn_sa_light_sample(L, u, extra, &res) || !(res.pdf > 0.0)) return;
#ifdef PN_TEST_DEFECTS
    if (defect_sample(L, p, x, n, extra, &res)) return;
#endif
    out->w = res.w;
    out->y = res.y;
    out->prim = idx;
    out->fallback = res.used_fallback;
    out->pdf_w = pick * p_tri * res.pdf;
    double cos_x = pn_dot(n, res.w);
    if (!(cos_x > 0.0)) return;
    double cos_y = -pn_dot(pn_prim_normal(p, res.y), res.w);
    double e = pn_light_emission_factor(li->light, li->is_sphere, cos_y);
    if (e == 0.0) return;
    out->g = e * cos_x;
}

static inline double mis_weight(pn_mis_heuristic h, double pa, double pb) {
    if (h == PN_MIS_BALANCE) return pa / (pa + pb);
    return pa * pa / (pa * pa + pb * pb);
}

/* Unoccluded weights of block-sampled lanes (sa_block.h) of light li: the same factor as
 * sample_light_solid_angle and the loop below give a scalar sample, emission * cos_x * MIS weight
 * / pdf, in a loop the compiler vectorises; `mode` (0 no MIS, 1 balance, 2 power) is a constant
 * in each instance. nl: the light's unit normal. */
static inline __attribute__((always_inline)) void block_weights_mode(const pn_light_info *li, pn_vec3 nl, pn_vec3 n, int m,
        const double *restrict wx, const double *restrict wy, const double *restrict wz, const double *restrict pdf,
        const double *restrict pick, double *restrict g, const int mode) {
    const int iso = li->light->emission != PN_EMISSION_LAMBERTIAN, two = li->light->two_sided;
    const double mx = nl.x, my = nl.y, mz = nl.z;
    for (int j = 0; j < m; ++j) {
        double cx = n.x * wx[j] + n.y * wy[j] + n.z * wz[j];
        double cy = -(mx * wx[j] + my * wy[j] + mz * wz[j]);
        int front = (cy > 0.0) | (two & (cy < 0.0));
        double e = iso ? 1.0 / fabs(cy) : 1.0;
        double pw = pick[j] * pdf[j], pc = cx * PN_INV_PI;
        double v = mode == 0 ? e * cx / pw : mode == 1 ? e * cx / (pw + pc) : e * cx * pw / (pw * pw + pc * pc);
        g[j] = (cx > 0.0) & front & (pdf[j] > 0.0) ? v : 0.0;
    }
}

PN_VECTOR_CLONES static void block_weights(const pn_light_info *li, pn_vec3 nl, pn_vec3 n, int mode, int m,
                                           const double *wx, const double *wy, const double *wz, const double *pdf,
                                           const double *pick, double *g) {
    if (mode == 0) block_weights_mode(li, nl, n, m, wx, wy, wz, pdf, pick, g, 0);
    else if (mode == 1) block_weights_mode(li, nl, n, m, wx, wy, wz, pdf, pick, g, 1);
    else block_weights_mode(li, nl, n, m, wx, wy, wz, pdf, pick, g, 2);
}

/* Block-samples every lane of light l (light_of[j] == l, not done) whose prepared sampler
 * supports it: samples, weighs and stores into blk (through a gather and scatter unless every
 * lane of the block is l's), and marks the lanes done. */
static void sample_lanes_block(const pn_integrator *it, sa_cache *cache, int l, pn_vec3 x, pn_vec3 n, int k0,
                               uint64_t select_key, const double *su, const double *sv, const double *pick,
                               const int *light_of, unsigned char *done, pn_segment_block *blk, pn_sample_counts *cnt) {
    const pn_light_info *li = &it->lights.info[l];
    if (li->nprims != 1 || l >= SA_CACHE || PN_DEFECT_GENERAL()) return;
    pn_sa_light scratch;
    const pn_sa_light *L = sa_for(cache, it, li, li->first_prim, x, &scratch);
    if (!pn_sa_block_supported(L)) return;
    int idx[PN_BLOCK], m = 0;
    for (int j = 0; j < blk->n; ++j)
        if (light_of[j] == l && !done[j]) idx[m++] = j;
    if (m == 0) return;
    bool all = m == blk->n; /* then idx[i] = i */
    double gu[PN_BLOCK], gv[PN_BLOCK], gp[PN_BLOCK];
    double wx[PN_BLOCK], wy[PN_BLOCK], wz[PN_BLOCK], yx[PN_BLOCK], yy[PN_BLOCK], yz[PN_BLOCK], d[PN_BLOCK], pdf[PN_BLOCK], g[PN_BLOCK];
    const double *pu = su, *pv = sv, *pp = pick;
    double *oyx = blk->yx, *oyy = blk->yy, *oyz = blk->yz, *og = blk->g;
    if (!all) {
        for (int i = 0; i < m; ++i) gu[i] = su[idx[i]], gv[i] = sv[idx[i]], gp[i] = pick[idx[i]];
        pu = gu, pv = gv, pp = gp, oyx = yx, oyy = yy, oyz = yz, og = g;
    }
    pn_rng rng[PN_BLOCK]; /* the disk's rejected first attempts continue on the sample's stream */
    if (L->kind == PN_SA_DISK)
        for (int i = 0; i < m; ++i) rng[i].key = select_key, rng[i].counter = (uint64_t)(k0 + idx[i]) << 24;
    pn_sa_sample_block(L, m, pu, pv, L->kind == PN_SA_DISK ? rng : NULL, wx, wy, wz, oyx, oyy, oyz, d, pdf);
    if (pn_sa_uses_fallback(L)) cnt->fallbacks += (uint64_t)m; /* the tiny / near-plane area fallback */
    int mode = it->s.light_sampling != PN_LS_MIS ? 0 : it->s.mis_heuristic == PN_MIS_BALANCE ? 1 : 2;
    block_weights(li, pn_normalize(L->n), n, mode, m, wx, wy, wz, pdf, pp, og);
    for (int i = 0; i < m; ++i) {
        int j = idx[i];
        if (!all) blk->g[j] = g[i], blk->yx[j] = yx[i], blk->yy[j] = yy[i], blk->yz[j] = yz[i];
        blk->target[j] = li->first_prim;
        done[j] = 1;
    }
}

_Static_assert(PN_BLOCK % PN_ACCUM_LANES == 0, "a block must hold whole accumulator lanes");

/* Plane coordinates (s, t) of the block's end points y = o + s e1 + t e2 on parallelogram p
 * (through the inverse Gram matrix, any parallelogram), clamped to the fan's box [0, 1]^2
 * against rounding. Lanes without a sample (g == 0) get whatever: the fan leaves them 0. */
static inline __attribute__((always_inline)) void fan_coords(const pn_prim *p, const pn_segment_block *blk,
                                                             double *restrict s, double *restrict t) {
    double g11 = pn_dot(p->a, p->a), g12 = pn_dot(p->a, p->b), g22 = pn_dot(p->b, p->b);
    double inv = 1.0 / (g11 * g22 - g12 * g12);
    pn_vec3 a = pn_scale(pn_sub(pn_scale(p->a, g22), pn_scale(p->b, g12)), inv); /* dual basis */
    pn_vec3 b = pn_scale(pn_sub(pn_scale(p->b, g11), pn_scale(p->a, g12)), inv);
    double a0 = pn_dot(a, p->p), b0 = pn_dot(b, p->p);
    for (int j = 0; j < blk->n; ++j) {
        double sj = a.x * blk->yx[j] + a.y * blk->yy[j] + a.z * blk->yz[j] - a0;
        double tj = b.x * blk->yx[j] + b.y * blk->yy[j] + b.z * blk->yz[j] - b0;
        s[j] = sj < 0.0 ? 0.0 : sj > 1.0 ? 1.0 : sj;
        t[j] = tj < 0.0 ? 0.0 : tj > 1.0 ? 1.0 : tj;
    }
}

/* Solid-angle sampling (alone) or MIS of solid-angle light sampling with cosine sampling: each
 * sample is one light sample per light choice (all lights with selection "all"), plus for MIS one
 * cosine-distributed direction, each weighted by the heuristic against the other's density. */
PN_VECTOR_CLONES static void sample_sa_mis(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                                          const pn_pattern_gen *pattern, uint64_t select_key, const double scale[3],
                                          pn_accum3 *acc, pn_sample_counts *cnt) {
    const pn_lights *ls = &it->lights;
    const pn_prim *prims = pn_world_prims(it->world);
    bool mis = it->s.light_sampling == PN_LS_MIS;
    bool per_light = ls->selection == PN_SELECT_ALL || ls->n == 1;
    int npass = per_light ? ls->n : 1;
    pn_vec3 t, b;
    pn_basis(n, &t, &b);
    sa_cache cache;
    memset(cache.ready, 0, sizeof cache.ready);
    double ux[PN_BLOCK], uy[PN_BLOCK], f[3][PN_BLOCK];
    int light_of[PN_BLOCK];
    unsigned char blocked[PN_BLOCK];
    pn_segment_block blk;
    pn_lanes3 lanes;
    pn_lanes3_reset(&lanes);
    for (int k0 = 0; k0 < pattern->count; k0 += PN_BLOCK) {
        blk.n = pattern->count - k0 < PN_BLOCK ? pattern->count - k0 : PN_BLOCK;
        pn_pattern_fill(pattern, k0, blk.n, ux, uy);
        for (int j = 0; j < blk.n; ++j) f[0][j] = f[1][j] = f[2][j] = 0.0;
        /* Light samples: directions and unoccluded weights per sample, then the block's
         * visibility (shadow_block.h), then the radiance of the unblocked ones. */
        for (int ps = 0; ps < npass; ++ps) {
            /* The light of each sample (its pattern point remapped by the choice), then the
             * lights the block sampler serves, then the rest one sample at a time. */
            double su[PN_BLOCK], sv[PN_BLOCK], pick[PN_BLOCK];
            unsigned char done[PN_BLOCK];
            for (int j = 0; j < blk.n; ++j) pick[j] = 1.0, light_of[j] = ps, su[j] = ux[j], sv[j] = uy[j], done[j] = 0;
            if (!per_light)
                for (int j = 0; j < blk.n; ++j) {
                    pn_rng extra = {select_key, (uint64_t)(k0 + j) << 24};
                    pn_vec2 u = pn_v2(ux[j], uy[j]);
                    light_of[j] = (int)(pn_lights_pick(ls, &u, &extra, &pick[j]) - ls->info);
                    su[j] = u.x, sv[j] = u.y;
                }
            /* One light with one primitive: every segment ends on it (shadow_block.h). */
            blk.common_target = per_light && ls->info[ps].nprims == 1 ? ls->info[ps].first_prim : -1;
            if (per_light) {
                sample_lanes_block(it, &cache, ps, x, n, k0, select_key, su, sv, pick, light_of, done, &blk, cnt);
            } else {
                for (int l = 0; l < ls->n && l < SA_CACHE; ++l)
                    sample_lanes_block(it, &cache, l, x, n, k0, select_key, su, sv, pick, light_of, done, &blk, cnt);
            }
            for (int j = 0; j < blk.n; ++j) {
                if (done[j]) continue;
                pn_rng extra = {select_key, (uint64_t)(k0 + j) << 24};
                const pn_light_info *li = &ls->info[light_of[j]];
                sa_light_sample ss;
                sample_light_solid_angle(it, &cache, li, pick[j], x, n, pn_v2(su[j], sv[j]), &extra, &ss);
                cnt->fallbacks += ss.fallback;
                double wgt = mis && ss.g > 0.0 ? mis_weight(it->s.mis_heuristic, ss.pdf_w, pn_dot(n, ss.w) * PN_INV_PI) : 1.0;
                blk.g[j] = ss.g > 0.0 ? ss.g * wgt / ss.pdf_w : 0.0;
                blk.yx[j] = ss.y.x, blk.yy[j] = ss.y.y, blk.yz[j] = ss.y.z;
                blk.target[j] = ss.prim;
            }
            cnt->rays += (uint64_t)blk.n;
            const pn_prim *fp = blk.common_target >= 0 ? &prims[blk.common_target] : NULL;
            if (per_light && fp && fp->type == PN_PRIM_PARALLELOGRAM) {
                /* Every sample ends on one parallelogram: its points are a fan (shadow_block.h),
                 * the area kernel's cheap visibility test instead of general segments (in
                 * cornell_box 8x fewer instructions). Up to rounding the same decisions. */
                double fs[PN_BLOCK], ft[PN_BLOCK];
                fan_coords(fp, &blk, fs, ft);
                pn_fan fan = {fp->p, fp->a, fp->b, blk.common_target, 0.0, 1.0, 0.0, 1.0};
                pn_occlude_fan(it->world, x, self, &fan, blk.n, fs, ft, blk.g);
                const double *L = ls->info[ps].light->radiance;
                for (int c = 0; c < 3; ++c)
                    for (int j = 0; j < blk.n; ++j) f[c][j] += L[c] * blk.g[j];
                continue;
            }
            pn_occluded_block(it->world, x, self, &blk, blocked);
            if (per_light) {
                const double *L = ls->info[ps].light->radiance;
                double vis[PN_BLOCK];
                for (int j = 0; j < blk.n; ++j) vis[j] = blocked[j] ? 0.0 : blk.g[j];
                for (int c = 0; c < 3; ++c)
                    for (int j = 0; j < blk.n; ++j) f[c][j] += L[c] * vis[j];
            } else {
                for (int j = 0; j < blk.n; ++j) {
                    if (blocked[j] || blk.g[j] == 0.0) continue;
                    const double *L = ls->info[light_of[j]].light->radiance;
                    for (int c = 0; c < 3; ++c) f[c][j] += L[c] * blk.g[j];
                }
            }
        }
        if (mis) {
            /* The cosine sample of sample k: two uniforms from the upper half of the sample's
             * block of extra counters (the light sample draws far fewer than 2^23). */
            for (int j = 0; j < blk.n; ++j) {
                pn_rng cr = {select_key, ((uint64_t)(k0 + j) << 24) | (1u << 23)};
                pn_vec2 uc = pn_v2(pn_rng_next(&cr), pn_rng_next(&cr));
                pn_vec3 wl = pn_sample_cosine_hemisphere(uc);
                pn_hit h;
                if (!(wl.z > 0.0)) continue;
                pn_vec3 w = pn_add(pn_add(pn_scale(t, wl.x), pn_scale(b, wl.y)), pn_scale(n, wl.z));
                if (!pn_world_intersect(it->world, x, w, 0.0, INFINITY, self, false, &h) || prims[h.prim].light < 0) continue;
                const pn_light_info *li = &ls->info[prims[h.prim].light];
                double e = pn_light_emission_factor(li->light, li->is_sphere, -pn_dot(h.n, w));
                if (e == 0.0) continue;
                double pc = wl.z * PN_INV_PI;
                pn_sa_light scratch;
                const pn_sa_light *L = sa_for(&cache, it, li, h.prim, x, &scratch);
                double pl = light_pick_prob(ls, li, h.prim) * pn_sa_light_pdf(L, w);
                if (PN_DEFECT(MIS_PDF_7PCT)) pl *= 1.07;
                double wgt = mis_weight(it->s.mis_heuristic, pc, pl);
                for (int c = 0; c < 3; ++c) f[c][j] += li->light->radiance[c] * e * wl.z * wgt / pc;
            }
            cnt->rays += (uint64_t)blk.n;
        }
        /* Accumulated in interleaved lanes (accum.h), shifted by the call's first sample. */
        pn_lanes3_add(&lanes, (double *const[3]){f[0], f[1], f[2]}, blk.n, scale);
    }
    pn_lanes3_merge_into(&lanes, acc);
}

void pn_integrator_sample_sa_mis(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self, const pn_pattern_gen *pattern,
                                 uint64_t select_key, const double scale[3], pn_accum3 *acc, pn_sample_counts *cnt) {
    /* Cost-aware choice of the kernel: where every light's area and solid-angle densities agree
     * to the factor R, the whole point goes to the (vectorised, several times cheaper) area
     * kernel; one exact density per point, so the estimate stays unbiased. Decided here, before
     * the solid-angle loop's large frame is set up. */
    if (point_to_area(it, x)) {
        cnt->switched_points += 1;
        cnt->rays += pn_integrator_sample_area(it, x, n, self, pattern, select_key, scale, acc);
        return;
    }
    sample_sa_mis(it, x, n, self, pattern, select_key, scale, acc, cnt);
}
