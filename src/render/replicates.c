/* replicates.c - K independently randomised copies of a render and the variance of their mean
 * (see replicates.h). */
#include "penumbra/render/replicates.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "penumbra/render/render_dist.h"
#include "penumbra/util/rng.h"

/* A salt that no plain seed stage uses, so replicate seeds are new streams (distinct from the
 * seeds 0, 1, 2, ... a user would pick, except with probability ~2^-64). */
#define REPLICATE_SALT 0x5EEDC0DE2B7E1516ull

uint64_t pn_replicate_seed(uint64_t seed, int r) {
    return pn_rng_key_b(pn_rng_key_a(seed) ^ REPLICATE_SALT, (uint64_t)r);
}

/* Adds one replicate's work to the total (times and counts add; the first non-finite pixel is
 * the smallest index over the replicates). */
static void stats_add(pn_render_stats *t, const pn_render_stats *s, int r) {
    if (r == 0) {
        *t = *s;
        return;
    }
    t->wall_s += s->wall_s;
    t->cpu_s += s->cpu_s;
    t->eye_rays += s->eye_rays;
    t->shadow_rays += s->shadow_rays;
    t->fallbacks += s->fallbacks;
    if (t->switched_points != PN_RENDER_NOT_COUNTED && s->switched_points != PN_RENDER_NOT_COUNTED)
        t->switched_points += s->switched_points;
    else
        t->switched_points = PN_RENDER_NOT_COUNTED;
    t->non_finite_samples += s->non_finite_samples;
    if (s->first_non_finite >= 0 && (t->first_non_finite < 0 || s->first_non_finite < t->first_non_finite))
        t->first_non_finite = s->first_non_finite;
    t->planted_non_finite = t->planted_non_finite || s->planted_non_finite;
    t->items_done += s->items_done;
    t->items_total += s->items_total;
    t->stop_requested = t->stop_requested || s->stop_requested;
}

/* Welford over the replicates, per value: mean and sum of squared deviations, in double. */
typedef struct rep_acc {
    size_t n;
    double *mean, *m2;
    unsigned char *lost; /* a replicate gave no information (variance +inf) or a non-finite value */
} rep_acc;

static int acc_init(rep_acc *a, size_t n, pn_error *err) {
    a->n = n;
    a->mean = calloc(n ? n : 1, sizeof *a->mean);
    a->m2 = calloc(n ? n : 1, sizeof *a->m2);
    a->lost = calloc(n ? n : 1, 1);
    if (a->mean && a->m2 && a->lost) return 0;
    free(a->mean);
    free(a->m2);
    free(a->lost);
    return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory for the replicates' sums (%zu values)", n);
}

static void acc_free(rep_acc *a) {
    free(a->mean);
    free(a->m2);
    free(a->lost);
}

static inline void acc_add(rep_acc *a, size_t i, int r, double x, bool lost) {
    if (lost || !isfinite(x)) a->lost[i] = 1;
    double d = x - a->mean[i];
    a->mean[i] += d / (double)(r + 1);
    a->m2[i] += d * (x - a->mean[i]);
}

/* The variance of the mean of k replicates (k >= 2), +inf where a replicate had none. */
static inline double acc_var(const rep_acc *a, size_t i, int k) {
    if (a->lost[i]) return INFINITY;
    return a->m2[i] / ((double)(k - 1) * (double)k);
}

static bool stopped(const pn_render_stats *s) { return s->items_done < s->items_total; }

/* One render, in this process or as one rank of a distributed run. */
static int render_one(const pn_integrator *it, pn_dist *d, int threads, bool quiet, pn_image *out,
                      pn_render_stats *st, pn_error *err) {
    return d ? pn_render_image_dist(d, it, threads, true, out, st, err) : pn_render_image(it, threads, quiet, out, st, err);
}

static int probes_one(const pn_integrator *it, pn_dist *d, const pn_probe *probes, size_t n, int threads, bool quiet,
                      double (*E)[3], double (*se)[3], pn_render_stats *st, pn_error *err) {
    return d ? pn_render_probes_dist(d, it, probes, n, threads, true, E, se, st, err)
             : pn_render_probes(it, probes, n, threads, quiet, E, se, st, err);
}

