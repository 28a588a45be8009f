/* render_job.h - what the scheduler (render.c) and the row kernels (rows.c) of a render share:
 * the job, a thread's counts, and the two item kernels (internal to src/render/). */
#ifndef PN_RENDER_JOB_H
#define PN_RENDER_JOB_H

#include <math.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "penumbra/geometry/camera.h"
#include "penumbra/render/render.h"
#include "penumbra/util/progress.h"

#define TILE PN_RENDER_TILE
#define PROBE_BLOCK PN_RENDER_PROBE_BLOCK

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

static inline bool finite3(const double v[3]) { return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]); }

static inline void note_bad_pixel(tile_counts *tc, int64_t pixel) {
    ++tc->bad_pixels;
    if (tc->first_bad < 0 || pixel < tc->first_bad) tc->first_bad = pixel;
}

/* One tile of the image (tiles of TILE x TILE pixels, row-major), into jb->img. */
void pn_rows_tile(job *jb, size_t t, tile_counts *tc);
/* One block of PROBE_BLOCK probes, into jb->E and jb->se. */
void pn_rows_probe_block(job *jb, size_t b, tile_counts *tc);

#endif
