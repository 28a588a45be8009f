/* rows.c - the row kernels of a render: a tile row's eye rays, shading points and pixel
 * estimates, stage by stage (spp 1), the spp >= 2 pixel loop, and the probe blocks. */
#define _GNU_SOURCE
#include <assert.h>
#include <math.h>
#include <string.h>

#include "geometry/bvh.h"
#include "geometry/eye_rows.h"
#include "geometry/intersect.h"
#include "penumbra/testing/defect.h"
#include "penumbra/util/rng.h"
#include "penumbra/util/simd.h"
#include "render/render_job.h"

_Static_assert(PN_RENDER_TILE <= PN_EYE_ROW_MAX, "a tile row is one eye_rows call");

/* The pixel stage of the pixel's stream keys (rng.h), shared by all its streams; the seed stage
 * is hashed once per render. A fixed pattern uses one pseudo-pixel for every pixel. */
static inline uint64_t pixel_hash(const job *jb, uint64_t pixel) {
    return pn_rng_key_b(jb->seed_hash, jb->it->s.fixed_pattern ? PN_FIXED_PIXEL : pixel);
}

static inline uint64_t stream_key(uint64_t ph, int eye, int purpose) {
    return pn_rng_key_c(ph, ((uint64_t)eye << 2) | (uint64_t)purpose);
}

/* The keys of one eye ray's shadow pattern and light-choice streams. */
typedef struct shade_keys {
    uint64_t shadow, select;
} shade_keys;

static inline shade_keys eye_keys(uint64_t ph, int e) {
    return (shade_keys){stream_key(ph, e, PN_STREAM_SHADOW), stream_key(ph, e, PN_STREAM_SELECT)};
}

/* Samples of one eye ray at a shading point: the shadow pattern and light-choice streams. */
static void shade(const job *jb, shade_keys key, pn_vec3 x, pn_vec3 n, int32_t self, const double scale[3],
                  pn_accum3 *acc, pn_sample_counts *cnt) {
    const pn_integrator *it = jb->it;
    pn_pattern_gen g = jb->shadow_pat;
    pn_pattern_rekey(&g, key.shadow, !it->s.fixed_pattern);
    pn_integrator_sample(it, x, n, self, &g, key.select, scale, acc, cnt);
}

/* Where an eye ray lands: a value every shadow sample equals (nothing hit, or a light seen
 * directly), or a shading point with its scale rho / pi. */
typedef struct eye_hit {
    bool shading;
    pn_vec3 p, n;  /* shading point and the normal of the side the camera sees */
    int32_t prim;
    double v[3];   /* the value, or the scale */
} eye_hit;

/* Classifies an eye ray's first hit (NULL: none). */
static inline void eye_land(const job *jb, pn_vec3 dir, const pn_hit *h, eye_hit *eh) {
    const pn_integrator *it = jb->it;
    const pn_scene *scene = it->scene;
    eh->shading = false;
    eh->v[0] = eh->v[1] = eh->v[2] = 0.0;
    if (!h) return;
    const pn_prim *p = &pn_world_prims(it->world)[h->prim];
    double cos_v = -pn_dot(h->n, dir);
    if (p->light >= 0) {
        /* Lights have no albedo: the camera sees their emission, or black from behind. */
        const pn_light *l = &scene->lights[p->light];
        double f = pn_light_emission_factor(l, p->type == PN_PRIM_SPHERE, cos_v);
        for (int c = 0; c < 3; ++c) eh->v[c] = l->radiance[c] * f;
        return;
    }
    const double *rho = scene->materials[scene->shapes[p->shape].material].albedo;
    for (int c = 0; c < 3; ++c) eh->v[c] = rho[c] * PN_INV_PI;
    eh->shading = true;
    eh->p = h->p, eh->n = cos_v >= 0.0 ? h->n : pn_neg(h->n), eh->prim = h->prim;
}

static void eye_find(job *jb, double px, double py, eye_hit *eh, tile_counts *tc) {
    pn_vec3 org, dir;
    pn_camera_ray(&jb->cam, px, py, &org, &dir);
    ++tc->eye;
    pn_hit h;
    bool hit = pn_world_intersect(jb->it->world, org, dir, 0.0, INFINITY, -1, true, &h);
    eye_land(jb, dir, hit ? &h : NULL, eh);
}

/* The eye rays through film positions (px[k], py[k]), k < n <= TILE, a row at once where the
 * world allows (eye_rows.h: the same hits as eye_find's pn_world_intersect). */
