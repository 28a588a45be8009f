/* integrator_area.c - the area-sampling estimator, a block of shadow samples at a time. */
#include "integrators/integrator_impl.h"

#include "penumbra/testing/defect.h"
#include "geometry/shadow_block.h"
#include "penumbra/util/simd.h"

/* Area sampling, a block of PN_BLOCK samples at a time (structure of arrays): pattern points,
 * then light points and unoccluded weights, then the block's visibility (shadow_block.h), then
 * accumulation into interleaved lanes (accum.h: sample k to lane k mod 8, one shift per call),
 * so the result does not depend on the block size or the thread count. With light selection
 * "all" (or a single light) each light gets one sample per pattern point, in a pass of its own;
 * a lone Lambertian parallelogram light takes the fan path (no 3D points, no division per
 * occluder), everything else the general per-sample path. The scene's only light being such a
 * light, with brute-force visibility, is the fast case: sample_area_points (the end of this
 * file) evaluates it for many shading points at once, in single precision where it may. */
typedef struct area_pass {
    const pn_light_info *li; /* the light of every sample in the pass, or NULL: per sample */
    double pick;
} area_pass;

/* The fast case: a Lambertian parallelogram light alone in its pass. Its samples form a fan
 * (shadow_block.h) whose plane coordinates are the pattern points, cos_y |d| = m.(x - p) is the
 * same for every sample (the distance of x from the light's plane), and cos_x |d| = n.d is
 * linear in (u, v): a sample's weight is cx c / r^4 with one constant c, and no 3D point is
 * stored. Returns false when the pass is not of that kind; *c <= 0 when x sees the light's
 * back (every weight 0). */
static inline const pn_prim *fan_light(const pn_integrator *it, const pn_light_info *li) {
    if (!li || li->nprims != 1 || li->light->emission != PN_EMISSION_LAMBERTIAN || it->bias.drop_light_cos ||
        PN_DEFECT_GENERAL())
        return NULL;
    const pn_prim *p = &pn_world_prims(it->world)[li->first_prim];
    return p->type == PN_PRIM_PARALLELOGRAM ? p : NULL;
}

static inline void fan_of(const pn_light_info *li, const pn_prim *p, pn_fan *fan) {
    fan->o = p->p, fan->e1 = p->a, fan->e2 = p->b, fan->target = li->first_prim;
    fan->s0 = fan->t0 = 0.0, fan->s1 = fan->t1 = 1.0; /* pattern points lie in [0,1)^2 */
}

static inline double fan_factor(const pn_light_info *li, const pn_prim *p, double pick, pn_vec3 x) {
    double cy = pn_dot(p->n, pn_sub(x, p->p));
    double acy = cy < 0.0 && li->light->two_sided ? -cy : cy; /* |cos_y| for two-sided lights */
    return acy * (li->area / pick);                           /* times 1 / (pdf_A pick) */
}

static inline __attribute__((always_inline)) bool area_fan(const pn_integrator *it, const area_pass *pass, pn_vec3 x, pn_fan *fan, double *c) {
    const pn_light_info *li = pass->li;
    const pn_prim *p = fan_light(it, li);
    if (!p) return false;
    fan_of(li, p, fan);
    *c = fan_factor(li, p, pass->pick, x);
    return true;
}

/* Inlined into the multi-versioned caller: straight-line code the compiler vectorises. */
static inline __attribute__((always_inline)) void fan_weights(const pn_fan *fan, pn_vec3 x, pn_vec3 n, double c,
                                                              int nb, const double *restrict ux,
                                                              const double *restrict uy, double *restrict g) {
    const pn_vec3 d0 = pn_sub(fan->o, x), e1 = fan->e1, e2 = fan->e2;
    const double c0 = pn_dot(n, d0), c1 = pn_dot(n, e1), c2 = pn_dot(n, e2);
    /* Fused multiply-adds (simd.h: the same bits in every version): 11 operations for the
     * direction, r^2 and cos_x instead of 20. */
    for (int j = 0; j < nb; ++j) {
        double dx = pn_fma(uy[j], e2.x, pn_fma(ux[j], e1.x, d0.x));
        double dy = pn_fma(uy[j], e2.y, pn_fma(ux[j], e1.y, d0.y));
        double dz = pn_fma(uy[j], e2.z, pn_fma(ux[j], e1.z, d0.z));
        double r2 = pn_fma(dz, dz, pn_fma(dy, dy, dx * dx));
        double cx = pn_fma(uy[j], c2, pn_fma(ux[j], c1, c0)); /* |d| cos_x */
        /* Computed unconditionally, then selected: a division under a branch would stop
         * vectorisation. */
        double val = cx * c / (r2 * r2);
        g[j] = cx > 0.0 ? val : 0.0;
    }
}

