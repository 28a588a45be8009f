/* test_dist.c - the distributed loop's command side (src/render/dist.c, src/render/render_dist.c) without MPI:
 * two ranks simulated in one process by a fake pn_dist (rank 1 runs first and "sends" its packed
 * items; rank 0 then renders the rest and unpacks them) must give the single process's image
 * and probes bit for bit, with the whole run's counts. Deterministic: no statistics. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "penumbra/render/dist.h"
#include "penumbra/render/render_dist.h"

/* Item i belongs to rank (i / 3) % 2: chunks of 3, alternating. */
typedef struct fake {
    size_t n, next;
    unsigned char *sent;  /* rank 1's packed items: index, then bytes */
    size_t sent_bytes, sent_items;
    unsigned char blob[512];
} fake;

static fake shared;

static int f_agree(pn_dist *d, const char *what, int status, const pn_error *mine, const char *identity, pn_error *err) {
    (void)d, (void)what, (void)mine, (void)identity, (void)err;
    return status ? -1 : 0;
}

static int f_start(pn_dist *d, size_t n, size_t min_chunk, int workers, bool (*stopped)(void), pn_error *err) {
    (void)min_chunk, (void)workers, (void)stopped, (void)err, (void)d;
    shared.n = n, shared.next = 0;
    return 0;
}

/* Single-threaded use below (threads = 1), so no lock. */
static int f_claim(pn_dist *d, size_t max, size_t *lo, size_t *hi) {
    (void)max;
    while (shared.next < shared.n && (int)((shared.next / 3) % 2) != d->rank) ++shared.next;
    if (shared.next >= shared.n) return 0;
    *lo = shared.next++, *hi = *lo + 1;
    return 1;
}

static int f_finish(pn_dist *d, int status, const pn_error *mine, const void *blob, size_t blob_bytes, void *blobs,
                    const pn_dist_items *items, pn_error *err) {
    (void)mine, (void)err;
    assert_int_equal(status, 0);
    assert_true(blob_bytes <= sizeof shared.blob);
    if (d->rank == 1) {
        memcpy(shared.blob, blob, blob_bytes);
        shared.sent = malloc(items->n * (sizeof(size_t) + items->max_item_bytes) + 1);
        shared.sent_bytes = shared.sent_items = 0;
        for (size_t i = 0; i < items->n; ++i) {
            if (!items->done[i]) continue;
            memcpy(shared.sent + shared.sent_bytes, &i, sizeof i);
            shared.sent_bytes += sizeof i;
            size_t b = items->pack(items->ctx, i, shared.sent + shared.sent_bytes);
            assert_true(b <= items->max_item_bytes);
            shared.sent_bytes += b;
            ++shared.sent_items;
        }
        return 0;
    }
    memcpy(blobs, blob, blob_bytes);
    memcpy((char *)blobs + blob_bytes, shared.blob, blob_bytes);
    size_t off = 0;
    for (size_t k = 0; k < shared.sent_items; ++k) {
        size_t i;
        memcpy(&i, shared.sent + off, sizeof i);
        off += sizeof i;
        assert_false(items->done[i]); /* no item twice */
        off += items->unpack(items->ctx, i, shared.sent + off);
        items->done[i] = 1;
    }
    assert_int_equal(off, shared.sent_bytes);
    free(shared.sent);
    shared.sent = NULL;
    return 0;
}

static const pn_dist_ops fake_ops = {f_agree, f_start, f_claim, f_finish};

/* The two simulated ranks, sharing rank 0's metadata arrays. */
typedef struct ranks {
    double secs[2];
    int threads[2];
    uint64_t items[2];
    pn_dist d[2];
} ranks;

static void make_ranks(ranks *r) {
    memset(r, 0, sizeof *r);
    for (int k = 0; k < 2; ++k) {
        pn_dist *d = &r->d[k];
        d->rank = k, d->size = 2, d->default_threads = 1, d->ops = &fake_ops;
        d->rank_seconds = r->secs, d->rank_threads = r->threads, d->rank_items = r->items;
    }
}

typedef struct setup {
    pn_scene s;
    pn_world *w;
    pn_integrator it;
} setup;

static void load(setup *u, int width, int height, int spp) {
    pn_error err = {0};
    assert_int_equal(pn_scene_load(PN_SOURCE_DIR "/scenes/two_lights.json", &u->s, &err), 0);
    u->s.film.width = width, u->s.film.height = height, u->s.render.spp = spp;
    assert_int_equal(pn_world_build(&u->s, &u->w, &err), 0);
    assert_int_equal(pn_integrator_init(&u->it, &u->s, u->w, &u->s.render, PN_DISK_POLAR, PN_TRI_CONDITIONAL, &err), 0);
}

static void unload(setup *u) {
    pn_integrator_free(&u->it);
    pn_world_free(u->w);
    pn_scene_free(&u->s);
}

