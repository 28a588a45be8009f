/* render_dist.c - a render shared among ranks (render_dist.h): the claim source, the tile and
 * probe-block packing for the gather, and the sums of the ranks' figures. */
#define _GNU_SOURCE
#include "penumbra/render/render_dist.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>

/* What each rank sends rank 0 besides its items (fixed size, plain numbers). */
typedef struct rank_figures {
    double wall_s, cpu_s;
    uint64_t eye_rays, shadow_rays, fallbacks, switched, bad_samples, bad_pixels;
    int64_t first_bad;
    uint64_t items_done, pixels_done;
    int32_t threads, stopped, planted, pad;
} rank_figures;

typedef struct part {
    pn_dist *d;
    unsigned char *done;
    pn_image *img;
    size_t tiles_x;
    double (*E)[3], (*se)[3];
    size_t nprobes;
    size_t nitems;
} part;

static int claim_one(void *ctx, size_t *item) {
    part *p = ctx;
    size_t lo, hi;
    if (p->d->ops->claim(p->d, 1, &lo, &hi) != 1) return 0;
    *item = pn_dist_spread(lo, p->nitems);
    return 1;
}

static void finished(void *ctx, size_t item) { ((part *)ctx)->done[item] = 1; }

/* Tile t's rectangle, as render.c cuts the film. */
static void tile_rect(const part *p, size_t t, int *x0, int *y0, int *x1, int *y1) {
    int tx = (int)(t % p->tiles_x), ty = (int)(t / p->tiles_x);
    *x0 = tx * PN_RENDER_TILE, *y0 = ty * PN_RENDER_TILE;
    *x1 = *x0 + PN_RENDER_TILE < p->img->width ? *x0 + PN_RENDER_TILE : p->img->width;
    *y1 = *y0 + PN_RENDER_TILE < p->img->height ? *y0 + PN_RENDER_TILE : p->img->height;
}

/* A tile's rows of values, then its rows of variances (floats, as in the image planes). */
static size_t tile_copy(void *ctx, size_t t, void *buf, bool pack) {
    part *p = ctx;
    int x0, y0, x1, y1;
    tile_rect(p, t, &x0, &y0, &x1, &y1);
    size_t row = 3 * (size_t)(x1 - x0) * sizeof(float), off = 0;
    for (int plane = 0; plane < 2; ++plane)
        for (int j = y0; j < y1; ++j, off += row) {
            float *img = (plane ? p->img->var : p->img->rgb) + 3 * ((size_t)j * (size_t)p->img->width + (size_t)x0);
            if (pack) memcpy((char *)buf + off, img, row);
            else memcpy(img, (const char *)buf + off, row);
        }
    return off;
}

static size_t tile_pack(void *ctx, size_t t, void *buf) { return tile_copy(ctx, t, buf, true); }
static size_t tile_unpack(void *ctx, size_t t, const void *buf) { return tile_copy(ctx, t, (void *)buf, false); }

/* A probe block's E and standard errors (doubles). */
static size_t block_copy(void *ctx, size_t b, void *buf, bool pack) {
    part *p = ctx;
    size_t i0 = b * PN_RENDER_PROBE_BLOCK, i1 = i0 + PN_RENDER_PROBE_BLOCK < p->nprobes ? i0 + PN_RENDER_PROBE_BLOCK : p->nprobes;
    size_t bytes = (i1 - i0) * sizeof p->E[0];
    char *c = buf;
    if (pack) memcpy(c, p->E[i0], bytes), memcpy(c + bytes, p->se[i0], bytes);
    else memcpy(p->E[i0], c, bytes), memcpy(p->se[i0], c + bytes, bytes);
    return 2 * bytes;
}

