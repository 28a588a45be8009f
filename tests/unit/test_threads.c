/* test_threads.c - threads.h: the placement hint's choice of CPU, a started thread running its
 * function unpinned (with its creator's mask), and the team's run-once and wait. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <sched.h>
#include <stdatomic.h>
#include <string.h>
#include <time.h>

#include "penumbra/util/threads.h"

static cpu_set_t set_of(const int *cpus, int n) {
    cpu_set_t s;
    CPU_ZERO(&s);
    for (int i = 0; i < n; ++i) CPU_SET(cpus[i], &s);
    return s;
}

static void test_pick_cpu(void **st) {
    (void)st;
    cpu_set_t two = set_of((const int[]){0, 1}, 2);
    assert_int_equal(pn_thread_pick_cpu(&two, 0, 0), 1);
    assert_int_equal(pn_thread_pick_cpu(&two, 0, 1), 1); /* only one other CPU */
    assert_int_equal(pn_thread_pick_cpu(&two, 1, 0), 0);
    cpu_set_t four = set_of((const int[]){0, 1, 2, 3}, 4);
    const int want[5] = {0, 1, 3, 0, 1}; /* round robin, skipping the creator's CPU 2 */
    for (int k = 0; k < 5; ++k) assert_int_equal(pn_thread_pick_cpu(&four, 2, k), want[k]);
    cpu_set_t sparse = set_of((const int[]){5, 9, 700}, 3);
    assert_int_equal(pn_thread_pick_cpu(&sparse, 9, 0), 5);
    assert_int_equal(pn_thread_pick_cpu(&sparse, 9, 1), 700);
    assert_int_equal(pn_thread_pick_cpu(&sparse, 3, 2), 700); /* a creator outside the mask */
    cpu_set_t one = set_of((const int[]){3}, 1);
    assert_int_equal(pn_thread_pick_cpu(&one, 3, 0), -1); /* no other CPU: no hint */
    assert_int_equal(pn_thread_pick_cpu(&one, 0, 4), 3);
}

typedef struct seen {
    int ran;
    int mask_ok;
} seen;

static cpu_set_t creator_mask;

static void *record(void *p) {
    seen *s = p;
    cpu_set_t m;
    s->ran = 1;
    s->mask_ok = pthread_getaffinity_np(pthread_self(), sizeof m, &m) == 0 && CPU_EQUAL(&m, &creator_mask);
    return p;
}

/* Workers beyond the CPU count too (round robin). With one allowed CPU the hint is off and
 * only the plain start is checked; with two or more, removing the trampoline's unpinning
 * makes mask_ok fail. */
static void test_started_threads_unpinned(void **st) {
    (void)st;
    assert_int_equal(sched_getaffinity(0, sizeof creator_mask, &creator_mask), 0);
    enum { N = 5 };
    pthread_t t[N];
    seen s[N];
    memset(s, 0, sizeof s);
    for (int k = 0; k < N; ++k) assert_int_equal(pn_thread_start(&t[k], k, record, &s[k]), 0);
    for (int k = 0; k < N; ++k) {
        void *r = NULL;
        assert_int_equal(pthread_join(t[k], &r), 0);
        assert_ptr_equal(r, &s[k]);
        assert_int_equal(s[k].ran, 1);
        assert_int_equal(s[k].mask_ok, 1);
    }
}

typedef struct team_work {
    _Atomic int calls;
    _Atomic int slow_done; /* set by the last call, after a sleep longer than the wait's spin */
} team_work;

static void count_call(void *p) {
    team_work *w = p;
    if (atomic_fetch_add(&w->calls, 1) == 0) {
        struct timespec ts = {0, 30 * 1000 * 1000}; /* 30 ms: the caller's wait must sleep, not give up */
        nanosleep(&ts, NULL);
        atomic_store(&w->slow_done, 1);
    }
}

/* Each started worker runs the function exactly once; pn_team_wait returns only after all have
 * returned (one of them sleeps past the wait's spin); a team ended without a run runs nothing;
 * a team of 0 workers is valid. Mutations checked: pn_team_wait returning after its spin alone
 * fails slow_done; a worker skipping the run hangs the wait (ctest's 30 s timeout fails it). */
static void test_team(void **st) {
    (void)st;
    const int sizes[3] = {0, 1, 3};
    for (int k = 0; k < 3; ++k) {
        team_work w;
        atomic_init(&w.calls, 0);
        atomic_init(&w.slow_done, 0);
        pn_team t;
        pn_team_start(&t, sizes[k]);
        assert_int_equal(t.n, sizes[k]);
        pn_team_run(&t, count_call, &w);
        pn_team_wait(&t);
        assert_int_equal(atomic_load(&w.calls), sizes[k]);
        if (sizes[k] > 0) assert_int_equal(atomic_load(&w.slow_done), 1);
        pn_team_end(&t);
        assert_int_equal(atomic_load(&w.calls), sizes[k]);
    }
    team_work w;
    atomic_init(&w.calls, 0);
    pn_team t;
    pn_team_start(&t, 2);
    struct timespec ts = {0, 20 * 1000 * 1000}; /* past the workers' spin: they wait asleep */
    nanosleep(&ts, NULL);
    pn_team_end(&t); /* never run: released and joined */
    assert_int_equal(atomic_load(&w.calls), 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pick_cpu),
        cmocka_unit_test(test_started_threads_unpinned),
        cmocka_unit_test(test_team),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
