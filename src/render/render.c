/* render.c - the tiled, multi-threaded, deterministic image and probe loops and the stop request
 * (see render.h). */
#define _GNU_SOURCE
#include "penumbra/render/render.h"

#include <assert.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "geometry/bvh.h"
#include "penumbra/geometry/camera.h"
#include "penumbra/testing/defect.h"
#include "geometry/eye_rows.h"
#include "geometry/intersect.h"
#include "penumbra/util/progress.h"
#include "penumbra/util/rng.h"
#include "penumbra/util/simd.h"
#include "penumbra/util/threads.h"

#define TILE PN_RENDER_TILE
_Static_assert(PN_RENDER_TILE <= PN_EYE_ROW_MAX, "a tile row is one eye_rows call");
#define PROBE_BLOCK PN_RENDER_PROBE_BLOCK

/* Set by pn_render_request_stop (from a signal handler): lock-free, hence async-signal-safe. */
_Static_assert(ATOMIC_BOOL_LOCK_FREE == 2, "the stop request needs a lock-free atomic_bool");
static atomic_bool stop_flag;

void pn_render_request_stop(void) { atomic_store(&stop_flag, true); }

bool pn_render_stop_requested(void) { return atomic_load(&stop_flag); }

static double now(clockid_t id) {
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Work shared by the threads of one render: items (tiles or probe blocks) are claimed with an
 * atomic counter; each item writes only its own outputs. */
typedef struct job {
    const pn_integrator *it;
    pn_camera_frame cam;
    pn_image *img;
    const pn_probe *probes;
    double (*E)[3], (*se)[3];
    size_t nprobes;
    size_t nitems, tiles_x;
    /* The counters the threads write, each tile (next) or once (the sums), on cache lines of
     * their own, away from the fields every pixel reads (~1 % of a 2-thread frame). */
    _Alignas(64) atomic_size_t next;
    _Alignas(64) atomic_uint_fast64_t eye_rays;
    atomic_uint_fast64_t shadow_rays, fallbacks, switched;
    atomic_uint_fast64_t bad_samples, bad_pixels;
    atomic_int_fast64_t first_bad;
    atomic_uint_fast64_t cpu_ns; /* the threads' CPU time in the job, each thread's own clock */
    /* From here on, read by every pixel: */
    _Alignas(64) int64_t plant; /* pixel (probe) that gets a planted NaN sample, or -1 */
    uint64_t seed_hash;   /* the seed stage of every stream key (rng.h), hashed once */
    pn_pattern_gen shadow_pat, eye_pat; /* shapes set up once; each stream re-keys a copy */
    uint64_t pixel_n;     /* spp 1: the usual sample count of a pixel, and its reciprocals */
    double inv_n, inv_n1; /* (pn_accum3_moments_inv; 0 when pixel_n < 2) */
    unsigned char *done;  /* done[item] = 1 once the item is finished (each written by one thread) */
    const pn_render_source *src; /* NULL: every item, claimed from next */
    _Alignas(64) pn_progress progress; /* its counter is written each tile: a line of its own */
} job;

/* What a thread's tiles (probe blocks) add to the job's counters (worker: added once). */
typedef struct tile_counts {
    uint64_t eye;
    pn_sample_counts cnt;
    uint64_t bad_samples, bad_pixels;
    int64_t first_bad;
} tile_counts;

static bool finite3(const double v[3]) { return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]); }

static void note_bad_pixel(tile_counts *tc, int64_t pixel) {
    ++tc->bad_pixels;
    if (tc->first_bad < 0 || pixel < tc->first_bad) tc->first_bad = pixel;
}

/* The calling thread's CPU time since its clock read c0, into the job's. Each thread reads
 * its own clock: the process clock, read while a worker runs on the other CPU, can be behind
 * by up to a scheduler tick for it (measured: 3 ms short of a 22 ms two-thread frame). */
static void add_cpu(job *jb, double c0) {
    double s = now(CLOCK_THREAD_CPUTIME_ID) - c0;
    atomic_fetch_add(&jb->cpu_ns, (uint_fast64_t)(s > 0.0 ? s * 1e9 + 0.5 : 0.0));
}

