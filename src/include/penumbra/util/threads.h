/* threads.h - worker threads: started on CPUs of their own, and ahead of their work (a team).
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

/* A team: worker threads started before their work is ready, so that their start (thread
 * creation, the waking of an idle CPU: 0.6-0.9 ms measured here, against an 11 ms frame) overlaps
 * the caller's set-up instead of delaying the work. Each worker waits for pn_team_run, spinning
 * for up to PN_TEAM_SPIN_MS (an awake CPU starts at once), then asleep (a long set-up costs no
 * more than that); it runs the function once and reports back. The caller works too and meets
 * the workers in pn_team_wait, which returns once every worker's function has returned (a short
 * spin, then asleep): the work is done there, before the threads' exit and join (pn_team_end),
 * which are clean-up. */
#define PN_TEAM_SPIN_MS 5
typedef struct pn_team {
    int n;          /* workers started */
    pthread_t *tid;
    void (*fn)(void *);
    void *arg;
    _Atomic int go;   /* 0 waiting, 1 run fn (fn and arg set before), 2 quit unrun */
    _Atomic int done; /* workers whose fn returned */
    pthread_mutex_t mutex; /* with cond: only for sleeping on go and done */
    pthread_cond_t cond;
} pn_team;

/* Starts up to `workers` threads (placement hints as pn_thread_start); t->n says how many
 * started (fewer when thread creation fails: the caller then does more of the work). */
void pn_team_start(pn_team *t, int workers);
/* Each worker calls fn(arg) once. */
void pn_team_run(pn_team *t, void (*fn)(void *), void *arg);
/* Until every worker's fn has returned (pn_team_run called before). */
void pn_team_wait(pn_team *t);
/* Releases workers still waiting (never run), joins all and frees the team. */
void pn_team_end(pn_team *t);

#if defined(__linux__) && defined(__GLIBC__) && defined(_GNU_SOURCE)
#include <sched.h>
/* The CPU worker `index` is placed on: the index-th (round robin) CPU of `allowed` other than
 * `self`, the creator's; -1 when there is none (no hint). */
int pn_thread_pick_cpu(const cpu_set_t *allowed, int self, int index);
#endif

#endif
