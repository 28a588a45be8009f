/* render.c - the scheduler of the image and probe loops: items claimed by a thread team in a
 * deterministic order of results, the counts, the stop request (see render.h; the row kernels
 * are in rows.c). */
#define _GNU_SOURCE
#include "penumbra/render/render.h"
#include "render/render_job.h"

#include <assert.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "penumbra/geometry/camera.h"
#include "penumbra/util/progress.h"
#include "penumbra/util/rng.h"
#include "penumbra/util/simd.h"
#include "penumbra/util/threads.h"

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
    if (jb->img) pn_rows_tile(jb, t, tc);
    else pn_rows_probe_block(jb, t, tc);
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
