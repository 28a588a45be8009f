/* threads.c - see threads.h. */
#define _GNU_SOURCE
#include "threads.h"

#include <sched.h>
#include <stdlib.h>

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