/* Light points and weights of one pass over the block, any light, warp and selection: the
 * general per-sample path. */
PN_VECTOR_CLONES static void area_block_points(const pn_integrator *it, const area_pass *pass, pn_vec3 x, pn_vec3 n,
                                               int k0, const double *ux, const double *uy, uint64_t select_key,
                                               pn_segment_block *b, int *light_of) {
    const pn_lights *ls = &it->lights;
    const pn_light_info *li = pass->li;
    b->common_target = -1;
    for (int j = 0; j < b->n; ++j) {
        /* Extra uniforms of sample k (light choice, mesh triangle, rejection warps): a block of
         * 2^24 counters per sample, more than any rejection loop draws. */
        pn_rng extra = {select_key, (uint64_t)(k0 + j) << 24};
        const pn_light_info *l = li;
        double pick = pass->pick;
        pn_vec2 u = pn_v2(ux[j], uy[j]);
        if (!l) l = pn_lights_pick(ls, &u, &extra, &pick);
        double ue = 0.0; /* unused: the triangle is chosen from the remapped u (light_sampler.h) */
        pn_light_point lp;
        pn_light_sample_area(ls, l, it->world, u, ue, &extra, &lp);
        pn_vec3 d = pn_sub(lp.p, x);
        double r2 = pn_length2(d);
        /* Cosines times |d| each: cos_x cos_y / r^2 = dx dy / r^4, no square root for a
         * Lambertian emitter; only an isotropic one needs |d|. */
        double dx = pn_dot(n, d), dy = -pn_dot(lp.n, d);
        double g = 0.0;
        bool two_sided = l->light->two_sided || PN_DEFECT(TWO_SIDED_EMITTER);
        bool front_ok = dy > 0.0 || (dy < 0.0 && two_sided && !l->is_sphere);
        if (dx > 0.0 && front_ok)
            g = l->light->emission == PN_EMISSION_LAMBERTIAN && !it->bias.drop_light_cos
                    ? dx * fabs(dy) / (r2 * r2 * lp.pdf_area * pick)
                    : dx / (r2 * sqrt(r2) * lp.pdf_area * pick);
        if (PN_DEFECT(DISTANCE_NOT_SQUARED)) g *= sqrt(r2); /* cos cos / r */
        b->yx[j] = lp.p.x, b->yy[j] = lp.p.y, b->yz[j] = lp.p.z;
        b->target[j] = lp.prim;
        b->g[j] = g;
        light_of[j] = (int)(l - ls->info);
    }
}

/* w[j] = V g of sample k0 + j in one pass: the fan for the fast case, else the general points
 * and the block's visibility. */
static inline __attribute__((always_inline)) void pass_weights(const pn_integrator *it, const area_pass *pass,
                                                               pn_vec3 x, pn_vec3 n, int32_t self, int k0, int nb,
                                                               const double *ux, const double *uy,
                                                               uint64_t select_key, int *light_of, double *w) {
    pn_fan fan;
    double c;
    if (area_fan(it, pass, x, &fan, &c)) {
        if (!(c > 0.0)) {
            for (int j = 0; j < nb; ++j) w[j] = 0.0;
            return;
        }
        fan_weights(&fan, x, n, c, nb, ux, uy, w);
        pn_occlude_fan(it->world, x, self, &fan, nb, ux, uy, w);
        return;
    }
    pn_segment_block b;
    unsigned char blocked[PN_BLOCK];
    b.n = nb;
    area_block_points(it, pass, x, n, k0, ux, uy, select_key, &b, light_of);
    pn_occluded_block(it->world, x, self, &b, blocked);
    for (int j = 0; j < nb; ++j) w[j] = blocked[j] ? 0.0 : b.g[j];
}

