/* threads.h - starting worker threads on CPUs of their own.
 *
 * Linux often puts a new thread on its creator's CPU and moves it only when the load balancer
 * next runs: measured on this 2-vCPU VM, half the 2-thread renders of a 11 ms frame ran up to
 * 7 ms late, the two threads sharing one CPU while the other idled (README, Performance). A
 * thread started here is placed first on an allowed CPU other than its creator's (round robin
 * over them, by its index), and unpins itself as its first act, so the scheduler stays free to
 * move it afterwards: a placement hint, not a pinning. */
#ifndef PN_THREADS_H
#define PN_THREADS_H

#include <pthread.h>

/* pthread_create(t, NULL, fn, arg) with the placement hint for worker `index` (0, 1, ...);
 * without the hint where the platform has none or it fails. Returns pthread_create's code. */
int pn_thread_start(pthread_t *t, int index, void *(*fn)(void *), void *arg);

#if defined(__linux__) && defined(__GLIBC__) && defined(_GNU_SOURCE)
#include <sched.h>
/* The CPU worker `index` is placed on: the index-th (round robin) CPU of `allowed` other than
 * `self`, the creator's; -1 when there is none (no hint). */
int pn_thread_pick_cpu(const cpu_set_t *allowed, int self, int index);
#endif

#endif
