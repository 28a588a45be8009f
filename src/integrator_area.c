/* integrator_area.c - the area-sampling estimator, a block of shadow samples at a time. */
#include "integrator_impl.h"

#include "shadow_block.h"
#include "simd.h"

/* Area sampling, a block of PN_BLOCK samples at a time (structure of arrays): pattern points,
 * then light points and unoccluded weights, then the block's visibility (shadow_block.h), then
 * accumulation in sample order, so the result does not depend on the block size. With light
 * selection "all" (or a single light) each light gets one sample per pattern point, in a pass
 * of its own. */
typedef struct area_pass {
    const pn_light_info *li; /* the light of every sample in the pass, or NULL: per sample */
    double pick;
} area_pass;

/* Light points and weights of one pass over the block: the fast loop for a lone Lambertian
 * parallelogram (vectorisable, no calls), the general per-sample path otherwise. */
PN_VECTOR_CLONES static void area_block_points(const pn_integrator *it, const area_pass *pass, pn_vec3 x, pn_vec3 n, int k0,
                              const double *ux, const double *uy, uint64_t select_key, pn_segment_block *b,
                              int *light_of) {
    const pn_lights *ls = &it->lights;
    const pn_light_info *li = pass->li;
    const pn_prim *prims = pn_world_prims(it->world);
    if (li && li->nprims == 1 && prims[li->first_prim].type == PN_PRIM_PARALLELOGRAM &&
        li->light->emission == PN_EMISSION_LAMBERTIAN && !it->bias.drop_light_cos) {
        const pn_prim *p = &prims[li->first_prim];
        const double scale = li->area / pass->pick; /* 1 / (pdf_A pick) */
        const double mx = p->n.x, my = p->n.y, mz = p->n.z;
        const double px = p->p.x, py = p->p.y, pz = p->p.z;
        const double ax = p->a.x, ay = p->a.y, az = p->a.z, bx = p->b.x, by = p->b.y, bz = p->b.z;
        const double flip = li->light->two_sided ? -1.0 : 1.0; /* |cos_y| for two-sided lights */
        const int32_t target = li->first_prim;
        const int nb = b->n;
        double *restrict gx = b->yx, *restrict gy = b->yy, *restrict gz = b->yz, *restrict g = b->g;
        int32_t *restrict tg = b->target;
        /* Locals and restrict: the loop is straight-line code the compiler vectorises. */
        for (int j = 0; j < nb; ++j) {
            double yx = px + ux[j] * ax + uy[j] * bx;
            double yy = py + ux[j] * ay + uy[j] * by;
            double yz = pz + ux[j] * az + uy[j] * bz;
            double dx = yx - x.x, dy = yy - x.y, dz = yz - x.z;
            double r2 = dx * dx + dy * dy + dz * dz;
            double cx = n.x * dx + n.y * dy + n.z * dz; /* |d| cos_x */
            double cy = -(mx * dx + my * dy + mz * dz); /* |d| cos_y */
            double acy = cy * (cy < 0.0 ? flip : 1.0);
            /* Computed unconditionally, then selected: a division under a branch would stop
             * vectorisation (it might trap). */
            double val = cx * acy / (r2 * r2) * scale;
            gx[j] = yx, gy[j] = yy, gz[j] = yz;
            tg[j] = target;
            g[j] = (cx > 0.0) & (acy > 0.0) ? val : 0.0;
        }
        b->common_target = target;
        return;
    }
    b->common_target = -1;
    for (int j = 0; j < b->n; ++j) {
        /* Extra uniforms of sample k (light choice, mesh triangle, rejection warps): a block of
         * 2^24 counters per sample, more than any rejection loop draws. */
        pn_rng extra = {select_key, (uint64_t)(k0 + j) << 24};
        const pn_light_info *l = li;
        double pick = pass->pick;
        pn_vec2 u = pn_v2(ux[j], uy[j]);
        if (!l) l = pn_lights_pick(ls, &u, &extra, &pick);
        double ue = l->triangles.n > 1 ? pn_rng_next(&extra) : 0.0;
        pn_light_point lp;
        pn_light_sample_area(ls, l, it->world, u, ue, &extra, &lp);
        pn_vec3 d = pn_sub(lp.p, x);
        double r2 = pn_length2(d);
        /* Cosines times |d| each: cos_x cos_y / r^2 = dx dy / r^4, no square root for a
         * Lambertian emitter; only an isotropic one needs |d|. */
        double dx = pn_dot(n, d), dy = -pn_dot(lp.n, d);
        double g = 0.0;
        bool front_ok = dy > 0.0 || (dy < 0.0 && l->light->two_sided && !l->is_sphere);
        if (dx > 0.0 && front_ok)
            g = l->light->emission == PN_EMISSION_LAMBERTIAN && !it->bias.drop_light_cos
                    ? dx * fabs(dy) / (r2 * r2 * lp.pdf_area * pick)
                    : dx / (r2 * sqrt(r2) * lp.pdf_area * pick);
        b->yx[j] = lp.p.x, b->yy[j] = lp.p.y, b->yz[j] = lp.p.z;
        b->target[j] = lp.prim;
        b->g[j] = g;
        light_of[j] = (int)(l - ls->info);
    }
}

