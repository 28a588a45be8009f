/* replicates.h - calibrated variance for every pattern: K independently randomised copies of a
 * render, and the variance of their mean.
 *
 * The variance layer of one render is the spread of its samples (render.h): exact for the
 * independent pattern, but for stratified, grid, Halton and Sobol patterns it is the variance
 * an independent pattern would have, 10-100x the real one. A replicated render draws the whole
 * pattern K times with K derived seeds (each a fresh randomisation: Cranley-Patterson shift,
 * jitter, Owen scramble) and returns the mean of the K estimates with the variance of that
 * mean, s^2 / K over the K replicate values of each pixel (probe): an unbiased estimate for
 * every pattern, at the cost of K patterns of M samples instead of one of K x M (docs/sampling.md
 * gives the efficiency lost). With a fixed pattern each replicate has its own shared pattern:
 * each pixel's variance is calibrated, but pixels remain correlated within a replicate.
 *
 * The replicates' seeds are a pure function of (seed, r), so the output is deterministic for a
 * seed, whatever the thread count. K = 1 is exactly the plain render. */
#ifndef PN_REPLICATES_H
#define PN_REPLICATES_H

#include <stdbool.h>
#include <stdint.h>

#include "penumbra/render/dist.h"
#include "penumbra/render/render.h"

#define PN_MAX_REPLICATES 4096

/* The seed of replicate r (0-based) of a render with seed `seed` and K >= 2 replicates. */
uint64_t pn_replicate_seed(uint64_t seed, int r);

/* pn_render_image with `replicates` >= 1 copies (see above); with d not NULL each replicate is
 * one distributed render (render_dist.h) and the result is rank 0's (the other ranks return 0
 * with *out empty). st sums the replicates' work and times; st->variance_estimator is
 * "replicates" for K >= 2. A stop request ends the run after the replicate in progress (its
 * unfinished tiles have variance +inf, as in render.h). */
int pn_render_image_replicated(const pn_integrator *it, int replicates, pn_dist *d, int threads, bool quiet,
                               pn_image *out, pn_render_stats *st, pn_error *err);
/* pn_render_probes with `replicates` >= 1 copies (d as above); se is the standard error of the
 * mean of the replicates. */
int pn_render_probes_replicated(const pn_integrator *it, int replicates, pn_dist *d, const pn_probe *probes,
                                size_t n, int threads, bool quiet, double (*E)[3], double (*se)[3],
                                pn_render_stats *st, pn_error *err);

#endif
