/* dist_mpi.c - dist.h over Open MPI: rank 0's dispenser of guided chunks, the check-ins, the
 * gather, and the liveness watch that bounds every wait.
 *
 * Threads: every MPI call is made under one mutex (MPI_THREAD_SERIALIZED); during a loop each
 * rank runs an agent thread beside its workers. Rank 0's agent answers chunk requests, sends a
 * heartbeat to every rank each second and ends the run (one line, MPI_Abort) when a rank has
 * given no sign of life for timeout_s; the other ranks' agents send heartbeats and watch rank
 * 0's. Waits poll (MPI_Test + a short sleep): Open MPI's blocking calls spin a core. */
#define _GNU_SOURCE
#include "dist_mpi.h"

#include <mpi.h>
#include <pthread.h>
#include <sched.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "penumbra/util/atomic_file.h"
#include "penumbra/cli/cli.h"

enum { TAG_REQ = 11, TAG_CHUNK, TAG_BEAT, TAG_DONE, TAG_DATA, TAG_VERDICT };

#define POLL_NS 200000L    /* 0.2 ms between polls: ~0.1 % of a core, well under a tile's time */
#define BEAT_S 1.0         /* heartbeat period */
/* What a heartbeat carries (nothing): static, as the sends are freed, never waited for. */
static const uint64_t beat_word = 0;
#define IDENTITY_MAX 256

typedef struct mpi_impl {
    double timeout_s;
    bool static_split; /* block b of min_chunk items is rank b % size's: no hand-out (measured in
                          docs/scaling.md against the dynamic default) */
    atomic_size_t static_k;
    const char *cmd; /* for messages: "render", "reference" */
    pthread_mutex_t mpi; /* every MPI call */
    /* The loop (start .. finish). */
    size_t n, min_chunk;
    int all_workers;
    bool (*stopped)(void);
    pthread_t agent;
    bool agent_running;
    atomic_bool agent_quit;
    double *last_seen; /* rank 0: when each rank was last heard of; others: [0] = rank 0 */
    atomic_bool *finished; /* rank 0: the rank has sent its items */
    /* rank 0: the dispenser */
    pthread_mutex_t disp;
    size_t next;
    bool closing; /* rank 0 failed or was stopped: no more chunks */
    /* other ranks: the chunk being handed out to the workers, and the request for the next
     * one, sent ahead while the last items of this one run (it hides the round trip) */
    pthread_mutex_t claim;
    size_t cur_lo, cur_hi;
    bool exhausted, pending;
    int workers;
    MPI_Request pend[2];
    uint64_t want, got[2];
} mpi_impl;

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void nap_ns(long ns) {
    struct timespec ts = {0, ns};
    nanosleep(&ts, NULL);
}

static void nap(void) { nap_ns(POLL_NS); }

static mpi_impl *impl(pn_dist *d) { return d->impl; }

/* Ends the whole run at once: the line, this rank's temp files, every process. */
static _Noreturn void fatal(pn_dist *d, const char *fmt, ...) PN_PRINTF(2, 3);
static _Noreturn void fatal(pn_dist *d, const char *fmt, ...) {
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (d->rank == 0) fprintf(stderr, "penumbra %s: %s\n", impl(d)->cmd, msg);
    else fprintf(stderr, "penumbra %s (rank %d): %s\n", impl(d)->cmd, d->rank, msg);
    pn_atomic_unlink_all_live();
    MPI_Abort(MPI_COMM_WORLD, PN_EXIT_RUNTIME);
    _exit(PN_EXIT_RUNTIME);
}

/* Polls req until done. Without an agent (check-ins), gives up after timeout_s of waiting;
 * with one, the agent watches the peers and this waits as long as they live. spin: no nap
 * between the polls (only a yield) - for the gather's bulk transfers, which Open MPI moves
 * only inside MPI calls. */
static void wait_req_ex(pn_dist *d, MPI_Request *req, const char *what, bool spin) {
    mpi_impl *m = impl(d);
    double t0 = now_s();
    for (;;) {
        int done = 0;
        pthread_mutex_lock(&m->mpi);
        MPI_Test(req, &done, MPI_STATUS_IGNORE);
        pthread_mutex_unlock(&m->mpi);
        if (done) return;
        if (!m->agent_running && now_s() - t0 > m->timeout_s)
            fatal(d, "%s: no answer within %.0f s (a rank is hung, stopped or lost; --mpi-timeout)", what, m->timeout_s);
        if (spin) sched_yield();
        else nap();
    }
}