_Static_assert(PN_BLOCK % PN_ACCUM_LANES == 0, "a block must hold whole accumulator lanes");

static void sample_area_points(const pn_integrator *it, int m, const pn_shade_point *pts,
                               const pn_pattern_gen *pattern, bool randomise, const pn_pattern_gen *keyed,
                               pn_accum3 *acc);

PN_VECTOR_CLONES uint64_t pn_integrator_sample_area(const pn_integrator *it, pn_vec3 x, pn_vec3 n, int32_t self,
                                                    const pn_pattern_gen *pattern, uint64_t select_key,
                                                    const double scale[3], pn_accum3 *acc) {
    const pn_lights *ls = &it->lights;
    bool per_light = ls->selection == PN_SELECT_ALL || ls->n == 1;
    int npass = per_light ? ls->n : 1;
    /* One light in one pass: sample k is w_k a with the scalar weight w_k = V_k g_k and a[c] =
     * L[c] scale[c], so only w is accumulated (one channel instead of three) and the sums are
     * scaled at the end: mean by a, variance by a^2. */
    bool scalar = per_light && ls->n == 1;
    if (scalar && pn_integrator_area_points_apply(it)) {
        /* The fast case: the many-point kernel with one point, so a pixel gets the same bits
         * whichever path renders it (render.c: rows of spp-1 pixels, single pixels, probes). */
        pn_shade_point pt = {x, n, self, pattern->key, select_key, scale};
        sample_area_points(it, 1, &pt, pattern, false, pattern, acc);
        return (uint64_t)pattern->count;
    }
    double ux[PN_BLOCK], uy[PN_BLOCK], w[PN_BLOCK], f[3][PN_BLOCK];
    int light_of[PN_BLOCK];
    pn_lanes scalar_lanes; /* one channel: the scalar path */
    double scalar_k = 0.0; /* its shift: the call's first sample */
    pn_lanes_reset(&scalar_lanes);
    pn_lanes3 lanes; /* three channels: the general path (not touched by the scalar one) */
    if (!scalar) pn_lanes3_reset(&lanes);
    for (int k0 = 0; k0 < pattern->count; k0 += PN_BLOCK) {
        int nb = pattern->count - k0 < PN_BLOCK ? pattern->count - k0 : PN_BLOCK;
        pn_pattern_fill(pattern, k0, nb, ux, uy);
        if (scalar) {
            area_pass pass = {&ls->info[0], 1.0};
            pass_weights(it, &pass, x, n, self, k0, nb, ux, uy, select_key, light_of, w);
            if (k0 == 0) scalar_k = w[0];
            pn_lanes_add(&scalar_lanes, w, nb, scalar_k);
            continue;
        }
        for (int j = 0; j < nb; ++j) f[0][j] = f[1][j] = f[2][j] = 0.0;
        for (int ps = 0; ps < npass; ++ps) {
            area_pass pass = {per_light ? &ls->info[ps] : NULL, 1.0};
            pass_weights(it, &pass, x, n, self, k0, nb, ux, uy, select_key, light_of, w);
            if (pass.li) {
                const double *L = pass.li->light->radiance;
                for (int c = 0; c < 3; ++c)
                    for (int j = 0; j < nb; ++j) f[c][j] += L[c] * w[j];
            } else {
                for (int j = 0; j < nb; ++j) {
                    const double *L = ls->info[light_of[j]].light->radiance;
                    for (int c = 0; c < 3; ++c) f[c][j] += L[c] * w[j];
                }
            }
        }
        pn_lanes3_add(&lanes, (double *const[3]){f[0], f[1], f[2]}, nb, scale);
    }
    if (scalar) {
        double s1, s2, k3[3], s13[3], s23[3];
        pn_lanes_total(&scalar_lanes, &s1, &s2);
        for (int c = 0; c < 3; ++c) {
            double a = ls->info[0].light->radiance[c] * scale[c];
            k3[c] = a * scalar_k, s13[c] = a * s1, s23[c] = a * a * s2;
        }
        pn_accum3_add_sums(acc, (uint64_t)pattern->count, k3, s13, s23);
    } else {
        pn_lanes3_merge_into(&lanes, acc);
    }
    return (uint64_t)pattern->count * (uint64_t)npass;
}

