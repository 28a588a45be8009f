/* ref_parallel.h - the reference's parallel loop: forked worker processes over shared memory.
 *
 * Processes rather than threads because the thread safety of CGAL's lazy exact kernel (shared
 * reference-counted DAG nodes, static caches in the arrangement traits) is not established
 * (docs/reference.md); forked workers share nothing but an anonymous shared mapping holding the
 * results, a work counter and the first error. Every item is computed independently from the
 * same inputs, so the output is bit-identical for any number of processes. */
#ifndef PN_REF_PARALLEL_H
#define PN_REF_PARALLEL_H

#include <stdbool.h>
#include <stddef.h>

#include "penumbra/util/error.h"
#include "ref_scene.h"

/* Computes one item: writes `stride` doubles to out. Returns 0, or -1 with err set. */
typedef int (*pn_par_item_fn)(void *ctx, size_t item, double *out, pn_ref_work *work, pn_error *err);

typedef struct pn_par_report {
    double wall_s, cpu_s; /* elapsed, and CPU of all workers */
    pn_ref_stats stats;   /* summed over workers */
} pn_par_report;

/* Runs fn over items [0, n) on `procs` processes (1: in this process, no fork), writing item i to
 * out[i * stride ...]. Draws a progress bar labelled `label` unless quiet (or stderr is not a
 * terminal). The first error of any worker stops the run and is returned. */
int pn_par_run(size_t n, size_t stride, int procs, bool quiet, const char *label, pn_par_item_fn fn, void *ctx,
               double *out, pn_par_report *report, pn_error *err);

#endif