static void wait_req(pn_dist *d, MPI_Request *req, MPI_Status *status, const char *what) {
    (void)status;
    wait_req_ex(d, req, what, false);
}

/* ---- check-ins ------------------------------------------------------------------------------- */

typedef struct checkin {
    int32_t status;
    char msg[sizeof(((pn_error *)0)->msg)];
    char identity[IDENTITY_MAX];
} checkin;

static int agree(pn_dist *d, const char *what, int status, const pn_error *mine, const char *identity, pn_error *err) {
    mpi_impl *m = impl(d);
    checkin me;
    memset(&me, 0, sizeof me);
    me.status = status;
    if (status) snprintf(me.msg, sizeof me.msg, "%s", mine->msg);
    snprintf(me.identity, sizeof me.identity, "%s", identity);
    checkin *all = d->rank == 0 ? calloc((size_t)d->size, sizeof *all) : NULL;
    if (d->rank == 0 && !all) fatal(d, "out of memory");
    MPI_Request req;
    char where[128];
    snprintf(where, sizeof where, "checking in (%s)", what);
    pthread_mutex_lock(&m->mpi);
    MPI_Igather(&me, (int)sizeof me, MPI_BYTE, all, (int)sizeof me, MPI_BYTE, 0, MPI_COMM_WORLD, &req);
    pthread_mutex_unlock(&m->mpi);
    wait_req(d, &req, NULL, where);
    /* Rank 0's verdict: the first failing rank, else the first rank that differs from rank 0. */
    struct { int32_t status; char msg[sizeof me.msg]; } v;
    memset(&v, 0, sizeof v);
    if (d->rank == 0) {
        for (int r = 0; r < d->size && !v.status; ++r)
            if (all[r].status) {
                v.status = all[r].status;
                snprintf(v.msg, sizeof v.msg, "rank %d: %s", r, all[r].msg);
            }
        for (int r = 1; r < d->size && !v.status; ++r)
            if (strcmp(all[r].identity, all[0].identity) != 0) {
                v.status = PN_EXIT_BAD_INPUT;
                snprintf(v.msg, sizeof v.msg, "rank %d differs from rank 0 in %s: '%.200s' vs '%.200s'", r, what,
                         all[r].identity, all[0].identity);
            }
        free(all);
    }
    pthread_mutex_lock(&m->mpi);
    MPI_Ibcast(&v, (int)sizeof v, MPI_BYTE, 0, MPI_COMM_WORLD, &req);
    pthread_mutex_unlock(&m->mpi);
    wait_req(d, &req, NULL, where);
    if (!v.status) return 0;
    err->status = v.status;
    snprintf(err->msg, sizeof err->msg, "%s", d->rank == 0 ? v.msg : "");
    return -1;
}

/* ---- the loop -------------------------------------------------------------------------------- */

/* Rank 0: the next chunk of at most max items for a rank with the guided size; lo == hi: none. */
static void dispense(mpi_impl *m, size_t max, size_t *lo, size_t *hi) {
    pthread_mutex_lock(&m->disp);
    if (m->stopped && m->stopped()) m->closing = true;
    size_t left = m->closing || m->next >= m->n ? 0 : m->n - m->next;
    size_t c = left ? pn_dist_guided_chunk(left, m->min_chunk, m->all_workers) : 0;
    if (c > max) c = max;
    *lo = m->next, *hi = m->next + c;
    m->next += c;
    pthread_mutex_unlock(&m->disp);
}

