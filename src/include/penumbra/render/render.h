/* render.h - the image and probe loops over the integrator, multi-threaded and deterministic.
 *
 * Work is split into 16x16 tiles (probes: blocks of 64) handed out by an atomic counter; every
 * random number is a function of (seed, pixel, sample, dimension), so the output is bit-identical
 * for any thread count and any tile order.
 *
 * Per-pixel variance of the pixel estimate (what the EXR's variance layer holds):
 *   pixel_sampling center: the N x M samples of a pixel are estimates at one point; variance =
 *     s^2 / (N M) over all of them ("pooled"). Exact in expectation for the independent pattern;
 *     for stratified/grid/QMC patterns it is the variance an independent pattern would have (an
 *     over-estimate for stratified), so gates stay calibrated but lose power: validate uses batch
 *     means over seeds there.
 *   pixel_sampling jittered, N >= 2: the N eye-ray estimates are independent replicas; variance =
 *     s^2 / N over them ("between-eye-rays"): it includes the pixel-footprint variance.
 *   jittered, N = 1: s^2 / M over the shadow samples ("shadow-only"): ignores the footprint. */
#ifndef PN_RENDER_H
#define PN_RENDER_H

#include <stdbool.h>
#include <stdint.h>

#include "penumbra/util/memory.h"
#include "penumbra/image/image.h"
#include "penumbra/integrators/integrator.h"
#include "penumbra/scene/probes.h"

typedef struct pn_render_stats {
    double wall_s, cpu_s;
    uint64_t eye_rays, shadow_rays;
    uint64_t fallbacks; /* solid-angle samples drawn by the area fallback */
    uint64_t switched_points; /* solid-angle shading points sent to the area kernel, or
                                 PN_RENDER_NOT_COUNTED */
    const char *variance_estimator; /* "pooled", "between-eye-rays" or "shadow-only" */
    /* Non-finite values (a valid scene must have none; assert()ed in builds without NDEBUG,
     * counted and reported in every build). A sample here is one eye ray's estimate, the mean
     * of its shadow samples (probes: one spp round): a NaN or Inf shadow sample makes it
     * non-finite, so non_finite_samples counts the poisoned eye rays (a lower bound on the
     * poisoned shadow samples, which are not counted one by one). */
    uint64_t non_finite_samples;
    uint64_t non_finite_pixels; /* pixels (probes) with a NaN/Inf value or variance, any channel */
    int64_t first_non_finite;   /* the first of them (y * width + x; probes: index), or -1 */
    bool planted_non_finite;    /* PENUMBRA_PLANT_NONFINITE was active (tests) */
    /* Work done: tiles (probes: blocks of PN_RENDER_PROBE_BLOCK) finished of the total. Smaller
     * than the total only after pn_render_request_stop(). */
    uint64_t items_done, items_total;
    uint64_t pixels_done, pixels_total; /* pixels (probes) inside the finished items */
    bool stop_requested;                /* pn_render_request_stop() was called during the run */
} pn_render_stats;

#define PN_RENDER_NOT_COUNTED UINT64_MAX
#define PN_RENDER_TILE 16
#define PN_RENDER_PROBE_BLOCK 64

/* Test hook (like PENUMBRA_PLANT_BIAS): PENUMBRA_PLANT_NONFINITE=X,Y adds one NaN sample to
 * pixel (X, Y) of every image render (probes: X = the probe index, Y = 0), so the tests can see
 * the count reported (the render command sets pn_integrator.plant_nonfinite from it; a
 * malformed value is a bad-input error there). */

/* Asks every render of this process to stop: no new tile (probe block) is started, the tiles
 * in progress are finished, and pn_render_image returns normally with items_done < items_total
 * when some were never started. The pixels of unstarted tiles are 0 with variance +inf (no
 * information; never NaN). Async-signal-safe (a lock-free atomic store): meant for a SIGINT
 * handler. It stays set for the life of the process. */
void pn_render_request_stop(void);

int pn_render_image(const pn_integrator *it, int threads, bool quiet, pn_image *out, pn_render_stats *st,
                    pn_error *err);

/* True once pn_render_request_stop() was called in this process. */
bool pn_render_stop_requested(void);

/* Where the items (tiles, probe blocks) of a render come from when this process renders only
 * some of them (a distributed run, render_dist.h): claim gives the next item (1) or says there
 * is none left (0); finished is told each item done. Both are called from every worker thread.
 * With a source, the counts and items_done in *st are this process's part only. */
typedef struct pn_render_source {
    int (*claim)(void *ctx, size_t *item);
    void (*finished)(void *ctx, size_t item);
    void *ctx;
} pn_render_source;

int pn_render_image_from(const pn_integrator *it, int threads, bool quiet, const pn_render_source *src,
                         pn_image *out, pn_render_stats *st, pn_error *err);
int pn_render_probes_from(const pn_integrator *it, const pn_probe *probes, size_t n, int threads, bool quiet,
                          const pn_render_source *src, double (*E)[3], double (*se)[3], pn_render_stats *st,
                          pn_error *err);

/* E[i] and its standard error se[i] (RGB) at each probe, with spp x shadow_rays samples. */
int pn_render_probes(const pn_integrator *it, const pn_probe *probes, size_t n, int threads, bool quiet,
                     double (*E)[3], double (*se)[3], pn_render_stats *st, pn_error *err);

/* Memory estimate (--max-memory, docs/hardening.md): adds what loading and flattening the scene
 * takes - "scene" (mesh arrays), "primitives", "BVH" (2 nodes per primitive while building, as
 * bvh.c allocates; built for first hits from 9 primitives on, also beside Embree) and "Embree"
 * (128 bytes per primitive, measured; for AUTO from 49 primitives on, as if this build had
 * Embree: an upper bound) - to m. The commands add their own outputs and workers. */
void pn_render_memory_world(const pn_scene *sc, pn_visibility vis, pn_mem_estimate *m);
/* Primitives the world will hold (a mesh: one per triangle); *mesh_bytes (may be NULL): the
 * bytes of the scene's mesh arrays. */
uint64_t pn_render_scene_prims(const pn_scene *sc, uint64_t *mesh_bytes);

#endif