/* Films whose edge tiles are partial (37 x 29) or whole (48 x 32), both pixel paths. */
static void test_image_two_ranks(void **st) {
    (void)st;
    const int w[2] = {37, 48}, h[2] = {29, 32}, spp[2] = {1, 3};
    for (int v = 0; v < 4; ++v) {
        setup u;
        load(&u, w[v % 2], h[v % 2], spp[v / 2]);
        pn_error err = {0};
        pn_image one, r1 = {0}, r0 = {0};
        pn_render_stats s1, sr1, sr0;
        assert_int_equal(pn_render_image(&u.it, 1, true, &one, &s1, &err), 0);
        ranks rk;
        make_ranks(&rk);
        assert_int_equal(pn_render_image_dist(&rk.d[1], &u.it, 1, true, &r1, &sr1, &err), 0);
        assert_int_equal(pn_render_image_dist(&rk.d[0], &u.it, 1, true, &r0, &sr0, &err), 0);
        size_t bytes = pn_image_plane_floats(&one) * sizeof(float);
        assert_memory_equal(one.rgb, r0.rgb, bytes);
        assert_memory_equal(one.var, r0.var, bytes);
        /* The whole run's counts on rank 0, each rank's share in the metadata arrays. */
        assert_int_equal(sr0.eye_rays, s1.eye_rays);
        assert_int_equal(sr0.shadow_rays, s1.shadow_rays);
        assert_int_equal(sr0.items_done, s1.items_total);
        assert_int_equal(sr0.pixels_done, s1.pixels_total);
        assert_true(rk.items[0] > 0 && rk.items[1] > 0);
        assert_int_equal(rk.items[0] + rk.items[1], s1.items_total);
        pn_image_free(&one);
        pn_image_free(&r1);
        pn_image_free(&r0);
        unload(&u);
    }
}

static void test_probes_two_ranks(void **st) {
    (void)st;
    setup u;
    load(&u, 8, 8, 2);
    size_t n = 7 * PN_RENDER_PROBE_BLOCK + 5;
    pn_probe *pr = calloc(n, sizeof *pr);
    for (size_t i = 0; i < n; ++i)
        pr[i].p = pn_v3(-1.9 + 3.8 * (double)(i % 31) / 30.0, -1.9 + 3.8 * (double)(i / 31) / 20.0, 0), pr[i].n = pn_v3(0, 0, 1);
    double(*E)[3] = calloc(n, sizeof *E), (*se)[3] = calloc(n, sizeof *se);
    double(*E0)[3] = calloc(n, sizeof *E0), (*se0)[3] = calloc(n, sizeof *se0);
    double(*E1)[3] = calloc(n, sizeof *E1), (*se1)[3] = calloc(n, sizeof *se1);
    pn_error err = {0};
    pn_render_stats s1, sr;
    assert_int_equal(pn_render_probes(&u.it, pr, n, 1, true, E, se, &s1, &err), 0);
    ranks rk;
    make_ranks(&rk);
    assert_int_equal(pn_render_probes_dist(&rk.d[1], &u.it, pr, n, 1, true, E1, se1, &sr, &err), 0);
    assert_int_equal(pn_render_probes_dist(&rk.d[0], &u.it, pr, n, 1, true, E0, se0, &sr, &err), 0);
    assert_memory_equal(E, E0, n * sizeof *E);
    assert_memory_equal(se, se0, n * sizeof *se);
    assert_int_equal(sr.shadow_rays, s1.shadow_rays);
    assert_int_equal(sr.pixels_done, n);
    free(pr), free(E), free(se), free(E0), free(se0), free(E1), free(se1);
    unload(&u);
}

/* Guided chunks: never more than what remains, at least min_chunk while that much remains,
 * shrinking, and a loop of them covers every item once; the hand-out order's permutation. */
static void test_guided_chunks(void **st) {
    (void)st;
    const size_t ns[] = {1, 7, 1000, 16384, 1 << 20};
    for (size_t k = 0; k < sizeof ns / sizeof ns[0]; ++k)
        for (int workers = 1; workers <= 64; workers *= 4)
            for (size_t m = 1; m <= 64; m *= 8) {
                size_t left = ns[k], last = SIZE_MAX, chunks = 0;
                while (left > 0) {
                    size_t c = pn_dist_guided_chunk(left, m, workers);
                    assert_true(c >= 1 && c <= left && c <= last);
                    assert_true(c >= (m < left ? m : left));
                    left -= c, last = c, ++chunks;
                }
                assert_true(chunks <= ns[k]);
            }
    /* The hand-out order is a permutation of the items. */
    const size_t sizes[] = {1, 2, 3, 10, 64, 1000, 4096, 16384, 99991};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; ++k) {
        size_t n = sizes[k];
        unsigned char *seen = calloc(n, 1);
        for (size_t v = 0; v < n; ++v) {
            size_t i = pn_dist_spread(v, n);
            assert_true(i < n && !seen[i]);
            seen[i] = 1;
        }
        free(seen);
    }
    pn_error err = {0};
    assert_int_equal(pn_dist_check(NULL, "x", -1, NULL, &err), -1); /* one process: rc through */
    assert_int_equal(pn_dist_check(NULL, "x", 0, NULL, &err), 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_image_two_ranks),
        cmocka_unit_test(test_probes_two_ranks),
        cmocka_unit_test(test_guided_chunks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