static void root_agent(pn_dist *d) {
    mpi_impl *m = impl(d);
    uint64_t dummy = 0, reply[2 * 64];
    double last_beat = 0;
    int idle = 0; /* polls since the last request: the nap grows from 50 us to 0.8 ms */
    while (!atomic_load(&m->agent_quit)) {
        bool busy = false;
        for (;;) { /* every pending request */
            int flag = 0;
            MPI_Status st;
            pthread_mutex_lock(&m->mpi);
            MPI_Iprobe(MPI_ANY_SOURCE, TAG_REQ, MPI_COMM_WORLD, &flag, &st);
            if (flag) {
                uint64_t want;
                MPI_Recv(&want, 1, MPI_UINT64_T, st.MPI_SOURCE, TAG_REQ, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
                size_t lo, hi;
                dispense(m, (size_t)want, &lo, &hi);
                uint64_t *r = &reply[2 * (st.MPI_SOURCE % 64)];
                r[0] = lo, r[1] = hi;
                /* 16 bytes go eagerly: this returns at once. */
                MPI_Send(r, 2, MPI_UINT64_T, st.MPI_SOURCE, TAG_CHUNK, MPI_COMM_WORLD);
                m->last_seen[st.MPI_SOURCE] = now_s();
                busy = true;
            }
            pthread_mutex_unlock(&m->mpi);
            if (!flag) break;
        }
        for (;;) {
            int flag = 0;
            MPI_Status st;
            pthread_mutex_lock(&m->mpi);
            MPI_Iprobe(MPI_ANY_SOURCE, TAG_BEAT, MPI_COMM_WORLD, &flag, &st);
            if (flag) {
                MPI_Recv(&dummy, 1, MPI_UINT64_T, st.MPI_SOURCE, TAG_BEAT, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
                m->last_seen[st.MPI_SOURCE] = now_s();
            }
            pthread_mutex_unlock(&m->mpi);
            if (!flag) break;
        }
        double t = now_s();
        if (t - last_beat >= BEAT_S) {
            last_beat = t;
            pthread_mutex_lock(&m->mpi);
            for (int r = 1; r < d->size; ++r) {
                MPI_Request q;
                MPI_Isend(&beat_word, 1, MPI_UINT64_T, r, TAG_BEAT, MPI_COMM_WORLD, &q);
                MPI_Request_free(&q);
            }
            pthread_mutex_unlock(&m->mpi);
            for (int r = 1; r < d->size; ++r)
                if (!atomic_load(&m->finished[r]) && t - m->last_seen[r] > m->timeout_s)
                    fatal(d, "rank %d gave no sign of life for %.0f s (hung, stopped or lost; --mpi-timeout): "
                             "run abandoned, no output written", r, t - m->last_seen[r]);
        }
        idle = busy ? 0 : idle + 1;
        nap_ns(50000L << (idle < 4 ? idle : 4));
    }
}

static void other_agent(pn_dist *d) {
    mpi_impl *m = impl(d);
    uint64_t in = 0;
    double last_beat = 0;
    while (!atomic_load(&m->agent_quit)) {
        double t = now_s();
        pthread_mutex_lock(&m->mpi);
        for (;;) {
            int flag = 0;
            MPI_Iprobe(0, TAG_BEAT, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
            if (!flag) break;
            MPI_Recv(&in, 1, MPI_UINT64_T, 0, TAG_BEAT, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            m->last_seen[0] = t;
        }
        if (t - last_beat >= BEAT_S) {
            MPI_Request q;
            MPI_Isend(&beat_word, 1, MPI_UINT64_T, 0, TAG_BEAT, MPI_COMM_WORLD, &q);
            MPI_Request_free(&q);
            last_beat = t;
        }
        pthread_mutex_unlock(&m->mpi);
        if (t - m->last_seen[0] > m->timeout_s)
            fatal(d, "rank 0 gave no sign of life for %.0f s (hung, stopped or lost; --mpi-timeout)", t - m->last_seen[0]);
        for (int i = 0; i < 5 && !atomic_load(&m->agent_quit); ++i) nap();
    }
}

static void *agent_main(void *arg) {
    pn_dist *d = arg;
    if (d->rank == 0) root_agent(d);
    else other_agent(d);
    return NULL;
}

static int start(pn_dist *d, size_t n, size_t min_chunk, int workers, bool (*stopped)(void), pn_error *err) {
    mpi_impl *m = impl(d);
    m->n = n, m->min_chunk = min_chunk ? min_chunk : 1, m->stopped = stopped;
    m->next = 0, m->closing = false;
    m->cur_lo = m->cur_hi = 0, m->exhausted = false, m->pending = false, m->workers = workers > 0 ? workers : 1;
    atomic_store(&m->static_k, 0);
    int32_t w = workers > 0 ? workers : 1, *all = calloc((size_t)d->size, sizeof *all);
    if (!all) return pn_error_set(err, PN_EXIT_RUNTIME, "out of memory");
    MPI_Request req;
    pthread_mutex_lock(&m->mpi);
    MPI_Iallgather(&w, 1, MPI_INT32_T, all, 1, MPI_INT32_T, MPI_COMM_WORLD, &req);
    pthread_mutex_unlock(&m->mpi);
    wait_req(d, &req, NULL, "starting the loop");
    m->all_workers = 0;
    for (int r = 0; r < d->size; ++r) m->all_workers += all[r];
    free(all);
    double t = now_s();
    for (int r = 0; r < d->size; ++r) m->last_seen[r] = t, atomic_store(&m->finished[r], false);
    atomic_store(&m->agent_quit, false);
    if (pthread_create(&m->agent, NULL, agent_main, d) != 0) fatal(d, "cannot start the agent thread");
    m->agent_running = true;
    return 0;
}

/* Other ranks, under the claim mutex: sends the request for the next chunk (answered into got). */
static void request_chunk(mpi_impl *m) {
    m->want = SIZE_MAX;
    pthread_mutex_lock(&m->mpi);
    MPI_Irecv(m->got, 2, MPI_UINT64_T, 0, TAG_CHUNK, MPI_COMM_WORLD, &m->pend[1]);
    MPI_Isend(&m->want, 1, MPI_UINT64_T, 0, TAG_REQ, MPI_COMM_WORLD, &m->pend[0]);
    pthread_mutex_unlock(&m->mpi);
    m->pending = true;
}

static int claim(pn_dist *d, size_t max, size_t *lo, size_t *hi) {
    mpi_impl *m = impl(d);
    if (max < 1) max = 1;
    if (m->static_split) {
        size_t b = (size_t)d->rank + atomic_fetch_add(&m->static_k, 1) * (size_t)d->size;
        if (b >= (m->n + m->min_chunk - 1) / m->min_chunk) return 0;
        *lo = b * m->min_chunk;
        *hi = *lo + m->min_chunk < m->n ? *lo + m->min_chunk : m->n;
        return 1;
    }
    if (d->rank == 0) {
        dispense(m, max, lo, hi);
        return *hi > *lo;
    }
    pthread_mutex_lock(&m->claim);
    if (m->cur_lo >= m->cur_hi && !m->exhausted) {
        /* The next chunk from rank 0 (the guided size: the pieces of it are handed out below). */
        if (!m->pending) request_chunk(m);
        wait_req(d, &m->pend[0], NULL, "asking rank 0 for work");
        wait_req(d, &m->pend[1], NULL, "asking rank 0 for work");
        m->pending = false;
        m->cur_lo = (size_t)m->got[0], m->cur_hi = (size_t)m->got[1];
        if (m->cur_lo >= m->cur_hi) m->exhausted = true;
    }
    int rc = 0;
    if (m->cur_lo < m->cur_hi) {
        *lo = m->cur_lo;
        *hi = m->cur_hi - m->cur_lo > max ? m->cur_lo + max : m->cur_hi;
        m->cur_lo = *hi;
        rc = 1;
        /* The last pieces of the chunk are out: ask for the next one now. Not for a caller that
         * takes whole chunks (the reference): that would reserve a second chunk a whole chunk
         * early (measured: 2 ranks ended 2.3 s apart on a 6.6 s reference). */
        if (!m->pending && max != SIZE_MAX && m->cur_hi - m->cur_lo <= (size_t)m->workers) request_chunk(m);
    }
    pthread_mutex_unlock(&m->claim);
    return rc;
}

/* The DONE header each rank sends rank 0, then its items (indices, then packed values). */
typedef struct done_header {
    int32_t status, pad;
    uint64_t nitems, data_bytes;
    char msg[sizeof(((pn_error *)0)->msg)];
} done_header;

static void stop_agent(mpi_impl *m) {
    if (!m->agent_running) return;
    atomic_store(&m->agent_quit, true);
    pthread_join(m->agent, NULL);
    m->agent_running = false;
}

static int finish_other(pn_dist *d, int status, const pn_error *mine, const void *blob, size_t blob_bytes,
                        const pn_dist_items *items, pn_error *err) {
    mpi_impl *m = impl(d);
    if (m->pending) { /* a request sent ahead by a rank that stopped early: its chunk is dropped */
        wait_req(d, &m->pend[0], NULL, "asking rank 0 for work");
        wait_req(d, &m->pend[1], NULL, "asking rank 0 for work");
        m->pending = false;
    }
    size_t k = 0;
    for (size_t i = 0; i < items->n && !status; ++i) k += items->done[i] != 0;
    size_t cap = blob_bytes + k * (sizeof(uint64_t) + items->max_item_bytes);
    char *buf = malloc(cap ? cap : 1);
    done_header h;
    memset(&h, 0, sizeof h);
    if (!buf && !status) status = PN_EXIT_RUNTIME, snprintf(h.msg, sizeof h.msg, "out of memory for the gather");
    size_t off = 0;
    if (!status) {
        memcpy(buf, blob, blob_bytes);
        off = blob_bytes;
        uint64_t *idx = (uint64_t *)(buf + off);
        size_t j = 0;
        for (size_t i = 0; i < items->n; ++i)
            if (items->done[i]) idx[j++] = i;
        off += k * sizeof(uint64_t);
        for (size_t i = 0; i < items->n; ++i)
            if (items->done[i]) off += items->pack(items->ctx, i, buf + off);
        h.nitems = k;
    } else if (!h.msg[0]) {
        snprintf(h.msg, sizeof h.msg, "%s", mine && mine->msg[0] ? mine->msg : "failed");
    }
    h.status = status, h.data_bytes = off;
    MPI_Request rq[3];
    int32_t verdict = 0;
    pthread_mutex_lock(&m->mpi);
    MPI_Irecv(&verdict, 1, MPI_INT32_T, 0, TAG_VERDICT, MPI_COMM_WORLD, &rq[2]);
    MPI_Isend(&h, (int)sizeof h, MPI_BYTE, 0, TAG_DONE, MPI_COMM_WORLD, &rq[0]);
    MPI_Isend(buf, (int)off, MPI_BYTE, 0, TAG_DATA, MPI_COMM_WORLD, &rq[1]);
    pthread_mutex_unlock(&m->mpi);
    for (int i = 0; i < 3; ++i) wait_req_ex(d, &rq[i], "sending the results to rank 0", i < 2);
    free(buf);
    stop_agent(m);
    if (!verdict) return 0;
    err->status = verdict;
    err->msg[0] = '\0';
    return -1;
}

/* Sizes of MPI messages are ints: a rank's part must stay under 2 GiB (a 2048x2048 image is
 * 100 MB whole). */
static int finish_root(pn_dist *d, int status, const pn_error *mine, const void *blob, size_t blob_bytes, void *blobs,
                       const pn_dist_items *items, pn_error *err) {
    mpi_impl *m = impl(d);
    pthread_mutex_lock(&m->disp);
    if (status) m->closing = true; /* the others get no more work and report at once */
    pthread_mutex_unlock(&m->disp);
    int32_t verdict = status;
    char msg[sizeof err->msg];
    snprintf(msg, sizeof msg, "%s", status && mine ? mine->msg : "");
    int vrank = status ? 0 : -1;
    d->gather_seconds = 0;
    if (blobs) memcpy(blobs, blob, blob_bytes);
    for (int got = 1; got < d->size; ++got) {
        MPI_Status st;
        int flag = 0;
        done_header h;
        while (!flag) {
            pthread_mutex_lock(&m->mpi);
            MPI_Iprobe(MPI_ANY_SOURCE, TAG_DONE, MPI_COMM_WORLD, &flag, &st);
            if (flag) MPI_Recv(&h, (int)sizeof h, MPI_BYTE, st.MPI_SOURCE, TAG_DONE, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            pthread_mutex_unlock(&m->mpi);
            if (!flag) nap(); /* the agent watches that the ranks live */
        }
        int r = st.MPI_SOURCE;
        atomic_store(&m->finished[r], true);
        double g0 = now_s();
        char *buf = malloc(h.data_bytes ? h.data_bytes : 1);
        if (!buf) fatal(d, "out of memory for rank %d's %llu bytes", r, (unsigned long long)h.data_bytes);
        MPI_Request rq;
        pthread_mutex_lock(&m->mpi);
        MPI_Irecv(buf, (int)h.data_bytes, MPI_BYTE, r, TAG_DATA, MPI_COMM_WORLD, &rq);
        pthread_mutex_unlock(&m->mpi);
        wait_req_ex(d, &rq, "receiving results", true);
        if (h.status && (vrank < 0 || r < vrank)) {
            verdict = h.status, vrank = r;
            snprintf(msg, sizeof msg, "%s", h.msg);
        }
        if (!h.status && !verdict) {
            if (blobs) memcpy((char *)blobs + (size_t)r * blob_bytes, buf, blob_bytes);
            const uint64_t *idx = (const uint64_t *)(buf + blob_bytes);
            const char *p = buf + blob_bytes + h.nitems * sizeof(uint64_t);
            for (uint64_t j = 0; j < h.nitems; ++j) {
                if (idx[j] >= items->n) fatal(d, "rank %d sent item %llu of %zu", r, (unsigned long long)idx[j], items->n);
                p += items->unpack(items->ctx, (size_t)idx[j], p);
                items->done[idx[j]] = 1;
            }
        }
        free(buf);
        d->gather_seconds += now_s() - g0;
    }
    pthread_mutex_lock(&m->mpi);
    MPI_Request *rq = calloc((size_t)d->size, sizeof *rq);
    if (!rq) fatal(d, "out of memory");
    for (int r = 1; r < d->size; ++r) MPI_Isend(&verdict, 1, MPI_INT32_T, r, TAG_VERDICT, MPI_COMM_WORLD, &rq[r]);
    pthread_mutex_unlock(&m->mpi);
    for (int r = 1; r < d->size; ++r) wait_req(d, &rq[r], NULL, "sending the verdict");
    free(rq);
    stop_agent(m);
    if (!verdict) return 0;
    err->status = verdict;
    if (vrank > 0) snprintf(err->msg, sizeof err->msg, "rank %d: %.990s", vrank, msg);
    else snprintf(err->msg, sizeof err->msg, "%s", msg);
    return -1;
}

static int finish(pn_dist *d, int status, const pn_error *mine, const void *blob, size_t blob_bytes, void *blobs,
                  const pn_dist_items *items, pn_error *err) {
    if (status == -1) status = mine && mine->status ? mine->status : PN_EXIT_RUNTIME;
    return d->rank == 0 ? finish_root(d, status, mine, blob, blob_bytes, blobs, items, err)
                        : finish_other(d, status, mine, blob, blob_bytes, items, err);
}

static const pn_dist_ops mpi_ops = {agree, start, claim, finish};

int pn_dist_mpi_init(pn_dist *d, const char *cmd, double timeout_s, bool static_split) {
    memset(d, 0, sizeof *d);
    MPI_Comm_rank(MPI_COMM_WORLD, &d->rank);
    MPI_Comm_size(MPI_COMM_WORLD, &d->size);
    mpi_impl *m = calloc(1, sizeof *m);
    if (!m) return -1;
    m->timeout_s = timeout_s, m->cmd = cmd, m->static_split = static_split;
    pthread_mutex_init(&m->mpi, NULL);
    pthread_mutex_init(&m->disp, NULL);
    pthread_mutex_init(&m->claim, NULL);
    m->last_seen = calloc((size_t)d->size, sizeof *m->last_seen);
    m->finished = calloc((size_t)d->size, sizeof *m->finished);
    d->rank_seconds = calloc((size_t)d->size, sizeof *d->rank_seconds);
    d->rank_threads = calloc((size_t)d->size, sizeof *d->rank_threads);
    d->rank_items = calloc((size_t)d->size, sizeof *d->rank_items);
    if (!m->last_seen || !m->finished || !d->rank_seconds || !d->rank_threads || !d->rank_items) return -1;
    d->ops = &mpi_ops;
    d->impl = m;
    /* Threads: a rank bound to some CPUs (mpirun's default --bind-to core) uses those; an
     * unbound one its share of the node among the ranks on it. */
    MPI_Comm node;
    int local = 1;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &local);
    MPI_Comm_free(&node);
    int mine = pn_cli_default_threads();
    long online = sysconf(_SC_NPROCESSORS_ONLN);
    d->default_threads = mine < online ? mine : (mine / local > 0 ? mine / local : 1);
    return 0;
}

void pn_dist_mpi_free(pn_dist *d) {
    mpi_impl *m = d->impl;
    if (m) {
        stop_agent(m);
        free(m->last_seen);
        free(m->finished);
        free(m);
    }
    free(d->rank_seconds);
    free(d->rank_threads);
    free(d->rank_items);
    memset(d, 0, sizeof *d);
}