_Static_assert(PN_BLOCK % PN_ACCUM_LANES == 0, "a block must hold whole accumulator lanes");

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
    double ux[PN_BLOCK], uy[PN_BLOCK], f[3][PN_BLOCK];
    int light_of[PN_BLOCK];
    unsigned char blocked[PN_BLOCK];
    pn_segment_block b;
    pn_lanes lanes[3];
    double K[3] = {0.0, 0.0, 0.0}; /* the shift: the call's first sample */
    for (int c = 0; c < 3; ++c) pn_lanes_reset(&lanes[c]);
    for (int k0 = 0; k0 < pattern->count; k0 += PN_BLOCK) {
        b.n = pattern->count - k0 < PN_BLOCK ? pattern->count - k0 : PN_BLOCK;
        pn_pattern_fill(pattern, k0, b.n, ux, uy);
        if (scalar) {
            area_pass pass = {&ls->info[0], 1.0};
            area_block_points(it, &pass, x, n, k0, ux, uy, select_key, &b, light_of);
            pn_occluded_block(it->world, x, self, &b, blocked);
            for (int j = 0; j < b.n; ++j) f[0][j] = blocked[j] ? 0.0 : b.g[j];
            if (k0 == 0) K[0] = f[0][0];
            pn_lanes_add(&lanes[0], f[0], b.n, K[0]);
            continue;
        }
        for (int j = 0; j < b.n; ++j) f[0][j] = f[1][j] = f[2][j] = 0.0;
        for (int ps = 0; ps < npass; ++ps) {
            area_pass pass = {per_light ? &ls->info[ps] : NULL, 1.0};
            area_block_points(it, &pass, x, n, k0, ux, uy, select_key, &b, light_of);
            pn_occluded_block(it->world, x, self, &b, blocked);
            if (pass.li) {
                const double *L = pass.li->light->radiance;
                for (int c = 0; c < 3; ++c)
                    for (int j = 0; j < b.n; ++j) f[c][j] += blocked[j] ? 0.0 : L[c] * b.g[j];
            } else {
                for (int j = 0; j < b.n; ++j) {
                    const double *L = ls->info[light_of[j]].light->radiance;
                    for (int c = 0; c < 3; ++c) f[c][j] += blocked[j] ? 0.0 : L[c] * b.g[j];
                }
            }
        }
        for (int c = 0; c < 3; ++c) {
            for (int j = 0; j < b.n; ++j) f[c][j] *= scale[c];
            if (k0 == 0) K[c] = f[c][0];
            pn_lanes_add(&lanes[c], f[c], b.n, K[c]);
        }
    }
    pn_accum3 out;
    out.n = (uint64_t)pattern->count;
    for (int c = 0; c < 3; ++c) {
        double s1, s2;
        if (scalar) {
            double a = ls->info[0].light->radiance[c] * scale[c];
            pn_lanes_total(&lanes[0], &s1, &s2);
            out.k[c] = a * K[0], out.s1[c] = a * s1, out.s2[c] = a * a * s2;
        } else {
            pn_lanes_total(&lanes[c], &s1, &s2);
            out.k[c] = K[c], out.s1[c] = s1, out.s2[c] = s2;
        }
    }
    pn_accum3_merge(acc, &out);
    return (uint64_t)pattern->count * (uint64_t)npass;
}