static inline __attribute__((always_inline)) void eye_find_row(job *jb, int n, const double *px, const double *py, eye_hit *eh, tile_counts *tc) {
    double ox[TILE], oy[TILE], oz[TILE], dx[TILE], dy[TILE], dz[TILE], t[TILE];
    int32_t prim[TILE];
    pn_eye_row_rays(&jb->cam, n, px, py, ox, oy, oz, dx, dy, dz);
    tc->eye += (uint64_t)n;
    const pn_world *w = jb->it->world;
    bool row = pn_eye_row_intersect(w, n, ox, oy, oz, dx, dy, dz, t, prim);
    for (int k = 0; k < n; ++k) {
        pn_vec3 org = pn_v3(ox[k], oy[k], oz[k]), dir = pn_v3(dx[k], dy[k], dz[k]);
        pn_hit h;
        bool hit;
        if (row) {
            /* The hit record as pn_world_intersect fills it from (t, primitive). */
            hit = prim[k] >= 0;
            if (hit) {
                h.t = t[k], h.prim = prim[k], h.p = pn_madd(org, dir, t[k]);
                h.n = pn_prim_normal(&pn_world_prims(w)[prim[k]], h.p);
            }
        } else {
            hit = pn_world_intersect(w, org, dir, 0.0, INFINITY, -1, true, &h);
        }
        eye_land(jb, dir, hit ? &h : NULL, &eh[k]);
    }
}

/* The shadow samples of eye ray e of pixel `pixel` that landed at *eh, into *eye. */
static void eye_samples(job *jb, uint64_t pixel, int e, shade_keys key, const eye_hit *eh, pn_accum3 *eye,
                        tile_counts *tc) {
    pn_accum3_reset(eye);
    if (eh->shading) shade(jb, key, eh->p, eh->n, eh->prim, eh->v, eye, &tc->cnt);
    else pn_accum3_add_constant(eye, eh->v, (uint64_t)jb->it->s.shadow_rays);
    if (jb->plant == (int64_t)pixel && e == 0) pn_accum3_add(eye, (const double[3]){NAN, 0.0, 0.0});
}

/* Pixel `pixel`'s estimate into rgb[0..2] and vo[0..2] of its row's buffers (run_tile stores
 * the row to the image planes): value and variance as floats, non-finite counted. */
static inline void row_pixel(job *jb, uint64_t pixel, const double mean[3], const double var[3], float *rgb,
                             float *vo, tile_counts *tc) {
    (void)jb; /* read by the assert only */
    bool finite = true;
    double vf = PN_DEFECT(VARIANCE_X2) ? 2.0 : PN_DEFECT(VARIANCE_HALF) ? 0.5 : 1.0;
    for (int c = 0; c < 3; ++c) {
        rgb[c] = (float)mean[c];
        vo[c] = (float)(var[c] * vf);
        finite &= isfinite(rgb[c]) & isfinite(vo[c]); /* no branches: they are all finite */
    }
    if (!finite) note_bad_pixel(tc, (int64_t)pixel);
    /* A valid scene never gives NaN/Inf (the loader's checks, the fuzzer's tiny renders): one
     * here is a bug in the estimators, to be caught in debug builds. */
    assert(finite || jb->plant >= 0);
}

/* The pixel hashes and shadow-stream keys of pixels p0 .. p0+n-1 (n <= TILE), in one loop that
 * vectorises (64-bit multiplies of the mixer: AVX-512's vpmullq), instead of three dependent
 * mixer chains at the head of each pixel. */
PN_VECTOR_CLONES static void row_keys(const job *jb, uint64_t p0, int n, uint64_t *ph, uint64_t *shadow,
                                      uint64_t *select) {
    const uint64_t seed = jb->seed_hash;
    const bool fixed = jb->it->s.fixed_pattern;
    for (int k = 0; k < n; ++k) {
        uint64_t h = pn_rng_key_b(seed, fixed ? PN_FIXED_PIXEL : p0 + (uint64_t)k);
        ph[k] = h;
        shadow[k] = stream_key(h, 0, PN_STREAM_SHADOW);
        select[k] = stream_key(h, 0, PN_STREAM_SELECT);
    }
}

