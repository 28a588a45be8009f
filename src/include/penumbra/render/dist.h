/* dist.h - the interface a command uses to share one run among several processes (ranks).
 *
 * The commands (render, reference) take a `pn_dist *`: NULL is the usual single process. The one
 * implementation is Open MPI's (src/mpi/, built into `penumbra-mpi` only when CMake finds MPI),
 * so nothing here names an MPI type and the default binaries neither link nor start MPI.
 *
 * A distributed run: every rank loads the same scene and checks in (agree: status and identity
 * strings, compared on rank 0); the items of the loop (tiles, probe blocks, reference points)
 * are handed out dynamically by rank 0 in guided chunks (claim); at the end every rank sends the
 * items it finished to rank 0 (finish), which alone writes the outputs. Every item's value is a
 * pure function of the item, so the gathered result is bit-identical to one process's.
 *
 * Every wait is bounded (timeout_s without a sign of life from a rank): a rank that dies,
 * hangs or fails is one line on rank 0 and a non-zero exit, never a hang. */
#ifndef PN_DIST_H
#define PN_DIST_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "penumbra/util/error.h"

typedef struct pn_dist pn_dist;

/* How finish() moves one item's values: pack writes item's bytes to buf and returns their count
 * (at most max_item_bytes); unpack reads them back on rank 0 and returns the count consumed. */
typedef struct pn_dist_items {
    size_t n;                    /* items of the loop */
    unsigned char *done;         /* done[i] = 1 for the items this rank finished; on rank 0,
                                    finish() also sets it for every item it received */
    size_t max_item_bytes;
    size_t (*pack)(void *ctx, size_t item, void *buf);
    size_t (*unpack)(void *ctx, size_t item, const void *buf);
    void *ctx;
} pn_dist_items;

typedef struct pn_dist_ops {
    /* Collective: every rank reports its status (0, or mine) and identity (a short string that
     * must be equal on all ranks: scene hash, sizes). 0 when all are 0 and equal. Otherwise -1:
     * on rank 0 err names the first failing rank ("rank 2: scenes/a.json: cannot open ..."), on
     * the others err holds the status and an empty message (rank 0 speaks for the run). */
    int (*agree)(pn_dist *d, const char *what, int status, const pn_error *mine, const char *identity,
                 pn_error *err);
    /* Collective: starts a shared loop over n items; chunks are at least min_chunk items;
     * workers = this rank's threads (processes), which weighs the guided chunk sizes; rank 0
     * hands out nothing more once stopped() (may be NULL) returns true. */
    int (*start)(pn_dist *d, size_t n, size_t min_chunk, int workers, bool (*stopped)(void), pn_error *err);
    /* Thread-safe: the next items [*lo, *hi) for this rank, at most max of them. 1: got some;
     * 0: none left (the loop is done, stopped or failed somewhere). */
    int (*claim)(pn_dist *d, size_t max, size_t *lo, size_t *hi);
    /* Collective: ends the loop. Every rank sends its status (mine when non-zero), `blob`
     * (blob_bytes of per-rank figures, gathered into blobs[rank * blob_bytes] on rank 0) and
     * its finished items (rank 0: unpacked into its arrays). 0 when every rank succeeded. */
    int (*finish)(pn_dist *d, int status, const pn_error *mine, const void *blob, size_t blob_bytes, void *blobs,
                  const pn_dist_items *items, pn_error *err);
} pn_dist_ops;

struct pn_dist {
    int rank, size;
    int default_threads; /* the CPUs of this node divided among its ranks */
    const pn_dist_ops *ops;
    void *impl;
    /* Rank 0, after finish(): what each rank did (for the metadata). */
    double *rank_seconds; /* wall seconds of each rank's part of the loop */
    int *rank_threads;
    uint64_t *rank_items;
    double gather_seconds; /* rank 0: receiving and unpacking the other ranks' items (not the
                              wait for them to finish) */
};

/* Status-preserving check point: with d == NULL returns rc; otherwise every rank's rc/err are
 * compared with agree() (identity may be NULL: ""). The usual call is
 * `if (pn_dist_check(d, "scene", rc, identity, err)) goto fail;` on every rank. */
int pn_dist_check(pn_dist *d, const char *what, int rc, const char *identity, pn_error *err);

/* The guided chunk rank 0 hands out: remaining / (2 x all workers), at least min_chunk, never
 * more than remaining. */
size_t pn_dist_guided_chunk(size_t remaining, size_t min_chunk, int all_workers);

/* The item handed out v-th of n: a fixed permutation of [0, n) (v a mod n, a coprime with n
 * near n / golden ratio) that spreads every run of consecutive v over the whole range, so that a
 * chunk of tiles or reference points costs about its share whatever the scene's layout of cheap
 * and costly regions (a penumbra band, a lit floor). */
size_t pn_dist_spread(size_t v, size_t n);

/* FNV-1a 64 of n bytes (identities of inputs that have no hash of their own). */
uint64_t pn_dist_hash(const void *p, size_t n);

/* {"ranks": N, "threads": [...], "rank_seconds": [...], "rank_items": [...], "gather_seconds": G}
 * for the metadata
 * (a jansson json_t *, as void * so that this header needs no jansson). */
void *pn_dist_json(const pn_dist *d);

#endif
