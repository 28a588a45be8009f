/* render_dist.h - a render's image or probes shared among the ranks of a distributed run
 * (dist.h): each rank renders the tiles (probe blocks) rank 0 hands it, rank 0 gathers them. */
#ifndef PN_RENDER_DIST_H
#define PN_RENDER_DIST_H

#include "penumbra/render/dist.h"
#include "penumbra/render/render.h"

/* As pn_render_image / pn_render_probes, called on every rank. On rank 0, out (E, se) and *st
 * are the whole run's when it returns 0 (st: sums over the ranks; wall_s: rank 0's whole loop);
 * on the others, their own part. Fails on every rank when any rank failed. */
int pn_render_image_dist(pn_dist *d, const pn_integrator *it, int threads, bool quiet, pn_image *out,
                         pn_render_stats *st, pn_error *err);
int pn_render_probes_dist(pn_dist *d, const pn_integrator *it, const pn_probe *probes, size_t n, int threads,
                          bool quiet, double (*E)[3], double (*se)[3], pn_render_stats *st, pn_error *err);

#endif
