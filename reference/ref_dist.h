/* ref_dist.h - the reference's parallel loop shared among the ranks of a distributed run
 * (dist.h): each rank runs pn_par_run over the chunks rank 0 hands it, rank 0 gathers. */
#ifndef PN_REF_DIST_H
#define PN_REF_DIST_H

#include "penumbra/render/dist.h"
#include "ref_parallel.h"

/* As pn_par_run, on every rank: on rank 0, out and *report are the whole run's (report: the
 * ranks' CPU and counters summed, rank 0's wall time of the whole loop). */
int pn_par_run_dist(pn_dist *d, size_t n, size_t stride, int procs, const char *label, pn_par_item_fn fn, void *ctx,
                    double *out, pn_par_report *report, pn_error *err);

#endif