/* One tile row (pixels i0 .. i1-1 of row j) with one eye ray per pixel (spp 1), stage by stage
 * over the row: keys, eye rays, shadow samples, then moments and image writes. Each stage's
 * pixels are independent, so the core overlaps them; one pixel at a time, each pixel's scalar
 * head (keys, eye ray) and tail (moments waiting on the last lane sums, stores) were one long
 * dependency chain between shadow-sample loops. The same operations per pixel as the general
 * path of render_pixel (the same bits: test_throughput, golden_exact). Into the row's buffers
 * rgb and vo (3 floats a pixel). */
PN_VECTOR_CLONES static void render_row_spp1(job *jb, int i0, int i1, int j, float *rgb, float *vo, tile_counts *tc) {
    const pn_render_settings *s = &jb->it->s;
    const int n = i1 - i0;
    const uint64_t p0 = (uint64_t)j * (uint64_t)jb->cam.width + (uint64_t)i0;
    uint64_t ph[TILE], shadow[TILE], select[TILE];
    eye_hit eh[TILE];
    pn_accum3 acc[TILE];
    row_keys(jb, p0, n, ph, shadow, select);
    bool jittered = s->pixel_sampling == PN_PIXEL_JITTERED;
    double px[TILE] = {0}, py[TILE] = {0}; /* set below; zeroed for the compiler, which cannot tell */
    const double centre = PN_DEFECT(HALF_PIXEL_OFFSET) ? 0.0 : 0.5;
    for (int k = 0; k < n; ++k) {
        px[k] = i0 + k + centre, py[k] = j + centre;
        if (jittered) {
            pn_pattern_gen eg = jb->eye_pat;
            pn_pattern_rekey(&eg, stream_key(ph[k], 0, PN_STREAM_EYE), !s->fixed_pattern);
            pn_vec2 u = pn_pattern_point(&eg, 0);
            px[k] = i0 + k + u.x, py[k] = j + u.y;
        }
    }
    eye_find_row(jb, n, px, py, eh, tc);
    /* The row's shading points in one call (integrator.h: the fast case goes stage by stage
     * across them), each with the keys and arguments eye_samples would give it. */
    pn_shade_point pts[TILE];
    int at[TILE], m = 0;
    for (int k = 0; k < n; ++k) {
        pn_accum3_reset(&acc[k]);
        if (eh[k].shading) {
            pts[m] = (pn_shade_point){eh[k].p, eh[k].n, eh[k].prim, shadow[k], select[k], eh[k].v};
            at[m++] = k;
        } else {
            pn_accum3_add_constant(&acc[k], eh[k].v, (uint64_t)s->shadow_rays);
        }
    }
    /* Into the shading points' own (reset) accumulators, then to their pixels. */
    pn_accum3 sub[TILE];
    for (int i = 0; i < m; ++i) pn_accum3_reset(&sub[i]);
    pn_integrator_sample_points(jb->it, m, pts, &jb->shadow_pat, !s->fixed_pattern, sub, &tc->cnt);
    for (int i = 0; i < m; ++i) acc[at[i]] = sub[i];
    if (jb->plant >= (int64_t)p0 && jb->plant < (int64_t)(p0 + (uint64_t)n))
        pn_accum3_add(&acc[jb->plant - (int64_t)p0], (const double[3]){NAN, 0.0, 0.0});
    for (int k = 0; k < n; ++k) {
        /* The one eye ray's accumulator is both the pooled sums and the pixel's estimate (what
         * the general path's one-sample replica and pooled merge give, up to the rounding of
         * pn_accum3_moments). */
        double mean[3], var[3];
        if (acc[k].n == jb->pixel_n && jb->pixel_n >= 2) pn_accum3_moments_inv(&acc[k], jb->inv_n, jb->inv_n1, mean, var);
        else pn_accum3_moments(&acc[k], mean, var);
        if (!finite3(mean)) ++tc->bad_samples;
        row_pixel(jb, p0 + (uint64_t)k, mean, var, &rgb[3 * k], &vo[3 * k], tc);
    }
}

