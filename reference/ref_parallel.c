/* ref_parallel.c - fork-based work distribution with results in MAP_SHARED memory. */
#define _GNU_SOURCE
#include "ref_parallel.h"

#include <errno.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "penumbra/util/progress.h"

#define PAR_CHUNK 64
#define PAR_MAX_PROCS 256

typedef struct par_shared {
    atomic_size_t next;      /* first item not yet claimed */
    atomic_size_t done;      /* items finished (progress) */
    atomic_int failed;       /* 1 once a worker has stored its error */
    pn_error err;
    pn_ref_stats stats[PAR_MAX_PROCS];
} par_shared;

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static double cpu_s(int who) {
    struct rusage u;
    getrusage(who, &u);
    return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/* The body of every worker: claim chunks until the items run out or someone failed. */
static void work_loop(par_shared *sh, int id, size_t n, size_t stride, pn_par_item_fn fn, void *ctx, double *out) {
    pn_ref_work w;
    memset(&w, 0, sizeof w);
    pn_error err;
    pn_error_clear(&err);
    for (;;) {
        if (atomic_load(&sh->failed)) break;
        size_t lo = atomic_fetch_add(&sh->next, PAR_CHUNK);
        if (lo >= n) break;
        size_t hi = lo + PAR_CHUNK < n ? lo + PAR_CHUNK : n;
        for (size_t i = lo; i < hi; i++) {
            if (fn(ctx, i, out + i * stride, &w, &err)) {
                int expected = 0;
                if (atomic_compare_exchange_strong(&sh->failed, &expected, 1)) sh->err = err;
                goto out;
            }
        }
        atomic_fetch_add(&sh->done, hi - lo);
    }
out:
    sh->stats[id] = w.stats;
    pn_ref_work_free(&w);
}

int pn_par_run(size_t n, size_t stride, int procs, bool quiet, const char *label, pn_par_item_fn fn, void *ctx,
               double *out, pn_par_report *report, pn_error *err) {
    memset(report, 0, sizeof *report);
    if (procs < 1) procs = 1;
    if (procs > PAR_MAX_PROCS) procs = PAR_MAX_PROCS;
    if ((size_t)procs > (n + PAR_CHUNK - 1) / PAR_CHUNK) procs = (int)((n + PAR_CHUNK - 1) / PAR_CHUNK);
    if (procs < 1) procs = 1;
    size_t out_bytes = n * stride * sizeof(double);
    size_t bytes = sizeof(par_shared) + out_bytes;
    void *map = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (map == MAP_FAILED) return pn_error_set(err, PN_EXIT_RUNTIME, "reference: cannot map %zu bytes of shared memory: %s", bytes, strerror(errno));
    par_shared *sh = map;
    double *shared_out = (double *)((char *)map + sizeof(par_shared));
    atomic_init(&sh->next, 0);
    atomic_init(&sh->done, 0);
    atomic_init(&sh->failed, 0);

    pn_progress prog;
    pn_progress_init(&prog, label, n, quiet);
    double t0 = now_s(), c0 = cpu_s(RUSAGE_SELF) + cpu_s(RUSAGE_CHILDREN);
    int rc = 0;
    if (procs == 1) {
        work_loop(sh, 0, n, stride, fn, ctx, shared_out);
    } else {
        pid_t pids[PAR_MAX_PROCS];
        int started = 0;
        fflush(NULL); /* no buffered output duplicated into the children */
        for (; started < procs; started++) {
            pid_t p = fork();
            if (p < 0) {
                rc = pn_error_set(err, PN_EXIT_RUNTIME, "reference: fork failed: %s", strerror(errno));
                atomic_store(&sh->failed, 2);
                break;
            }
            if (p == 0) {
                work_loop(sh, started, n, stride, fn, ctx, shared_out);
                _exit(0);
            }
            pids[started] = p;
        }
        int alive = started;
        while (alive > 0) {
            for (int k = 0; k < started; k++) {
                if (pids[k] <= 0) continue;
                int status;
                pid_t r = waitpid(pids[k], &status, WNOHANG);
                if (r == 0) continue;
                if (r < 0 && errno == EINTR) continue;
                pids[k] = 0;
                alive--;
                if (r > 0 && !(WIFEXITED(status) && WEXITSTATUS(status) == 0) && !rc) {
                    atomic_store(&sh->failed, 2);
                    if (WIFSIGNALED(status))
                        rc = pn_error_set(err, PN_EXIT_RUNTIME, "reference: worker process died with signal %d (%s)",
                                          WTERMSIG(status), strsignal(WTERMSIG(status)));
                    else
                        rc = pn_error_set(err, PN_EXIT_RUNTIME, "reference: worker process exited with status %d",
                                          WIFEXITED(status) ? WEXITSTATUS(status) : -1);
                }
            }
            if (alive > 0) {
                atomic_store(&prog.done, atomic_load(&sh->done));
                pn_progress_draw(&prog);
                usleep(20000);
            }
        }
    }
    atomic_store(&prog.done, atomic_load(&sh->done));
    pn_progress_finish(&prog);
    report->wall_s = now_s() - t0;
    report->cpu_s = cpu_s(RUSAGE_SELF) + cpu_s(RUSAGE_CHILDREN) - c0;
    if (!rc && atomic_load(&sh->failed) == 1) {
        *err = sh->err;
        rc = -1;
    }
    for (int k = 0; k < procs; k++) {
        report->stats.points += sh->stats[k].points;
        report->stats.closed += sh->stats[k].closed;
        report->stats.umbra += sh->stats[k].umbra;
        report->stats.boolean += sh->stats[k].boolean;
    }
    if (!rc) memcpy(out, shared_out, out_bytes);
    munmap(map, bytes);
    return rc ? -1 : 0;
}