/* Many shading points, the fast case only: one light (so one pass, the scalar accumulation)
 * whose samples form a fan, brute-force visibility. Stage by stage across the points: each
 * point's fan constants and its occluders' forms (the culled ones dropped) once, then per block
 * of samples the stratified cells once for all points, then each point's pattern points,
 * weights, occlusion and lanes, then the points' sums. pn_integrator_sample_area sends its one
 * point of this case here too, so every path (tile rows, single pixels, probes) gives the same
 * bits. A point in double precision gets the operations of the block path (pass_weights); one
 * in single precision (fan_fp32) the float forms of its points and weights. */
bool pn_integrator_area_points_apply(const pn_integrator *it) {
    return it->s.light_sampling == PN_LS_AREA && it->lights.n == 1 && fan_light(it, &it->lights.info[0]) &&
           pn_world_visibility(it->world) == PN_VIS_BRUTE_FORCE;
}

enum { POINTS = PN_FAN_POINTS, KEPT = 4 }; /* points per stage pass; occluder forms kept a point */

typedef struct fan_point {
    double c;       /* the weights' factor; <= 0: x sees the light's back, every weight 0 */
    int nocc;       /* its occluders' forms, kept[i][0 .. nocc-1]; nocc < 0: pn_occlude_fan */
    bool fp32;      /* points and weights in single precision (fan_fp32) */
    float d0[3], cx[3], cf; /* fan_weights_f's constants: o - x, n.(o - x), n.e1, n.e2, c */
    pn_lanes lanes;
    double k; /* the lanes' shift: the point's first weight */
} fan_point;

/* Whether point x's weights may be computed in single precision: the pattern has a float form
 * (pattern.h), and the weight cx c / r^4 stays far inside float's range with a small relative
 * error. With h = |cos_y| |d| the distance of x from the light's plane and R = |o - x| + |e1| +
 * |e2| >= |d| over the light, r^4 lies in [h^4, R^4] and a weight is at most R c / h^4. The
 * rounding of d = (o - x) + s e1 + t e2 is ~6e-8 R absolute, which matters where r ~ h << R
 * (x just under the light): points with h < R / 100 keep double precision. Measured
 * (test_fast_float): the float estimates agree with the double ones to ~1e-6 relative on the
 * soft-shadow ground; without the h >= R / 100 rule, points 1e-3 .. 2e-2 under the light are
 * off by up to 3e-5, and without the range rules a scene in units of 1e10 gives NaN. */
static inline bool fan_fp32(double c, double area, double d0_length, double edges) {
    double h = c / area, R = d0_length + edges;
    double h4 = (h * h) * (h * h), R4 = (R * R) * (R * R);
    return (h >= 0.01 * R) & (h4 > 1e-30) & (R4 < 1e30) & (R * c < 1e30 * h4);
}

/* fan_weights in single precision: the same forms, sixteen lanes to a vector; the weights are
 * stored as doubles for the occlusion and the lanes. (Fusing this loop with the pattern's was
 * measured 7-10 % slower, twice.) */
static inline __attribute__((always_inline)) void fan_weights_f(const fan_point *f, const float e[6], int nb,
                                                                const float *restrict ux, const float *restrict uy,
                                                                double *restrict g) {
    const float d0x = f->d0[0], d0y = f->d0[1], d0z = f->d0[2], c0 = f->cx[0], c1 = f->cx[1], c2 = f->cx[2];
    const float e1x = e[0], e1y = e[1], e1z = e[2], e2x = e[3], e2y = e[4], e2z = e[5], c = f->cf;
    for (int j = 0; j < nb; ++j) {
        float dx = pn_fmaf(uy[j], e2x, pn_fmaf(ux[j], e1x, d0x));
        float dy = pn_fmaf(uy[j], e2y, pn_fmaf(ux[j], e1y, d0y));
        float dz = pn_fmaf(uy[j], e2z, pn_fmaf(ux[j], e1z, d0z));
        float r2 = pn_fmaf(dz, dz, pn_fmaf(dy, dy, dx * dx));
        float cx = pn_fmaf(uy[j], c2, pn_fmaf(ux[j], c1, c0));
        float val = cx * c / (r2 * r2);
        g[j] = (double)(cx > 0.0f ? val : 0.0f);
    }
}

