/* threads.c - worker threads started on CPUs of their own, ahead of their work (see threads.h). */
#define _GNU_SOURCE
#include "penumbra/util/threads.h"

#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <time.h>
#if defined(__x86_64__) || defined(__SSE2__)
#include <emmintrin.h>
#define cpu_relax() _mm_pause()
#else
#define cpu_relax() ((void)0)
#endif

#if defined(__linux__) && defined(__GLIBC__)
typedef struct start {
    void *(*fn)(void *);
    void *arg;
    cpu_set_t allowed; /* the creator's mask, restored by the thread itself */
} start;

static void *trampoline(void *p) {
    start s = *(start *)p;
    free(p);
    pthread_setaffinity_np(pthread_self(), sizeof s.allowed, &s.allowed); /* failure: stays placed */
    return s.fn(s.arg);
}

int pn_thread_pick_cpu(const cpu_set_t *allowed, int self, int index) {
    int n = 0;
    for (int c = 0; c < CPU_SETSIZE; ++c) n += c != self && CPU_ISSET(c, allowed);
    if (n == 0) return -1;
    int want = index % n;
    for (int c = 0; c < CPU_SETSIZE; ++c)
        if (c != self && CPU_ISSET(c, allowed) && want-- == 0) return c;
    return -1;
}

int pn_thread_start(pthread_t *t, int index, void *(*fn)(void *), void *arg) {
    start *s = malloc(sizeof *s);
    int cpu = -1;
    if (s && sched_getaffinity(0, sizeof s->allowed, &s->allowed) == 0)
        cpu = pn_thread_pick_cpu(&s->allowed, sched_getcpu(), index);
    pthread_attr_t attr;
    if (cpu < 0 || pthread_attr_init(&attr) != 0) {
        free(s);
        return pthread_create(t, NULL, fn, arg);
    }
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    s->fn = fn, s->arg = arg;
    int rc = pthread_attr_setaffinity_np(&attr, sizeof one, &one) == 0 ? pthread_create(t, &attr, trampoline, s) : -1;
    pthread_attr_destroy(&attr);
    if (rc != 0) { /* the hint refused: a plain thread */
        free(s);
        rc = pthread_create(t, NULL, fn, arg);
    }
    return rc;
}
#else
int pn_thread_start(pthread_t *t, int index, void *(*fn)(void *), void *arg) {
    (void)index;
    return pthread_create(t, NULL, fn, arg);
}
#endif

static double seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Spins until *flag >= want for up to `ms` milliseconds; whether it got there. */
static int spin_until(_Atomic int *flag, int want, double ms) {
    double until = -1.0;
    for (unsigned k = 0;; ++k) {
        if (atomic_load_explicit(flag, memory_order_acquire) >= want) return 1;
        cpu_relax();
        if ((k & 255) == 255) {
            double t = seconds();
            if (until < 0.0) until = t + 1e-3 * ms;
            else if (t > until) return 0;
        }
    }
}

/* Sleeps until *flag >= want. The flag is stored before the mutex is taken for the broadcast,
 * so a waiter checking it under the mutex either sees it or is asleep when the broadcast comes. */
static void sleep_until(pn_team *t, _Atomic int *flag, int want) {
    pthread_mutex_lock(&t->mutex);
    while (atomic_load_explicit(flag, memory_order_acquire) < want) pthread_cond_wait(&t->cond, &t->mutex);
    pthread_mutex_unlock(&t->mutex);
}

static void wake_all(pn_team *t) {
    pthread_mutex_lock(&t->mutex);
    pthread_cond_broadcast(&t->cond);
    pthread_mutex_unlock(&t->mutex);
}

static void *team_worker(void *p) {
    pn_team *t = p;
    if (!spin_until(&t->go, 1, PN_TEAM_SPIN_MS)) sleep_until(t, &t->go, 1);
    if (atomic_load_explicit(&t->go, memory_order_acquire) != 1) return NULL; /* ended unrun */
    t->fn(t->arg);
    if (atomic_fetch_add_explicit(&t->done, 1, memory_order_acq_rel) + 1 == t->n) wake_all(t);
    return NULL;
}

void pn_team_start(pn_team *t, int workers) {
    t->n = 0, t->fn = NULL, t->arg = NULL;
    atomic_init(&t->go, 0);
    atomic_init(&t->done, 0);
    pthread_mutex_init(&t->mutex, NULL);
    pthread_cond_init(&t->cond, NULL);
    t->tid = workers > 0 ? calloc((size_t)workers, sizeof *t->tid) : NULL;
    if (!t->tid) return;
    /* t->n grows as threads start: a worker reads it only after its function, by when
     * pn_team_run (after every start) has published it with `go`. */
    for (int k = 0; k < workers; ++k) {
        if (pn_thread_start(&t->tid[k], k, team_worker, t) != 0) break;
        t->n = k + 1;
    }
}

void pn_team_run(pn_team *t, void (*fn)(void *), void *arg) {
    t->fn = fn, t->arg = arg;
    atomic_store_explicit(&t->go, 1, memory_order_release);
    wake_all(t);
}

void pn_team_wait(pn_team *t) {
    /* The workers end within about one work item of the caller: spin for that long first. */
    if (!spin_until(&t->done, t->n, 0.2)) sleep_until(t, &t->done, t->n);
}

void pn_team_end(pn_team *t) {
    int waiting = 0;
    if (atomic_compare_exchange_strong(&t->go, &waiting, 2)) wake_all(t); /* never run: release them */
    for (int k = 0; k < t->n; ++k) pthread_join(t->tid[k], NULL);
    free(t->tid);
    t->tid = NULL, t->n = 0;
    pthread_cond_destroy(&t->cond);
    pthread_mutex_destroy(&t->mutex);
}