/* A pixel with spp >= 2 eye rays, into rgb[0..2] and vo[0..2] of its row's buffers. */
static void render_pixel(job *jb, int i, int j, float *rgb, float *vo, tile_counts *tc) {
    const pn_render_settings *s = &jb->it->s;
    uint64_t pixel = (uint64_t)j * (uint64_t)jb->cam.width + (uint64_t)i;
    uint64_t ph = pixel_hash(jb, pixel);
    bool jittered = s->pixel_sampling == PN_PIXEL_JITTERED;
    pn_pattern_gen eg = jb->eye_pat;
    if (jittered) pn_pattern_rekey(&eg, stream_key(ph, 0, PN_STREAM_EYE), !s->fixed_pattern);
    double mean[3], var[3];
    pn_accum3 pooled, replicas;
    pn_accum3_reset(&pooled);
    pn_accum3_reset(&replicas);
    for (int e = 0; e < s->spp; ++e) {
        const double centre = PN_DEFECT(HALF_PIXEL_OFFSET) ? 0.0 : 0.5;
        double px = i + centre, py = j + centre;
        if (jittered) {
            pn_vec2 u = pn_pattern_point(&eg, e);
            px = i + u.x, py = j + u.y;
        }
        pn_accum3 eye;
        eye_hit eh;
        eye_find(jb, px, py, &eh, tc);
        eye_samples(jb, pixel, e, eye_keys(ph, e), &eh, &eye, tc);
        double y[3] = {pn_accum3_mean(&eye, 0), pn_accum3_mean(&eye, 1), pn_accum3_mean(&eye, 2)};
        if (!finite3(y)) ++tc->bad_samples;
        pn_accum3_add(&replicas, y);
        /* Centre sampling: every eye ray estimates at the same point, so all samples pool. */
        if (!jittered) pn_accum3_merge(&pooled, &eye);
    }
    double unused[3];
    pn_accum3_moments(&replicas, mean, var);
    if (!jittered) pn_accum3_moments(&pooled, unused, var);
    row_pixel(jb, pixel, mean, var, rgb, vo, tc);
}

void pn_rows_tile(job *jb, size_t t, tile_counts *tc) {
    int tx = (int)(t % jb->tiles_x), ty = (int)(t / jb->tiles_x);
    int x1 = (tx + 1) * TILE < jb->cam.width ? (tx + 1) * TILE : jb->cam.width;
    int y1 = (ty + 1) * TILE < jb->cam.height ? (ty + 1) * TILE : jb->cam.height;
    for (int j = ty * TILE; j < y1; ++j) {
        float rgb[3 * TILE], vo[3 * TILE];
        int i0 = tx * TILE, n = x1 - i0;
        if (jb->it->s.spp == 1) render_row_spp1(jb, i0, x1, j, rgb, vo, tc);
        else
            for (int i = i0; i < x1; ++i) render_pixel(jb, i, j, &rgb[3 * (i - i0)], &vo[3 * (i - i0)], tc);
        /* The row into the image with streaming stores (simd.h says why). */
        size_t p0 = (size_t)j * (size_t)jb->cam.width + (size_t)i0;
        pn_stream_floats(jb->img->rgb + 3 * p0, rgb, 3 * n);
        pn_stream_floats(jb->img->var + 3 * p0, vo, 3 * n);
    }
    jb->done[t] = 1;
    pn_progress_add(&jb->progress, (uint64_t)(x1 - tx * TILE) * (uint64_t)(y1 - ty * TILE));
}

void pn_rows_probe_block(job *jb, size_t b, tile_counts *tc) {
    const pn_integrator *it = jb->it;
    const pn_render_settings *s = &it->s;
    size_t end = (b + 1) * PROBE_BLOCK < jb->nprobes ? (b + 1) * PROBE_BLOCK : jb->nprobes;
    const double one[3] = {1.0, 1.0, 1.0};
    for (size_t i = b * PROBE_BLOCK; i < end; ++i) {
        pn_accum3 acc;
        pn_accum3_reset(&acc);
        uint64_t ph = pixel_hash(jb, i);
        for (int e = 0; e < s->spp; ++e) shade(jb, eye_keys(ph, e), jb->probes[i].p, jb->probes[i].n, -1, one, &acc, &tc->cnt);
        if (jb->plant == (int64_t)i) pn_accum3_add(&acc, (const double[3]){NAN, 0.0, 0.0});
        for (int c = 0; c < 3; ++c) {
            jb->E[i][c] = pn_accum3_mean(&acc, c);
            jb->se[i][c] = sqrt(pn_accum3_variance(&acc, c) / (double)acc.n);
        }
        /* The spp rounds share one accumulator (splitting it would change the bits), so for
         * probes a "sample" is the probe's whole estimate. */
        if (!finite3(jb->E[i]) || !finite3(jb->se[i])) ++tc->bad_samples, note_bad_pixel(tc, (int64_t)i);
        assert((finite3(jb->E[i]) && finite3(jb->se[i])) || jb->plant >= 0);
    }
    jb->done[b] = 1;
    pn_progress_add(&jb->progress, end - b * PROBE_BLOCK);
}