/* The occluder forms of the live points (c > 0) that survive culling, into kept[i], each
 * primitive's for all points in one call; a point whose forms do not fit (or every point, when
 * a sphere needs the general test) gets nocc = -1: it uses pn_occlude_fan, which decides
 * alike. */
static void keep_occluders(const pn_world *w, int m, const pn_shade_point *pts, const pn_fan *fan,
                           pn_fan_occluder kept[][KEPT], fan_point *fp) {
    const pn_prim *prims = pn_world_prims(w);
    size_t np = pn_world_prim_count(w);
    double px[POINTS], py[POINTS], pz[POINTS];
    for (int i = 0; i < m; ++i) px[i] = pts[i].x.x, py[i] = pts[i].x.y, pz[i] = pts[i].x.z;
    int count[POINTS] = {0};
    bool sphere = false;
    for (size_t j = 0; j < np; ++j) {
        if ((int32_t)j == fan->target) continue;
        if (prims[j].type == PN_PRIM_SPHERE) {
            sphere = true;
            break;
        }
        bool wanted = false; /* by a live point not lying on it (a row of the ground: none) */
        for (int i = 0; i < m; ++i) wanted |= (int32_t)j != pts[i].self && fp[i].c > 0.0;
        if (!wanted) continue;
        pn_fan_forms fo;
        pn_fan_occluder_forms(&prims[j], fan, m, px, py, pz, &fo);
        for (int i = 0; i < m; ++i) {
            if (!fo.keep[i] || (int32_t)j == pts[i].self || !(fp[i].c > 0.0)) continue;
            if (count[i] < KEPT) pn_fan_forms_get(&fo, i, &kept[i][count[i]]);
            ++count[i];
        }
    }
    for (int i = 0; i < m; ++i) fp[i].nocc = sphere || count[i] > KEPT ? -1 : count[i];
}

