/* dist.c - the helpers of dist.h shared by every distributed command (no MPI here). */
#include "penumbra/render/dist.h"

#include <jansson.h>

int pn_dist_check(pn_dist *d, const char *what, int rc, const char *identity, pn_error *err) {
    if (!d) return rc;
    pn_error mine = *err;
    if (rc == 0) pn_error_clear(&mine);
    else if (!mine.status) mine.status = PN_EXIT_RUNTIME;
    pn_error all;
    pn_error_clear(&all);
    if (d->ops->agree(d, what, rc ? mine.status : 0, &mine, identity ? identity : "", &all) == 0) return 0;
    *err = all;
    return -1;
}

uint64_t pn_dist_hash(const void *p, size_t n) {
    const unsigned char *c = p;
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
    return h;
}

static size_t gcd(size_t a, size_t b) {
    while (b) {
        size_t t = a % b;
        a = b, b = t;
    }
    return a;
}

size_t pn_dist_spread(size_t v, size_t n) {
    if (n < 3) return v;
    size_t a = (size_t)((double)n * 0.6180339887498949);
    while (gcd(a, n) != 1) ++a; /* a few steps at most: a coprime step exists near any a */
    return (size_t)((unsigned __int128)v * a % n);
}

size_t pn_dist_guided_chunk(size_t remaining, size_t min_chunk, int all_workers) {
    if (min_chunk < 1) min_chunk = 1;
    size_t w = all_workers > 0 ? (size_t)all_workers : 1;
    size_t c = remaining / (2 * w);
    if (c < min_chunk) c = min_chunk;
    return c < remaining ? c : remaining;
}

void *pn_dist_json(const pn_dist *d) {
    json_t *threads = json_array(), *secs = json_array(), *items = json_array();
    for (int r = 0; r < d->size; ++r) {
        json_array_append_new(threads, json_integer(d->rank_threads ? d->rank_threads[r] : 0));
        json_array_append_new(secs, json_real(d->rank_seconds ? d->rank_seconds[r] : 0.0));
        json_array_append_new(items, json_integer(d->rank_items ? (json_int_t)d->rank_items[r] : 0));
    }
    return json_pack("{s:s, s:i, s:o, s:o, s:o, s:f}", "transport", "mpi", "ranks", d->size, "threads", threads,
                     "rank_seconds", secs, "rank_items", items, "gather_seconds", d->gather_seconds);
}
