/* ref_dist.c - pn_par_run over the chunks a distributed run hands this rank (ref_dist.h). */
#define _GNU_SOURCE
#include "ref_dist.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define REF_MIN_CHUNK 64 /* pn_par_run's own chunk: a fork per chunk pays for itself */

/* A chunk [lo, hi) of the hand-out order: item k of it is point pn_dist_spread(lo + k, n). */
typedef struct sub {
    pn_par_item_fn fn;
    void *ctx;
    size_t lo, n;
} sub;

static int sub_item(void *c, size_t item, double *out, pn_ref_work *w, pn_error *err) {
    const sub *s = c;
    return s->fn(s->ctx, pn_dist_spread(s->lo + item, s->n), out, w, err);
}

typedef struct rank_figures {
    double wall_s, cpu_s;
    pn_ref_stats stats;
    uint64_t items;
    int32_t procs, pad;
} rank_figures;

typedef struct values {
    double *out;
    size_t stride;
} values;

static size_t pack(void *ctx, size_t item, void *buf) {
    const values *v = ctx;
    memcpy(buf, v->out + item * v->stride, v->stride * sizeof(double));
    return v->stride * sizeof(double);
}

static size_t unpack(void *ctx, size_t item, const void *buf) {
    const values *v = ctx;
    memcpy(v->out + item * v->stride, buf, v->stride * sizeof(double));
    return v->stride * sizeof(double);
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int pn_par_run_dist(pn_dist *d, size_t n, size_t stride, int procs, const char *label, pn_par_item_fn fn, void *ctx,
                    double *out, pn_par_report *report, pn_error *err) {
    memset(report, 0, sizeof *report);
    double t0 = now_s();
    if (d->ops->start(d, n, REF_MIN_CHUNK, procs, NULL, err)) return -1;
    unsigned char *done = calloc(n ? n : 1, 1);
    int rc = done ? 0 : pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory");
    rank_figures mine;
    memset(&mine, 0, sizeof mine);
    size_t lo, hi;
    double *chunk = NULL;
    while (!rc && d->ops->claim(d, SIZE_MAX, &lo, &hi) == 1) {
        sub s = {fn, ctx, lo, n};
        pn_par_report r;
        free(chunk);
        if (!(chunk = malloc((hi - lo) * stride * sizeof *chunk))) {
            rc = pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory");
            break;
        }
        rc = pn_par_run(hi - lo, stride, procs, true, label, sub_item, &s, chunk, &r, err);
        if (rc) break;
        for (size_t k = 0; k < hi - lo; ++k) {
            size_t i = pn_dist_spread(lo + k, n);
            memcpy(out + i * stride, chunk + k * stride, stride * sizeof *chunk);
            done[i] = 1;
        }
        mine.cpu_s += r.cpu_s;
        mine.stats.points += r.stats.points, mine.stats.closed += r.stats.closed;
        mine.stats.umbra += r.stats.umbra, mine.stats.boolean += r.stats.boolean;
        mine.items += hi - lo;
    }
    free(chunk);
    mine.wall_s = now_s() - t0, mine.procs = procs;
    rank_figures *all = d->rank == 0 ? calloc((size_t)d->size, sizeof *all) : NULL;
    if (d->rank == 0 && !all && !rc) rc = pn_error_set(err, PN_EXIT_RUNTIME, "reference: out of memory");
    values v = {out, stride};
    pn_dist_items items = {n, done, stride * sizeof(double), pack, unpack, &v};
    pn_error ferr;
    pn_error_clear(&ferr);
    int frc = d->ops->finish(d, rc, err, &mine, sizeof mine, all, &items, &ferr);
    free(done);
    if (frc) {
        free(all);
        *err = ferr;
        return -1;
    }
    if (d->rank == 0) {
        for (int r = 0; r < d->size; ++r) {
            const rank_figures *f = &all[r];
            report->cpu_s += f->cpu_s;
            report->stats.points += f->stats.points, report->stats.closed += f->stats.closed;
            report->stats.umbra += f->stats.umbra, report->stats.boolean += f->stats.boolean;
            d->rank_seconds[r] = f->wall_s, d->rank_threads[r] = f->procs, d->rank_items[r] = f->items;
        }
        free(all);
    }
    report->wall_s = now_s() - t0;
    return 0;
}