int pn_render_image_replicated(const pn_integrator *it, int replicates, pn_dist *d, int threads, bool quiet,
                               pn_image *out, pn_render_stats *st, pn_error *err) {
    if (replicates <= 1) return render_one(it, d, threads, quiet, out, st, err);
    if (d && d->rank != 0) { /* a worker rank: its part of every replicate, nothing to combine */
        pn_integrator rep = *it;
        for (int r = 0; r < replicates; ++r) {
            rep.s.seed = pn_replicate_seed(it->s.seed, r);
            pn_image tmp = {0};
            pn_render_stats s;
            s.switched_points = st->switched_points;
            int rc = render_one(&rep, d, threads, quiet, &tmp, &s, err);
            pn_image_free(&tmp);
            if (rc) return -1;
            stats_add(st, &s, r);
        }
        return 0;
    }
    pn_integrator rep = *it; /* a shallow copy: only the seed differs */
    rep_acc acc = {0};
    pn_image tmp = {0};
    int done = 0, rc = -1;
    for (int r = 0; r < replicates; ++r) {
        rep.s.seed = pn_replicate_seed(it->s.seed, r);
        pn_render_stats s;
        s.switched_points = st->switched_points;
        if (render_one(&rep, d, threads, quiet, &tmp, &s, err)) goto fail;
        size_t n = pn_image_plane_floats(&tmp);
        if (r == 0 && acc_init(&acc, n, err)) goto fail;
        for (size_t i = 0; i < n; ++i) acc_add(&acc, i, r, tmp.rgb[i], isinf(tmp.var[i]));
        stats_add(st, &s, r);
        done = r + 1;
        bool halt = stopped(&s);
        if (r + 1 < replicates && !halt) pn_image_free(&tmp);
        if (halt) break;
    }
    /* The last replicate's image becomes the output: mean and variance of the mean. */
    *out = tmp;
    tmp = (pn_image){0};
    for (size_t i = 0; i < acc.n; ++i) {
        out->rgb[i] = (float)acc.mean[i];
        out->var[i] = done >= 2 ? (float)acc_var(&acc, i, done) : INFINITY;
    }
    if (done < replicates) { /* stopped: the replicates never started count as unfinished work */
        st->items_total += (uint64_t)(replicates - done) * (st->items_total / (uint64_t)done);
        for (size_t i = 0; i < acc.n; ++i) out->var[i] = INFINITY;
    }
    /* Pixel counts describe the image: complete only when every replicate was. */
    st->pixels_total = (uint64_t)out->width * (uint64_t)out->height;
    if (done < replicates || st->items_done < st->items_total) st->pixels_done = 0;
    st->non_finite_pixels = 0;
    for (size_t p = 0; p < st->pixels_total; ++p) {
        const float *v = out->rgb + 3 * p, *w = out->var + 3 * p;
        if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]) ||
            (done == replicates && (!isfinite(w[0]) || !isfinite(w[1]) || !isfinite(w[2]))))
            st->non_finite_pixels++;
    }
    st->variance_estimator = "replicates";
    rc = 0;
fail:
    acc_free(&acc);
    pn_image_free(&tmp);
    if (rc) pn_image_free(out);
    return rc;
}

int pn_render_probes_replicated(const pn_integrator *it, int replicates, pn_dist *d, const pn_probe *probes,
                                size_t n, int threads, bool quiet, double (*E)[3], double (*se)[3],
                                pn_render_stats *st, pn_error *err) {
    if (replicates <= 1) return probes_one(it, d, probes, n, threads, quiet, E, se, st, err);
    pn_integrator rep = *it;
    rep_acc acc = {0};
    int done = 0, rc = -1;
    if (acc_init(&acc, 3 * n, err)) return -1;
    for (int r = 0; r < replicates; ++r) {
        rep.s.seed = pn_replicate_seed(it->s.seed, r);
        pn_render_stats s;
        s.switched_points = st->switched_points;
        if (probes_one(&rep, d, probes, n, threads, quiet, E, se, &s, err)) goto fail;
        for (size_t i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c) acc_add(&acc, 3 * i + (size_t)c, r, E[i][c], isinf(se[i][c]));
        stats_add(st, &s, r);
        done = r + 1;
        if (stopped(&s)) break;
    }
    st->non_finite_pixels = 0;
    for (size_t i = 0; i < n; ++i) {
        bool bad = false;
        for (int c = 0; c < 3; ++c) {
            size_t j = 3 * i + (size_t)c;
            E[i][c] = acc.mean[j];
            se[i][c] = done == replicates ? sqrt(acc_var(&acc, j, done)) : INFINITY;
            bad = bad || !isfinite(E[i][c]) || !isfinite(se[i][c]);
        }
        st->non_finite_pixels += bad;
    }
    st->pixels_total = n;
    if (done < replicates) st->pixels_done = 0;
    st->variance_estimator = "replicates";
    rc = 0;
fail:
    acc_free(&acc);
    return rc;
}