/* keyed: for m = 1, the point's pattern already keyed (pn_integrator_sample_area), else NULL. */
PN_VECTOR_CLONES static void sample_area_points(const pn_integrator *it, int m, const pn_shade_point *pts,
                                                const pn_pattern_gen *pattern, bool randomise,
                                                const pn_pattern_gen *keyed, pn_accum3 *acc) {
    const pn_light_info *li = &it->lights.info[0];
    const pn_prim *lp = fan_light(it, li);
    const bool stratified = pattern->kind == PN_PATTERN_STRATIFIED;
    const bool float_kind = it->fast_float && (stratified || pattern->kind == PN_PATTERN_INDEPENDENT); /* pattern.h */
    pn_fan fan;
    fan_of(li, lp, &fan); /* the light's: the same for every point */
    const double edges = pn_length(fan.e1) + pn_length(fan.e2);
    fan_point fp[POINTS];
    pn_fan_occluder kept[POINTS][KEPT];
    for (int i = 0; i < m; ++i) {
        fan_point *f = &fp[i];
        f->c = fan_factor(li, lp, 1.0, pts[i].x);
        pn_lanes_reset(&f->lanes);
        f->k = 0.0;
        pn_vec3 d0 = pn_sub(fan.o, pts[i].x), n = pts[i].n;
        f->fp32 = float_kind & (f->c > 0.0) & fan_fp32(f->c, li->area, pn_length(d0), edges);
        f->d0[0] = (float)d0.x, f->d0[1] = (float)d0.y, f->d0[2] = (float)d0.z;
        f->cx[0] = (float)pn_dot(n, d0), f->cx[1] = (float)pn_dot(n, fan.e1), f->cx[2] = (float)pn_dot(n, fan.e2);
        f->cf = (float)f->c;
    }
    keep_occluders(it->world, m, pts, &fan, kept, fp);
    const float e[6] = {(float)fan.e1.x, (float)fan.e1.y, (float)fan.e1.z,
                        (float)fan.e2.x, (float)fan.e2.y, (float)fan.e2.z};
    const double nx = pattern->nx, inv_nx = pattern->inv_nx, inv_ny = pattern->inv_ny;
    const float step_x = (float)(inv_nx * 0x1p-24), step_y = (float)(inv_ny * 0x1p-24); /* pattern.h */
    double col[PN_BLOCK], row[PN_BLOCK], ux[PN_BLOCK], uy[PN_BLOCK], w[PN_BLOCK];
    float colf[PN_BLOCK], rowf[PN_BLOCK], uxf[PN_BLOCK], uyf[PN_BLOCK];
    for (int k0 = 0; k0 < pattern->count; k0 += PN_BLOCK) {
        int nb = pattern->count - k0 < PN_BLOCK ? pattern->count - k0 : PN_BLOCK;
        if (stratified)
            for (int j = 0; j < nb; ++j) {
                pn_pattern_stratified_cell((double)(k0 + j), nx, inv_nx, &col[j], &row[j]);
                colf[j] = (float)(col[j] * inv_nx), rowf[j] = (float)(row[j] * inv_ny); /* cell origins */
            }
        for (int i = 0; i < m; ++i) {
            fan_point *f = &fp[i];
            /* Its weights are all 0 (pass_weights): adding them to zero lanes with shift 0
             * leaves the lanes as they are. */
            if (!(f->c > 0.0)) continue;
            const uint64_t key = pts[i].shadow_key;
            if (f->fp32) {
                uint64_t z = pn_rng_input(key, (uint64_t)k0);
                if (stratified)
                    for (int j = 0; j < nb; ++j, z += PN_RNG_GAMMA)
                        pn_pattern_stratified_jitter_f(colf[j], rowf[j], z, step_x, step_y, &uxf[j], &uyf[j]);
                else
                    for (int j = 0; j < nb; ++j, z += PN_RNG_GAMMA) {
                        uint64_t b = pn_mix64(z);
                        uxf[j] = pn_rng_hi_odd24(b) * 0x1p-24f, uyf[j] = pn_rng_lo_odd24(b) * 0x1p-24f;
                    }
                fan_weights_f(f, e, nb, uxf, uyf, w);
                /* Occlusion in double (the forms' margins are set for it), at the same points. */
                if (f->nocc != 0)
                    for (int j = 0; j < nb; ++j) ux[j] = uxf[j], uy[j] = uyf[j];
            } else {
                if (stratified) {
                    uint64_t z = pn_rng_input(key, (uint64_t)k0);
                    for (int j = 0; j < nb; ++j, z += PN_RNG_GAMMA)
                        pn_pattern_stratified_jitter(col[j], row[j], z, inv_nx, inv_ny, &ux[j], &uy[j]);
                } else {
                    pn_pattern_gen g = *pattern;
                    if (keyed) g = *keyed;
                    else pn_pattern_rekey(&g, key, randomise);
                    pn_pattern_fill(&g, k0, nb, ux, uy);
                }
                fan_weights(&fan, pts[i].x, pts[i].n, f->c, nb, ux, uy, w);
            }
            if (f->nocc < 0) pn_occlude_fan(it->world, pts[i].x, pts[i].self, &fan, nb, ux, uy, w);
            else
                for (int o = 0; o < f->nocc; ++o) pn_fan_occluder_apply(&kept[i][o], nb, ux, uy, w);
            if (k0 == 0) f->k = w[0];
            pn_lanes_add(&f->lanes, w, nb, f->k);
        }
    }
    const double *L = it->lights.info[0].light->radiance;
    for (int i = 0; i < m; ++i) {
        double s1, s2, k3[3], s13[3], s23[3];
        pn_lanes_total(&fp[i].lanes, &s1, &s2);
        for (int c = 0; c < 3; ++c) {
            double a = L[c] * pts[i].scale[c];
            k3[c] = a * fp[i].k, s13[c] = a * s1, s23[c] = a * a * s2;
        }
        pn_accum3_add_sums(&acc[i], (uint64_t)pattern->count, k3, s13, s23);
    }
}

uint64_t pn_integrator_sample_area_points(const pn_integrator *it, int m, const pn_shade_point *pts,
                                          const pn_pattern_gen *pattern, bool randomise, pn_accum3 *acc) {
    for (int i0 = 0; i0 < m; i0 += POINTS)
        sample_area_points(it, m - i0 < POINTS ? m - i0 : POINTS, pts + i0, pattern, randomise, NULL, acc + i0);
    return (uint64_t)pattern->count * (uint64_t)m;
}