/* Called once by each thread, at its end: its streaming stores are fenced here too (simd.h). */
static void job_add_counts(job *jb, const tile_counts *tc) {
    pn_stream_fence();
    atomic_fetch_add(&jb->eye_rays, tc->eye);
    atomic_fetch_add(&jb->shadow_rays, tc->cnt.rays);
    atomic_fetch_add(&jb->fallbacks, tc->cnt.fallbacks);
    atomic_fetch_add(&jb->switched, tc->cnt.switched_points);
    if (tc->bad_pixels == 0 && tc->bad_samples == 0) return;
    atomic_fetch_add(&jb->bad_samples, tc->bad_samples);
    atomic_fetch_add(&jb->bad_pixels, tc->bad_pixels);
    /* The smallest index wins, so the reported pixel does not depend on the thread count. */
    int_fast64_t cur = atomic_load(&jb->first_bad);
    while ((cur < 0 || tc->first_bad < cur) && !atomic_compare_exchange_weak(&jb->first_bad, &cur, tc->first_bad)) {
    }
}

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

static void run_tile(job *jb, size_t t, tile_counts *tc) {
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

static void run_probe_block(job *jb, size_t b, tile_counts *tc) {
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

/* Claims and runs the next item, adding its counts to the thread's *tc; false when none is left
 * or a stop was requested. */
static bool run_next(job *jb, tile_counts *tc) {
    if (atomic_load(&stop_flag)) return false;
    size_t t;
    if (jb->src) {
        if (jb->src->claim(jb->src->ctx, &t) != 1 || t >= jb->nitems) return false;
    } else if ((t = atomic_fetch_add(&jb->next, 1)) >= jb->nitems) {
        return false;
    }
    if (jb->img) run_tile(jb, t, tc);
    else run_probe_block(jb, t, tc);
    if (jb->src && jb->src->finished) jb->src->finished(jb->src->ctx, t);
    return true;
}

/* Each thread sums its items' counts privately and adds them to the job's once, at its end:
 * per item, the job's shared atomic counters moved between the cores five times a tile. */
static void work(job *jb, bool draw) {
    tile_counts tc = {.first_bad = -1};
    double c0 = now(CLOCK_THREAD_CPUTIME_ID);
    while (run_next(jb, &tc))
        if (draw) pn_progress_draw(&jb->progress);
    add_cpu(jb, c0);
    job_add_counts(jb, &tc);
}

static void team_work(void *jb) { work(jb, false); }

/* The workers a job of nitems items gets beside the caller: threads - 1, at most nitems - 1. */
static int team_size(int threads, size_t nitems) {
    if (threads < 1) threads = 1;
    if ((size_t)threads > nitems) threads = (int)(nitems ? nitems : 1);
    return threads - 1;
}

/* Runs the job on the team's workers (started by the caller before its set-up: threads.h) and
 * the calling thread; the timed window opens when the workers are released and closes when the
 * last item is done. */
static void run(job *jb, pn_team *team, pn_render_stats *st) {
    double w0 = now(CLOCK_MONOTONIC);
    pn_team_run(team, team_work, jb);
    work(jb, jb->progress.enabled); /* the calling thread also draws the bar, between items */
    pn_team_wait(team);
    pn_progress_finish(&jb->progress);
    st->wall_s = now(CLOCK_MONOTONIC) - w0;
    st->cpu_s = 1e-9 * (double)atomic_load(&jb->cpu_ns);
    st->eye_rays = atomic_load(&jb->eye_rays);
    st->shadow_rays = atomic_load(&jb->shadow_rays);
    st->fallbacks = atomic_load(&jb->fallbacks);
    st->switched_points = atomic_load(&jb->switched);
    st->non_finite_samples = atomic_load(&jb->bad_samples);
    st->non_finite_pixels = atomic_load(&jb->bad_pixels);
    st->first_non_finite = atomic_load(&jb->first_bad);
    st->planted_non_finite = jb->plant >= 0;
    st->stop_requested = atomic_load(&stop_flag);
    st->items_total = jb->nitems;
    st->items_done = 0;
    for (size_t t = 0; t < jb->nitems; ++t) st->items_done += jb->done[t];
}

static void job_init(job *jb, const pn_integrator *it, size_t nitems, uint64_t units, const char *label, bool quiet) {
    memset(jb, 0, sizeof *jb);
    jb->it = it;
    jb->nitems = nitems;
    atomic_init(&jb->next, 0);
    atomic_init(&jb->eye_rays, 0);
    atomic_init(&jb->shadow_rays, 0);
    atomic_init(&jb->fallbacks, 0);
    atomic_init(&jb->switched, 0);
    atomic_init(&jb->bad_samples, 0);
    atomic_init(&jb->bad_pixels, 0);
    atomic_init(&jb->first_bad, -1);
    atomic_init(&jb->cpu_ns, 0);
    jb->plant = -1;
    const pn_render_settings *s = &it->s;
    jb->seed_hash = pn_rng_key_a(s->seed);
    pn_pattern_init(&jb->shadow_pat, s->pattern, s->shadow_rays, 0, false);
    pn_pattern_init(&jb->eye_pat, s->pattern, s->spp, 0, false);
    /* The usual count of a pixel's samples; a pixel with another count (several passes of
     * selection "all", a planted NaN) takes the general pn_accum3_moments. */
    jb->pixel_n = (uint64_t)s->shadow_rays;
    if (jb->pixel_n >= 2) jb->inv_n = 1.0 / (double)jb->pixel_n, jb->inv_n1 = 1.0 / ((double)jb->pixel_n - 1.0);
    pn_progress_init(&jb->progress, label, units, quiet);
}

int pn_render_image(const pn_integrator *it, int threads, bool quiet, pn_image *out, pn_render_stats *st,
                    pn_error *err) {
    return pn_render_image_from(it, threads, quiet, NULL, out, st, err);
}

int pn_render_image_from(const pn_integrator *it, int threads, bool quiet, const pn_render_source *src,
                         pn_image *out, pn_render_stats *st, pn_error *err) {
    const pn_scene *scene = it->scene;
    size_t tiles_x = (size_t)(scene->film.width + TILE - 1) / TILE;
    size_t tiles_y = (size_t)(scene->film.height + TILE - 1) / TILE;
    pn_team team; /* started first: the workers' start overlaps the image's allocation */
    pn_team_start(&team, team_size(threads, tiles_x * tiles_y));
    if (pn_image_alloc(out, scene->film.width, scene->film.height, true, err)) {
        pn_team_end(&team);
        return -1;
    }
    job jb;
    job_init(&jb, it, tiles_x * tiles_y, (uint64_t)scene->film.width * (uint64_t)scene->film.height, "render", quiet);
    jb.tiles_x = tiles_x;
    jb.img = out;
    jb.plant = it->plant_nonfinite;
    jb.src = src;
    if (!(jb.done = calloc(jb.nitems, 1))) {
        pn_team_end(&team);
        pn_image_free(out);
        return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu tiles", jb.nitems);
    }
    pn_camera_frame_init(&jb.cam, &scene->camera, &scene->film);
    const pn_render_settings *s = &it->s;
    st->variance_estimator = s->pixel_sampling == PN_PIXEL_CENTER ? "pooled"
                             : s->spp >= 2                         ? "between-eye-rays"
                                                                   : "shadow-only";
    run(&jb, &team, st);
    pn_team_end(&team);
    /* Tiles never started (a stop was requested): value 0, variance +inf = "no information". */
    st->pixels_total = (uint64_t)out->width * (uint64_t)out->height;
    st->pixels_done = 0;
    for (size_t t = 0; t < jb.nitems; ++t) {
        int tx = (int)(t % tiles_x), ty = (int)(t / tiles_x);
        int x1 = (tx + 1) * TILE < out->width ? (tx + 1) * TILE : out->width;
        int y1 = (ty + 1) * TILE < out->height ? (ty + 1) * TILE : out->height;
        if (jb.done[t]) {
            st->pixels_done += (uint64_t)(x1 - tx * TILE) * (uint64_t)(y1 - ty * TILE);
            continue;
        }
        for (int j = ty * TILE; j < y1; ++j)
            for (int i = tx * TILE; i < x1; ++i)
                for (int c = 0; c < 3; ++c) out->var[3 * ((size_t)j * (size_t)out->width + (size_t)i) + c] = INFINITY;
    }
    free(jb.done);
    return 0;
}

int pn_render_probes(const pn_integrator *it, const pn_probe *probes, size_t n, int threads, bool quiet,
                     double (*E)[3], double (*se)[3], pn_render_stats *st, pn_error *err) {
    return pn_render_probes_from(it, probes, n, threads, quiet, NULL, E, se, st, err);
}

int pn_render_probes_from(const pn_integrator *it, const pn_probe *probes, size_t n, int threads, bool quiet,
                          const pn_render_source *src, double (*E)[3], double (*se)[3], pn_render_stats *st,
                          pn_error *err) {
    job jb;
    job_init(&jb, it, (n + PROBE_BLOCK - 1) / PROBE_BLOCK, n, "probes", quiet);
    jb.probes = probes;
    jb.nprobes = n;
    jb.E = E;
    jb.se = se;
    jb.plant = it->plant_nonfinite;
    jb.src = src;
    st->variance_estimator = "pooled";
    if (!(jb.done = calloc(jb.nitems ? jb.nitems : 1, 1)))
        return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for %zu probe blocks", jb.nitems);
    pn_team team;
    pn_team_start(&team, team_size(threads, jb.nitems));
    run(&jb, &team, st);
    pn_team_end(&team);
    st->pixels_total = n;
    st->pixels_done = 0;
    for (size_t b = 0; b < jb.nitems; ++b)
        if (jb.done[b]) st->pixels_done += ((b + 1) * PROBE_BLOCK < n ? (b + 1) * PROBE_BLOCK : n) - b * PROBE_BLOCK;
    free(jb.done);
    return 0;
}

/* ---- memory estimate ------------------------------------------------------------------------- */
#define MEM_EMBREE_PER_PRIM ((uint64_t)128) /* measured 88 B + margin: docs/hardening.md */
#define MEM_BVH_MIN 9     /* world.c: a BVH (first hits) from 9 primitives on, unless brute force */
#define MEM_AUTO_EMBREE 49 /* world.c: AUTO takes Embree from 49 primitives on (where built) */

uint64_t pn_render_scene_prims(const pn_scene *sc, uint64_t *mesh_bytes) {
    uint64_t n = 0, bytes = 0;
    for (int pass = 0; pass < 2; ++pass) {
        size_t count = pass ? sc->nlights : sc->nshapes;
        for (size_t i = 0; i < count; ++i) {
            const pn_geometry *g = pass ? &sc->lights[i].geom : &sc->shapes[i].geom;
            if (g->type != PN_SHAPE_MESH) {
                ++n;
                continue;
            }
            n += g->u.mesh.ntriangles;
            bytes += (uint64_t)g->u.mesh.npositions * sizeof(pn_vec3) +
                     (uint64_t)g->u.mesh.ntriangles * sizeof *g->u.mesh.indices;
        }
    }
    if (mesh_bytes) *mesh_bytes = bytes;
    return n;
}

void pn_render_memory_world(const pn_scene *sc, pn_visibility vis, pn_mem_estimate *m) {
    uint64_t mesh_bytes, n = pn_render_scene_prims(sc, &mesh_bytes);
    pn_mem_add(m, "scene", mesh_bytes + sc->nshapes * sizeof(pn_shape) + sc->nlights * sizeof(pn_light));
    bool bvh = vis != PN_VIS_BRUTE_FORCE && (vis == PN_VIS_BVH || n >= MEM_BVH_MIN);
    /* the prims, their bounds while the BVH is built, and the leaf-ordered copy it traverses */
    pn_mem_add(m, "primitives", n * (sizeof(pn_prim) + 2 * sizeof(pn_vec3) + (bvh ? sizeof(pn_prim) : 0)));
    if (bvh) pn_mem_add(m, "BVH", 2 * n * sizeof(pn_bvh_node) + n * (sizeof(pn_vec3) + sizeof(uint32_t)));
    /* AUTO: counted as if Embree were built (an upper bound for builds without it) */
    if (vis == PN_VIS_EMBREE || (vis == PN_VIS_AUTO && n >= MEM_AUTO_EMBREE))
        pn_mem_add(m, "Embree", n * MEM_EMBREE_PER_PRIM);
}