static size_t block_pack(void *ctx, size_t b, void *buf) { return block_copy(ctx, b, buf, true); }
static size_t block_unpack(void *ctx, size_t b, const void *buf) { return block_copy(ctx, b, (void *)buf, false); }

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The shared loop around one rank's render (image when p->img, else probes). */
static int run(pn_dist *d, part *p, size_t nitems, const pn_integrator *it, const pn_probe *probes, int threads,
               bool quiet, pn_render_stats *st, pn_error *err) {
    double t0 = now_s();
    p->nitems = nitems;
    if (d->ops->start(d, nitems, 1, threads, pn_render_stop_requested, err)) return -1;
    pn_render_source src = {claim_one, finished, p};
    int rc = (p->done = calloc(nitems ? nitems : 1, 1)) ? 0 : pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    if (!rc) rc = p->img ? pn_render_image_from(it, threads, quiet, &src, p->img, st, err)
                         : pn_render_probes_from(it, probes, p->nprobes, threads, quiet, &src, p->E, p->se, st, err);
    rank_figures mine;
    memset(&mine, 0, sizeof mine);
    if (!rc) {
        mine = (rank_figures){now_s() - t0, st->cpu_s, st->eye_rays, st->shadow_rays, st->fallbacks,
                              st->switched_points, st->non_finite_samples, st->non_finite_pixels,
                              st->first_non_finite, 0, 0, threads, st->stop_requested, st->planted_non_finite, 0};
        for (size_t i = 0; i < nitems; ++i) mine.items_done += p->done[i];
    }
    rank_figures *all = d->rank == 0 ? calloc((size_t)d->size, sizeof *all) : NULL;
    size_t max_item = p->img ? 6 * PN_RENDER_TILE * PN_RENDER_TILE * sizeof(float) : 6 * PN_RENDER_PROBE_BLOCK * sizeof(double);
    pn_dist_items items = {nitems, p->done, max_item, p->img ? tile_pack : block_pack,
                           p->img ? tile_unpack : block_unpack, p};
    pn_error ferr;
    pn_error_clear(&ferr);
    if (d->rank == 0 && !all && !rc) rc = pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    int frc = d->ops->finish(d, rc, err, &mine, sizeof mine, all, &items, &ferr);
    if (frc) {
        free(all);
        *err = ferr;
        return -1;
    }
    if (d->rank != 0) return 0;
    /* Rank 0: the run's figures. */
    st->cpu_s = 0;
    st->eye_rays = st->shadow_rays = st->fallbacks = st->non_finite_samples = st->non_finite_pixels = 0;
    st->items_done = 0;
    st->first_non_finite = -1;
    bool counted = true;
    for (int r = 0; r < d->size; ++r) {
        const rank_figures *f = &all[r];
        st->cpu_s += f->cpu_s;
        st->eye_rays += f->eye_rays, st->shadow_rays += f->shadow_rays, st->fallbacks += f->fallbacks;
        if (f->switched == PN_RENDER_NOT_COUNTED) counted = false;
        st->non_finite_samples += f->bad_samples, st->non_finite_pixels += f->bad_pixels;
        if (f->first_bad >= 0 && (st->first_non_finite < 0 || f->first_bad < st->first_non_finite))
            st->first_non_finite = f->first_bad;
        st->stop_requested |= f->stopped != 0;
        st->planted_non_finite |= f->planted != 0;
        if (d->rank_seconds) d->rank_seconds[r] = f->wall_s, d->rank_threads[r] = f->threads, d->rank_items[r] = f->items_done;
    }
    st->switched_points = 0;
    for (int r = 0; r < d->size; ++r) st->switched_points = counted ? st->switched_points + all[r].switched : PN_RENDER_NOT_COUNTED;
    free(all);
    st->items_total = nitems, st->items_done = 0;
    for (size_t i = 0; i < nitems; ++i) st->items_done += p->done[i]; /* the union (finish marks) */
    st->wall_s = now_s() - t0;
    return 0;
}

int pn_render_image_dist(pn_dist *d, const pn_integrator *it, int threads, bool quiet, pn_image *out,
                         pn_render_stats *st, pn_error *err) {
    const pn_film *film = &it->scene->film;
    part p = {.d = d, .img = out, .tiles_x = (size_t)(film->width + PN_RENDER_TILE - 1) / PN_RENDER_TILE};
    size_t tiles_y = (size_t)(film->height + PN_RENDER_TILE - 1) / PN_RENDER_TILE;
    int rc = run(d, &p, p.tiles_x * tiles_y, it, NULL, threads, quiet, st, err);
    if (!rc && d->rank == 0) {
        /* The pixels inside finished tiles; a tile nobody finished kept variance +inf (render.c). */
        st->pixels_total = (uint64_t)film->width * (uint64_t)film->height;
        st->pixels_done = 0;
        for (size_t t = 0; t < st->items_total; ++t) {
            if (!p.done[t]) continue;
            int x0, y0, x1, y1;
            tile_rect(&p, t, &x0, &y0, &x1, &y1);
            st->pixels_done += (uint64_t)(x1 - x0) * (uint64_t)(y1 - y0);
        }
    }
    free(p.done);
    if (rc) pn_image_free(out);
    return rc;
}

int pn_render_probes_dist(pn_dist *d, const pn_integrator *it, const pn_probe *probes, size_t n, int threads,
                          bool quiet, double (*E)[3], double (*se)[3], pn_render_stats *st, pn_error *err) {
    part p = {.d = d, .E = E, .se = se, .nprobes = n};
    int rc = run(d, &p, (n + PN_RENDER_PROBE_BLOCK - 1) / PN_RENDER_PROBE_BLOCK, it, probes, threads, quiet, st, err);
    if (!rc && d->rank == 0) {
        st->pixels_total = n;
        st->pixels_done = 0;
        for (size_t b = 0; b < st->items_total; ++b)
            if (p.done[b])
                st->pixels_done += ((b + 1) * PN_RENDER_PROBE_BLOCK < n ? (b + 1) * PN_RENDER_PROBE_BLOCK : n) - b * PN_RENDER_PROBE_BLOCK;
    }
    free(p.done);
    return rc;
}
